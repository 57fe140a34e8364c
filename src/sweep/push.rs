//! The push-recovery envelope: per direction and phase of the step, the largest impulse on the
//! base that the robot (or the template model) recovers from.
//!
//! - The scenario's gait, settings and gait changes run as written; its own pushes and balls
//!   are left out.
//! - A first run without a push finds the step to push: the first touchdown at or after
//!   `after` [s] (default: 2 s after the scenario's last gait change, or 2 s), the next take-off
//!   and the next touchdown, all from the stepper's own events. Phase k of N is the instant
//!   k/N of the way from that touchdown to the next; `part` says whether it falls in the
//!   stance or the ballistic phase after the take-off.
//! - Direction j of M is the angle 360°·j/M in the horizontal plane from the robot's heading
//!   (0° forward, 90° to the left), the heading being the base's yaw at the start, which the
//!   controller keeps (the yaw at any instant swings by ±10° with the gait).
//! - **Recovered** means no fall within `window` (3 s) of the push (on the template model, which
//!   cannot fall: no tick on which the stepper's QP fell back), and at the end of it
//!   either the DCM offset at a touchdown of the last second within 1 cm of nominal (ξ − r_vrp
//!   against the nominal b, horizontal) or the mean speed over the last second within the
//!   scenario's tolerance of the command (a fraction `speed_tolerance`, at least 0.03 m/s).
//! - The impulses are the multiples of `resolution` up to `max_impulse`. The search bisects
//!   between 0 (which must be recovered: the sweep refuses a scenario that is not) and the
//!   largest, to a boundary: an impulse recovered next to one that is not. `max_impulse` is that
//!   boundary; larger impulses between it and the range's end are not all tried, so a recovery
//!   beyond a failure can be missed. Then every smaller multiple is run: a **hole** is one that
//!   is not recovered below the boundary.
//! - Each result is given as the impulse [N·s] and as the Δv = J/m of the CoM [m/s], m being
//!   Bolt's mass. On the template model, a push is that Δv added to the CoM velocity.

use crate::centroidal::CentroidalState;
use crate::gait::NominalStep;
use crate::headless::{TickSink, run_scenario};
use crate::robot::RobotDescription;
use crate::runner::{Runner, TickRecord};
use crate::scenario::{EventSchedule, EventSpec, Scenario, SpeedWindow};
use crate::stepper::StepEvent;
use crate::template::{TemplateConfig, TemplateSim};
use anyhow::{Context, bail};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which closed loop is pushed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Bolt in rapier3d with the whole-body controller.
    Robot,
    /// The point-mass closed loop of the stepper (`template`).
    Template,
}

/// A push sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushSpec {
    /// The scenario's name (a built-in or a file path), for people.
    pub scenario: String,
    /// The scenario's TOML, so that every shard runs the same one wherever it runs.
    pub scenario_toml: String,
    /// Which model is pushed.
    pub model: Model,
    /// Directions in the horizontal plane, ≥ 1.
    pub directions: usize,
    /// Phases of each pushed step, ≥ 1.
    pub phases: usize,
    /// Consecutive steps pushed, each at every phase, ≥ 1 (default: 1): 2 pushes both stance
    /// feet, whose envelopes differ where the gait or the robot's state is not a mirror image.
    #[serde(default = "one_step")]
    pub steps: usize,
    /// The largest impulse tried [N·s].
    pub max_impulse: f64,
    /// The step between the impulses tried [N·s].
    pub resolution: f64,
    /// The pushed step begins at the first touchdown from this time on [s] (default: 2 s after
    /// the scenario's last gait change).
    pub after: Option<f64>,
    /// How long after the push the robot must keep going [s] (default: [`WINDOW`]).
    pub window: f64,
}

fn one_step() -> usize {
    1
}

/// The most consecutive steps a sweep pushes.
pub const MAX_STEPS: usize = 4;

/// How long after a push the robot must keep going, by default [s].
pub const WINDOW: f64 = 3.0;

/// The CSV's columns, as JSON pointers into a cell.
pub(crate) const CSV_COLUMNS: &[&str] = &[
    "index",
    "direction_deg",
    "phase",
    "part",
    "push_time",
    "max_impulse",
    "max_dv",
    "beyond_range",
    "holes",
    "trials_run",
    "wall_s",
];

