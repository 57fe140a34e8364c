//! Every scenario runs headless with assertions on physics: no fall, speed tracked, step times
//! and lengths near the nominal gait, a flight in every running step. Scenario files are
//! validated.

use gaitlab::gait::{Foot, Mode};
use gaitlab::headless::{NoSink, TickSink, run_scenario};
use gaitlab::runner::{Runner, TickRecord};
use gaitlab::scenario::{BUILT_IN, Scenario, ScenarioError};
use gaitlab::sim::FootContact;
use gaitlab::stepper::{Phase, StepEvent};
use gaitlab::wbc::WbcMethod;

/// Built-in scenario `name` pushed by `impulse` [N·s] on the base at `time` [s], without its
/// own later events and its expectations, and with `change` made to its file.
pub fn pushed(
    name: &str,
    time: f64,
    impulse: [f64; 3],
    change: impl FnOnce(&mut gaitlab::scenario::ScenarioFile),
) -> Scenario {
    use gaitlab::scenario::EventSpec;
    let mut file = Scenario::load(name).unwrap().file;
    file.events.retain(|e| e.time() < time);
    file.events.push(EventSpec::Push {
        time,
        link: "base_link".into(),
        impulse,
        offset: [0.0; 3],
    });
    file.expect = Default::default();
    change(&mut file);
    Scenario::parse(&toml::to_string(&file).unwrap(), name).unwrap()
}

/// [`pushed`] run into `sink` for `duration` (the scenario's own when `None`): the sink, and
/// whether the robot fell.
pub fn run_pushed<S: TickSink>(
    name: &str,
    time: f64,
    impulse: [f64; 3],
    change: impl FnOnce(&mut gaitlab::scenario::ScenarioFile),
    duration: Option<f64>,
    mut sink: S,
) -> (S, bool) {
    let scenario = pushed(name, time, impulse, change);
    let summary = run_scenario(&scenario, duration, &mut sink, false).unwrap();
    (sink, summary.fell)
}

fn passes(name: &str) {
    meets_expectations(name, Some(5.0));
}

/// Runs a built-in scenario and checks its expectations, the torque limit and, with an
/// `angle` bound [°], how well the virtual constraint was realised.
fn meets_expectations(name: &str, angle: Option<f64>) -> gaitlab::scenario::Summary {
    let scenario = Scenario::load(name).unwrap();
    let summary = run_scenario(&scenario, None, &mut NoSink, false).unwrap();
    let report = summary.report();
    assert!(summary.passed(), "{report}");
    assert!(!summary.fell && summary.steps > 20, "{report}");
    // The controller keeps its torques within the scenario's limit itself: the simulator's
    // clamp never acts.
    assert_eq!(summary.clamped_ticks, 0, "{report}");
    if scenario.file.wbc.method == WbcMethod::InverseDynamics {
        assert_eq!(scenario.file.trim.gain, 0.0, "{report}");
    }
    if let Some(bound) = angle.filter(|_| scenario.file.wbc.method == WbcMethod::InverseDynamics) {
        // The virtual constraint as the simulator's contacts realise it: its magnitude within
        // 10 % on 95 % of the stance ticks (the Jacobian-transpose mapping is 37-82 % off), its
        // direction within the bound (the attitude and momentum tasks tilt it).
        for c in &summary.constraint {
            assert!(c.ticks > 300, "{report}");
            assert!(
                c.magnitude_p95 < 0.10 && c.angle_p95_deg < bound,
                "{report}"
            );
        }
    }
    summary
}

#[test]
fn walk_in_place() {
    passes("walk-in-place");
}

#[test]
fn walk_forward() {
    passes("walk-forward");
}

/// rapier's f32 loses precision far from its origin, and LIPM walking used to slow to 0.263
/// m/s by 30 s, 9 m out (docs/measurements.md, "A floating origin for rapier").
#[test]
fn walk_forward_holds_its_speed_for_30_s() {
    let mut scenario = Scenario::load("walk-forward").unwrap();
    scenario.file.duration = 30.0;
    let summary = run_scenario(&scenario, None, &mut NoSink, false).unwrap();
    let report = summary.report();
    assert!(!summary.fell && summary.distance > 8.5, "{report}");
    let speed = summary.mean_speed[0];
    assert!((speed - 0.3).abs() < 0.05 * 0.3, "{speed} m/s\n{report}");
}

