//! The robot's capability model (reach, stance torque, swing), checked against the robot's
//! geometry and against what the simulator applies.

use super::scenarios::run_pushed;
use gaitlab::gait::{Foot, Gait, GaitParams, Preset};
use gaitlab::headless::{TickSink, run_scenario};
use gaitlab::robot::{Capability, Limit, RobotDescription};
use gaitlab::runner::{Runner, TickRecord};
use gaitlab::scenario::{Scenario, ScenarioFile};

fn bolt() -> Capability {
    gaitlab::runner::bolt_capability(None, Default::default()).unwrap()
}

fn gait(omega: f64, stance_time: f64, vx: f64) -> Gait {
    Gait::try_from(GaitParams {
        omega,
        stance_time,
        vx,
        ..GaitParams::default()
    })
    .unwrap()
}

/// The peak |τ| the simulator applied to each joint after `from` [s], and whether it fell.
struct Peaks {
    from: f64,
    peak: Vec<f64>,
    limits: Vec<f64>,
}

impl TickSink for Peaks {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        if tick.time >= self.from {
            self.peak.resize(tick.applied_torques.len(), 0.0);
            for (p, t) in self.peak.iter_mut().zip(tick.applied_torques.iter()) {
                *p = p.max(t.abs());
            }
            self.limits = tick.torque_limits.to_vec();
        }
        Ok(())
    }
}

fn run(scenario: &Scenario, from: f64) -> (Peaks, bool) {
    let mut peaks = Peaks {
        from,
        peak: Vec::new(),
        limits: Vec::new(),
    };
    let summary = run_scenario(scenario, None, &mut peaks, false).unwrap();
    (peaks, summary.fell)
}

#[test]
fn the_legs_reach_is_their_length_in_the_urdf() {
    let robot = RobotDescription::bolt();
    let joint = |name: &str| {
        robot
            .model
            .joints()
            .iter()
            .find(|j| j.name == name)
            .unwrap()
            .origin
            .translation
            .vector
    };
    // Straight, the foot lies the thigh and the shank below the hip, offset along the axis.
    let (knee, ankle) = (joint("FL_KFE"), joint("FL_ANKLE"));
    let straight = (knee.z + ankle.z).hypot(knee.y + ankle.y);
    let cap = bolt();
    for foot in [Foot::Left, Foot::Right] {
        let [lo, hi] = cap.reach(foot);
        assert!((hi - straight).abs() < 1e-4, "{hi} against {straight}");
        assert!(lo > 0.0 && lo < 0.5 * hi, "folded: {lo}");
    }
}

#[test]
fn each_limit_is_named_with_its_numbers() {
    let cap = bolt();
    // High ω at Bolt's torque: the knee.
    match cap.judge(&gait(9.6, 0.2, 0.0)) {
        Err(Limit::Torque {
            joint, need, limit, ..
        }) => {
            assert!(
                joint.ends_with("_KFE") && need > limit,
                "{joint} {need} {limit}"
            );
        }
        other => panic!("a torque limit: {other:?}"),
    }
    // A long stance at a low ω: the CoM falls far below where the leg reaches.
    let e = cap.judge(&gait(3.0, 0.5, 1.5)).unwrap_err();
    assert!(
        matches!(e, Limit::Reach { need, range, .. } if need > range[1]),
        "{e}"
    );
    assert!(e.to_string().contains("from hip to foot"), "{e}");
    // A long step in a short swing, and a swing too short even in place.
    let e = cap.judge(&gait(5.7184, 0.1, 1.5)).unwrap_err();
    let Limit::Swing {
        travel, manages, ..
    } = e
    else {
        panic!("a swing limit: {e}")
    };
    assert!(manages > 0.0 && manages < travel, "{travel} {manages}");
    let e = cap.judge(&gait(5.7184, 0.05, 0.0)).unwrap_err();
    assert!(matches!(e, Limit::Lift { .. }), "{e}");
    assert!(e.to_string().contains("even in place"), "{e}");
    // The presets Bolt runs.
    for p in [Preset::LipmWalking, Preset::Running] {
        cap.judge(&Gait::try_from(p.gait()).unwrap())
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
    }
}