impl PushSpec {
    /// Refuses what cannot run.
    pub fn validate(&self) -> anyhow::Result<()> {
        if self.directions == 0 {
            bail!("--directions must be at least 1");
        }
        if self.phases == 0 {
            bail!("--phases must be at least 1");
        }
        if !(1..=MAX_STEPS).contains(&self.steps) {
            bail!("--steps must be 1 to {MAX_STEPS}, not {}", self.steps);
        }
        if self.cell_count() > super::MAX_CELLS {
            bail!(
                "{} directions × {} phases × {} steps: at most {} cells",
                self.directions,
                self.phases,
                self.steps,
                super::MAX_CELLS
            );
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.max_impulse) || !positive(self.resolution) {
            bail!(
                "--max-impulse ({}) and --resolution ({}) must be positive impulses [N·s]",
                self.max_impulse,
                self.resolution
            );
        }
        if self.resolution > self.max_impulse {
            bail!(
                "--resolution {} is larger than --max-impulse {}",
                self.resolution,
                self.max_impulse
            );
        }
        if self.max_impulse / self.resolution > 1000.0 {
            bail!("more than 1000 impulses per cell: raise --resolution");
        }
        if self.after.is_some_and(|a| !(a.is_finite() && a >= 0.0)) {
            bail!("--after must be a non-negative time [s]");
        }
        if !positive(self.window) {
            bail!("the recovery window must be positive");
        }
        let scenario = Scenario::parse(&self.scenario_toml, &self.scenario)?;
        if self.model == Model::Template
            && scenario
                .file
                .events
                .iter()
                .any(|e| matches!(e, EventSpec::SetStepper { .. }))
        {
            bail!(
                "`{}` changes the stepper's settings, which the template model cannot: push the robot",
                self.scenario
            );
        }
        Ok(())
    }

    /// Directions × phases × steps.
    pub fn cell_count(&self) -> usize {
        self.directions.saturating_mul(self.phase_count())
    }

    /// The phases of all pushed steps: per direction, cell k pushes step k / phases at its
    /// phase k % phases.
    pub fn phase_count(&self) -> usize {
        self.phases.saturating_mul(self.steps)
    }

    /// The scenario without its pushes and balls, the first run, and the checks that make the
    /// search meaningful.
    pub fn prepare(&self) -> anyhow::Result<Prepared> {
        let mut scenario = Scenario::parse(&self.scenario_toml, &self.scenario)?;
        scenario
            .file
            .events
            .retain(|e| !matches!(e, EventSpec::Push { .. } | EventSpec::Ball { .. }));
        let last_change = scenario
            .file
            .events
            .iter()
            .filter(|e| matches!(e, EventSpec::SetGait { .. }))
            .map(EventSpec::time)
            .fold(0.0, f64::max);
        let after = self.after.unwrap_or(last_change + 2.0);
        let expect = scenario.file.expect;
        let mut prepared = Prepared {
            spec: self.clone(),
            scenario,
            mass: RobotDescription::bolt().model.total_mass(),
            steps: Vec::new(),
            heading: 0.0,
            speed_tolerance: expect.speed_tolerance,
        };
        let (steps, heading) = prepared.first_run(after)?;
        prepared.steps = steps;
        prepared.heading = heading;
        for k in 0..self.phase_count() {
            let (time, _, _) = prepared.phase(k);
            let baseline = prepared.trial(time, Vector3::zeros())?;
            if !baseline.recovered {
                bail!(
                    "`{}` does not meet the recovery criterion without a push at {time:.3} s ({}): the envelope would mean nothing",
                    self.scenario,
                    baseline.why
                );
            }
        }
        Ok(prepared)
    }
}

/// A pushed step, from the first run's stepper events [s].
#[derive(Debug, Clone, Copy, Default)]
struct StepTimes {
    touchdown: f64,
    takeoff: Option<f64>,
    next_touchdown: f64,
}

/// What every cell of a push sweep shares.
pub struct Prepared {
    spec: PushSpec,
    scenario: Scenario,
    mass: f64,
    /// The pushed steps, in order.
    steps: Vec<StepTimes>,
    heading: f64,
    speed_tolerance: f64,
}

/// One impulse tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The impulse [N·s].
    pub impulse: f64,
    /// Whether it was recovered.
    pub recovered: bool,
    /// Why, in words.
    pub why: String,
}

/// The part of the step a push falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// The stance phase.
    Stance,
    /// After the take-off: the ballistic phase (running's flight, sneaking's unloaded foot);
    /// `flight` in the files of earlier versions.
    #[serde(alias = "flight")]
    Ballistic,
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Part::Stance => "stance",
            Part::Ballistic => "ballistic",
        })
    }
}