#[test]
fn walk_sideways() {
    passes("walk-sideways");
}

#[test]
fn speed_changes() {
    passes("speed-changes");
}

#[test]
fn rough_terrain() {
    passes("rough-terrain");
}

#[test]
fn run_rough() {
    passes("run-rough");
}

/// A terrain scenario: its expectations (every touchdown on a foothold among them), and at
/// least `distance` travelled [m]. Each step's height change tilts the stance force at its
/// touchdown, so the angle is held to 8°.
fn on_footholds(name: &str, distance: f64) {
    let summary = meets_expectations(name, Some(8.0));
    let [on, all] = summary
        .foothold_landings
        .expect("the terrain has footholds");
    assert_eq!(on, all);
    assert!(summary.distance > distance, "{}", summary.distance);
}

#[test]
fn stairs_up() {
    // Past the last of the 6 steps of 25 cm from 0.4 m.
    on_footholds("stairs-up", 0.4 + 6.0 * 0.25);
}

#[test]
fn stairs_down() {
    on_footholds("stairs-down", 0.4 + 6.0 * 0.25);
}

#[test]
fn stepping_stones() {
    on_footholds("stepping-stones", 2.0);
}

/// The push mid-crossing makes the stepper switch, within the step it lands in, from the stone
/// it was heading for to another, and change the step's time; every touchdown still lands on a
/// stone (the scenario's expectation).
#[test]
fn a_push_on_the_stones_switches_the_stone_and_the_step_time() {
    #[derive(Default)]
    struct Switch {
        /// (time, chosen stone, planned stance time) of every tick of the step the push lands in.
        step: Vec<(f64, Option<usize>, f64)>,
        pushed: bool,
        done: bool,
    }
    impl TickSink for Switch {
        fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
            if self.done {
                return Ok(());
            }
            let touchdown = f.stepper.event == Some(StepEvent::Touchdown);
            if touchdown && self.pushed {
                self.done = true;
                return Ok(());
            }
            if touchdown {
                self.step.clear();
            }
            let chosen = f.stepper.footholds.and_then(|c| c.chosen);
            self.step.push((f.time, chosen, f.stepper.plan.stance_time));
            Ok(())
        }
        fn event(&mut self, _: f64, what: &str) -> anyhow::Result<()> {
            self.pushed |= what.contains("push");
            Ok(())
        }
    }
    let scenario = Scenario::load("stones-push").unwrap();
    let mut sink = Switch::default();
    let summary = run_scenario(&scenario, None, &mut sink, false).unwrap();
    assert!(summary.passed(), "{}", summary.report());
    let push = 3.0;
    let before = sink
        .step
        .iter()
        .rev()
        .find(|s| s.0 < push)
        .expect("ticks before the push");
    let after = sink.step.last().expect("ticks after the push");
    assert_ne!(before.1, after.1, "the stone: {before:?} → {after:?}");
    assert!(
        (before.2 - after.2).abs() > 0.01,
        "the step time: {before:?} → {after:?}"
    );
    println!(
        "stone {:?} → {:?}, stance {:.3} → {:.3} s",
        before.1, after.1, before.2, after.2
    );
}

#[test]
fn every_built_in_scenario_parses_and_validates() {
    for (name, _) in BUILT_IN {
        let s = Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.file.duration > 0.0 && !s.file.description.is_empty());
    }
}