#[test]
fn the_predicted_stance_torque_is_what_the_simulator_applies_when_running() {
    // Bolt's running in place, in steady state: the stance knee's peak as the simulator applied
    // it, against the model's nominal peak.
    let scenario = Scenario::load("run-in-place").unwrap();
    let config = scenario.runner_config();
    let runner = Runner::new(RobotDescription::bolt(), config).unwrap();
    let running = Gait::try_from(Preset::Running.gait()).unwrap();
    let predicted = runner.capability().judge(&running).unwrap();
    let (peaks, fell) = run(&scenario, 3.0);
    assert!(!fell);
    let model = &runner.robot().model;
    let dof = model.dof_index(&predicted.stance.0).unwrap();
    let applied = peaks.peak[dof];
    assert!(
        (0.85..=1.05).contains(&(predicted.stance.1 / applied)),
        "{} predicted {:.3} N·m, applied {applied:.3}",
        predicted.stance.0,
        predicted.stance.1
    );
}

#[test]
fn a_gait_refused_for_torque_saturates_the_joint_it_names() {
    let params = GaitParams {
        omega: 9.6,
        stance_time: 0.2,
        ..GaitParams::default()
    };
    let Err(Limit::Torque { joint, .. }) = bolt().judge(&Gait::try_from(params).unwrap()) else {
        panic!("refused for torque")
    };
    let mut file = ScenarioFile::switching_to(&params, 1.0, 4.0, "refused gait".into()).unwrap();
    file.sim.torque_limit = Some(2.7);
    // The test's bypass: the stepper runs it anyway.
    file.capability.enforce = false;
    let scenario = Scenario::parse(&toml::to_string(&file).unwrap(), "refused gait").unwrap();
    let (peaks, fell) = run(&scenario, 1.0);
    let dof = RobotDescription::bolt().model.dof_index(&joint).unwrap();
    let saturated = peaks
        .peak
        .get(dof)
        .is_some_and(|p| *p >= 0.999 * peaks.limits[dof]);
    // The simulator's applied torque, not the model's: the joint the refusal named saturates.
    assert!(
        saturated,
        "{joint}: peak {:?} of {:?} (fell: {fell})",
        peaks.peak.get(dof),
        peaks.limits.get(dof)
    );
}

#[test]
fn the_runner_refuses_a_gait_beyond_the_robot_and_keeps_the_one_in_force() {
    let scenario = Scenario::load("walk-in-place").unwrap();
    let high = GaitParams {
        omega: 9.6,
        mode: None,
        ..*Runner::new(RobotDescription::bolt(), scenario.runner_config())
            .unwrap()
            .command()
    };
    let mut runner = Runner::new(RobotDescription::bolt(), scenario.runner_config()).unwrap();
    let before = *runner.command();
    let e = runner.set_gait(high).unwrap_err();
    assert!(
        matches!(
            &e,
            gaitlab::stepper::StepperError::BeyondRobot(Limit::Torque { joint, .. })
                if joint.ends_with("_KFE")
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("beyond the robot: "), "{e}");
    assert_eq!(*runner.command(), before);
    // Not enforced, the stepper takes it.
    let mut config = scenario.runner_config();
    config.controller.capability.enforce = false;
    let mut runner = Runner::new(RobotDescription::bolt(), config).unwrap();
    runner.set_gait(high).unwrap();
    assert_eq!(*runner.command(), high);
}

/// The largest hip-to-foot distance of either leg after `from` [s], from the simulator's link
/// poses, and whether it fell.
struct Reach {
    from: f64,
    pairs: [(usize, usize); 2],
    longest: f64,
}

impl TickSink for Reach {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        if tick.time >= self.from {
            for (hip, foot) in self.pairs {
                let d = tick.link_poses[foot].translation.vector
                    - tick.link_poses[hip].translation.vector;
                self.longest = self.longest.max(d.norm());
            }
        }
        Ok(())
    }
}