/// One cell: a direction and a phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PushCell {
    /// The direction from the heading [°], counter-clockwise.
    pub direction_deg: f64,
    /// The fraction of the step from its touchdown, plus the step's index among the pushed
    /// steps (so 1.25 is a quarter into the second).
    pub phase: f64,
    /// The part of the step the push fell in.
    pub part: Part,
    /// When the push happened [s].
    pub push_time: f64,
    /// The bisection's boundary: the largest impulse recovered next to one that is not [N·s].
    pub max_impulse: f64,
    /// The same as the CoM's change of velocity [m/s].
    pub max_dv: f64,
    /// The largest impulse tried was recovered: the envelope is beyond the range.
    pub beyond_range: bool,
    /// Smaller impulses that were not recovered [N·s].
    pub holes: Vec<f64>,
    /// How many runs the cell took.
    pub trials_run: usize,
    /// Every impulse tried, in increasing order.
    pub trials: Vec<TrialRecord>,
}

/// The `i`-th impulse of the ladder [N·s], rounded to 1e-9 so that 3 × 0.3 prints as 0.9.
fn impulse(i: usize, resolution: f64) -> f64 {
    (i as f64 * resolution * 1e9).round() / 1e9
}

/// What a trial measures, from either model's ticks.
struct Probe {
    push_time: f64,
    end: f64,
    speed: SpeedWindow,
    /// Touchdowns of the last second: the horizontal DCM offset error [m].
    offset_errors: Vec<f64>,
    command: [f64; 2],
    diverged: bool,
    /// Ticks after the push on which the stepper's QP was not used, and the first reason.
    fallbacks: usize,
    first_fallback: Option<String>,
}

impl Probe {
    fn new(push_time: f64, end: f64) -> Self {
        Self {
            push_time,
            end,
            speed: SpeedWindow::new(1.0),
            offset_errors: Vec::new(),
            command: [0.0; 2],
            diverged: false,
            fallbacks: 0,
            first_fallback: None,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        time: f64,
        com: &CentroidalState,
        event: Option<StepEvent>,
        nominal: &NominalStep,
        stance: &Vector3<f64>,
        command: [f64; 2],
        fallback: Option<&crate::stepper::Fallback>,
    ) {
        if let Some(f) = fallback
            && time >= self.push_time
        {
            self.fallbacks += 1;
            self.first_fallback
                .get_or_insert_with(|| format!("{} ({:?} plan)", f.reason, f.plan));
        }
        let touchdown = event == Some(StepEvent::Touchdown);
        self.speed.add_sample(time, com.com, touchdown);
        if time >= self.push_time {
            self.command = command;
        }
        if touchdown && time >= self.end - 1.0 {
            self.offset_errors
                .push(nominal.dcm_offset_error(com, stance));
        }
        let dcm = com.dcm(nominal.omega);
        if !dcm.iter().all(|v| v.is_finite()) || (dcm - stance).xy().norm() > 1.0 {
            self.diverged = true;
        }
    }

    /// The outcome; with `strict`, a tick on which the stepper's QP fell back fails it (the
    /// template model's criterion, which cannot fall).
    fn verdict(&self, fell: Option<String>, tolerance: f64, strict: bool) -> Trial {
        let qp = match &self.first_fallback {
            Some(why) => format!(
                "; the QP fell back on {} ticks, first: {why}",
                self.fallbacks
            ),
            None => String::new(),
        };
        if let Some(f) = fell {
            return Trial::no(format!("fell: {f}{qp}"));
        }
        if self.diverged {
            return Trial::no(format!("the DCM left the stance foot by more than 1 m{qp}"));
        }
        if strict && self.fallbacks > 0 {
            return Trial::no(format!("not solved{qp}"));
        }
        if let Some(e) = self.offset_errors.iter().copied().reduce(f64::min)
            && e < 0.01
        {
            return Trial::yes(format!("DCM offset back within {:.1} mm{qp}", 1e3 * e));
        }
        let Some(v) = self.speed.speed() else {
            return Trial::no("the run ended before a whole second after the push".into());
        };
        let c = self.command;
        let tol = (tolerance * c[0].hypot(c[1])).max(0.03);
        let err = (v[0] - c[0]).hypot(v[1] - c[1]);
        if err <= tol {
            Trial::yes(format!("speed back within {err:.3} m/s{qp}"))
        } else {
            Trial::no(
                format!(
                    "speed {err:.3} m/s off the command (tolerance {tol:.3}), DCM offset {}",
                    self.offset_errors.iter().copied().reduce(f64::min).map_or(
                        "never at a touchdown".into(),
                        |e| format!("{:.1} mm off", 1e3 * e)
                    )
                ) + &qp,
            )
        }
    }
}

impl TickSink for Probe {
    fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        let s = &f.stepper;
        self.add(
            f.time,
            &f.com,
            s.event,
            &s.nominal,
            &s.stance_position,
            [f.command.vx, f.command.vy],
            s.fallback.as_ref(),
        );
        Ok(())
    }
}

