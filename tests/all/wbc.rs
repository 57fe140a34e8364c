//! The inverse-dynamics QP: its answers meet the dynamics, the contact, the torque limits and
//! the friction cone, and rapier realises the accelerations it plans.

// Matrix rows and columns read best by index.
#![allow(clippy::needless_range_loop)]

use gaitlab::gait::Foot;
use gaitlab::robot::{
    BASE_DOFS, Dynamics, JointVector, Kinematics, RobotDescription, RobotModel, RobotState,
};
use gaitlab::runner::{Runner, TickRecord};
use gaitlab::scenario::Scenario;
use gaitlab::wbc::inverse_dynamics::{
    ContactState, InverseDynamicsLayout, InverseDynamicsLimits, InverseDynamicsQp,
    InverseDynamicsSolution, SolveMethod, TaskCost, TickDynamics, WbcError,
};
use gaitlab::wbc::{BipedLayout, WbcMethod};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

const LIMIT: f64 = 2.7;
const MU: f64 = 0.8;

/// Bolt standing on its right foot, perturbed.
fn stance_state(seed: u64) -> RobotState {
    let mut rng = super::rng::Rng::new(seed);
    let mut u = |k: f64| rng.uniform(-k, k);
    let q = [-0.3, 0.785, -1.57, 0.3, 0.785, -1.57].map(|q| q + u(0.3));
    let rot = UnitQuaternion::from_euler_angles(u(0.2), u(0.2), u(1.0));
    let base = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.35), rot);
    let mut s = RobotState::at_rest(base, JointVector::from_slice(&q));
    s.base_linear_velocity = Vector3::new(u(0.5), u(0.5), u(0.3));
    s.base_angular_velocity = Vector3::new(u(1.0), u(1.0), u(1.0));
    s.qd = (0..6).map(|_| u(3.0)).collect();
    s
}

struct Problem {
    data: TickDynamics,
    limits: InverseDynamicsLimits,
    tasks: TaskCost,
}

fn problem(model: &RobotModel, s: &RobotState, contact: ContactState, push: f64) -> Problem {
    let layout = InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    };
    let mut kin = Kinematics::new(model);
    kin.update(model, s);
    let mut dynamics = Dynamics::new(model, 3.6e-4, 9.81);
    dynamics.update(model, &kin, s);
    let mut data = TickDynamics::new(layout);
    data.mass.copy_from(dynamics.mass_matrix());
    data.bias.copy_from(dynamics.bias());
    data.q.copy_from_slice(&s.q);
    data.qd.copy_from_slice(&s.qd);
    data.contact = contact;
    let link = model.link_index("FR_FOOT").unwrap();
    let foot = kin.pose(link) * nalgebra::Point3::new(0.0, 0.0, -0.016);
    dynamics.point_jacobian(model, &kin, link, &foot.coords, &mut data.contact_jacobian);
    data.contact_drift = dynamics.point_drift(&kin, link, &foot.coords);
    data.contact_velocity = kin.point_velocity(link, &foot.coords);
    let limits = InverseDynamicsLimits {
        torque: vec![LIMIT; 6],
        position: vec![[-10.0, 10.0]; 6],
        horizon: 0.05,
        friction: MU,
        normal_min: 0.5,
        normal_max: 80.0,
        contact_damping: 0.0,
    };
    let mut tasks = TaskCost::new(layout);
    tasks.clear(1e-8);
    let com = kin.com(model);
    // The virtual constraint toward the CoM, `push` times the weight: large pushes need more
    // torque than the limit allows.
    let f = push * model.total_mass() * 9.81 * (com - foot.coords) / (com.z - foot.z);
    for i in 0..3 {
        tasks.add_variable(layout.force() + i, f[i], 1.0);
    }
    for i in 0..3 {
        tasks.add_variable(3 + i, 0.0, 0.01);
    }
    for k in 0..6 {
        tasks.add_variable(BASE_DOFS + k, 0.0, 1e-4);
    }
    Problem {
        data,
        limits,
        tasks,
    }
}

fn nu_dot(s: &InverseDynamicsSolution) -> DVector<f64> {
    DVector::from_fn(12, |k, _| s.nu_dot(k))
}

