//! The nominal gait against two steps of the exact dynamics, and its input validation.

use super::rng::Rng;
use gaitlab::centroidal::CentroidalState;
use gaitlab::gait::{Foot, Gait, GaitError, GaitParams, Mode, NominalStep};
use nalgebra::Vector3;

/// Exact stance on a fixed VRP, written independently of the crate's closed forms:
/// x − r = (x0 − r)·cosh(ωt) + (ẋ0/ω)·sinh(ωt).
fn stance(s: &CentroidalState, vrp: &Vector3<f64>, omega: f64, t: f64) -> CentroidalState {
    let (c, sh) = ((omega * t).cosh(), (omega * t).sinh());
    let d = s.com - vrp;
    CentroidalState::new(
        vrp + d * c + s.com_vel / omega * sh,
        d * omega * sh + s.com_vel * c,
    )
}

fn flight(s: &CentroidalState, g: f64, t: f64) -> CentroidalState {
    let gv = Vector3::new(0.0, 0.0, -g);
    CentroidalState::new(s.com + s.com_vel * t + 0.5 * gv * t * t, s.com_vel + gv * t)
}

/// One step of the exact hybrid dynamics from touchdown on `foot_cop`: stance, flight, then, for
/// the modes without flight, the double support that reverses the vertical velocity. Returns the
/// state at the next touchdown and the next foot's CoP.
fn one_step(
    n: &NominalStep,
    start: &CentroidalState,
    foot_cop: Vector3<f64>,
) -> (CentroidalState, CentroidalState, Vector3<f64>) {
    let vrp = foot_cop + Vector3::new(0.0, 0.0, n.gravity / (n.omega * n.omega));
    let takeoff = stance(start, &vrp, n.omega, n.stance_time);
    let mut landing = flight(&takeoff, n.gravity, n.ballistic_time);
    if !n.mode.is_ballistic() {
        landing.com_vel.z = -landing.com_vel.z;
    }
    let next_cop = foot_cop + Vector3::new(n.step.x, n.step.y, 0.0);
    (takeoff, landing, next_cop)
}

fn assert_close(a: Vector3<f64>, b: Vector3<f64>, tol: f64, what: &str, p: &GaitParams) {
    assert!((a - b).norm() < tol, "{what}: {a:?} vs {b:?} ({p:?})");
}

fn check_two_step_periodicity(p: GaitParams, first: Foot) {
    let gait = Gait::try_from(p).unwrap_or_else(|e| panic!("{e}: {p:?}"));
    let n1 = gait.nominal(first);
    let n2 = gait.nominal(first.other());
    let cop0 = Vector3::new(0.3, -0.2, 0.0);
    let vrp_rel = n1.vrp();
    let start = n1.touchdown_state();
    let s0 = CentroidalState::new(start.com + cop0, start.com_vel);

    let (takeoff1, land1, cop1) = one_step(&n1, &s0, cop0);
    // The step ends where the nominal says: take-off velocity (20), touchdown height z0, and the
    // DCM offset b (19) relative to the next foot's VRP.
    assert_close(
        takeoff1.com_vel,
        n1.takeoff_velocity,
        1e-9,
        "take-off velocity",
        &p,
    );
    assert!(
        (land1.com.z - n1.com_height).abs() < 1e-9,
        "touchdown height ({p:?})"
    );
    let land1_rel = CentroidalState::new(land1.com - cop1, land1.com_vel);
    assert_close(
        land1_rel.dcm(n1.omega) - vrp_rel,
        n1.dcm_offset,
        1e-9,
        "DCM offset b",
        &p,
    );
    // ...which is the next step's nominal touchdown state.
    let next = n2.touchdown_state();
    assert_close(land1_rel.com, next.com, 1e-9, "touchdown CoM", &p);
    assert_close(
        land1_rel.com_vel,
        next.com_vel,
        1e-9,
        "touchdown velocity",
        &p,
    );

    let (_, land2, cop2) = one_step(&n2, &land1, cop1);
    // Two steps later the state relative to the stance VRP repeats.
    assert_close(land2.com - cop2, start.com, 1e-9, "CoM after two steps", &p);
    assert_close(
        land2.com_vel,
        start.com_vel,
        1e-9,
        "velocity after two steps",
        &p,
    );
    // The mean velocity over the two steps is the one asked for.
    let mean = (cop2 - cop0) / (n1.step_time + n2.step_time);
    assert!(
        (mean.x - p.vx).abs() < 1e-9 && (mean.y - p.vy).abs() < 1e-9,
        "mean velocity ({p:?})"
    );
}

