//! Scenarios: TOML files that say what to run (gait, world, pushes) and what must hold.
//!
//! ```toml
//! description = "LIPM walking forward at 0.3 m/s"
//! duration = 6.0                      # [s]
//!
//! [gait]                              # a preset plus overrides of GaitParams
//! preset = "lipm-walking"             # walking, sneaking, running (Bolt's 2.7 N·m gait), paper-running
//! vx = 0.3
//!
//! [sim]                               # SimConfig: dt, gravity, torque_limit, friction, terrain, …
//! torque_limit = 2.7                  # dt and gravity are given here only: the stepper, the
//!                                     # whole-body controller and the gait take them from [sim]
//!
//! [capability]                        # CapabilityConfig: the robot's limits in the stepper
//! enforce = true                      # false runs gaits beyond the robot anyway
//!
//! [[events]]                          # set-gait, set-stepper, set-torque-limit, push, ball
//!                                     # at a time [s]
//! kind = "push"
//! time = 3.0
//! link = "base_link"
//! impulse = [0.3, 0.0, 0.0]           # [N·s]
//!
//! [expect]                            # what must hold; see Expectations
//! speed = [0.3, 0.0]
//! ```
//!
//! Raw TOML is parsed into [`ScenarioFile`], then validated into a [`Scenario`] that carries only
//! legal values.

mod schedule;
mod summary;

pub use schedule::EventSchedule;
pub use summary::{ConstraintStats, Summary};
pub(crate) use summary::{SpeedWindow, SummaryBuilder};

use crate::controller::ControllerConfig;
use crate::gait::{Gait, GaitParams, Mode, Preset};
use crate::runner::RunnerConfig;
use crate::sim::SimConfig;
use crate::stepper::StepperConfig;
use crate::wbc::WbcConfig;
use serde::{Deserialize, Serialize};

/// The scenarios shipped in `assets/scenarios/`, built into the binary.
pub const BUILT_IN: [(&str, &str); 16] = [
    (
        "walk-in-place",
        include_str!("../../assets/scenarios/walk-in-place.toml"),
    ),
    (
        "walk-forward",
        include_str!("../../assets/scenarios/walk-forward.toml"),
    ),
    (
        "walk-sideways",
        include_str!("../../assets/scenarios/walk-sideways.toml"),
    ),
    (
        "run-in-place",
        include_str!("../../assets/scenarios/run-in-place.toml"),
    ),
    (
        "run-forward",
        include_str!("../../assets/scenarios/run-forward.toml"),
    ),
    (
        "paper-fig2-8nm",
        include_str!("../../assets/scenarios/paper-fig2-8nm.toml"),
    ),
    (
        "paper-fig2-hardware",
        include_str!("../../assets/scenarios/paper-fig2-hardware.toml"),
    ),
    (
        "speed-changes",
        include_str!("../../assets/scenarios/speed-changes.toml"),
    ),
    (
        "rough-terrain",
        include_str!("../../assets/scenarios/rough-terrain.toml"),
    ),
    (
        "run-rough",
        include_str!("../../assets/scenarios/run-rough.toml"),
    ),
    (
        "stairs-up",
        include_str!("../../assets/scenarios/stairs-up.toml"),
    ),
    (
        "stairs-down",
        include_str!("../../assets/scenarios/stairs-down.toml"),
    ),
    (
        "stepping-stones",
        include_str!("../../assets/scenarios/stepping-stones.toml"),
    ),
    (
        "stones-push",
        include_str!("../../assets/scenarios/stones-push.toml"),
    ),
    (
        "walking",
        include_str!("../../assets/scenarios/walking.toml"),
    ),
    (
        "sneaking",
        include_str!("../../assets/scenarios/sneaking.toml"),
    ),
];

/// A gait as written in a scenario: a preset and the fields that differ from it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitSpec {
    /// The preset (default: running).
    pub preset: Preset,
    /// v_x [m/s].
    pub vx: Option<f64>,
    /// v_y [m/s].
    pub vy: Option<f64>,
    /// ω [rad/s].
    pub omega: Option<f64>,
    /// Ts [s].
    pub stance_time: Option<f64>,
    /// z0 [m].
    pub com_height: Option<f64>,
    /// l_p [m].
    pub pelvis_width: Option<f64>,
    /// The mode asked for.
    pub mode: Option<Mode>,
}