#[test]
fn answers_meet_the_dynamics_the_contact_the_torque_limits_and_the_friction_cone() {
    let model = RobotDescription::bolt().model;
    let layout = InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    };
    let mut qp = InverseDynamicsQp::new(layout).unwrap();
    let mut bound = 0;
    for seed in 0..60 {
        let s = stance_state(seed);
        let push = [1.0, 2.0, 4.0][seed as usize % 3];
        let p = problem(&model, &s, ContactState::Stance, push);
        let sol = qp.solve(&p.data, &p.limits, &p.tasks).unwrap();
        // M·ν̇ + h = Sᵀτ + Jᵀf, every row, from the returned torques and force.
        let a = nu_dot(&sol);
        let lhs = &p.data.mass * &a + &p.data.bias;
        let jtf = p.data.contact_jacobian.transpose() * sol.force;
        for k in 0..12 {
            let tau = if k < BASE_DOFS {
                0.0
            } else {
                sol.torques[k - BASE_DOFS]
            };
            assert!(
                (lhs[k] - jtf[k] - tau).abs() < 1e-6,
                "seed {seed}, row {k}: {} vs {}",
                lhs[k] - jtf[k],
                tau
            );
        }
        // The contact point does not accelerate: J·ν̇ + J̇ν = 0.
        let contact = &p.data.contact_jacobian * &a + p.data.contact_drift;
        assert!(contact.norm() < 1e-6, "seed {seed}: contact {contact:?}");
        assert!(qp.equality_residual(&sol) < 1e-6);
        for k in 0..6 {
            assert!(sol.torques[k].abs() <= LIMIT + 1e-9);
        }
        let f = sol.force;
        assert!(f.z >= 0.5 - 1e-6 && f.z <= 80.0 + 1e-6, "{f:?}");
        assert!(f.x.abs() <= MU * f.z + 1e-6 && f.y.abs() <= MU * f.z + 1e-6);
        bound += sol.torque_bound_active;
    }
    // The large pushes drive some torques into their bounds: the limits were exercised.
    assert!(bound > 10, "{bound} active torque bounds");
}

#[test]
fn in_flight_there_is_no_force_and_the_com_falls_freely() {
    // f = 0: the floating-base rows then fix the CoM acceleration to gravity, whatever the
    // tasks ask.
    let model = RobotDescription::bolt().model;
    let mut qp = InverseDynamicsQp::new(InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    })
    .unwrap();
    for seed in 0..20 {
        let s = stance_state(100 + seed);
        let p = problem(&model, &s, ContactState::Flight, 1.0);
        let sol = qp.solve(&p.data, &p.limits, &p.tasks).unwrap();
        assert!(sol.force.norm() < 1e-7, "{:?}", sol.force);
        let mut kin = Kinematics::new(&model);
        kin.update(&model, &s);
        let mut dynamics = Dynamics::new(&model, 3.6e-4, 9.81);
        dynamics.update(&model, &kin, &s);
        // m·c̈ = Σ mᵢ(Jᵢν̇ + J̇ᵢν) over the link CoMs must be m·g.
        let mut jc = DMatrix::zeros(3, 12);
        let mut com_acc = Vector3::zeros();
        for (i, link) in model.links().iter().enumerate() {
            if link.mass == 0.0 {
                continue;
            }
            let c = kin.link_com(&model, i);
            dynamics.point_jacobian(&model, &kin, i, &c, &mut jc);
            let acc = &jc * nu_dot(&sol);
            com_acc += link.mass
                * (Vector3::new(acc[0], acc[1], acc[2]) + dynamics.point_drift(&kin, i, &c));
        }
        com_acc /= model.total_mass();
        assert!(
            (com_acc - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-6,
            "seed {seed}: {com_acc:?}"
        );
    }
}

#[test]
fn non_finite_input_is_an_error_not_an_answer() {
    let model = RobotDescription::bolt().model;
    let mut qp = InverseDynamicsQp::new(InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    })
    .unwrap();
    let mut p = problem(&model, &stance_state(7), ContactState::Stance, 1.0);
    p.data.bias[2] = f64::NAN;
    assert_eq!(
        qp.solve(&p.data, &p.limits, &p.tasks),
        Err(WbcError::NonFiniteInput)
    );
    // A normal-force range that cannot hold: f_z ≥ 10 N and f_z ≤ 1 N.
    let mut p = problem(&model, &stance_state(7), ContactState::Stance, 1.0);
    p.limits.normal_min = 10.0;
    p.limits.normal_max = 1.0;
    assert!(matches!(
        qp.solve(&p.data, &p.limits, &p.tasks),
        Err(WbcError::NotSolved(_))
    ));
    // And the solver still answers the next good problem.
    let p = problem(&model, &stance_state(8), ContactState::Stance, 1.0);
    assert!(qp.solve(&p.data, &p.limits, &p.tasks).is_ok());
}