#[test]
fn malformed_scenarios_are_clear_errors() {
    let cases = [
        ("duration = 5.0\n", "description"),
        ("description = \"x\"\nduration = -1.0\n", "duration"),
        ("description = \"x\"\nduration = 1.0\nbogus = 3\n", "bogus"),
        (
            "description = \"x\"\nduration = 1.0\n[gait]\nomega = -2.0\n",
            "omega",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[[events]]\nkind = \"ball\"\ntime = 0.5\nspeed = 0.0\n",
            "ball",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[[events]]\nkind = \"teleport\"\ntime = 0.5\n",
            "teleport",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[sim]\ndt = \"fast\"\n",
            "dt",
        ),
        // Every section is checked when the file is read, not when a run starts, and nothing
        // is clamped silently.
        (
            "description = \"x\"\nduration = 1.0\n[sim]\nsolver_iterations = 0\n",
            "simulation parameter `solver_iterations` = 0",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[wbc]\nheight_kp = -1.0\n",
            "wbc parameter `height_kp` = -1",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[wbc.inverse_dynamics]\nnormal_min = 90.0\n",
            "at most inverse_dynamics.normal_max",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[trim]\nerror_limit = 0.0\n",
            "trim parameter `error_limit` = 0",
        ),
        // The period and gravity have one source, [sim]: the stepper and the whole-body
        // controller take them from it.
        (
            "description = \"x\"\nduration = 1.0\n[stepper]\ndt = 0.002\n",
            "unknown field `dt`",
        ),
        (
            "description = \"x\"\nduration = 1.0\n[wbc]\ngravity = 9.7\n",
            "unknown field `gravity`",
        ),
    ];
    for (text, needle) in cases {
        let err = Scenario::parse(text, "bad.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("bad.toml") && msg.contains(needle), "{msg}");
    }
    assert!(matches!(
        Scenario::load("no-such-scenario"),
        Err(ScenarioError::Unknown(_))
    ));
    // [sim] gives the period and gravity to the stepper, the whole-body controller and the gait.
    let text = "description = \"x\"\nduration = 1.0\n[sim]\ndt = 0.002\ngravity = 9.7\n";
    let c = Scenario::parse(text, "moon.toml")
        .unwrap()
        .runner_config()
        .controller;
    assert_eq!(
        (c.stepper.dt, c.wbc.gravity, c.gait.gravity),
        (0.002, 9.7, 9.7)
    );
}

#[test]
fn walking_below_omega0() {
    passes("walking");
}

#[test]
fn sneaking_above_omega0_without_flight() {
    passes("sneaking");
}

/// Sneaking's velocity reversal, from the simulator: during the ballistic phase the foot that
/// carried the stance stays on the ground with (almost) no load, the CoM falls at about g, and
/// no tick of sneaking has both feet in the air.
#[test]
fn sneaking_reverses_the_com_ballistically_on_an_unloaded_foot() {
    #[derive(Default)]
    struct Reversal {
        sneaking: usize,
        airborne: usize,
        ballistic: usize,
        resting: usize,
        loads: Vec<f64>,
        fall: Vec<f64>,
        weight: f64,
        last_vz: Option<f64>,
    }
    impl TickSink for Reversal {
        fn tick(&mut self, runner: &Runner, f: &TickRecord) -> anyhow::Result<()> {
            let vz = f.com.com_vel.z;
            let last_vz = self.last_vz.replace(vz);
            if f.stepper.nominal.mode != Mode::Sneaking {
                return Ok(());
            }
            self.weight = runner.robot().model.total_mass() * f.stepper.nominal.gravity;
            self.sneaking += 1;
            let (l, r) = (f.contacts.left, f.contacts.right);
            self.airborne += usize::from(l.is_none() && r.is_none());
            // The first and last 5 ms of the phase are the hand-overs.
            if f.stepper.phase == Phase::Ballistic
                && f.stepper.phase_time > 0.005
                && f.stepper.phase_time < f.stepper.plan.ballistic_time - 0.005
            {
                self.ballistic += 1;
                let resting = match f.stepper.stance_foot {
                    Foot::Left => l,
                    Foot::Right => r,
                };
                self.resting += usize::from(resting.is_some());
                let load = |c: Option<FootContact>| c.map_or(0.0, |c| c.force.z);
                self.loads.push((load(l) + load(r)) / self.weight);
                if let Some(v) = last_vz {
                    self.fall.push((vz - v) / runner.config().sim.dt);
                }
            }
            Ok(())
        }
    }
    let scenario = Scenario::load("sneaking").unwrap();
    let mut rev = Reversal::default();
    run_scenario(&scenario, None, &mut rev, false).unwrap();
    assert!(
        rev.sneaking > 6000 && rev.ballistic > 800,
        "{} {}",
        rev.sneaking,
        rev.ballistic
    );
    assert_eq!(
        rev.airborne, 0,
        "ticks of sneaking with no foot on the ground"
    );
    assert!(
        rev.resting as f64 > 0.95 * rev.ballistic as f64,
        "the stance foot rests on the ground on {} of {} ballistic ticks",
        rev.resting,
        rev.ballistic
    );
    // Measured: a load of 4 % of the weight (the whole-body QP's minimum normal force of 0.5 N)
    // on every ballistic tick, and a fall at 0.91 g.
    rev.loads.sort_by(f64::total_cmp);
    let median = rev.loads[rev.loads.len() / 2];
    let p90 = rev.loads[rev.loads.len() * 9 / 10];
    let fall = -rev.fall.iter().sum::<f64>() / rev.fall.len() as f64 / 9.81;
    assert!(
        median < 0.06 && p90 < 0.1 && fall > 0.85,
        "ground load {median:.3} (median), {p90:.3} (p90) of the weight; CoM falls at {fall:.3} g"
    );
}

#[test]
fn run_in_place() {
    passes("run-in-place");
}

#[test]
fn run_forward() {
    passes("run-forward");
}

#[test]
fn paper_fig2_runs_switches_to_walking_and_recovers_from_both_balls() {
    passes("paper-fig2-8nm");
    let scenario = Scenario::load("paper-fig2-8nm").unwrap();
    let s = run_scenario(&scenario, None, &mut NoSink, false).unwrap();
    // The last 2 s are walking in place: no flight.
    assert_eq!(s.flight_fraction, 0.0, "{}", s.report());
}

#[test]
fn paper_fig2_hardware_runs_flies_from_contacts_and_recovers_within_bolts_limit() {
    meets_expectations("paper-fig2-hardware", None);
    // Flights as the simulator's contacts show them (no foot on the ground), during running.
    flies_in_every_running_step("paper-fig2-hardware", 4);
}

/// Between 0.4 s and 1.6 s, the running of the paper-fig2 scenarios, at least `count` flights
/// longer than 0.09 s (no foot on the ground, from the simulator's contacts), one in every
/// 0.3 s step.
fn flies_in_every_running_step(name: &str, count: usize) {
    let scenario = Scenario::load(name).unwrap();
    let mut flights = ContactFlights::default();
    run_scenario(&scenario, Some(1.7), &mut flights, false).unwrap();
    let long: Vec<(f64, f64)> = flights
        .flights
        .iter()
        .copied()
        .filter(|&(start, length)| start > 0.4 && start < 1.6 && length > 0.09)
        .collect();
    assert!(long.len() >= count, "{:?}", flights.flights);
    for w in long.windows(2) {
        // One long flight per running step (0.3 s).
        assert!(
            w[1].0 - w[0].0 < 0.45,
            "a running step without a flight: {long:?}"
        );
    }
}

/// Flights from the simulator's contacts: (start, duration) of each run of ticks with no foot
/// on the ground.
#[derive(Default)]
struct ContactFlights {
    flights: Vec<(f64, f64)>,
    since: Option<f64>,
}

impl TickSink for ContactFlights {
    fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        let airborne = f.contacts.left.is_none() && f.contacts.right.is_none();
        match (airborne, self.since) {
            (true, None) => self.since = Some(f.time),
            (false, Some(start)) => {
                self.flights.push((start, f.time - start));
                self.since = None;
            }
            _ => {}
        }
        Ok(())
    }
}

