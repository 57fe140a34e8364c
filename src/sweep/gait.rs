//! The gait map: for every (ω, Ts, vx, vy) of a grid, the nominal gait, whether the stepper
//! accepts it (and if not, which bound refuses it), and a closed-loop run on the robot.
//!
//! The run starts in LIPM walking in place at the cell's CoM height (ω = √(g/z0)), switches to
//! the cell's gait at `switch_at` (1 s) and runs `run_for` (4 s) more at the cell's torque limit.
//! Its outcome: `falls`, `runs` (a flight in the steps of the last 2 s, from the simulator's
//! contacts) or `walks`; with the speed error over the last 2 s, the flight, the peak torque
//! against the limit and the virtual constraint as realised.

use super::Range;
use crate::gait::{Foot, Gait, GaitParams, Preset};
use crate::headless::{NoSink, run_scenario};
use crate::scenario::{Scenario, ScenarioFile, Summary};
use crate::stepper::{StepperConfig, check_nominal};
use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

/// A gait-map sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSweepSpec {
    /// ω [rad/s].
    pub omega: Range,
    /// Ts [s].
    pub stance_time: Range,
    /// vx [m/s].
    pub vx: Range,
    /// vy [m/s].
    pub vy: Range,
    /// z0 [m].
    pub com_height: f64,
    /// l_p [m] (default: Bolt's, as the LIPM walking preset has it).
    #[serde(default = "pelvis_width")]
    pub pelvis_width: f64,
    /// The mode asked for (sneaking must be); `None` lets ω decide (default).
    #[serde(default)]
    pub mode: Option<crate::gait::Mode>,
    /// The stepper's weights and bounds, which judge and run every cell (default: Bolt's).
    #[serde(default)]
    pub stepper: StepperConfig,
    /// The torque limit of every joint [N·m].
    pub torque_limit: f64,
    /// How the robot's limits judge the cells (default: enforced, as the runner does).
    #[serde(default)]
    pub capability: crate::robot::CapabilityConfig,
    /// When the run switches from LIPM walking to the cell's gait [s] (default:
    /// [`SWITCH_AT`]).
    pub switch_at: f64,
    /// How long it runs the cell's gait [s] (default: [`RUN_FOR`]).
    pub run_for: f64,
    /// Without a closed-loop run: only the nominal gait and the stepper's verdict.
    pub nominal_only: bool,
    /// The physics engine of the closed-loop runs (default: rapier).
    #[serde(default)]
    pub engine: crate::sim::Engine,
}

fn pelvis_width() -> f64 {
    Preset::LipmWalking.gait().pelvis_width
}

/// When a cell's run switches from LIPM walking to its gait, by default [s].
pub const SWITCH_AT: f64 = 1.0;
/// How long a cell runs its gait, by default [s].
pub const RUN_FOR: f64 = 4.0;

/// The CSV's columns, as JSON pointers into a cell.
pub(crate) const CSV_COLUMNS: &[&str] = &[
    "index",
    "omega",
    "stance_time",
    "vx",
    "vy",
    "outcome",
    "refused",
    "robot",
    "robot_limit",
    "nominal.mode",
    "nominal.ballistic_time",
    "nominal.step_length",
    "nominal.step_width",
    "run.speed_error",
    "run.flight_time",
    "run.peak_torque",
    "run.torque_limit",
    "run.constraint_angle_p95_deg",
    "run.constraint_magnitude_p95",
    "wall_s",
];

/// The axes of the map, in index order (the last varies fastest).
pub(crate) const AXES: [&str; 4] = ["omega", "stance_time", "vx", "vy"];

impl GaitSweepSpec {
    /// Refuses what cannot run.
    pub fn validate(&self) -> anyhow::Result<()> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.com_height) || !positive(self.torque_limit) {
            bail!("--com-height and --torque-limit must be positive");
        }
        if !positive(self.switch_at) || !positive(self.run_for) {
            bail!("the switch time and the run length must be positive");
        }
        if !positive(self.pelvis_width) {
            bail!("the pelvis width must be positive");
        }
        self.stepper.validate()?;
        if self.cell_count() > super::MAX_CELLS {
            bail!("more than {} cells", super::MAX_CELLS);
        }
        Ok(())
    }

    fn ranges(&self) -> [&Range; 4] {
        [&self.omega, &self.stance_time, &self.vx, &self.vy]
    }

    /// The product of the ranges' counts.
    pub fn cell_count(&self) -> usize {
        self.ranges()
            .iter()
            .try_fold(1usize, |n, r| n.checked_mul(r.count))
            .unwrap_or(usize::MAX)
    }

    /// Cell `index`'s (ω, Ts, vx, vy).
    pub fn values(&self, index: usize) -> [f64; 4] {
        let mut rest = index;
        let mut out = [0.0; 4];
        for (k, r) in self.ranges().iter().enumerate().rev() {
            out[k] = r.values()[rest % r.count];
            rest /= r.count;
        }
        out
    }

    /// The robot's capability at the sweep's torque limit, shared by every cell.
    pub fn prepare(&self) -> anyhow::Result<Prepared> {
        Ok(Prepared {
            spec: self.clone(),
            capability: crate::runner::bolt_capability(Some(self.torque_limit), self.capability)
                .context("the robot for the capability model")?,
        })
    }
}