/// Relative errors of rapier's generalized acceleration over one 1 ms step (by differencing its
/// velocities) against the QP's ν̇, walking in place with `substeps` rapier substeps per step, on
/// settled ticks: (base and stance leg, swing leg), each sorted.
fn acceleration_errors(substeps: usize) -> (Vec<f64>, Vec<f64>) {
    let scenario = Scenario::load("walk-in-place").unwrap();
    assert_eq!(scenario.file.wbc.method, WbcMethod::InverseDynamics);
    let mut config = scenario.runner_config();
    config.sim.solver_iterations = substeps;
    let mut runner = Runner::new(RobotDescription::bolt(), config).unwrap();
    let nu = |f: &TickRecord| {
        let s = &f.state;
        DVector::from_fn(12, |k, _| match k {
            0..3 => s.base_linear_velocity[k],
            3..6 => s.base_angular_velocity[k - 3],
            _ => s.qd[k - 6],
        })
    };
    let bolt = RobotDescription::bolt();
    let legs = BipedLayout::bolt(&bolt.model, &bolt.source).unwrap();
    let dofs = |foot: Foot| {
        legs.leg(foot)
            .dofs
            .iter()
            .map(|d| 6 + d)
            .collect::<Vec<_>>()
    };
    let mut last = runner.step();
    let (mut held, mut swing) = (Vec::new(), Vec::new());
    for _ in 0..3000 {
        let frame = runner.step();
        if let Some(plan) = last.wbc.inverse_dynamics {
            let measured = (nu(&frame) - nu(&last)) / 1e-3;
            let planned = DVector::from_fn(12, |k, _| plan.nu_dot(k));
            // Impacts are not in the plan: skip ticks whose contacts change, and the 20 ms
            // after a touchdown.
            let feet = |f: &TickRecord| (f.contacts.left.is_some(), f.contacts.right.is_some());
            let settled = last.stepper.phase_time > 0.02 && feet(&last) == feet(&frame);
            if last.time > 0.5 && settled {
                let d = measured - &planned;
                let scale = planned.norm().max(1.0);
                let part = |rows: &[usize]| rows.iter().map(|&k| d[k] * d[k]).sum::<f64>();
                let stance = last.stepper.stance_foot;
                let base: Vec<usize> = (0..6).collect();
                held.push((part(&base) + part(&dofs(stance))).sqrt() / scale);
                swing.push(part(&dofs(stance.other())).sqrt() / scale);
            }
        }
        last = frame;
    }
    held.sort_by(f64::total_cmp);
    swing.sort_by(f64::total_cmp);
    (held, swing)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q) as usize]
}

#[test]
fn rapier_realises_the_accelerations_the_qp_plans() {
    // Walking in place on the inverse-dynamics controller, rapier's ν̇ over the next step against
    // the QP's. Measured at 1 ms, one substep (the default):
    // - base and stance leg: median 0.7 %, p90 5.4 % of the planned acceleration's norm; the
    //   contact is rapier's soft constraint, solved to its tolerance;
    // - swing leg: median 4.5 %, p90 35 %. This tail is rapier's integration error on the light,
    //   fast swing leg. It falls in proportion to the substep (first order): p90 7.7 % at 4
    //   substeps, 1.8 % at 16. A true change of the acceleration within the 1 ms would not
    //   shrink that way, since the torques are held over the same 1 ms at any substep.
    let (held, swing) = acceleration_errors(1);
    assert!(held.len() > 1000);
    assert!(
        quantile(&held, 0.5) < 0.02 && quantile(&held, 0.9) < 0.1,
        "base and stance leg: median {}, p90 {}",
        quantile(&held, 0.5),
        quantile(&held, 0.9)
    );
    let coarse = quantile(&swing, 0.9);
    assert!(
        quantile(&swing, 0.5) < 0.1 && coarse < 0.5,
        "swing: p90 {coarse}"
    );
    let (_, swing) = acceleration_errors(4);
    let fine = quantile(&swing, 0.9);
    assert!(
        fine < 0.12 && fine < 0.35 * coarse,
        "swing p90 {fine} at 4 substeps against {coarse} at one"
    );
}