#[test]
fn paper_fig2_runs_with_a_flight_in_every_step() {
    // From the first running touchdown to the switch back to walking, every step flies, as
    // the simulator's contacts show it (no foot on the ground). Measured: 0.152-0.154 s
    // against the stepper's nominal 0.2 s: the foot lands about 45 ms before the planned
    // touchdown and bounces once, 5 ms later, for 12-20 ms.
    flies_in_every_running_step("paper-fig2-8nm", 3);
}

#[test]
fn the_runner_refuses_a_bad_trim_another_period_and_disagreeing_gravity() {
    use gaitlab::controller::ControllerError;
    use gaitlab::robot::RobotDescription;
    use gaitlab::runner::{Runner, RunnerError};
    let scenario = Scenario::load("walk-in-place").unwrap();
    let mut config = scenario.runner_config();
    config.controller.trim.error_limit = f64::NAN;
    assert!(matches!(
        Runner::new(RobotDescription::bolt(), config),
        Err(RunnerError::Controller(ControllerError::Trim(_)))
    ));
    // The simulation and the controller must assume the same gravity.
    let mut config = scenario.runner_config();
    config.sim.gravity = 9.7;
    assert!(matches!(
        Runner::new(RobotDescription::bolt(), config),
        Err(RunnerError::Gravity { .. })
    ));
    let mut config = scenario.runner_config();
    config.controller.gait.gravity = 9.7;
    config.sim.gravity = 9.81;
    assert!(matches!(
        Runner::new(RobotDescription::bolt(), config),
        Err(RunnerError::Controller(ControllerError::Disagree { .. }))
    ));
    let mut runner = Runner::new(RobotDescription::bolt(), scenario.runner_config()).unwrap();
    let mut stepper = runner.config().controller.stepper;
    stepper.dt = 0.002;
    assert!(matches!(
        runner.set_stepper_config(stepper),
        Err(RunnerError::Periods { .. })
    ));
    assert_eq!(runner.config().controller.stepper.dt, 0.001);
}

