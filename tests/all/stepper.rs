//! The step-adaptation QP and the stepper state machine.

use super::rng::Rng;
use gaitlab::centroidal::{CentroidalState, flight_state};
use gaitlab::gait::{Foot, Gait, GaitParams, Mode, NominalStep};
use gaitlab::stepper::{
    FallbackPlan, Interval, Phase, PhaseClock, QpError, SolveMethod, StepBounds, StepEvent, StepQp,
    Stepper, StepperConfig, StepperError, StepperInput, StepperOutput, predict_and_bound,
};
use nalgebra::Vector3;

pub fn gaits() -> Vec<(&'static str, GaitParams)> {
    let run = GaitParams::paper_running();
    let lipm = GaitParams::bolt_lipm_walking();
    vec![
        ("running in place", run),
        ("running forward", run.with_velocity(1.0, 0.0)),
        ("running sideways", run.with_velocity(0.0, 0.2)),
        ("lipm walking in place", lipm),
        ("lipm walking forward", lipm.with_velocity(0.3, 0.0)),
        ("lipm walking sideways", lipm.with_velocity(0.0, 0.1)),
        (
            "walking",
            GaitParams {
                omega: 5.0,
                mode: None,
                ..lipm.with_velocity(0.2, 0.0)
            },
        ),
        (
            "sneaking",
            GaitParams {
                omega: 6.5,
                mode: Some(Mode::Sneaking),
                ..lipm.with_velocity(0.2, 0.05)
            },
        ),
    ]
}

/// A stepper with the default configuration, right stance on the origin.
fn stepper_at_origin(params: GaitParams) -> Stepper {
    Stepper::new(
        StepperConfig::default(),
        params,
        Foot::Right,
        Vector3::zeros(),
    )
    .unwrap()
}

fn input(state: CentroidalState) -> StepperInput {
    StepperInput {
        state,
        yaw: 0.0,
        swing_foot: None,
        swing_velocity: None,
        stance_foot: None,
        swing_contact: false,
    }
}

/// World-frame nominal state `t` into the stance of `n` on `foot`.
fn nominal_world(n: &NominalStep, foot: &Vector3<f64>, t: f64) -> CentroidalState {
    let s = n.stance_state_at(t);
    CentroidalState::new(s.com + foot, s.com_vel)
}

fn assert_plan_is_nominal(out: &StepperOutput, n: &NominalStep, foot: &Vector3<f64>, what: &str) {
    let p = &out.plan;
    let step = p.next_foot - foot;
    let tol = 1e-9;
    assert!(
        out.fallback.is_none(),
        "{what}: fallback {:?}",
        out.fallback
    );
    assert!(
        (step.x - n.step.x).abs() < tol && (step.y - n.step.y).abs() < tol,
        "{what}: step {step:?} vs {:?}",
        n.step
    );
    assert!(
        (p.stance_time - n.stance_time).abs() < tol,
        "{what}: Ts {} vs {}",
        p.stance_time,
        n.stance_time
    );
    assert!(
        (p.ballistic_time - n.ballistic_time).abs() < tol,
        "{what}: Tf {} vs {}",
        p.ballistic_time,
        n.ballistic_time
    );
    assert!(
        (p.dcm_offset - n.dcm_offset.xy()).norm() < tol,
        "{what}: b {:?} vs {:?}",
        p.dcm_offset,
        n.dcm_offset
    );
}

#[test]
fn without_disturbance_the_qp_returns_the_nominal_step() {
    for (name, params) in gaits() {
        for foot in [Foot::Right, Foot::Left] {
            let n = Gait::try_from(params).unwrap().nominal(foot);
            let origin = Vector3::new(0.4, -0.3, 0.0);
            let mut stepper = Stepper::new(StepperConfig::default(), params, foot, origin)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let dt = stepper.config().dt;
            // Stance, tick by tick along the nominal trajectory, up to just before take-off.
            let ticks = (n.stance_time / dt).round() as usize;
            for k in 0..ticks {
                let t = k as f64 * dt;
                let out = stepper.tick(&input(nominal_world(&n, &origin, t)));
                assert_eq!(out.phase, Phase::Stance);
                assert_plan_is_nominal(
                    &out,
                    &n,
                    &origin,
                    &format!("{name}, {foot} stance, t = {t:.3}"),
                );
            }
            if n.mode.is_ballistic() {
                let takeoff = nominal_world(&n, &origin, n.stance_time);
                for k in 0..(n.ballistic_time / dt) as usize {
                    let tau = k as f64 * dt;
                    let out = stepper.tick(&input(flight_state(&takeoff, n.gravity, tau)));
                    assert_eq!(out.phase, Phase::Ballistic, "{name}: τ = {tau}");
                    if k == 0 {
                        assert_eq!(out.event, Some(StepEvent::TakeOff));
                    }
                    assert_plan_is_nominal(
                        &out,
                        &n,
                        &origin,
                        &format!("{name}, flight τ = {tau:.3}"),
                    );
                }
            }
        }
    }
}