#[test]
fn the_warm_active_set_gives_the_interior_points_answer() {
    // A slowly changing stance, as consecutive control ticks are: each tick solved from the
    // last tick's active set and, independently, by clarabel from scratch.
    let model = RobotDescription::bolt().model;
    let layout = InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    };
    let mut warm = InverseDynamicsQp::new(layout).unwrap();
    let mut cold = InverseDynamicsQp::new(layout).unwrap();
    cold.set_warm_start(false);
    let (a, b) = (stance_state(300), stance_state(301));
    let mut warm_ticks = 0;
    let ticks = 400;
    for k in 0..ticks {
        let t = k as f64 / ticks as f64;
        let mut s = a.clone();
        for d in 0..6 {
            s.q[d] = a.q[d] + t * (b.q[d] - a.q[d]);
            s.qd[d] = a.qd[d] + t * (b.qd[d] - a.qd[d]);
        }
        // Pushes that move some torques onto their bounds and off again.
        let push = 2.0 + 1.5 * (12.0 * t).sin();
        let p = problem(&model, &s, ContactState::Stance, push);
        let w = warm.solve(&p.data, &p.limits, &p.tasks).unwrap();
        let c = cold.solve(&p.data, &p.limits, &p.tasks).unwrap();
        assert_eq!(c.method, SolveMethod::InteriorPoint);
        if w.method == SolveMethod::WarmActiveSet {
            warm_ticks += 1;
        }
        for i in 0..12 {
            assert!(
                (w.nu_dot(i) - c.nu_dot(i)).abs() < 1e-5 * (1.0 + c.nu_dot(i).abs()),
                "tick {k}, ν̇[{i}]: warm {} vs cold {}",
                w.nu_dot(i),
                c.nu_dot(i)
            );
        }
        assert!((w.force - c.force).norm() < 1e-5 * (1.0 + c.force.norm()));
    }
    assert!(warm_ticks > ticks * 9 / 10, "{warm_ticks} of {ticks} warm");
}

#[test]
fn the_foot_force_estimate_matches_the_simulators_contacts() {
    // The controller's estimate at a tick, J_legᵀf = M·ν̇ + h − Sᵀτ over the last period,
    // against the ground force rapier applied over that period, foot by foot.
    let scenario = Scenario::load("walk-in-place").unwrap();
    let mut runner = Runner::new(RobotDescription::bolt(), scenario.runner_config()).unwrap();
    let mut last = runner.step();
    let mut errors = Vec::new();
    for _ in 0..3000 {
        let frame = runner.step();
        let estimate = frame
            .wbc
            .foot_forces
            .expect("an estimate after the first tick");
        let settled = last.stepper.phase_time > 0.02 && frame.stepper.phase_time > 0.02;
        if frame.time > 1.0 && settled {
            let applied = [last.contacts.left, last.contacts.right]
                .map(|c| c.map_or(Vector3::zeros(), |c| c.force));
            for k in 0..2 {
                errors.push((estimate[k] - applied[k]).norm());
            }
        }
        last = frame;
    }
    errors.sort_by(f64::total_cmp);
    let (median, p99) = (errors[errors.len() / 2], errors[errors.len() * 99 / 100]);
    // Measured: median 0.015 N, p99 0.96 N of Bolt's 12.3 N weight; the rare worst ticks
    // (13 N) are impacts within the period.
    assert!(errors.len() > 3000);
    assert!(median < 0.1 && p99 < 2.0, "median {median} N, p99 {p99} N");
}

#[test]
fn joints_without_a_torque_limit_are_unbounded_not_an_error() {
    let model = RobotDescription::bolt().model;
    let mut qp = InverseDynamicsQp::new(InverseDynamicsLayout {
        joints: 6,
        relaxed: false,
    })
    .unwrap();
    let mut p = problem(&model, &stance_state(3), ContactState::Stance, 4.0);
    p.limits.torque = vec![f64::INFINITY; 6];
    let sol = qp.solve(&p.data, &p.limits, &p.tasks).unwrap();
    assert_eq!(sol.torque_bound_active, 0);
    assert!(
        sol.torques.iter().any(|t| t.abs() > LIMIT),
        "{:?}",
        sol.torques
    );
}