/// Per step of a run: touchdown time, the nominal step time, and the DCM offset error at the
/// touchdown (measured ξ relative to the new stance VRP against the nominal one, horizontal);
/// and when a thrown ball first touched the robot.
#[derive(Default)]
struct Figure3 {
    steps: Vec<(f64, f64, f64)>,
    hits: Vec<f64>,
}

impl TickSink for Figure3 {
    fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        let s = &f.stepper;
        if s.event == Some(StepEvent::Touchdown) {
            let n = &s.nominal;
            let error = n.dcm_offset_error(&f.com, &s.stance_position);
            self.steps.push((f.time, n.step_time, error));
        }
        if !f.contacts.ball_hits.is_empty() && self.hits.last().is_none_or(|t| f.time - t > 0.3) {
            self.hits.push(f.time);
        }
        Ok(())
    }
}

/// Runs `scenario` and returns its summary and, per ball, when it hit, how long the step it
/// landed in lasted against its nominal, and the DCM offset errors at the touchdowns after.
fn ball_responses(scenario: &Scenario) -> (gaitlab::scenario::Summary, Vec<BallResponse>) {
    let mut fig = Figure3::default();
    let summary = run_scenario(scenario, None, &mut fig, false).unwrap();
    let responses = fig
        .hits
        .iter()
        .filter_map(|&hit| {
            let k = fig.steps.iter().position(|&(t, _, _)| t > hit)?;
            (k > 0).then(|| BallResponse {
                hit,
                step_change: (fig.steps[k].0 - fig.steps[k - 1].0) - fig.steps[k - 1].1,
                errors: fig.steps[k..].iter().map(|&(_, _, e)| e).collect(),
            })
        })
        .collect();
    (summary, responses)
}

/// What one ball did: see [`ball_responses`].
struct BallResponse {
    hit: f64,
    step_change: f64,
    errors: Vec<f64>,
}

/// The paper's Figs. 2-3 claims on the robot: both balls hit it; the step each ball lands in
/// changes its duration by at least 5 ms; the DCM offset at the touchdowns is back within 1 cm
/// of nominal within 5 steps.
fn figure3(name: &str) {
    let scenario = Scenario::load(name).unwrap();
    let balls = ball_times(&scenario);
    let (_, responses) = ball_responses(&scenario);
    assert_eq!(balls.len(), 2);
    assert_eq!(responses.len(), 2, "{} ball responses", responses.len());
    for (&thrown, r) in balls.iter().zip(&responses) {
        assert!(
            r.hit > thrown && r.hit < thrown + 0.1,
            "thrown {thrown} s, hit {} s",
            r.hit
        );
        assert!(
            r.step_change.abs() >= 0.005,
            "the step hit at {} s changed by {} s",
            r.hit,
            r.step_change
        );
        let first = &r.errors[..5.min(r.errors.len())];
        assert!(
            first.iter().any(|&e| e < 0.01),
            "DCM offset errors after the hit at {} s: {first:?}",
            r.hit
        );
    }
}