#[test]
fn a_gait_refused_for_reach_drives_the_leg_to_its_full_length() {
    let params = GaitParams {
        omega: 3.0,
        stance_time: 0.5,
        vx: 0.24,
        ..GaitParams::default()
    };
    let cap = bolt();
    let Err(Limit::Reach { range, .. }) = cap.judge(&Gait::try_from(params).unwrap()) else {
        panic!("refused for reach")
    };
    let mut file = ScenarioFile::switching_to(&params, 1.0, 4.0, "out of reach".into()).unwrap();
    file.capability.enforce = false;
    let scenario = Scenario::parse(&toml::to_string(&file).unwrap(), "out of reach").unwrap();
    let model = RobotDescription::bolt().model;
    let link = |name: &str| model.link_index(name).unwrap();
    let mut reach = Reach {
        from: 1.0,
        pairs: [
            (link("FL_UPPER_LEG"), link("FL_FOOT")),
            (link("FR_UPPER_LEG"), link("FR_FOOT")),
        ],
        longest: 0.0,
    };
    let summary = run_scenario(&scenario, None, &mut reach, false).unwrap();
    // The simulator's link poses: the leg is stretched to its full length (and then it falls).
    assert!(
        reach.longest >= 0.98 * range[1],
        "longest {:.4} m of {:.4} (fell: {})",
        reach.longest,
        range[1],
        summary.fell
    );
}

#[test]
fn a_switch_whose_stance_unloads_is_refused_and_falls_when_run_anyway() {
    // From LIPM walking into running at ω 7.4 with a long stance: the landing at LIPM's speed
    // asks the height task to let the CoM drop after the running nominal, and the stance force
    // falls below the model's 2 N floor. Run anyway, the stance foot unloads again and again
    // (the controller reaches for the ground it stands on) and the robot falls, 3 s after the
    // switch at the controller's 1 N threshold (in the first running step at 2 N).
    let params = GaitParams {
        omega: 7.4,
        stance_time: 0.35,
        vx: 0.24,
        mode: None,
        ..GaitParams::default()
    };
    let mut file = ScenarioFile::switching_to(&params, 1.0, 6.0, "unloads".into()).unwrap();
    let scenario = Scenario::parse(&toml::to_string(&file).unwrap(), "unloads").unwrap();
    let start = Gait::try_from(scenario.runner_config().controller.gait).unwrap();
    let to = Gait::try_from(params).unwrap();
    let cap = bolt();
    cap.judge(&to)
        .expect("every step of it is within the robot");
    let e = cap.judge_change(&start, &to).unwrap_err();
    assert!(
        matches!(e, Limit::Unload { force, carries, .. } if force < carries),
        "{e}"
    );
    file.capability.enforce = false;
    let scenario = Scenario::parse(&toml::to_string(&file).unwrap(), "unloads").unwrap();
    let (_, fell) = run(&scenario, 1.0);
    assert!(fell);
}

#[test]
fn a_lower_torque_limit_reaches_the_stepper_judgement() {
    // Walking forward at 0.3 m/s needs about 1.5 N·m at the knee: accepted at 2.7 N·m, refused
    // at 1.2 N·m once the limit is lowered live.
    let scenario = Scenario::load("walk-in-place").unwrap();
    let mut runner = Runner::new(RobotDescription::bolt(), scenario.runner_config()).unwrap();
    let forward = runner.command().with_velocity(0.3, 0.0);
    let slower = runner.command().with_velocity(0.1, 0.0);
    runner.set_gait(forward).unwrap();
    let lower = gaitlab::scenario::EventSpec::SetTorqueLimit {
        time: 0.0,
        limit: 1.2,
    };
    gaitlab::headless::apply_event(&mut runner, &lower).unwrap();
    assert!((runner.capability().torque_limit() - 1.2).abs() < 1e-12);
    let e = runner.set_gait(slower).unwrap_err();
    assert!(
        matches!(e, gaitlab::stepper::StepperError::BeyondRobot(Limit::Torque { limit, .. }) if (limit - 1.2).abs() < 1e-12),
        "{e}"
    );
}

/// Per landing after `from` [s]: how far the simulator's first contact of the landing foot lies
/// from the footstep the stepper planned on the tick before, and how far that plan had moved
/// in the flight's last 40 ms [m].
struct Landings {
    from: f64,
    plans: Vec<(f64, nalgebra::Vector3<f64>)>,
    pending: Option<(Foot, nalgebra::Vector3<f64>, f64)>,
    misses: Vec<(f64, f64)>,
}