#[test]
fn bad_controller_settings_and_limits_are_refused() {
    use gaitlab::controller::{Controller, ControllerError};
    use gaitlab::robot::JointVector;
    use gaitlab::wbc::{Actuation, BipedLayout};
    let robot = RobotDescription::bolt();
    let layout = || BipedLayout::bolt(&robot.model, &robot.source).unwrap();
    let scenario = Scenario::load("walk-in-place").unwrap();
    let state = stance_state(5);
    let actuation = Actuation {
        torque_limits: JointVector::from_slice(&[2.7; 6]),
        armature: 3.6e-4,
        period: 1e-3,
    };
    let build = |config: gaitlab::controller::ControllerConfig, actuation: &Actuation| {
        Controller::new(&robot.model, layout(), config, actuation, &state)
    };
    let mut config = scenario.runner_config().controller;
    config.wbc.inverse_dynamics.normal_min = 10.0;
    config.wbc.inverse_dynamics.normal_max = 1.0;
    assert!(matches!(
        build(config, &actuation),
        Err(ControllerError::Wbc(WbcError::Range(_)))
    ));
    let mut config = scenario.runner_config().controller;
    config.wbc.inverse_dynamics.joint_limit_horizon = 0.0;
    assert!(build(config, &actuation).is_err());
    let config = scenario.runner_config().controller;
    let short = Actuation {
        torque_limits: JointVector::from_slice(&[2.7; 5]),
        ..actuation.clone()
    };
    assert!(build(config, &short).is_err());
    let negative = Actuation {
        torque_limits: JointVector::from_slice(&[-1.0; 6]),
        ..actuation.clone()
    };
    assert!(build(config, &negative).is_err());
    let mut controller = build(config, &actuation).unwrap();
    assert!(controller.set_torque_limits(&[f64::NAN; 6]).is_err());
    assert!(controller.set_torque_limits(&[1.0; 4]).is_err());
    assert!(controller.set_torque_limits(&[1.0; 6]).is_ok());
    // It runs on what hardware gives it: a measured state and the time.
    let out = controller.step(&state, 0.0);
    assert!(out.wbc.torques.iter().all(|t| t.abs() <= 1.0 + 1e-9));
}

/// The built-in scenario `name` with `wbc` added to its `[wbc]` table.
fn with_wbc(name: &str, wbc: &str) -> Scenario {
    let text = std::fs::read_to_string(format!("assets/scenarios/{name}.toml")).unwrap();
    Scenario::parse(&format!("{text}\n[wbc]\n{wbc}\n"), name).unwrap()
}

/// run-in-place's mean flight per step over its last 2 s, from the simulator's contacts [s],
/// with `wbc` added to the scenario's `[wbc]` table.
fn run_in_place_flight(wbc: &str) -> f64 {
    let scenario = with_wbc("run-in-place", wbc);
    let summary = gaitlab::headless::run_scenario(
        &scenario,
        Some(6.0),
        &mut gaitlab::headless::NoSink,
        false,
    )
    .unwrap();
    assert!(!summary.fell, "{wbc}: {}", summary.report());
    summary.flight_time[0] / summary.flight_time[1]
}

#[test]
fn a_swing_foot_kept_up_and_on_its_path_lands_on_time_and_the_flight_lasts_as_planned() {
    // With walking's 64σ³(1−σ)³ and walking's swing weight, the landing foot sags under its
    // path, is under 5 mm up for the swing's last 15 %, touches ~40 ms early and bounces: the
    // flight from the contacts is 70 % of nominal. Kept up (σ³(1−σ)²) and on its path (the
    // running swing weight), it lands on time (docs/measurements.md).
    let old = "swing_descent_running = 3\n[wbc.inverse_dynamics]\nswing_weight_running = 0.1";
    let (low, high) = (run_in_place_flight(old), run_in_place_flight(""));
    assert!(low < 0.75, "the walking swing: {low}");
    assert!(high > 0.8, "the running swing: {high}");
}

#[test]
fn a_running_lift_descent_outside_two_to_six_is_refused() {
    let text = std::fs::read_to_string("assets/scenarios/run-in-place.toml").unwrap();
    for b in [1, 7] {
        let bad = format!("{text}\n[wbc]\nswing_descent_running = {b}\n");
        let e = Scenario::parse(&bad, "bad").unwrap_err();
        assert!(e.to_string().contains("swing_descent_running"), "{e}");
    }
}

