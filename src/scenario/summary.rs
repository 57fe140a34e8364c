//! What a run did, and whether it met its scenario's expectations.

use super::Expectations;
use crate::gait::NominalStep;
use crate::runner::TickRecord;
use crate::stats::{self, rms};
use crate::stepper::StepEvent;
use nalgebra::Vector3;
use serde::Serialize;

#[derive(Debug, Clone, Copy)]
struct StepStat {
    start: f64,
    /// The CoM at the step's touchdown.
    com: Vector3<f64>,
    foot: Vector3<f64>,
    /// The longest time with no foot on the ground, from the simulator's contacts, of the
    /// flights that began in this step [s].
    flight: f64,
    end: Option<f64>,
    nominal: NominalStep,
}

/// How well the robot realised the virtual constraint in one mode, measured per stance tick
/// from the simulator's contacts (more than 20 ms after a touchdown): the total ground force
/// against the commanded m·λ·(x − r_cop) with the height task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintStats {
    /// The gait mode.
    pub mode: String,
    /// Stance ticks measured.
    pub ticks: usize,
    /// Stance ticks not measured because the controller found its stance foot off the ground
    /// and reached down for it, commanding no force (a late landing, a bounce).
    pub reaching_ticks: usize,
    /// 95th percentile of the angle between the realised and the commanded force [°].
    pub angle_p95_deg: f64,
    /// RMS of the same [°].
    pub angle_rms_deg: f64,
    /// 95th percentile of |‖f‖ − ‖f_cmd‖| / ‖f_cmd‖.
    pub magnitude_p95: f64,
    /// RMS of the same.
    pub magnitude_rms: f64,
    /// 95th percentile of ‖L‖, the centroidal angular momentum [kg·m²/s].
    pub momentum_p95: f64,
    /// RMS of ‖L‖ [kg·m²/s].
    pub momentum_rms: f64,
}