/// A random perturbation of the nominal state `t` into stance (stance frame).
fn perturbed(n: &NominalStep, t: f64, rng: &mut Rng, size: f64) -> CentroidalState {
    let s = n.stance_state_at(t);
    let mut r = |k: f64| rng.uniform(-k, k) * size;
    CentroidalState::new(
        s.com + Vector3::new(r(0.03), r(0.03), r(0.01)),
        s.com_vel + Vector3::new(r(0.5), r(0.5), r(0.1)),
    )
}

/// Every hard constraint of (30) at the solution, checked from the paper's quantities.
fn assert_constraints_hold(
    sol: &gaitlab::stepper::QpSolution,
    pr: &gaitlab::stepper::Prediction,
    b: &StepBounds,
    what: &str,
) {
    let tol = 1e-7;
    let v = pr.takeoff_velocity.xy();
    // (30b) holds exactly for the reported offset.
    let xi = pr.dcm_const + sol.gamma * pr.dcm_per_gamma;
    let residual = sol.step - (sol.flight_time * v + xi - sol.dcm_offset);
    assert!(
        residual.norm() < 1e-9,
        "{what}: (30b) residual {residual:?}"
    );
    let reach = sol.step - sol.flight_time * v;
    assert!(
        b.step_x.contains(reach.x, tol) && b.step_y.contains(reach.y, tol),
        "{what}: reach {reach:?} {b:?}"
    );
    assert!(
        b.gamma.contains(sol.gamma, tol),
        "{what}: Γ {} {:?}",
        sol.gamma,
        b.gamma
    );
    assert!(
        b.flight_time.contains(sol.flight_time, tol),
        "{what}: Tf {} {:?}",
        sol.flight_time,
        b.flight_time
    );
    // Soft bounds: whatever b exceeds is carried by a non-negative slack.
    let [sxl, sxh, syl, syh] = sol.slack;
    assert!(
        sol.slack.iter().all(|s| *s >= -tol),
        "{what}: slacks {:?}",
        sol.slack
    );
    let (bx, by) = (sol.dcm_offset.x, sol.dcm_offset.y);
    assert!(
        bx >= b.dcm_offset_x.lo - sxl - tol && bx <= b.dcm_offset_x.hi + sxh + tol,
        "{what}: b_x"
    );
    assert!(
        by >= b.dcm_offset_y.lo - syl - tol && by <= b.dcm_offset_y.hi + syh + tol,
        "{what}: b_y"
    );
}