fn random_params(rng: &mut Rng, mode: Mode) -> GaitParams {
    let com_height = rng.uniform(0.2, 1.0);
    let gravity = rng.uniform(9.0, 10.0);
    let omega0 = (gravity / com_height).sqrt();
    let omega = match mode {
        Mode::LipmWalking => omega0,
        Mode::Walking => omega0 * rng.uniform(0.5, 0.98),
        Mode::Sneaking | Mode::Running => omega0 * rng.uniform(1.02, 2.5),
    };
    GaitParams {
        vx: rng.uniform(-1.5, 1.5),
        vy: rng.uniform(-0.5, 0.5),
        omega,
        // ωTs up to 4 (Γ ≈ 55): beyond that the unstable stance amplifies rounding past 1e-9.
        stance_time: rng.uniform(0.2, 4.0) / omega,
        com_height,
        pelvis_width: rng.uniform(0.0, 0.3),
        gravity,
        mode: Some(mode),
    }
}

#[test]
fn nominal_gait_repeats_after_two_steps_of_the_exact_dynamics_in_every_mode() {
    let mut rng = Rng::new(42);
    for mode in Mode::ALL {
        for i in 0..200 {
            let p = random_params(&mut rng, mode);
            let foot = if i % 2 == 0 { Foot::Right } else { Foot::Left };
            check_two_step_periodicity(p, foot);
        }
    }
}

#[test]
fn presets_are_periodic_and_in_their_modes() {
    for (p, mode) in [
        (GaitParams::paper_running(), Mode::Running),
        (GaitParams::bolt_lipm_walking(), Mode::LipmWalking),
        (
            GaitParams::paper_running().with_velocity(1.0, 0.0),
            Mode::Running,
        ),
        (
            GaitParams::bolt_lipm_walking().with_velocity(0.0, 0.1),
            Mode::LipmWalking,
        ),
    ] {
        assert_eq!(Gait::try_from(p).unwrap().mode(), mode);
        check_two_step_periodicity(p, Foot::Right);
        check_two_step_periodicity(p, Foot::Left);
    }
    let run = Gait::try_from(GaitParams::paper_running())
        .unwrap()
        .nominal(Foot::Right);
    assert!(
        (run.ballistic_time - 0.2).abs() < 0.005,
        "Bolt's running preset flies ≈ 0.2 s"
    );
}

#[test]
fn worked_example_of_the_algorithm_notes() {
    // Right stance, v = (0.5, 0), ω = 8, Ts = 0.2, z0 = 0.35, l_p = 0.1.
    let p = GaitParams {
        vx: 0.5,
        vy: 0.0,
        omega: 8.0,
        stance_time: 0.2,
        com_height: 0.35,
        pelvis_width: 0.1,
        gravity: 9.81,
        mode: None,
    };
    let n = Gait::try_from(p).unwrap().nominal(Foot::Right);
    assert_eq!(n.mode, Mode::Running);
    assert!((n.ballistic_time - 0.213053592).abs() < 1e-9);
    assert!(
        (n.dcm_offset.y - -0.010727469).abs() < 1e-9,
        "b_y = {}",
        n.dcm_offset.y
    );
    // At the end of a right-stance step the DCM ends inside the next (left) foot.
    assert!(n.dcm_offset.y < 0.0);
    assert!((n.step.y - 0.1).abs() < 1e-12 && (n.step.x - 0.5 * n.step_time).abs() < 1e-12);
}

#[test]
fn lipm_walking_keeps_the_com_height_constant() {
    let g = Gait::try_from(GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0)).unwrap();
    let n = g.nominal(Foot::Left);
    assert_eq!(n.ballistic_time, 0.0);
    for i in 0..=10 {
        let s = n.stance_state_at(n.stance_time * i as f64 / 10.0);
        assert!((s.com.z - 0.3).abs() < 1e-12 && s.com_vel.z.abs() < 1e-12);
    }
}

#[test]
fn walking_vaults_and_sneaking_dips() {
    let base = GaitParams {
        vx: 0.2,
        stance_time: 0.2,
        ..GaitParams::paper_running()
    };
    let walk = Gait::try_from(GaitParams { omega: 4.5, ..base }).unwrap();
    assert_eq!(walk.mode(), Mode::Walking);
    let n = walk.nominal(Foot::Right);
    assert!(n.stance_state_at(n.stance_time / 2.0).com.z > n.com_height);
    let sneak = Gait::try_from(GaitParams {
        omega: 7.0,
        mode: Some(Mode::Sneaking),
        ..base
    })
    .unwrap();
    let n = sneak.nominal(Foot::Right);
    assert!(n.stance_state_at(n.stance_time / 2.0).com.z < n.com_height);
}