/// The steps of the last window: (index, nominal flight time) of each, and their durations,
/// flights (from the contacts) and lengths [s], [m].
struct WindowSteps {
    index: Vec<(usize, f64)>,
    times: Vec<f64>,
    flights: Vec<f64>,
    lengths: Vec<f64>,
    nominal: Option<NominalStep>,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Per-tick errors of one mode.
#[derive(Debug, Clone, Default)]
struct ConstraintSamples {
    angle: Vec<f64>,
    magnitude: Vec<f64>,
    momentum: Vec<f64>,
    reaching: usize,
}

impl ConstraintSamples {
    fn stats(&self, mode: crate::gait::Mode) -> ConstraintStats {
        let (mut a, mut m, mut l) = (
            self.angle.clone(),
            self.magnitude.clone(),
            self.momentum.clone(),
        );
        ConstraintStats {
            mode: mode.name().into(),
            ticks: a.len(),
            reaching_ticks: self.reaching,
            angle_p95_deg: percentile(&mut a, 0.95),
            angle_rms_deg: rms(&a),
            magnitude_p95: percentile(&mut m, 0.95),
            magnitude_rms: rms(&m),
            momentum_p95: percentile(&mut l, 0.95),
            momentum_rms: rms(&l),
        }
    }
}

/// A percentile of `values`, 0 when there are none.
fn percentile(values: &mut [f64], q: f64) -> f64 {
    stats::percentile(values, q).unwrap_or(0.0)
}

/// The summary of a run, printed by `gaitlab run` and written by `--summary`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Simulated time [s].
    pub duration: f64,
    /// True when the robot fell.
    pub fell: bool,
    /// How it fell, in words.
    pub fall: Option<String>,
    /// Horizontal distance travelled by the CoM [m].
    pub distance: f64,
    /// Mean CoM velocity over the whole gait cycles in the last window, or over the window when
    /// it holds fewer than two [m/s].
    pub mean_speed: [f64; 2],
    /// The speed the scenario expects over that window [m/s], if it sets one.
    pub commanded_speed: Option<[f64; 2]>,
    /// Completed steps.
    pub steps: usize,
    /// Fraction of the last window with no foot on the ground (the simulator's contacts).
    pub flight_fraction: f64,
    /// Mean step time of the steps in the last window, and the nominal [s].
    pub step_time: [f64; 2],
    /// Mean step length (along x) in the last window, and the nominal [m].
    pub step_length: [f64; 2],
    /// Mean flight time of the steps in the last window (the longest time each spent with no
    /// foot on the ground, from the simulator's contacts), and the nominal [s].
    pub flight_time: [f64; 2],
    /// The base's yaw from the simulator, against its start: at the end, and the largest |·|
    /// on the way [rad]. Bolt has no hip yaw, so its heading drifts; the footsteps keep the
    /// starting one.
    pub heading: [f64; 2],
    /// Peak |τ| each joint was asked for, before the clamp: (joint, N·m).
    pub peak_torque: Vec<(String, f64)>,
    /// The torque limit the simulation enforced on each joint [N·m].
    pub torque_limit: Vec<f64>,
    /// Ticks on which the stepper fell back from its QP.
    pub stepper_fallbacks: usize,
    /// Ticks on which the exact whole-body QP gave no answer and the relaxed QP, or failing
    /// that the Jacobian-transpose mapping, stood in.
    pub wbc_fallbacks: usize,
    /// Why the first whole-body fallback happened, in words.
    pub wbc_first_fallback: Option<String>,
    /// Ticks on which at least one torque bound of the whole-body QP was active.
    pub torque_bound_ticks: usize,
    /// Ticks on which the simulator's clamp changed a commanded torque: the controller asked
    /// for more than the limit.
    pub clamped_ticks: usize,
    /// The virtual constraint as realised, per mode that had stance ticks.
    pub constraint: Vec<ConstraintStats>,
    /// Median time of the whole controller per tick (kinematics, stepper, whole-body control)
    /// [µs].
    pub controller_tick_median_us: f64,
    /// 99th percentile of the same [µs].
    pub controller_tick_p99_us: f64,
    /// Median time of the stepper per tick (bounds + QP) [µs].
    pub stepper_tick_median_us: f64,
    /// 99th percentile of the same [µs].
    pub stepper_tick_p99_us: f64,
    /// Median time of the simulator's step per tick [µs].
    pub sim_tick_median_us: f64,
    /// The physics engine that simulated the run.
    pub engine: crate::sim::Engine,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// With a terrain map: how many touchdowns landed on a foothold, of how many, from the
    /// simulator's contact points (the first contact of a foot after it was off the ground).
    pub foothold_landings: Option<[usize; 2]>,
    /// The first touchdown that missed every foothold, in words.
    pub first_off_foothold: Option<String>,
    /// Unmet expectations, in words; empty when the run passed.
    pub failures: Vec<String>,
}

impl Summary {
    /// True when every expectation held.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// A readable report: the motion, what the controller and the simulator cost, how the
    /// control went, and the expectations.
    pub fn report(&self) -> String {
        let mut s = String::new();
        self.report_motion(&mut s);
        self.report_cost(&mut s);
        self.report_control(&mut s);
        if self.failures.is_empty() {
            s.push_str("expectations        all met");
        } else {
            s.push_str("expectations        FAILED:\n  - ");
            s.push_str(&self.failures.join("\n  - "));
        }
        s
    }