/// What every cell of a gait sweep shares.
pub struct Prepared {
    spec: GaitSweepSpec,
    capability: crate::robot::Capability,
}

/// The nominal gait of a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalSummary {
    /// Its mode.
    pub mode: String,
    /// T_f (17) [s]: the ballistic phase, a flight in running (sneaking keeps a foot down);
    /// `flight_time` in the files of earlier versions.
    #[serde(alias = "flight_time")]
    pub ballistic_time: f64,
    /// Step length [m] (right stance).
    pub step_length: f64,
    /// Step width [m] (right stance).
    pub step_width: f64,
}

/// The closed-loop run of a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Whether it fell.
    pub fell: bool,
    /// |mean speed − command| over the last 2 s [m/s].
    #[serde(deserialize_with = "super::f64_or_nan")]
    pub speed_error: f64,
    /// Mean flight per step from the contacts, last 2 s [s].
    #[serde(deserialize_with = "super::f64_or_nan")]
    pub flight_time: f64,
    /// The largest |τ| of any joint [N·m].
    #[serde(deserialize_with = "super::f64_or_nan")]
    pub peak_torque: f64,
    /// The limit [N·m].
    #[serde(deserialize_with = "super::f64_or_nan")]
    pub torque_limit: f64,
    /// The worst mode's p95 angle of the realised stance force [°].
    pub constraint_angle_p95_deg: Option<f64>,
    /// The worst mode's p95 relative magnitude error.
    pub constraint_magnitude_p95: Option<f64>,
    /// The whole summary, as the cell's file holds it (not read back: it is `None` in a cell
    /// read from a file).
    #[serde(skip_deserializing)]
    pub summary: Option<Summary>,
}

/// What became of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The gait or the stepper refused the parameters.
    Refused,
    /// Accepted, not run (`--nominal-only`).
    Nominal,
    /// The robot fell.
    Falls,
    /// It walked: no flight in the steps of the last 2 s.
    Walks,
    /// It ran: flights in the steps of the last 2 s, from the simulator's contacts.
    Runs,
}

impl Outcome {
    /// Every outcome, in the order of a map's legend.
    pub const ALL: [Outcome; 5] = [
        Outcome::Walks,
        Outcome::Runs,
        Outcome::Falls,
        Outcome::Refused,
        Outcome::Nominal,
    ];