/// Between steps without a flight the vertical CoM velocity reverses. Walking's reversal is
/// upward, which a ground that pushes can do at once; sneaking's is downward, which only gravity
/// can do, in at least 2ż_Ts/g: its nominal step has exactly that ballistic phase, the T_f of (17).
#[test]
fn sneakings_reversal_is_ballistic_and_walkings_is_a_push() {
    let base = GaitParams {
        vx: 0.2,
        mode: None,
        ..GaitParams::bolt_lipm_walking()
    };
    let exact_takeoff = |n: &NominalStep| {
        let s = n.touchdown_state();
        stance(&s, &n.vrp(), n.omega, n.stance_time)
    };
    let walk = Gait::try_from(GaitParams { omega: 5.0, ..base }).unwrap();
    let n = walk.nominal(Foot::Right);
    let takeoff = exact_takeoff(&n);
    assert_eq!(n.ballistic_time, 0.0);
    assert!(takeoff.com_vel.z < 0.0 && n.touchdown_velocity.z > 0.0);

    let sneak = Gait::try_from(GaitParams {
        omega: 6.5,
        mode: Some(Mode::Sneaking),
        ..base
    })
    .unwrap();
    let n = sneak.nominal(Foot::Right);
    let takeoff = exact_takeoff(&n);
    // It leaves rising and must land falling as fast.
    assert!(takeoff.com_vel.z > 0.1);
    assert!((n.touchdown_velocity.z + takeoff.com_vel.z).abs() < 1e-9);
    let free_fall = 2.0 * takeoff.com_vel.z / n.gravity;
    assert!(
        (n.ballistic_time - free_fall).abs() < 1e-9,
        "{} vs {free_fall}",
        n.ballistic_time
    );
    // Free fall over that time lands it at its touchdown height with its touchdown velocity.
    let landing = flight(&takeoff, n.gravity, n.ballistic_time);
    assert!((landing.com.z - n.com_height).abs() < 1e-9);
    assert!((landing.com_vel.z - n.touchdown_velocity.z).abs() < 1e-9);
    // The same ω, Ts and z0 as a run: the same orbit, the feet only stay down.
    let run = Gait::try_from(GaitParams {
        omega: 6.5,
        mode: Some(Mode::Running),
        ..base
    })
    .unwrap()
    .nominal(Foot::Right);
    assert_eq!(
        (run.ballistic_time, run.step, run.dcm_offset),
        (n.ballistic_time, n.step, n.dcm_offset)
    );
}

#[test]
fn invalid_parameters_are_named_with_their_range() {
    let base = GaitParams::paper_running();
    let cases = [
        (GaitParams { omega: 0.0, ..base }, "omega"),
        (
            GaitParams {
                omega: -3.0,
                ..base
            },
            "omega",
        ),
        (
            GaitParams {
                stance_time: 0.0,
                ..base
            },
            "stance_time",
        ),
        (
            GaitParams {
                com_height: -0.1,
                ..base
            },
            "com_height",
        ),
        (
            GaitParams {
                vx: f64::NAN,
                ..base
            },
            "vx",
        ),
        (
            GaitParams {
                vy: f64::INFINITY,
                ..base
            },
            "vy",
        ),
        (
            GaitParams {
                pelvis_width: f64::NAN,
                ..base
            },
            "pelvis_width",
        ),
        (
            GaitParams {
                gravity: 0.0,
                ..base
            },
            "gravity",
        ),
    ];
    for (p, name) in cases {
        match Gait::try_from(p) {
            Err(e @ GaitError::OutOfRange(gaitlab::config::RangeError { name: n, .. })) => {
                assert_eq!(n, name);
                let msg = e.to_string();
                assert!(msg.contains(name) && msg.contains("must be"), "{msg}");
            }
            other => panic!("{name}: expected OutOfRange, got {other:?}"),
        }
    }
}

#[test]
fn a_mode_that_does_not_fit_omega_is_refused() {
    let walk = GaitParams::bolt_lipm_walking();
    let omega0 = walk.omega;
    for (omega, mode) in [
        (omega0, Mode::Running),
        (omega0 * 0.9, Mode::Running),
        (omega0 * 0.9, Mode::Sneaking),
        (omega0 * 1.1, Mode::Walking),
        (omega0 * 1.1, Mode::LipmWalking),
    ] {
        let err = Gait::try_from(GaitParams {
            omega,
            mode: Some(mode),
            ..walk
        })
        .unwrap_err();
        assert!(
            matches!(err, GaitError::ModeMismatch { mode: m, .. } if m == mode),
            "{err}"
        );
        assert!(err.to_string().contains("ω0"), "{err}");
    }
}