    /// Where the robot went and how it stepped.
    fn report_motion(&self, s: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(s, "scenario            {}", self.scenario);
        let _ = writeln!(
            s,
            "simulated           {:.2} s at {:.1}× real time",
            self.duration, self.real_time_factor
        );
        let _ = writeln!(
            s,
            "fell                {}",
            self.fall.as_deref().unwrap_or("no")
        );
        let _ = writeln!(
            s,
            "distance            {:.3} m over {} steps",
            self.distance, self.steps
        );
        let cmd = self
            .commanded_speed
            .map(|c| format!(" (expected [{:+.3}, {:+.3}])", c[0], c[1]))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "mean speed          [{:+.3}, {:+.3}] m/s{cmd}",
            self.mean_speed[0], self.mean_speed[1]
        );
        let _ = writeln!(
            s,
            "step time           {:.3} s (nominal {:.3})",
            self.step_time[0], self.step_time[1]
        );
        let _ = writeln!(
            s,
            "step length         {:+.3} m (nominal {:+.3})",
            self.step_length[0], self.step_length[1]
        );
        let _ = writeln!(
            s,
            "flight              {:.0} % of the time, {:.3} s per step (nominal {:.3})",
            100.0 * self.flight_fraction,
            self.flight_time[0],
            self.flight_time[1]
        );
        let _ = writeln!(
            s,
            "heading             base yaw {:+.3} rad from the start at the end, at most {:.3} away",
            self.heading[0], self.heading[1]
        );
        let torques: Vec<String> = self
            .peak_torque
            .iter()
            .zip(&self.torque_limit)
            .map(|((j, t), l)| format!("{j} {t:.2}/{l:.1}"))
            .collect();
        let _ = writeln!(s, "peak torque [N·m]   {}", torques.join(", "));
        if let Some([on, all]) = self.foothold_landings {
            let _ = writeln!(
                s,
                "footholds           {on} of {all} touchdowns on a foothold (simulator contacts){}",
                self.first_off_foothold
                    .as_ref()
                    .map(|f| format!("; first miss: {f}"))
                    .unwrap_or_default()
            );
        }
    }

    /// The controller's and the simulator's time per tick.
    fn report_cost(&self, s: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(
            s,
            "controller per tick median {:.1} µs, p99 {:.1} µs (kinematics, stepper, whole-body control)",
            self.controller_tick_median_us, self.controller_tick_p99_us
        );
        let _ = writeln!(
            s,
            "simulator per tick median {:.1} µs ({}, {})",
            self.sim_tick_median_us,
            self.engine.name(),
            self.engine.precision()
        );
        let _ = writeln!(
            s,
            "stepper per tick    median {:.1} µs, p99 {:.1} µs, {} fallbacks",
            self.stepper_tick_median_us, self.stepper_tick_p99_us, self.stepper_fallbacks
        );
    }

    /// The stepper's and the whole-body controller's fallbacks, and the virtual constraint as
    /// realised.
    fn report_control(&self, s: &mut String) {
        use std::fmt::Write;
        let first = self
            .wbc_first_fallback
            .as_deref()
            .map(|r| format!(" (first: {r})"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "whole-body control  {} ticks at a torque bound, {} clamped by the simulator, {} fallbacks{first}",
            self.torque_bound_ticks, self.clamped_ticks, self.wbc_fallbacks
        );
        for c in &self.constraint {
            let _ = writeln!(
                s,
                "virtual constraint  {}: angle p95 {:.1}° rms {:.1}°, magnitude p95 {:.1} % rms {:.1} %, |L| p95 {:.4} kg·m²/s ({} ticks{})",
                c.mode,
                c.angle_p95_deg,
                c.angle_rms_deg,
                100.0 * c.magnitude_p95,
                100.0 * c.magnitude_rms,
                c.momentum_p95,
                c.ticks,
                if c.reaching_ticks > 0 {
                    format!(", and {} reaching for the ground", c.reaching_ticks)
                } else {
                    String::new()
                }
            );
        }
    }
}

/// The nominal step of the commanded gait (without the runner's velocity trim).
fn commanded_nominal(f: &TickRecord) -> NominalStep {
    crate::gait::Gait::try_from(f.command)
        .map_or(f.stepper.nominal, |g| g.nominal(f.stepper.stance_foot))
}

/// The mean CoM velocity from `from` on [m/s]: over whole gait cycles (touchdown to the
/// touchdown two steps later) when the window holds two, else from the first to the last CoM
/// sample. `touchdowns` are (time, CoM) of each touchdown, `track` (time, CoM xy) of each tick,
/// both in time order.
fn window_speed(
    touchdowns: impl Iterator<Item = (f64, Vector3<f64>)>,
    track: impl Iterator<Item = (f64, [f64; 2])>,
    from: f64,
) -> [f64; 2] {
    let touchdowns: Vec<_> = touchdowns.filter(|(t, _)| *t >= from).collect();
    let cycles = touchdowns.len().saturating_sub(1) / 2;
    if cycles >= 2 {
        let (a, b) = (touchdowns[0], touchdowns[2 * cycles]);
        let d = b.1 - a.1;
        return [d.x / (b.0 - a.0), d.y / (b.0 - a.0)];
    }
    let mut window = track.filter(|(t, _)| *t >= from);
    let first = window.next();
    match (first, window.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => [
            (b.1[0] - a.1[0]) / (b.0 - a.0),
            (b.1[1] - a.1[1]) / (b.0 - a.0),
        ],
        _ => [0.0, 0.0],
    }
}