#[test]
fn solutions_meet_their_kkt_conditions_and_every_constraint() {
    let mut rng = Rng::new(7);
    let config = StepperConfig::default();
    let mut solved = 0;
    for (name, params) in gaits() {
        let gait = Gait::try_from(params).unwrap();
        for foot in [Foot::Right, Foot::Left] {
            let n = gait.nominal(foot);
            let (p0, b0) = predict_and_bound(
                &n,
                &config,
                PhaseClock::Stance { t: 0.0 },
                &n.touchdown_state(),
            );
            let mut qp = StepQp::new(&config.weights, &n, &p0, &b0).unwrap();
            for k in 0..60 {
                // Large pushes (up to 1.5 m/s) drive the QP onto its bounds.
                let size = if k % 3 == 0 { 3.0 } else { 1.0 };
                let in_flight = n.mode.is_ballistic() && k % 2 == 1;
                let (clock, state) = if in_flight {
                    let tau = rng.uniform(0.0, n.ballistic_time);
                    let takeoff = n.stance_state_at(n.stance_time);
                    let s = flight_state(&takeoff, n.gravity, tau);
                    let mut s2 = s;
                    s2.com_vel.x += rng.uniform(-0.5, 0.5) * size;
                    s2.com_vel.y += rng.uniform(-0.5, 0.5) * size;
                    (
                        PhaseClock::Ballistic {
                            tau,
                            gamma: n.gamma,
                        },
                        s2,
                    )
                } else {
                    let t = rng.uniform(0.0, n.stance_time);
                    (PhaseClock::Stance { t }, perturbed(&n, t, &mut rng, size))
                };
                let what = format!("{name}, {foot}, case {k}");
                let (pr, b) = predict_and_bound(&n, &config, clock, &state);
                let sol = qp
                    .solve(&n, &pr, &b)
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                let kkt = qp.kkt_residuals();
                assert!(kkt.stationarity < 1e-6, "{what}: {kkt:?}");
                assert!(
                    kkt.primal < 1e-8 && kkt.dual < 1e-8 && kkt.complementarity < 1e-6,
                    "{what}: {kkt:?}"
                );
                assert_constraints_hold(&sol, &pr, &b, &what);
                if !n.mode.is_ballistic() {
                    assert_eq!(
                        sol.flight_time, 0.0,
                        "{what}: walking has no ballistic phase"
                    );
                }
                solved += 1;
            }
        }
    }
    assert!(solved > 900);
}

#[test]
fn the_warm_active_set_gives_clarabels_answer_on_most_ticks() {
    // Tick by tick through pushed stances and flights, as the stepper sees them: a warm QP and
    // one that calls clarabel every tick must agree, and the warm start must carry most ticks.
    let config = StepperConfig::default();
    let dt = config.dt;
    let (mut ticks, mut warm) = (0, 0);
    for (name, params) in gaits() {
        let gait = Gait::try_from(params).unwrap();
        let n = gait.nominal(Foot::Left);
        let (p0, b0) = predict_and_bound(
            &n,
            &config,
            PhaseClock::Stance { t: 0.0 },
            &n.touchdown_state(),
        );
        let mut hot = StepQp::new(&config.weights, &n, &p0, &b0).unwrap();
        let mut cold = StepQp::new(&config.weights, &n, &p0, &b0).unwrap();
        cold.set_warm_start(false);
        for push in [0.0, 0.3, -0.6] {
            let stance_ticks = (n.stance_time / dt).round() as usize;
            let flight_ticks = (n.ballistic_time / dt).round() as usize;
            for k in 0..stance_ticks + flight_ticks {
                let (clock, mut state) = if k < stance_ticks {
                    let t = k as f64 * dt;
                    (PhaseClock::Stance { t }, n.stance_state_at(t))
                } else {
                    let tau = (k - stance_ticks) as f64 * dt;
                    let takeoff = n.stance_state_at(n.stance_time);
                    let clock = PhaseClock::Ballistic {
                        tau,
                        gamma: n.gamma,
                    };
                    (clock, flight_state(&takeoff, n.gravity, tau))
                };
                state.com_vel.x += push;
                state.com_vel.y += 0.5 * push;
                let (pr, b) = predict_and_bound(&n, &config, clock, &state);
                let what = format!("{name}, push {push}, tick {k}");
                let a = hot
                    .solve(&n, &pr, &b)
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                let c = cold
                    .solve(&n, &pr, &b)
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(c.method, SolveMethod::InteriorPoint, "{what}");
                let gap = [
                    (a.step - c.step).amax(),
                    (a.gamma - c.gamma).abs() / c.gamma,
                    (a.flight_time - c.flight_time).abs(),
                    (a.dcm_offset - c.dcm_offset).amax(),
                ];
                assert!(gap.iter().all(|g| *g < 1e-9), "{what}: {gap:?}");
                let kkt = hot.kkt_residuals();
                assert!(
                    kkt.stationarity < 1e-6 && kkt.primal < 1e-9,
                    "{what}: {kkt:?}"
                );
                ticks += 1;
                warm += usize::from(a.method == SolveMethod::WarmActiveSet);
            }
        }
    }
    assert!(
        warm as f64 > 0.9 * ticks as f64,
        "warm start on {warm} of {ticks} ticks"
    );
}