/// When each of a scenario's balls is thrown [s].
fn ball_times(scenario: &Scenario) -> Vec<f64> {
    scenario
        .file
        .events
        .iter()
        .filter_map(|e| match e {
            gaitlab::scenario::EventSpec::Ball { time, .. } => Some(*time),
            _ => None,
        })
        .collect()
}

#[test]
fn paper_fig2_balls_hit_change_the_step_time_and_the_dcm_offset_recovers() {
    figure3("paper-fig2-8nm");
}

#[test]
fn paper_fig2_hardware_recovers_from_both_balls_at_most_phases_of_the_step() {
    // At 2.7 N·m whether a ball fells Bolt depends on the phase of the step it lands in, and one
    // run is one phase. So each ball is thrown at 9-10 phases over a full step instead, the
    // other at its time. Measured (docs/measurements.md): 7 of the 9 running phases stand (the
    // running swing that keeps to its path), 5 with walking's swing in running; 8 of the 10
    // walking phases (9 with the swing aimed at the loaded stance foot's contact). In every run
    // that stands, the DCM offset comes back within 1 cm of nominal after each ball.
    let running: Vec<f64> = (0..10)
        .map(|k| 0.87 + 0.02 * k as f64)
        .filter(|t| (t - 0.95).abs() > 1e-9)
        .collect();
    let walking: Vec<f64> = (0..10).map(|k| 2.40 + 0.02 * k as f64).collect();
    for (which, times, stand) in [(0, running, 7), (1, walking, 8)] {
        let mut stood = 0;
        for &at in &times {
            let mut scenario = Scenario::load("paper-fig2-hardware").unwrap();
            let ball = scenario
                .file
                .events
                .iter_mut()
                .filter_map(|e| match e {
                    gaitlab::scenario::EventSpec::Ball { time, .. } => Some(time),
                    _ => None,
                })
                .nth(which)
                .unwrap();
            *ball = at;
            let (summary, responses) = ball_responses(&scenario);
            if summary.fell {
                continue;
            }
            stood += 1;
            let report = summary.report();
            assert_eq!(responses.len(), 2, "ball {which} at {at} s: {report}");
            for r in &responses {
                assert!(
                    r.errors.iter().any(|&e| e < 0.01),
                    "ball {which} at {at} s, hit at {} s: {:?}",
                    r.hit,
                    r.errors
                );
            }
        }
        assert!(
            stood >= stand,
            "ball {which}: {stood} of {} stand",
            times.len()
        );
    }
}

/// The robot's spin about its CoM, L_z, at the last tick [kg·m²/s].
#[derive(Default)]
struct LastSpin(f64);

impl TickSink for LastSpin {
    fn tick(&mut self, _: &Runner, tick: &TickRecord) -> anyhow::Result<()> {
        self.0 = tick.angular_momentum.z;
        Ok(())
    }
}

#[test]
fn the_robot_stops_spinning_after_the_ball_hits_it_walking() {
    // paper-fig2-hardware: the ball at 2.5 s hits the walking base off its CoM and sets the
    // whole robot turning (L_z ≈ −0.035 kg·m²/s). Only a stance force off the line to the CoM
    // turns it back, with a lever arm of a few cm sideways: the momentum task's vertical row
    // has its own weight for that.
    let run = |weight: f64| {
        let mut file = Scenario::load("paper-fig2-hardware").unwrap().file;
        file.wbc.inverse_dynamics.momentum_weight_yaw = weight;
        let scenario = Scenario::parse(&toml::to_string(&file).unwrap(), "spin").unwrap();
        let mut spin = LastSpin::default();
        let summary = run_scenario(&scenario, Some(6.0), &mut spin, false).unwrap();
        assert!(!summary.fell, "{}", summary.report());
        (summary.heading, spin.0)
    };
    // The base's yaw from the simulator, against its start: at the end, and at most. At 300
    // the spin is gone within 1.5 s of the ball.
    let (heading, spin) = run(300.0);
    assert!(heading[1] < 2.5 && spin.abs() < 0.01, "{heading:?} {spin}");
    // At the weight of roll and pitch (the default: docs/measurements.md says why), it spins
    // on at about 1.2 rad/s, a turn by 6 s.
    let (heading, spin) = run(1.0);
    assert!(heading[1] > 5.0 && spin.abs() > 0.025, "{heading:?} {spin}");
}