/// The mean speed over the last `window` seconds exactly as a [`Summary`] measures it, in
/// bounded memory: what a long interactive session keeps to fill a saved scenario's
/// `[expect]`.
#[derive(Debug, Clone)]
pub(crate) struct SpeedWindow {
    window: f64,
    started: bool,
    touchdowns: std::collections::VecDeque<(f64, Vector3<f64>)>,
    track: std::collections::VecDeque<(f64, [f64; 2])>,
}

impl SpeedWindow {
    /// Over the last `window` seconds [s].
    pub fn new(window: f64) -> Self {
        Self {
            window,
            started: false,
            touchdowns: Default::default(),
            track: Default::default(),
        }
    }

    /// Adds one tick.
    pub(crate) fn add(&mut self, f: &TickRecord) {
        self.add_sample(
            f.time,
            f.com.com,
            f.stepper.event == Some(StepEvent::Touchdown),
        );
    }

    /// Adds one tick of any model: its time [s], the CoM [m], and whether it touched down.
    pub(crate) fn add_sample(&mut self, time: f64, com: Vector3<f64>, touchdown: bool) {
        // As in the summary, the first tick is the start from rest, even when it touches down.
        if self.started && touchdown {
            self.touchdowns.push_back((time, com));
        }
        self.started = true;
        self.track.push_back((time, [com.x, com.y]));
        // A margin of a tenth of the window keeps the oldest sample the query may use.
        let keep = time - 1.1 * self.window;
        while self.track.front().is_some_and(|(t, _)| *t < keep) {
            self.track.pop_front();
        }
        while self.touchdowns.front().is_some_and(|(t, _)| *t < keep) {
            self.touchdowns.pop_front();
        }
    }

    /// The mean velocity over the window [m/s]; `None` before a whole window has run.
    pub fn speed(&self) -> Option<[f64; 2]> {
        let (&(first, _), &(last, _)) = (self.track.front()?, self.track.back()?);
        if last - first < self.window {
            return None;
        }
        let from = last - self.window;
        Some(window_speed(
            self.touchdowns.iter().copied(),
            self.track.iter().copied(),
            from,
        ))
    }
}

/// Accumulates tick records into a [`Summary`].
pub(crate) struct SummaryBuilder {
    joints: Vec<String>,
    torque_limit: Vec<f64>,
    peak: Vec<f64>,
    steps: Vec<StepStat>,
    track: Vec<(f64, [f64; 2], bool)>,
    solve_us: Vec<f64>,
    controller_us: Vec<f64>,
    sim_us: Vec<f64>,
    fallbacks: usize,
    wbc_fallbacks: usize,
    wbc_first_fallback: Option<String>,
    torque_bound_ticks: usize,
    clamped_ticks: usize,
    /// When the current run of ticks with no foot on the ground began, and in which step.
    airborne_since: Option<(f64, usize)>,
    constraint: Vec<(crate::gait::Mode, ConstraintSamples)>,
    /// The terrain's footholds, the touchdowns checked against them.
    footholds: Option<crate::footholds::Footholds>,
    /// Whether each foot (left, right) touched the ground at the last tick.
    down: [bool; 2],
    /// Touchdowns on a foothold, and all touchdowns.
    landings: [usize; 2],
    first_off: Option<String>,
    fall: Option<String>,
    start: Option<Vector3<f64>>,
    last: Vector3<f64>,
    /// The base's yaw at the first tick, the last tick's unwrapped, and the largest |change|.
    yaw: Option<[f64; 3]>,
    time: f64,
}

impl SummaryBuilder {
    /// For a robot with these joint names and torque limits.
    pub fn new(joints: Vec<String>, torque_limit: Vec<f64>) -> Self {
        let n = joints.len();
        Self {
            joints,
            torque_limit,
            peak: vec![0.0; n],
            steps: Vec::new(),
            track: Vec::new(),
            solve_us: Vec::new(),
            controller_us: Vec::new(),
            sim_us: Vec::new(),
            fallbacks: 0,
            wbc_fallbacks: 0,
            wbc_first_fallback: None,
            torque_bound_ticks: 0,
            clamped_ticks: 0,
            airborne_since: None,
            constraint: Vec::new(),
            footholds: None,
            down: [true; 2],
            landings: [0; 2],
            first_off: None,
            fall: None,
            start: None,
            last: Vector3::zeros(),
            yaw: None,
            time: 0.0,
        }
    }