/// A trial's outcome.
struct Trial {
    recovered: bool,
    why: String,
}

impl Trial {
    fn yes(why: String) -> Self {
        Self {
            recovered: true,
            why,
        }
    }
    fn no(why: String) -> Self {
        Self {
            recovered: false,
            why,
        }
    }
}

/// The stepper events and the base yaw of a run without pushes.
#[derive(Default)]
struct Events {
    events: Vec<(f64, StepEvent)>,
    /// The base's yaw at the start: the heading the controller keeps.
    heading: Option<f64>,
}

impl TickSink for Events {
    fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        self.heading.get_or_insert_with(|| f.state.heading());
        if let Some(e) = f.stepper.event {
            self.events.push((f.time, e));
        }
        Ok(())
    }
}

impl Prepared {
    /// The step to push, and the heading: the base's yaw at the start, which the controller
    /// keeps (the yaw at an instant swings with the gait).
    fn first_run(&self, after: f64) -> anyhow::Result<(Vec<StepTimes>, f64)> {
        let mut events = Events::default();
        match self.spec.model {
            Model::Robot => {
                let mut first = self.scenario.clone();
                first.file.duration = after + 2.0;
                let summary = run_scenario(&first, None, &mut events, false)?;
                if let Some(f) = summary.fall {
                    bail!("`{}` falls without a push ({f})", self.spec.scenario);
                }
            }
            Model::Template => {
                let mut sim = self.template()?;
                let mut schedule = EventSchedule::new(&self.scenario);
                while sim.time() < after + 2.0 {
                    self.template_events(&mut sim, &mut schedule)?;
                    let tick = sim.tick();
                    if let Some(e) = tick.output.event {
                        events.events.push((tick.time, e));
                    }
                }
            }
        }
        let touchdowns: Vec<&(f64, StepEvent)> = events
            .events
            .iter()
            .filter(|(t, e)| *e == StepEvent::Touchdown && *t >= after)
            .collect();
        let wanted = self.spec.steps;
        if touchdowns.len() <= wanted {
            bail!(
                "`{}` takes fewer than {} steps between {after:.2} s and {:.2} s",
                self.spec.scenario,
                wanted + 1,
                after + 2.0
            );
        }
        let steps = touchdowns
            .windows(2)
            .take(wanted)
            .map(|w| {
                let (first, next) = (w[0].0, w[1].0);
                StepTimes {
                    touchdown: first,
                    takeoff: events
                        .events
                        .iter()
                        .find(|(t, e)| *e == StepEvent::TakeOff && *t > first && *t < next)
                        .map(|(t, _)| *t),
                    next_touchdown: next,
                }
            })
            .collect();
        Ok((steps, events.heading.unwrap_or(0.0)))
    }

    /// Phase `k` of [`PushSpec::phase_count`]: its time, its part of the step, and its place
    /// in the pushed steps (the step's index plus its fraction of that step).
    fn phase(&self, k: usize) -> (f64, Part, f64) {
        let phases = self.spec.phases;
        let s = self.steps[k / phases];
        let p = (k % phases) as f64 / phases as f64;
        let dt = self.scenario.file.sim.dt;
        // On a control tick, so that the push falls where the first run's events say.
        let time = ((s.touchdown + p * (s.next_touchdown - s.touchdown)) / dt).round() * dt;
        let part = match s.takeoff {
            Some(t) if time >= t => Part::Ballistic,
            _ => Part::Stance,
        };
        (time, part, (k / phases) as f64 + p)
    }

    fn template(&self) -> anyhow::Result<TemplateSim> {
        let c = self.scenario.runner_config().controller;
        TemplateSim::new(TemplateConfig::default(), c.stepper, c.gait)
            .context("the template model refuses the scenario's gait")
    }