impl TickSink for Landings {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        use gaitlab::stepper::{Phase, StepEvent};
        let s = &tick.stepper;
        if s.event == Some(StepEvent::Touchdown) && tick.time >= self.from {
            let (t_last, last) = *self.plans.last().expect("a flight before");
            let moved = self
                .plans
                .iter()
                .filter(|(t, _)| *t >= t_last - 0.04)
                .map(|(_, p)| (p - last).xy().norm())
                .fold(0.0, f64::max);
            self.pending = Some((s.stance_foot, last, moved));
        }
        if s.phase == Phase::Ballistic {
            self.plans.push((tick.time, s.plan.next_foot));
        } else {
            self.plans.clear();
        }
        if let Some((foot, plan, moved)) = self.pending
            && let Some(c) = tick.contacts.foot(foot)
        {
            self.misses.push(((c.point - plan).xy().norm(), moved));
            self.pending = None;
        }
        Ok(())
    }
}

fn landings(flight_step: bool, push: f64) -> (Vec<(f64, f64)>, bool) {
    let text = std::fs::read_to_string("assets/scenarios/run-in-place.toml").unwrap();
    let text = text.split("[expect]").next().unwrap();
    let text = format!(
        "{text}\n[[events]]\nkind = \"push\"\ntime = 3.46\nlink = \"base_link\"\n\
         impulse = [0.0, {push}, 0.0]\n\n[capability.bounds]\nflight_step = {flight_step}\n"
    );
    let scenario = Scenario::parse(&text, "run-in-place, pushed late in flight").unwrap();
    let mut sink = Landings {
        from: 3.3,
        plans: Vec::new(),
        pending: None,
        misses: Vec::new(),
    };
    let summary = run_scenario(&scenario, None, &mut sink, false).unwrap();
    (sink.misses, summary.fell)
}

#[test]
fn in_flight_the_stepper_plans_the_footstep_the_swing_foot_reaches() {
    // run-in-place pushed rightward late in flight (0.15 N·s at 3.46 s, 75 % of the step), and
    // every landing from 3.3 s: the simulator's contact against the plan of the tick before.
    let worst = |m: &[(f64, f64)]| m.iter().map(|x| x.0).fold(0.0, f64::max);
    let (on, fell_on) = landings(true, -0.15);
    let (off, fell_off) = landings(false, -0.15);
    assert!(!fell_on && !fell_off && on.len() >= 8 && off.len() >= 8);
    // Measured: 15.0 mm at the pushed landing and under 1 mm after. Without the bound, since
    // the running swing keeps to its path, 8.6 mm and 1.1 mm: the bound no longer shortens
    // the misses (docs/measurements.md, the running landing).
    assert!(worst(&on) < 0.016, "{on:?}");
    assert!(worst(&on[2..]) < 0.002, "{on:?}");
    assert!(worst(&off[2..]) < 0.002, "{off:?}");
}

#[test]
fn the_swing_reach_is_the_bang_bang_double_integrator() {
    let limits = bolt().step_limits();
    let a = limits.swing_acceleration;
    // Bolt's leg at 2.7 N·m, less the 3 % margin, at mid-swing (docs/measurements.md).
    assert!(
        a[0] > 100.0 && a[0] < 200.0 && a[1] > 100.0 && a[1] < 250.0,
        "{a:?}"
    );
    for (p, v, t) in [(0.0, 0.0, 0.1), (0.02, 0.5, 0.05), (-0.1, -1.0, 0.08)] {
        let [lo, hi] = limits.swing_reach(0, p, v, t).unwrap();
        // Full acceleration toward an end, then full braking, ends at rest there.
        for (end, sign) in [(hi, 1.0), (lo, -1.0)] {
            let switch = 0.5 * (t - sign * v / a[0]);
            let steps = 200_000;
            let dt = t / steps as f64;
            let (mut x, mut u) = (p, v);
            for k in 0..steps {
                let acc = if (k as f64 + 0.5) * dt < switch {
                    sign
                } else {
                    -sign
                } * a[0];
                x += u * dt + 0.5 * acc * dt * dt;
                u += acc * dt;
            }
            assert!(
                (x - end).abs() < 1e-6 && u.abs() < 1e-4,
                "{x} {u} against {end}"
            );
        }
    }
    // Too fast to stop in time.
    assert!(limits.swing_reach(0, 0.0, 20.0, 0.05).is_none());
}

/// Per walking touchdown the stepper declares after `from` [s]: how long until the simulator
/// reports the landing foot's contact [s], `None` when the next touchdown came first.
struct Arrivals {
    from: f64,
    pending: Option<(Foot, f64)>,
    delays: Vec<Option<f64>>,
}