    /// Checks every touchdown against the terrain's `footholds`.
    pub fn with_footholds(mut self, footholds: Option<crate::footholds::Footholds>) -> Self {
        self.footholds = footholds;
        self
    }

    /// A foot's first contact after it was off the ground: on a foothold when its contact
    /// point lies over one (to 1 mm) and on its surface (within 5 mm: not on a riser or a rim).
    fn add_landings(&mut self, f: &TickRecord) {
        let Some(map) = &self.footholds else {
            return;
        };
        let feet = [("left", &f.contacts.left), ("right", &f.contacts.right)];
        for (k, (name, contact)) in feet.into_iter().enumerate() {
            let down = contact.is_some();
            if let (Some(c), false) = (contact, self.down[k]) {
                let p = c.point;
                let on = map
                    .regions()
                    .iter()
                    .any(|r| r.contains(&p.xy(), 0.0, 1e-3) && (p.z - r.height).abs() <= 5e-3);
                self.landings[1] += 1;
                if on {
                    self.landings[0] += 1;
                } else {
                    self.first_off.get_or_insert_with(|| {
                        format!(
                            "{name} foot at ({:.3}, {:.3}, {:.3}) m, {:.3} s",
                            p.x, p.y, p.z, f.time
                        )
                    });
                }
            }
            self.down[k] = down;
        }
    }

    /// The base's yaw, unwrapped across ±π.
    fn add_yaw(&mut self, f: &TickRecord) {
        let yaw = f.state.heading();
        if !yaw.is_finite() {
            return;
        }
        let [start, last, peak] = self.yaw.get_or_insert([yaw, yaw, 0.0]);
        *last += f.state.heading_from(*last);
        *peak = peak.max((*last - *start).abs());
    }

    /// The realised ground force against the commanded one, on stance ticks more than 20 ms
    /// after the touchdown.
    fn add_constraint(&mut self, f: &TickRecord) {
        let error = f.constraint_error();
        if error.is_none() && !f.reaching_for_ground() {
            return;
        }
        let mode = f.stepper.nominal.mode;
        let samples = match self.constraint.iter().position(|(m, _)| *m == mode) {
            Some(k) => &mut self.constraint[k].1,
            None => {
                self.constraint.push((mode, ConstraintSamples::default()));
                &mut self.constraint.last_mut().expect("just pushed").1
            }
        };
        let Some(error) = error else {
            samples.reaching += 1;
            return;
        };
        samples.angle.push(error.angle_deg);
        samples.magnitude.push(error.magnitude);
        samples.momentum.push(f.angular_momentum.norm());
    }

    /// Adds one tick.
    pub(crate) fn add(&mut self, f: &TickRecord) {
        let com = f.com.com;
        self.start.get_or_insert(com);
        self.last = com;
        self.time = f.time;
        self.add_yaw(f);
        for (p, t) in self.peak.iter_mut().zip(&f.wbc.torques) {
            *p = p.max(t.abs());
        }
        self.solve_us.push(f.stepper.solve_time * 1e6);
        self.controller_us.push(f.controller_time * 1e6);
        self.sim_us.push(f.sim_time * 1e6);
        if f.stepper.fallback.is_some() {
            self.fallbacks += 1;
        }
        if let Some(error) = &f.wbc.fallback {
            self.wbc_fallbacks += 1;
            self.wbc_first_fallback
                .get_or_insert_with(|| format!("{error} at {:.3} s", f.time));
        }
        if f.wbc
            .inverse_dynamics
            .is_some_and(|s| s.torque_bound_active > 0)
        {
            self.torque_bound_ticks += 1;
        }
        if f.wbc
            .torques
            .iter()
            .zip(&f.applied_torques)
            .any(|(c, a)| (c - a).abs() > 1e-9)
        {
            self.clamped_ticks += 1;
        }
        self.add_constraint(f);
        self.add_landings(f);
        if self.fall.is_none() {
            self.fall = f.fall.as_ref().map(|fall| format!("{fall:?}"));
        }
        // Flights as the simulator's contacts show them: no foot on the ground.
        let airborne = f.contacts.left.is_none() && f.contacts.right.is_none();
        match (airborne, self.airborne_since) {
            (true, None) => self.airborne_since = Some((f.time, self.steps.len().max(1) - 1)),
            (false, Some((since, step))) => {
                if let Some(s) = self.steps.get_mut(step) {
                    s.flight = s.flight.max(f.time - since);
                }
                self.airborne_since = None;
            }
            _ => {}
        }
        self.track.push((f.time, [com.x, com.y], airborne));
        let begins = StepStat {
            start: f.time,
            com,
            foot: f.stepper.stance_position,
            flight: 0.0,
            end: None,
            nominal: commanded_nominal(f),
        };
        match (f.stepper.event, self.steps.last_mut()) {
            (Some(StepEvent::Touchdown), Some(last)) => {
                last.end = Some(f.time);
                self.steps.push(begins);
            }
            (_, None) => self.steps.push(begins),
            _ => {}
        }
    }