    /// Applies the scenario's due gait changes to the template model (it has no torques, and
    /// a scenario that changes the stepper's settings is refused for it).
    fn template_events(
        &self,
        sim: &mut TemplateSim,
        schedule: &mut EventSchedule,
    ) -> anyhow::Result<()> {
        let dt = self.scenario.file.sim.dt;
        while let Some(e) = schedule.next_due(sim.time(), dt) {
            if let EventSpec::SetGait { gait, .. } = e {
                sim.set_gait(gait.params_in(&self.scenario.file.sim))
                    .context("the template model refuses a gait change")?;
            }
        }
        Ok(())
    }

    /// One run with `impulse` [N·s] on the base at `time`.
    fn trial(&self, time: f64, impulse: Vector3<f64>) -> anyhow::Result<Trial> {
        let end = time + self.spec.window;
        let mut probe = Probe::new(time, end);
        match self.spec.model {
            Model::Robot => {
                let mut run = self.scenario.clone();
                run.file.duration = end;
                if impulse.norm() > 0.0 {
                    run.file.events.push(EventSpec::Push {
                        time,
                        link: "base_link".into(),
                        impulse: impulse.into(),
                        offset: [0.0; 3],
                    });
                }
                let summary = run_scenario(&run, None, &mut probe, false)?;
                Ok(probe.verdict(summary.fall, self.speed_tolerance, false))
            }
            Model::Template => {
                let mut sim = self.template()?;
                let mut schedule = EventSchedule::new(&self.scenario);
                let dt = self.scenario.file.sim.dt;
                let mut pushed = false;
                while sim.time() < end - 0.5 * dt {
                    self.template_events(&mut sim, &mut schedule)?;
                    if !pushed && sim.time() >= time - 0.5 * dt {
                        sim.push(impulse / self.mass);
                        pushed = true;
                    }
                    let tick = sim.tick();
                    let o = &tick.output;
                    let st = sim.stepper();
                    let gait = st.pending_gait().unwrap_or(st.gait()).params();
                    probe.add(
                        tick.time,
                        &tick.state,
                        o.event,
                        &o.nominal,
                        &o.stance_position,
                        [gait.vx, gait.vy],
                        o.fallback.as_ref(),
                    );
                    if probe.diverged {
                        break;
                    }
                }
                Ok(probe.verdict(None, self.speed_tolerance, true))
            }
        }
    }

    /// Cell `index`: bisection for the largest recovered impulse, then the ladder below it.
    pub(crate) fn run_cell(&self, index: usize) -> anyhow::Result<PushCell> {
        let phases = self.spec.phase_count();
        let (j, k) = (index / phases, index % phases);
        let angle = std::f64::consts::TAU * j as f64 / self.spec.directions as f64;
        let (time, part, phase) = self.phase(k);
        let dir = Vector3::new(
            (self.heading + angle).cos(),
            (self.heading + angle).sin(),
            0.0,
        );
        let res = self.spec.resolution;
        let n = (self.spec.max_impulse / res + 1e-9).floor() as usize;
        let mut tried = std::collections::BTreeMap::<usize, Trial>::new();
        let mut test = |i: usize| -> anyhow::Result<bool> {
            if let Some(t) = tried.get(&i) {
                return Ok(t.recovered);
            }
            let t = self.trial(time, dir * impulse(i, res))?;
            let ok = t.recovered;
            tried.insert(i, t);
            Ok(ok)
        };
        // The baseline was recovered at every phase when the sweep was prepared.
        let (mut lo, mut hi) = (0usize, n);
        let beyond_range = test(n)?;
        if beyond_range {
            lo = n;
        } else {
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                if test(mid)? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        for i in 1..lo {
            test(i)?;
        }
        let holes = tried
            .iter()
            .filter(|(i, t)| **i < lo && !t.recovered)
            .map(|(i, _)| impulse(*i, res))
            .collect();
        let max_impulse = impulse(lo, res);
        Ok(PushCell {
            direction_deg: angle.to_degrees(),
            phase,
            part,
            push_time: time,
            max_impulse,
            max_dv: max_impulse / self.mass,
            beyond_range,
            holes,
            trials_run: tried.len(),
            trials: tried
                .into_iter()
                .map(|(i, t)| TrialRecord {
                    impulse: impulse(i, res),
                    recovered: t.recovered,
                    why: t.why,
                })
                .collect(),
        })
    }
}