impl TickSink for Arrivals {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        let s = &tick.stepper;
        if s.event == Some(gaitlab::stepper::StepEvent::Touchdown) && tick.time >= self.from {
            if self.pending.is_some() {
                self.delays.push(None);
            }
            self.pending = Some((s.stance_foot, tick.time));
        }
        if let Some((foot, declared)) = self.pending
            && tick.contacts.foot(foot).is_some()
        {
            self.delays.push(Some(tick.time - declared));
            self.pending = None;
        }
        Ok(())
    }
}

/// A floor's cell: `scenario` pushed by `impulse` at `time`, run with the bounds that `set`
/// gives it with the floor on and then off. With it, at least `landings` declared touchdowns
/// from `from` whose feet all touch within 20 ms, and no fall; without it, a declared touchdown
/// whose foot never touches before the next, and a fall.
fn floor_saves(
    scenario: &str,
    time: f64,
    impulse: [f64; 3],
    set: fn(&mut gaitlab::robot::OnlineBounds, bool),
    landings: usize,
) {
    let run = |on: bool| {
        let sink = Arrivals {
            from: time - 0.025,
            pending: None,
            delays: Vec::new(),
        };
        let change = |f: &mut ScenarioFile| set(&mut f.capability.bounds, on);
        let (sink, fell) = run_pushed(scenario, time, impulse, change, None, sink);
        (sink.delays, fell)
    };
    let (on, fell_on) = run(true);
    assert!(!fell_on && on.len() >= landings, "{on:?}");
    assert!(on.iter().all(|d| d.is_some_and(|d| d < 0.02)), "{on:?}");
    let (off, fell_off) = run(false);
    assert!(fell_off && off.contains(&None), "{off:?}");
}

/// walk-in-place pushed 0.75 N·s at 45°, 37.5 % into a step (the worst cell of its envelope
/// before the bound): the QP cuts the stance 5 ms later. With the landing bound, the swing foot
/// reaches the ground after every touchdown the stepper declares, and the robot recovers;
/// without it, the stepper declares touchdowns for a foot still in the air (one never lands
/// before the next), and the robot falls. Measured: at most 15 ms from the declared
/// touchdown to the simulator's contact with the bound (docs/measurements.md, "A stance floor
/// from the swing foot").
#[test]
fn a_walking_stance_lasts_until_the_swing_foot_can_land() {
    floor_saves(
        "walk-in-place",
        2.225,
        [0.5303, 0.5303, 0.0],
        // (26)'s widest step, where the cell was measured: with the leg's reach instead, a
        // wider second step saves it either way.
        |b, on| {
            b.landing = on;
            b.reach_width = false;
        },
        20,
    );
}

/// run-in-place pushed 0.45 N·s leftward at a touchdown (the worst cell of its envelope before
/// the bound): the QP cuts the stance to 0.08 s. With the take-off bound, that stance lasts
/// until its take-off carries a flight in which the landing foot can come down, every declared
/// touchdown's foot reaches the ground, and the robot recovers. Without it the take-off carries
/// 10 ms of flight, the stepper declares a landing with the foot 43 mm up, a later declared
/// landing never touches before the next, and the robot falls (docs/measurements.md).
#[test]
fn a_running_stance_lasts_until_its_flight_lets_the_swing_foot_land() {
    floor_saves(
        "run-in-place",
        3.212,
        [0.0, 0.45, 0.0],
        |b, on| {
            b.takeoff = on;
            b.flight_landing = false;
            b.reach_width = false;
        },
        8,
    );
}

/// Every flight from `from` [s]: its length from the take-off to the touchdown the stepper
/// declares [s], and how far the landing foot's sphere is above the ground then, by the
/// simulator's link pose [m].
struct Flights {
    from: f64,
    feet: [usize; 2],
    takeoff: Option<f64>,
    flights: Vec<(f64, f64)>,
}