    /// The summary, checked against `expect`; `wall` is the wall-clock time of the run [s].
    pub fn finish(
        mut self,
        scenario: &str,
        engine: crate::sim::Engine,
        expect: &Expectations,
        wall: f64,
    ) -> Summary {
        let from = self.time - expect.window;
        let mean_speed = self.mean_speed(from);
        let window: Vec<_> = self.track.iter().filter(|(t, _, _)| *t >= from).collect();
        let flight_fraction =
            window.iter().filter(|w| w.2).count() as f64 / window.len().max(1) as f64;
        let steps = self.window_steps(from);
        let failures = self.failures(expect, mean_speed, &steps);
        let (nom_t, nom_l, nom_f) = steps.nominal.map_or((f64::NAN, f64::NAN, f64::NAN), |n| {
            (n.step_time, n.step.x, n.flight())
        });
        let stepper = [
            percentile(&mut self.solve_us, 0.5),
            percentile(&mut self.solve_us, 0.99),
        ];
        let controller = [
            percentile(&mut self.controller_us, 0.5),
            percentile(&mut self.controller_us, 0.99),
        ];
        let start = self.start.unwrap_or_default();
        Summary {
            scenario: scenario.into(),
            duration: self.time,
            fell: self.fall.is_some(),
            fall: self.fall.clone(),
            distance: (self.last - start).xy().norm(),
            mean_speed,
            commanded_speed: expect.speed,
            steps: self.steps.len().saturating_sub(1),
            flight_fraction,
            step_time: [mean(&steps.times), nom_t],
            step_length: [mean(&steps.lengths), nom_l],
            flight_time: [mean(&steps.flights), nom_f],
            heading: self
                .yaw
                .map_or([0.0; 2], |[start, last, peak]| [last - start, peak]),
            peak_torque: self
                .joints
                .iter()
                .cloned()
                .zip(self.peak.iter().copied())
                .collect(),
            torque_limit: self.torque_limit.clone(),
            stepper_fallbacks: self.fallbacks,
            wbc_fallbacks: self.wbc_fallbacks,
            wbc_first_fallback: self.wbc_first_fallback.clone(),
            torque_bound_ticks: self.torque_bound_ticks,
            clamped_ticks: self.clamped_ticks,
            // A mode whose stance ticks were all reaching for the ground has nothing measured.
            constraint: self
                .constraint
                .iter()
                .filter(|(_, c)| !c.angle.is_empty())
                .map(|(mode, c)| c.stats(*mode))
                .collect(),
            controller_tick_median_us: controller[0],
            controller_tick_p99_us: controller[1],
            stepper_tick_median_us: stepper[0],
            stepper_tick_p99_us: stepper[1],
            sim_tick_median_us: percentile(&mut self.sim_us, 0.5),
            engine,
            real_time_factor: if wall > 0.0 {
                self.time / wall
            } else {
                f64::INFINITY
            },
            foothold_landings: self.footholds.as_ref().map(|_| self.landings),
            first_off_foothold: self.first_off.clone(),
            failures,
        }
    }