/// How long before its planned touchdown the swing foot first touches the ground, from the
/// simulator's contacts, averaged over the steps of `scenario` (its events removed) after 2 s;
/// negative when it touches after [s]. `wbc` is added to the scenario's `[wbc]` table.
fn early_touch(scenario: &str, wbc: &str) -> f64 {
    struct Touches {
        /// The swing foot's first contact this step.
        first: Option<f64>,
        /// A touchdown whose foot has not touched yet: the foot and the time.
        pending: Option<(usize, f64)>,
        leads: Vec<f64>,
    }
    impl gaitlab::headless::TickSink for Touches {
        fn tick(&mut self, _: &Runner, t: &TickRecord) -> anyhow::Result<()> {
            let s = &t.stepper;
            let feet = [t.contacts.left, t.contacts.right];
            if let Some((k, at)) = self.pending
                && feet[k].is_some()
            {
                self.leads.push(at - t.time);
                self.pending = None;
            }
            if s.event == Some(gaitlab::stepper::StepEvent::Touchdown) {
                // The foot that lands now was the swing foot.
                let k = usize::from(s.stance_foot == Foot::Right);
                match self.first.take() {
                    Some(first) if t.time > 2.0 => self.leads.push(t.time - first),
                    None if t.time > 2.0 => self.pending = Some((k, t.time)),
                    _ => {}
                }
                return Ok(());
            }
            let swing = usize::from(s.stance_foot == Foot::Left);
            if feet[swing].is_some() && self.first.is_none() && s.phase_time > 0.05 {
                self.first = Some(t.time);
            }
            Ok(())
        }
    }
    let mut scenario = with_wbc(scenario, wbc);
    scenario.file.events.clear();
    let mut sink = Touches {
        first: None,
        pending: None,
        leads: Vec::new(),
    };
    let summary = gaitlab::headless::run_scenario(&scenario, Some(6.0), &mut sink, false).unwrap();
    assert!(
        !summary.fell && sink.leads.len() >= 15,
        "{} touchdowns: {}",
        sink.leads.len(),
        summary.report()
    );
    sink.leads.iter().sum::<f64>() / sink.leads.len() as f64
}

#[test]
fn on_flat_ground_the_swing_foot_aims_at_the_surface_and_touches_down_on_time() {
    // The loaded stance foot sits 1–2 mm into rapier's soft ground; a swing aimed at its
    // height meets the surface early, while it is still driven as a swing, and walks
    // walk-forward 9 % too fast (docs/measurements.md).
    let (surface, loaded) = (
        early_touch("walk-forward", ""),
        early_touch("walk-forward", "swing_to_ground = false"),
    );
    // Measured: 7.0 ms early on average, against 21.9 ms aimed at the loaded contact.
    assert!(
        surface.abs() < 0.5 * loaded,
        "{surface} s against {loaded} s"
    );
    assert!(loaded > 0.015, "{loaded} s");
}

/// Stance ticks after `from` [s] on which the simulator has the stance foot on the ground
/// while the controller, finding it unloaded, reaches down for it and commands no force.
struct Unloaded {
    from: f64,
    ticks: usize,
}

impl gaitlab::headless::TickSink for Unloaded {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        let s = &tick.stepper;
        let on_ground = tick.contacts.foot(s.stance_foot).is_some();
        if tick.time >= self.from
            && s.phase == gaitlab::stepper::Phase::Stance
            && tick.wbc.stance_force.is_none()
            && on_ground
        {
            self.ticks += 1;
        }
        Ok(())
    }
}

/// walk-forward pushed 0.3 N·s leftward 45 ms into a left stance (a hole of its envelope at
/// `contact_force` 2 N: larger pushes were recovered). The next stance foot lands lightly; at
/// 2 N the controller takes it for off the ground once the touchdown's grace is over, commands
/// no force, and so the foot stays light: 100 ms without support on a foot the simulator has on
/// the ground, and the robot falls. At the 1 N default the stance force goes on and the robot
/// recovers (docs/measurements.md, "An unloaded stance foot on the ground").
#[test]
fn a_stance_foot_on_the_ground_gets_its_force_even_when_it_lands_lightly() {
    let run = |contact_force: f64| {
        let sink = Unloaded {
            from: 2.2,
            ticks: 0,
        };
        let change = |f: &mut gaitlab::scenario::ScenarioFile| {
            f.wbc.inverse_dynamics.contact_force = contact_force
        };
        let (sink, fell) = super::scenarios::run_pushed(
            "walk-forward",
            2.245,
            [0.0, 0.3, 0.0],
            change,
            Some(4.0),
            sink,
        );
        (sink.ticks, fell)
    };
    let (light, fell) = run(1.0);
    assert!(!fell && light < 10, "{light}");
    let (light, fell) = run(2.0);
    assert!(fell && light > 50, "{light}");
}