    /// Its name, as the cells' files write it.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Refused => "refused",
            Outcome::Nominal => "nominal",
            Outcome::Falls => "falls",
            Outcome::Walks => "walks",
            Outcome::Runs => "runs",
        }
    }

    /// Its colour in the maps, the pictures' and the viewer's explorer, 8-bit sRGB.
    pub(crate) fn color(self) -> [u8; 3] {
        match self {
            Outcome::Walks => [90, 170, 90],
            Outcome::Runs => [70, 120, 210],
            Outcome::Falls => [215, 70, 60],
            Outcome::Nominal => [200, 200, 120],
            Outcome::Refused => [185, 185, 185],
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One cell of the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitCell {
    /// ω [rad/s].
    pub omega: f64,
    /// Ts [s].
    pub stance_time: f64,
    /// vx [m/s].
    pub vx: f64,
    /// vy [m/s].
    pub vy: f64,
    /// What became of it.
    pub outcome: Outcome,
    /// Why it was refused, in words.
    pub refused: Option<String>,
    /// The nominal gait, when the parameters make one.
    pub nominal: Option<NominalSummary>,
    /// The robot's limit that the gait (or the switch to it from LIPM walking) exceeds, by the
    /// capability model, for a gait the paper's bounds accept; `None` when it exceeds none (or
    /// was not judged). Such a cell is refused.
    #[serde(default)]
    pub robot: Option<String>,
    /// The kind of that limit.
    #[serde(default)]
    pub robot_limit: Option<crate::robot::LimitKind>,
    /// The closed-loop run, when the stepper accepts the gait.
    pub run: Option<RunSummary>,
}

/// The colour of a cell refused for the robot's limits, apart from the paper's bounds' grey.
pub(crate) const BEYOND_ROBOT_COLOR: [u8; 3] = [165, 125, 195];

impl GaitCell {
    /// Its colour in the maps and the explorer: its outcome's, or [`BEYOND_ROBOT_COLOR`] when
    /// the robot's limits refused it.
    pub(crate) fn color(&self) -> [u8; 3] {
        match (&self.outcome, &self.robot) {
            (Outcome::Refused, Some(_)) => BEYOND_ROBOT_COLOR,
            (o, _) => o.color(),
        }
    }

    /// Whether the robot's limits, not the paper's bounds, refused it.
    pub fn beyond_robot(&self) -> bool {
        self.outcome == Outcome::Refused && self.robot.is_some()
    }

    /// Its value on axis `a` of [`AXES`].
    pub fn axis(&self, a: usize) -> f64 {
        [self.omega, self.stance_time, self.vx, self.vy][a]
    }
}

impl Prepared {
    /// The gait of cell `index`.
    fn params(&self, index: usize) -> GaitParams {
        let [omega, stance_time, vx, vy] = self.spec.values(index);
        GaitParams {
            omega,
            stance_time,
            vx,
            vy,
            com_height: self.spec.com_height,
            pelvis_width: self.spec.pelvis_width,
            mode: self.spec.mode,
            ..Preset::LipmWalking.gait()
        }
    }

    /// The closed-loop scenario of a cell.
    fn scenario(&self, params: &GaitParams) -> anyhow::Result<Scenario> {
        let mut file = ScenarioFile::switching_to(
            params,
            self.spec.switch_at,
            self.spec.switch_at + self.spec.run_for,
            format!(
                "gait map cell: ω {:.3}, Ts {:.3}, v [{:+.2}, {:+.2}]",
                params.omega, params.stance_time, params.vx, params.vy
            ),
        )
        .context("no preset has this gravity")?;
        file.sim.torque_limit = Some(self.spec.torque_limit);
        file.sim.engine = self.spec.engine;
        file.stepper = self.spec.stepper;
        let text = toml::to_string(&file)?;
        Ok(Scenario::parse(&text, "gait map cell")?)
    }

    /// Cell `index`.
    pub(crate) fn run_cell(&self, index: usize) -> anyhow::Result<GaitCell> {
        let params = self.params(index);
        let mut cell = GaitCell {
            omega: params.omega,
            stance_time: params.stance_time,
            vx: params.vx,
            vy: params.vy,
            outcome: Outcome::Refused,
            refused: None,
            nominal: None,
            robot: None,
            robot_limit: None,
            run: None,
        };
        let gait = match Gait::try_from(params) {
            Ok(g) => g,
            Err(e) => {
                cell.refused = Some(format!("gait: {e}"));
                return Ok(cell);
            }
        };
        let n = gait.nominal(Foot::Right);
        cell.nominal = Some(NominalSummary {
            mode: n.mode.name().into(),
            ballistic_time: n.ballistic_time,
            step_length: n.step.x,
            step_width: n.step.y,
        });
        if let Err(e) = check_nominal(&gait, &self.spec.stepper) {
            cell.refused = Some(format!("stepper: {e}"));
            return Ok(cell);
        }
        // As the runner judges it: the gait, and the switch from the LIPM walking it starts in.
        let scenario = self.scenario(&params)?;
        let start = Gait::try_from(scenario.runner_config().controller.gait)?;
        // As the stepper: a cell that is the gait it starts in is not a change to judge.
        if params != *start.params()
            && let Err(e) = self.capability.judge_change(&start, &gait)
        {
            cell.robot = Some(e.to_string());
            cell.robot_limit = Some(e.kind());
            if self.spec.capability.enforce {
                cell.refused = Some(format!("robot: {e}"));
                return Ok(cell);
            }
        }
        if self.spec.nominal_only {
            cell.outcome = Outcome::Nominal;
            return Ok(cell);
        }
        let summary = run_scenario(&scenario, None, &mut NoSink, false)?;
        let speed_error =
            (summary.mean_speed[0] - params.vx).hypot(summary.mean_speed[1] - params.vy);
        let worst = |f: fn(&crate::scenario::ConstraintStats) -> f64| {
            summary.constraint.iter().map(f).reduce(f64::max)
        };
        cell.outcome = if summary.fell {
            Outcome::Falls
        } else if summary.flight_time[0] > 0.02 {
            Outcome::Runs
        } else {
            Outcome::Walks
        };
        cell.run = Some(RunSummary {
            fell: summary.fell,
            speed_error,
            flight_time: summary.flight_time[0],
            peak_torque: summary.peak_torque.iter().map(|p| p.1).fold(0.0, f64::max),
            torque_limit: self.spec.torque_limit,
            constraint_angle_p95_deg: worst(|c| c.angle_p95_deg),
            constraint_magnitude_p95: worst(|c| c.magnitude_p95),
            summary: Some(summary),
        });
        Ok(cell)
    }
}