#[test]
fn a_push_changes_both_the_step_location_and_the_step_time() {
    // The QP's ability to retime a step, with one stance-time weight for every mode (the
    // default weighs the stance time of running 100× more, which all but freezes it).
    let mut config = StepperConfig::default();
    config.weights.stance_time_flight = config.weights.stance_time;
    for (name, params) in gaits() {
        let n = Gait::try_from(params).unwrap().nominal(Foot::Right);
        for dv in [
            Vector3::new(0.3, 0.0, 0.0),
            Vector3::new(-0.3, 0.0, 0.0),
            Vector3::new(0.0, 0.3, 0.0),
            Vector3::new(0.0, -0.3, 0.0),
        ] {
            let mut stepper = Stepper::new(config, params, Foot::Right, Vector3::zeros()).unwrap();
            let dt = stepper.config().dt;
            let half = (0.5 * n.stance_time / dt).round() as usize;
            for k in 0..half {
                stepper.tick(&input(nominal_world(&n, &Vector3::zeros(), k as f64 * dt)));
            }
            let mut s = nominal_world(&n, &Vector3::zeros(), half as f64 * dt);
            s.com_vel += dv;
            let out = stepper.tick(&input(s));
            let what = format!("{name}, push {dv:?}");
            assert!(out.fallback.is_none(), "{what}");
            let moved = (out.plan.next_foot.xy() - n.step).norm();
            let retimed = (out.plan.step_time - n.step_time).abs();
            assert!(moved > 0.01, "{what}: footstep moved only {moved} m");
            assert!(
                retimed > 0.002,
                "{what}: step time changed only {retimed} s"
            );
        }
    }
}

#[test]
fn an_infeasible_qp_is_a_typed_error() {
    let config = StepperConfig::default();
    let n = Gait::try_from(GaitParams::paper_running())
        .unwrap()
        .nominal(Foot::Left);
    let (pr, mut b) = predict_and_bound(
        &n,
        &config,
        PhaseClock::Stance { t: 0.0 },
        &n.touchdown_state(),
    );
    let mut qp = StepQp::new(&config.weights, &n, &pr, &b).unwrap();
    b.step_x = Interval::new(0.1, -0.1);
    assert!(matches!(qp.solve(&n, &pr, &b), Err(QpError::NotSolved(_))));
    let mut bad = pr;
    bad.takeoff_velocity.x = f64::NAN;
    let (_, b) = predict_and_bound(
        &n,
        &config,
        PhaseClock::Stance { t: 0.0 },
        &n.touchdown_state(),
    );
    assert!(matches!(
        qp.solve(&n, &bad, &b),
        Err(QpError::NonFiniteInput(_))
    ));
    // The same workspace solves again once the data are sane.
    assert!(qp.solve(&n, &pr, &b).is_ok());
}

#[test]
fn a_non_finite_measurement_falls_back_and_says_so() {
    let params = GaitParams::bolt_lipm_walking();
    let n = Gait::try_from(params).unwrap().nominal(Foot::Right);
    let mut stepper = stepper_at_origin(params);
    let mut nan = n.touchdown_state();
    nan.com.x = f64::NAN;
    let first = stepper.tick(&input(nan));
    let fb = first.fallback.expect("a fallback");
    assert_eq!(fb.reason, StepperError::NonFiniteState);
    assert_eq!(fb.plan, FallbackPlan::Nominal);
    assert!((first.plan.next_foot.xy() - n.step).norm() < 1e-12);
    let good = stepper.tick(&input(nominal_world(&n, &Vector3::zeros(), 0.001)));
    assert!(good.fallback.is_none());
    let again = stepper.tick(&input(nan));
    assert_eq!(
        again.fallback.map(|f| f.plan),
        Some(FallbackPlan::LastFeasible)
    );
    assert_eq!(again.plan, good.plan);
}