impl GaitSpec {
    /// The gait parameters this spec describes.
    pub fn params(&self) -> GaitParams {
        let base = self.preset.gait();
        GaitParams {
            vx: self.vx.unwrap_or(base.vx),
            vy: self.vy.unwrap_or(base.vy),
            omega: self.omega.unwrap_or(base.omega),
            stance_time: self.stance_time.unwrap_or(base.stance_time),
            com_height: self.com_height.unwrap_or(base.com_height),
            pelvis_width: self.pelvis_width.unwrap_or(base.pelvis_width),
            gravity: base.gravity,
            mode: self.mode.or(base.mode),
        }
    }

    /// Its parameters in the world of `sim`, which gives gravity.
    pub fn params_in(&self, sim: &SimConfig) -> GaitParams {
        GaitParams {
            gravity: sim.gravity,
            ..self.params()
        }
    }

    /// The spec that gives exactly `params`, as a person would write it: the preset closest to
    /// it and the fields that differ. `None` when no preset has its mode and gravity.
    pub fn exact(params: &GaitParams) -> Option<Self> {
        let differs = |a: f64, b: f64| (a != b).then_some(a);
        let spec = |preset: Preset| {
            let base = preset.gait();
            Self {
                preset,
                vx: differs(params.vx, base.vx),
                vy: differs(params.vy, base.vy),
                omega: differs(params.omega, base.omega),
                stance_time: differs(params.stance_time, base.stance_time),
                com_height: differs(params.com_height, base.com_height),
                pelvis_width: differs(params.pelvis_width, base.pelvis_width),
                mode: (params.mode != base.mode).then_some(params.mode).flatten(),
            }
        };
        let overrides = |s: &Self| {
            [
                s.vx,
                s.vy,
                s.omega,
                s.stance_time,
                s.com_height,
                s.pelvis_width,
            ]
            .iter()
            .filter(|v| v.is_some())
            .count()
        };
        Preset::ALL
            .into_iter()
            .map(spec)
            .filter(|s| s.params() == *params)
            .min_by_key(overrides)
    }
}

/// Stepper settings at the period of `sim`, their one source.
pub(crate) fn stepper_in(stepper: &StepperConfig, sim: &SimConfig) -> StepperConfig {
    StepperConfig {
        dt: sim.dt,
        ..*stepper
    }
}

/// Something that happens during a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EventSpec {
    /// A new gait, effective at the next touchdown.
    SetGait {
        /// When [s].
        time: f64,
        /// The gait.
        gait: GaitSpec,
    },
    /// New stepper weights and bounds, from the next tick.
    SetStepper {
        /// When [s].
        time: f64,
        /// The settings.
        stepper: StepperConfig,
    },
    /// The torque limit of every joint [N·m], in the simulator and the controller.
    SetTorqueLimit {
        /// When [s].
        time: f64,
        /// The limit [N·m].
        limit: f64,
    },
    /// An impulse on a link, at its origin plus `offset` (world axes).
    Push {
        /// When [s].
        time: f64,
        /// The link's URDF name (default: base_link).
        #[serde(default = "base_link")]
        link: String,
        /// Impulse [N·s].
        impulse: [f64; 3],
        /// Offset of the point of application from the link origin [m] (default: 0).
        #[serde(default)]
        offset: [f64; 3],
    },
    /// A ball thrown at the base, arriving from `direction`'s opposite side.
    Ball {
        /// When it is thrown [s]; it starts 0.3 m from the base.
        time: f64,
        /// Direction of flight (normalised) (default: [0, -1, 0], from the left).
        #[serde(default = "from_left")]
        direction: [f64; 3],
        /// Speed [m/s] (default: 5.0).
        #[serde(default = "ball_speed")]
        speed: f64,
        /// Mass [kg] (default: 0.1, as in the paper).
        #[serde(default = "ball_mass")]
        mass: f64,
    },
}

fn base_link() -> String {
    "base_link".into()
}
fn from_left() -> [f64; 3] {
    [0.0, -1.0, 0.0]
}
fn ball_speed() -> f64 {
    5.0
}
fn ball_mass() -> f64 {
    0.1
}