impl TickSink for Flights {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        use gaitlab::stepper::StepEvent;
        let s = &tick.stepper;
        match s.event {
            Some(StepEvent::TakeOff) if tick.time >= self.from => self.takeoff = Some(tick.time),
            Some(StepEvent::Touchdown) => {
                if let Some(t) = self.takeoff.take() {
                    let link = self.feet[usize::from(s.stance_foot == Foot::Right)];
                    let up = tick.link_poses[link].translation.vector.z - 0.016;
                    self.flights.push((tick.time - t, up));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// run-in-place pushed 0.9 N·s at 45°, 12.5 % into a step, with the defaults: the QP cuts the
/// stance to 0.08 s, and its take-off carries a flight that the QP would end at once. With the
/// flight's floor (the landing foot's time to come down, capped at the plan's flight), that
/// flight lasts 36 ms, and the robot recovers. Without it, the stepper declares the landing
/// 1 ms after the take-off with the landing foot 43 mm up, and the robot falls
/// (docs/measurements.md, "A flight floor from the landing foot").
#[test]
fn a_running_flight_lasts_until_the_landing_foot_can_come_down() {
    let model = RobotDescription::bolt().model;
    let run = |on: bool| {
        let sink = Flights {
            from: 3.249,
            feet: ["FL_FOOT", "FR_FOOT"].map(|f| model.link_index(f).unwrap()),
            takeoff: None,
            flights: Vec::new(),
        };
        let change = |f: &mut ScenarioFile| f.capability.bounds.flight_landing = on;
        let (sink, fell) = run_pushed(
            "run-in-place",
            3.249,
            [0.6364, 0.6364, 0.0],
            change,
            None,
            sink,
        );
        (sink.flights, fell)
    };
    let (on, fell_on) = run(true);
    assert!(!fell_on && on.len() >= 8, "{on:?}");
    assert!(on[0].0 >= 0.03 && on[0].1 < 0.02, "{on:?}");
    let (off, fell_off) = run(false);
    assert!(fell_off, "{off:?}");
    assert!(off[0].0 <= 0.005 && off[0].1 > 0.03, "{off:?}");
}

/// The simulator's first contact point of each foot that lands after `from` [s].
struct Landed {
    from: f64,
    pending: Option<Foot>,
    points: Vec<nalgebra::Vector3<f64>>,
}

impl TickSink for Landed {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        let s = &tick.stepper;
        if s.event == Some(gaitlab::stepper::StepEvent::Touchdown) && tick.time >= self.from {
            self.pending = Some(s.stance_foot);
        }
        if let Some(foot) = self.pending
            && let Some(c) = tick.contacts.foot(foot)
        {
            self.points.push(c.point);
            self.pending = None;
        }
        Ok(())
    }
}

/// walk-in-place pushed 0.9 N·s leftward 25 ms into a left stance (the worst cell of its
/// envelope with the paper's box): the right foot can only step in beside the left, and the
/// left must then step far out. With the leg's reach as the outward bound, the feet land more
/// than (26)'s 0.30 m apart (the simulator's contact points) and the robot recovers; held at
/// 0.30 m, it falls (docs/measurements.md, "The leg's reach instead of the paper's widest
/// step").
#[test]
fn a_step_away_from_the_stance_foot_may_go_as_far_as_the_leg_reaches() {
    let run = |reach_width: bool| {
        let sink = Landed {
            from: 2.2,
            pending: None,
            points: Vec::new(),
        };
        let change = |f: &mut ScenarioFile| f.capability.bounds.reach_width = reach_width;
        let (sink, fell) = run_pushed("walk-in-place", 2.175, [0.0, 0.9, 0.0], change, None, sink);
        let widest = sink
            .points
            .windows(2)
            .map(|w| (w[1].y - w[0].y).abs())
            .fold(0.0, f64::max);
        (widest, fell)
    };
    let (on, fell_on) = run(true);
    assert!(!fell_on && on > 0.32, "{on}");
    let (off, fell_off) = run(false);
    assert!(fell_off && off < 0.32, "{off}");
}

/// The swing foot's arrival and landing times against the double integrator integrated: the
/// bang-bang profile brings it to rest at the target at that time, the single switch that
/// stops it 2 % sooner leaves it short, and a foot too fast to stop before the ground lands
/// braking.
#[test]
fn the_landing_time_is_the_bang_bang_double_integrator() {
    let limits = bolt().step_limits();
    let a = limits.swing_acceleration;
    assert!(a[2] > 100.0 && a[2] < 300.0, "{a:?}");
    // From offset e at speed v: `sign`·A before `switch`, −`sign`·A after.
    let fly = |a: f64, e: f64, v: f64, sign: f64, switch: f64, t: f64| {
        let steps = 100_000;
        let dt = t / steps as f64;
        let (mut x, mut u) = (e, v);
        for k in 0..steps {
            let acc = if (k as f64 + 0.5) * dt < switch {
                sign
            } else {
                -sign
            } * a;
            x += u * dt + 0.5 * acc * dt * dt;
            u += acc * dt;
        }
        (x, u)
    };
    // (axis, offset, speed): the far side of the switching curve, where the foot first
    // accelerates toward the target, and the near side, where it brakes first.
    for (i, e, v) in [
        (2, 0.05, 0.0),
        (2, 0.03, 0.5),
        (2, 0.04, -0.6),
        (2, 0.01, 1.0),
        (0, -0.08, 0.4),
        (1, 0.02, -1.2),
    ] {
        let t = limits.arrival_time(i, e, v);
        let far = e + v * v.abs() / (2.0 * a[i]) >= 0.0;
        let sign = if far { -1.0 } else { 1.0 };
        // Zero speed at t needs the switch where v + sign·A·s − sign·A·(t − s) = 0.
        let switch = |t: f64| 0.5 * (t - sign * v / a[i]);
        let (x, u) = fly(a[i], e, v, sign, switch(t), t);
        assert!(
            x.abs() < 1e-5 && u.abs() < 1e-3,
            "({i}, {e}, {v}): {x} {u} at {t}"
        );
        let sooner = 0.98 * t;
        let (x, u) = fly(a[i], e, v, sign, switch(sooner), sooner);
        assert!(
            x.abs() > 1e-4 && u.abs() < 1e-3,
            "({i}, {e}, {v}) arrives by {sooner}: {x}"
        );
        if i == 2 {
            assert_eq!(limits.landing_time(e, v), t);
        }
    }
    // 5 mm up, coming down at 1.5 m/s: it cannot stop before the ground, and lands braking.
    let (h, w) = (0.005, -1.5);
    let t = limits.landing_time(h, w);
    let (z, v) = fly(a[2], h, w, 1.0, t, t);
    assert!(z.abs() < 1e-6 && v < 0.0, "{z} {v}");
    assert_eq!(limits.landing_time(0.0, 0.3), 0.0);
}

/// The shank's clearance of an edge, against the distance from the edge to the shank's
/// cylinder computed point by point: at the clearance the edge is clear of the cylinder, and
/// where it meets the cylinder's side (not below its lower end) it touches it exactly: its
/// distance to the axis segment is the radius, and 1 mm nearer it is inside.
#[test]
fn the_shank_clears_an_edge_exactly_at_its_clearance() {
    use nalgebra::Vector2;
    let limits = bolt().step_limits();
    let lean = limits.shin_lean().expect("Bolt's shank is a cylinder");
    assert_eq!(lean, -1.0, "Bolt's knee is behind its foot");
    // The distance from a point to the axis segment, 16 cm long, from its lower end up.
    let distance = |s: &gaitlab::robot::Shin, p: Vector2<f64>| {
        let b = Vector2::from(s.bottom);
        let u = Vector2::from(s.axis);
        let t = (p - b).dot(&u).clamp(0.0, 0.16);
        (p - (b + u * t)).norm()
    };
    for shin in limits.shin.iter().flatten() {
        let mut exact = 0;
        for rise in [0.01, 0.03, 0.05, 0.08] {
            let d = shin.clearance(rise);
            assert!(d > 0.0, "{rise}");
            let edge = |d: f64| Vector2::new(lean * d, rise);
            let at = distance(shin, edge(d));
            assert!(at > shin.radius - 1e-9, "rise {rise}: {at} at {d}");
            assert!(distance(shin, edge(d + 1e-3)) > shin.radius);
            let along = (edge(d) - Vector2::from(shin.bottom)).dot(&Vector2::from(shin.axis));
            if along > 0.0 {
                assert!((at - shin.radius).abs() < 1e-9, "rise {rise}: {at} at {d}");
                assert!(distance(shin, edge(d - 1e-3)) < shin.radius);
                exact += 1;
            }
        }
        assert!(exact >= 2, "the 3 cm rise and above meet the shank's side");
        assert_eq!(shin.clearance(-0.02), 0.0, "a lower edge needs nothing");
    }
    // The envelope over the postures is the largest.
    let each: Vec<f64> = limits
        .shin
        .iter()
        .flatten()
        .map(|s| s.clearance(0.03))
        .collect();
    assert_eq!(
        limits.shin_clearance(0.03),
        each.iter().copied().fold(0.0, f64::max)
    );
}