    /// The mean CoM velocity from `from` on: over whole gait cycles (touchdown to touchdown of
    /// the same foot) where the window holds two or more, so that the lateral sway cancels,
    /// which it does not between two arbitrary instants (a 3 cm sway over 2 s reads as
    /// 0.03 m/s); else between the window's ends.
    fn mean_speed(&self, from: f64) -> [f64; 2] {
        // The first entry is the start from rest, not a touchdown.
        let touchdowns = self.steps.iter().skip(1).map(|s| (s.start, s.com));
        let track = self.track.iter().map(|(t, p, _)| (*t, *p));
        window_speed(touchdowns, track, from)
    }

    /// The steps that started and ended from `from` on; the first step of a run is excluded.
    fn window_steps(&self, from: f64) -> WindowSteps {
        let done: Vec<(usize, &StepStat)> = self
            .steps
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, s)| s.end.is_some() && s.start >= from)
            .collect();
        WindowSteps {
            index: done.iter().map(|(i, s)| (*i, s.nominal.flight())).collect(),
            times: done
                .iter()
                .map(|(_, s)| s.end.unwrap_or(s.start) - s.start)
                .collect(),
            flights: done.iter().map(|(_, s)| s.flight).collect(),
            lengths: done
                .iter()
                .filter_map(|(i, s)| self.steps.get(i + 1).map(|n| n.foot.x - s.foot.x))
                .collect(),
            nominal: done.last().map(|(_, s)| s.nominal),
        }
    }

    /// The expectations that did not hold, in words.
    fn failures(&self, expect: &Expectations, speed: [f64; 2], steps: &WindowSteps) -> Vec<String> {
        let mut failures = Vec::new();
        if let (true, Some(f)) = (expect.no_fall, &self.fall) {
            failures.push(format!("the robot fell: {f}"));
        }
        if let Some(v) = expect.speed {
            let cmd = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let tol = (expect.speed_tolerance * cmd).max(0.03);
            let err = ((speed[0] - v[0]).powi(2) + (speed[1] - v[1]).powi(2)).sqrt();
            if err > tol {
                failures.push(format!("mean speed [{:+.3}, {:+.3}] m/s over the last {} s is {err:.3} m/s from the expected [{:+.3}, {:+.3}] (tolerance {tol:.3})", speed[0], speed[1], expect.window, v[0], v[1]));
            }
        }
        if expect.flight_every_step {
            if steps.index.is_empty() {
                failures.push("no complete step in the window to check for flight".into());
            }
            for (&(i, nominal), tf) in steps.index.iter().zip(&steps.flights) {
                if let Some(min) = expect.flight_min {
                    if *tf < min {
                        failures.push(format!(
                            "step {i} flew {tf:.3} s, less than {min:.3} s (nominal {nominal:.3} s)"
                        ));
                    }
                } else if (tf - nominal).abs() > expect.flight_tolerance * nominal {
                    failures.push(format!(
                        "step {i} flew {tf:.3} s, nominal {nominal:.3} s (tolerance {:.0} %)",
                        100.0 * expect.flight_tolerance
                    ));
                }
            }
        }
        if let (true, Some(_), [on, all]) = (expect.on_footholds, &self.footholds, self.landings)
            && on < all
        {
            failures.push(format!(
                "{} of {all} touchdowns missed every foothold (first: {})",
                all - on,
                self.first_off.as_deref().unwrap_or("?")
            ));
        }
        if let (Some(_), None) = (expect.nominal_tolerance, steps.nominal) {
            failures.push("no complete step in the window to compare with the nominal gait".into());
        }
        if let (Some(tol), Some(n)) = (expect.nominal_tolerance, steps.nominal) {
            let (t, l) = (mean(&steps.times), mean(&steps.lengths));
            let (nom_t, nom_l) = (n.step_time, n.step.x);
            if (t - nom_t).abs() > tol * nom_t || t.is_nan() {
                failures.push(format!(
                    "mean step time {t:.3} s is not within {:.0} % of the nominal {nom_t:.3} s",
                    100.0 * tol
                ));
            }
            if (l - nom_l).abs() > tol * nom_l.abs() + 0.01 || l.is_nan() {
                failures.push(format!("mean step length {l:+.3} m is not within {:.0} % (+1 cm) of the nominal {nom_l:+.3} m", 100.0 * tol));
            }
        }
        failures
    }
}