impl EventSpec {
    /// Checks its values in the world of `sim` (its period and gravity); the error names the
    /// field, from its `.`.
    fn validate(&self, sim: &SimConfig) -> Result<(), String> {
        // The section is the event's kind as the file spells it.
        let section = match self {
            EventSpec::SetGait { .. } => "set-gait event",
            EventSpec::SetStepper { .. } => "set-stepper event",
            EventSpec::SetTorqueLimit { .. } => "set-torque-limit event",
            EventSpec::Push { .. } => "push event",
            EventSpec::Ball { .. } => "ball event",
        };
        let check = |name, value, range, ok| {
            crate::config::Checker::new(section)
                .check(name, value, range, ok)
                .map_err(|e| format!(": {e}"))
        };
        let t = self.time();
        check("time", t, "a non-negative number of seconds", t >= 0.0)?;
        match self {
            EventSpec::SetGait { gait, .. } => {
                Gait::try_from(gait.params_in(sim)).map_err(|err| format!(".gait: {err}"))?;
            }
            EventSpec::SetStepper { stepper, .. } => {
                stepper_in(stepper, sim)
                    .validate()
                    .map_err(|err| format!(".stepper: {err}"))?;
            }
            EventSpec::SetTorqueLimit { limit, .. } => {
                check("limit", *limit, "a positive torque [N·m]", *limit > 0.0)?;
            }
            EventSpec::Push {
                impulse, offset, ..
            } => {
                for &v in impulse {
                    check("impulse", v, "finite [N·s]", true)?;
                }
                for &v in offset {
                    check("offset", v, "finite [m]", true)?;
                }
            }
            EventSpec::Ball {
                direction,
                speed,
                mass,
                ..
            } => {
                let n = nalgebra::Vector3::from(*direction).norm();
                check("direction", n, "a non-zero vector (its length)", n > 1e-9)?;
                check("speed", *speed, "positive [m/s]", *speed > 0.0)?;
                check("mass", *mass, "positive [kg]", *mass > 0.0)?;
            }
        }
        Ok(())
    }

    /// When the event happens [s].
    pub fn time(&self) -> f64 {
        match self {
            EventSpec::SetGait { time, .. }
            | EventSpec::SetStepper { time, .. }
            | EventSpec::SetTorqueLimit { time, .. }
            | EventSpec::Push { time, .. }
            | EventSpec::Ball { time, .. } => *time,
        }
    }
}

/// What must hold at the end of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Expectations {
    /// The robot must not fall (default: true).
    pub no_fall: bool,
    /// Mean CoM velocity over the last `window` seconds must match this [m/s] (default: none).
    pub speed: Option<[f64; 2]>,
    /// Tolerance on that speed: a fraction of the commanded speed, at least 0.03 m/s
    /// (default: 0.1).
    pub speed_tolerance: f64,
    /// Averaging window for the speed [s] (default: 2.0).
    pub window: f64,
    /// Every step in the window must fly, within `flight_tolerance` of the nominal T_f
    /// (default: false).
    pub flight_every_step: bool,
    /// Relative tolerance of the flight time (default: 0.3).
    pub flight_tolerance: f64,
    /// When set, every step in the window must instead fly at least this long [s]: flights
    /// are measured from the simulator's contacts (the longest time a step spends with no foot
    /// on the ground), and a bounce after landing shortens them against the stepper's plan
    /// (default: none).
    pub flight_min: Option<f64>,
    /// Mean step time and step length in the window within this fraction of the nominal gait,
    /// when set (default: none).
    pub nominal_tolerance: Option<f64>,
    /// On a terrain with a foothold map, every touchdown must land on a foothold, from the
    /// simulator's contact points (default: true).
    pub on_footholds: bool,
}

impl Default for Expectations {
    fn default() -> Self {
        Self {
            no_fall: true,
            speed: None,
            speed_tolerance: 0.1,
            window: 2.0,
            flight_every_step: false,
            flight_tolerance: 0.3,
            flight_min: None,
            nominal_tolerance: None,
            on_footholds: true,
        }
    }
}

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// One line for people.
    pub description: String,
    /// Length of the run [s].
    pub duration: f64,
    /// The gait at the start.
    #[serde(default)]
    pub gait: GaitSpec,
    /// The world.
    #[serde(default)]
    pub sim: SimConfig,
    /// The stepper.
    #[serde(default)]
    pub stepper: StepperConfig,
    /// The whole-body controller.
    #[serde(default)]
    pub wbc: WbcConfig,
    /// The runner's velocity trim.
    #[serde(default)]
    pub trim: crate::runner::TrimConfig,
    /// How gaits are judged against the robot's limits.
    #[serde(default)]
    pub capability: crate::robot::CapabilityConfig,
    /// Gait changes and pushes.
    #[serde(default)]
    pub events: Vec<EventSpec>,
    /// What must hold.
    #[serde(default)]
    pub expect: Expectations,
}