#[test]
fn bad_gaits_and_configs_are_refused_and_the_running_gait_kept() {
    let mut stepper = Stepper::new(
        StepperConfig::default(),
        GaitParams::paper_running(),
        Foot::Right,
        Vector3::zeros(),
    )
    .unwrap();
    let err = stepper
        .set_gait(GaitParams {
            omega: -1.0,
            ..GaitParams::paper_running()
        })
        .unwrap_err();
    assert!(err.to_string().contains("omega"), "{err}");
    let err = stepper
        .set_gait(GaitParams::paper_running().with_velocity(4.0, 0.0))
        .unwrap_err();
    assert!(
        matches!(err, StepperError::NominalOutsideBounds { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("reach"), "{err}");
    assert!(stepper.pending_gait().is_none());
    let bad = StepperConfig {
        min_stance_time: 0.0,
        ..StepperConfig::default()
    };
    assert!(matches!(
        stepper.set_config(bad),
        Err(StepperError::Config(_))
    ));
    let bad = StepperConfig {
        step_width: [0.3, 0.1],
        ..StepperConfig::default()
    };
    assert!(
        Stepper::new(
            bad,
            GaitParams::paper_running(),
            Foot::Left,
            Vector3::zeros()
        )
        .is_err()
    );
}

#[test]
fn a_new_gait_takes_effect_at_the_next_touchdown() {
    let run = GaitParams::paper_running();
    let n = Gait::try_from(run).unwrap().nominal(Foot::Right);
    let mut stepper = stepper_at_origin(run);
    let dt = stepper.config().dt;
    stepper.set_gait(GaitParams::bolt_lipm_walking()).unwrap();
    let takeoff = nominal_world(&n, &Vector3::zeros(), n.stance_time);
    let mut touchdown_seen = false;
    for k in 0..400 {
        let t = k as f64 * dt;
        let s = if t < n.stance_time - 0.5 * dt {
            nominal_world(&n, &Vector3::zeros(), t)
        } else {
            flight_state(&takeoff, n.gravity, t - n.stance_time)
        };
        let out = stepper.tick(&input(s));
        if out.event == Some(StepEvent::Touchdown) {
            assert_eq!(out.stance_foot, Foot::Left);
            assert_eq!(out.nominal.mode, Mode::LipmWalking);
            assert!(
                (t - n.step_time).abs() <= dt,
                "touchdown at {t}, nominal {}",
                n.step_time
            );
            touchdown_seen = true;
            break;
        }
        assert_eq!(out.nominal.mode, Mode::Running, "t = {t}");
    }
    assert!(touchdown_seen);
    assert_eq!(stepper.gait().mode(), Mode::LipmWalking);
    assert!(stepper.pending_gait().is_none());
}

#[test]
fn the_measured_stance_foot_moves_the_cop_and_an_early_landing_ends_the_flight() {
    let run = GaitParams::paper_running();
    let n = Gait::try_from(run).unwrap().nominal(Foot::Right);
    let mut stepper = stepper_at_origin(run);
    // A stance foot measured 2 mm lower than where it touched down becomes the CoP.
    let mut inp = input(nominal_world(&n, &Vector3::zeros(), 0.0));
    stepper.tick(&inp);
    inp.state = nominal_world(&n, &Vector3::zeros(), 0.001);
    inp.stance_foot = Some(Vector3::new(0.0, 0.0, -0.002));
    let out = stepper.tick(&inp);
    assert_eq!(out.stance_position, Vector3::new(0.0, 0.0, -0.002));
    assert!((out.vrp.unwrap().z - (n.vrp_height - 0.002)).abs() < 1e-12);
    // Into the flight, then a swing foot that touches the ground lands the robot at once.
    let dt = stepper.config().dt;
    let takeoff = nominal_world(&n, &Vector3::zeros(), n.stance_time);
    let mut k = 2;
    let planned = loop {
        let t = k as f64 * dt;
        let s = if t < n.stance_time - 0.5 * dt {
            nominal_world(&n, &Vector3::zeros(), t)
        } else {
            flight_state(&takeoff, n.gravity, t - n.stance_time)
        };
        let out = stepper.tick(&StepperInput {
            state: s,
            ..input(s)
        });
        if out.phase == Phase::Ballistic && out.phase_time > 0.05 {
            break out.plan.ballistic_time;
        }
        k += 1;
        assert!(k < 400, "never took off");
    };
    let s = flight_state(&takeoff, n.gravity, 0.06);
    let landed = stepper.tick(&StepperInput {
        swing_contact: true,
        ..input(s)
    });
    assert_eq!(landed.event, Some(StepEvent::Touchdown));
    assert_eq!(landed.stance_foot, Foot::Left);
    assert!(
        planned > 0.1,
        "the plan still had {planned} s of flight: the landing was early"
    );
}