#[test]
fn the_swing_lift_leaves_and_lands_still_peaks_at_one_and_its_derivatives_are_its_slopes() {
    use gaitlab::gait::swing::lift_shape;
    for b in [2, 3, 4] {
        let apex = 3.0 / (3.0 + b as f64);
        let (h, dh, _) = lift_shape(apex, b);
        assert!(
            (h - 1.0).abs() < 1e-12 && dh.abs() < 1e-12,
            "b {b}: apex {h}, {dh}"
        );
        for s in [0.0, 1.0] {
            let (h, dh, _) = lift_shape(s, b);
            assert!(
                h.abs() < 1e-12 && dh.abs() < 1e-12,
                "b {b} at {s}: {h}, {dh}"
            );
        }
        let e = 1e-6;
        for k in 1..100 {
            let s = k as f64 / 100.0;
            let (h, dh, ddh) = lift_shape(s, b);
            let (hp, dhp, _) = lift_shape(s + e, b);
            let (hm, dhm, _) = lift_shape(s - e, b);
            assert!(
                ((hp - hm) / (2.0 * e) - dh).abs() < 1e-6,
                "b {b}, σ {s}: dh"
            );
            assert!(
                ((dhp - dhm) / (2.0 * e) - ddh).abs() < 1e-5,
                "b {b}, σ {s}: ddh"
            );
            assert!((0.0..=1.0 + 1e-12).contains(&h));
        }
    }
    // b = 3 is 64σ³(1−σ)³.
    let s: f64 = 0.3;
    assert!((lift_shape(s, 3).0 - 64.0 * (s * (1.0 - s)).powi(3)).abs() < 1e-12);
}

/// ẍ = ω²(x − r), integrated by RK4 in `steps` steps over `t`: the stance dynamics under the
/// virtual constraint, with no closed form.
fn integrate_stance(
    s: &CentroidalState,
    vrp: &Vector3<f64>,
    omega: f64,
    t: f64,
    steps: usize,
) -> CentroidalState {
    super::centroidal::rk4(*s, t, steps, |x| omega * omega * (x - vrp))
}

/// The step onto a foothold Δz higher (or lower) under the exact stance dynamics: it starts z0
/// above its own foot and ends z0 above the next, with the take-off velocity and the vertical
/// DCM offset (to the next VRP, Δz higher) that `rising` gives, and the horizontal motion of the
/// flat step: the next step starts as on flat ground.
#[test]
fn a_step_onto_a_higher_or_lower_foothold_ends_z0_above_it_under_the_exact_dynamics() {
    let walking = GaitParams {
        omega: 4.5,
        vx: 0.2,
        stance_time: 0.2,
        ..GaitParams::paper_running()
    };
    let lipm = GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.05);
    for (params, foot) in [(lipm, Foot::Right), (walking, Foot::Left)] {
        let n = Gait::try_from(params).unwrap().nominal(foot);
        assert!(!n.mode.is_ballistic());
        assert_eq!(n.rising(0.0), n);
        for dz in [-0.05, -0.03, 0.02, 0.04] {
            let r = n.rising(dz);
            let start = r.touchdown_state();
            assert!(
                (start.com.z - n.com_height).abs() < 1e-12,
                "starts z0 above its foot"
            );
            let vrp = r.vrp();
            let takeoff = integrate_stance(&start, &vrp, r.omega, r.stance_time, 20_000);
            let what = format!("{:?} Δz {dz}", n.mode);
            assert!(
                (takeoff.com.z - dz - n.com_height).abs() < 1e-9,
                "{what}: ends {} above the next foot",
                takeoff.com.z - dz
            );
            assert!(
                (takeoff.com_vel.z - r.takeoff_velocity.z).abs() < 1e-9,
                "{what}: take-off velocity"
            );
            let next_vrp = Vector3::new(n.step.x, n.step.y, dz + n.vrp_height);
            let offset = takeoff.dcm(r.omega) - next_vrp;
            assert!(
                (offset.z - r.dcm_offset.z).abs() < 1e-9,
                "{what}: vertical DCM offset {} vs {}",
                offset.z,
                r.dcm_offset.z
            );
            // The horizontal motion is the flat step's: (10) does not couple it to z.
            let flat = integrate_stance(
                &n.touchdown_state(),
                &n.vrp(),
                n.omega,
                n.stance_time,
                20_000,
            );
            assert!((flat.com.xy() - takeoff.com.xy()).norm() < 1e-9, "{what}");
            assert!((offset.xy() - n.dcm_offset.xy()).norm() < 1e-9, "{what}");
        }
    }
    // In the ballistic modes the flight absorbs Δz: the stance is the flat one.
    let running = Gait::try_from(GaitParams::paper_running()).unwrap();
    let n = running.nominal(Foot::Right);
    assert_eq!(n.rising(0.03), n);
}