impl ScenarioFile {
    /// A run that starts as the scenarios do, in LIPM walking in place from rest at `gait`'s
    /// CoM height and pelvis width (ω = √(g/z0)), and switches to `gait` at `switch_at` [s];
    /// `duration` [s] in all, expecting `gait`'s velocity, with default settings otherwise.
    /// `None` when no preset has `gait`'s gravity.
    pub fn switching_to(
        gait: &GaitParams,
        switch_at: f64,
        duration: f64,
        description: String,
    ) -> Option<Self> {
        let start = GaitParams {
            omega: (gait.gravity / gait.com_height).sqrt(),
            vx: 0.0,
            vy: 0.0,
            com_height: gait.com_height,
            pelvis_width: gait.pelvis_width,
            ..Preset::LipmWalking.gait()
        };
        Some(Self {
            description,
            duration,
            gait: GaitSpec::exact(&start)?,
            sim: SimConfig::default(),
            stepper: StepperConfig::default(),
            wbc: WbcConfig::default(),
            trim: Default::default(),
            capability: Default::default(),
            events: vec![EventSpec::SetGait {
                time: switch_at,
                gait: GaitSpec::exact(gait)?,
            }],
            expect: Expectations {
                speed: Some([gait.vx, gait.vy]),
                ..Expectations::default()
            },
        })
    }
}

/// A scenario that failed to parse or validate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// No such built-in scenario and no such file.
    #[error("no scenario `{0}`: give a file path or one of {names}", names = BUILT_IN.map(|(n, _)| n).join(", "))]
    Unknown(String),
    /// The file could not be read.
    #[error("cannot read scenario `{file}`: {message}")]
    Io {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// The TOML is malformed or has unknown keys.
    #[error("scenario `{file}` is malformed: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value is out of range.
    #[error("scenario `{file}`: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Its name (built-in name or file path).
    pub name: String,
    /// The file's content.
    pub file: ScenarioFile,
}

impl Scenario {
    /// A built-in scenario by name, or a TOML file by path.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        if let Some((name, text)) = BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
            return Self::parse(text, name);
        }
        let path = std::path::Path::new(name_or_path);
        if !path.exists() {
            return Err(ScenarioError::Unknown(name_or_path.into()));
        }
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: name_or_path.into(),
            message: e.to_string(),
        })?;
        Self::parse(&text, name_or_path)
    }

    /// Parses and validates TOML text; `name` names it in errors.
    pub fn parse(text: &str, name: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: name.into(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| ScenarioError::Invalid {
            file: name.into(),
            message,
        };
        let d = file.duration;
        crate::config::Checker::new("scenario")
            .check("duration", d, "in (0, 3600] s", d > 0.0 && d <= 3600.0)
            .map_err(|e| invalid(e.to_string()))?;
        let config = Self::runner_config_of(&file);
        let c = &config.controller;
        Gait::try_from(c.gait).map_err(|e| invalid(format!("[gait]: {e}")))?;
        c.stepper
            .validate()
            .map_err(|e| invalid(format!("[stepper]: {e}")))?;
        // [sim], [wbc], [trim] and what they must agree on, before any robot is built.
        config.validate().map_err(|e| invalid(e.to_string()))?;
        for (k, e) in file.events.iter().enumerate() {
            e.validate(&file.sim)
                .map_err(|m| invalid(format!("events[{k}]{m}")))?;
        }
        let x = &file.expect;
        let expect = crate::config::Checker::new("expect");
        expect
            .check("window", x.window, "positive [s]", x.window > 0.0)
            .and_then(|()| {
                expect.check(
                    "speed_tolerance",
                    x.speed_tolerance,
                    "positive [m/s]",
                    x.speed_tolerance > 0.0,
                )
            })
            .map_err(|e| invalid(e.to_string()))?;
        Ok(Self {
            name: name.into(),
            file,
        })
    }

    /// The runner configuration of this scenario.
    pub fn runner_config(&self) -> RunnerConfig {
        Self::runner_config_of(&self.file)
    }

    /// `[sim]` is the one source of the control period and gravity: the stepper, the
    /// whole-body controller and the gait take them from it.
    fn runner_config_of(file: &ScenarioFile) -> RunnerConfig {
        let sim = file.sim.clone();
        RunnerConfig {
            controller: ControllerConfig {
                stepper: stepper_in(&file.stepper, &sim),
                wbc: WbcConfig {
                    gravity: sim.gravity,
                    ..file.wbc
                },
                gait: file.gait.params_in(&sim),
                trim: file.trim,
                capability: file.capability,
            },
            sim,
        }
    }

    /// Events in time order.
    pub fn events(&self) -> Vec<EventSpec> {
        let mut e = self.file.events.clone();
        e.sort_by(|a, b| a.time().total_cmp(&b.time()));
        e
    }
}
