//! One scenario running in the viewer: the runner, the scenario's events on time, and what the
//! scene shows besides the robot (footsteps taken, recent pushes). The viewer changes the
//! simulation only through [`Command`]s.

use super::scene::PushMark;
use crate::gait::GaitParams;
use crate::headless::{EventSchedule, apply_event};
use crate::robot::RobotDescription;
use crate::runner::{ConstraintError, Frame, Runner};
use crate::scenario::{EventSpec, Scenario};
use crate::stepper::{StepEvent, StepperConfig};
use anyhow::Context;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// What the viewer asks of the simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Start the scenario again from its first instant.
    Reset,
    /// Load another scenario (a built-in name or a file) and start it.
    Load(String),
    /// A new gait; it applies at the next touchdown.
    SetGait(GaitParams),
    /// New stepper weights and bounds; they apply from the next tick.
    SetStepper(StepperConfig),
    /// Terrain amplitude [m]; 0 is flat. Restarts the scenario on the new ground.
    SetTerrain(f64),
    /// The torque limit of every joint [N·m], in the simulator and the controller, from the
    /// next tick; kept across resets.
    SetTorqueLimit(f64),
    /// An impulse [N·s] on `link` at `point` (world frame).
    Push {
        /// Link index.
        link: usize,
        /// Where, world frame [m].
        point: Vector3<f64>,
        /// Impulse [N·s].
        impulse: Vector3<f64>,
    },
    /// A force [N] on `link` at `point` for this tick (the spring of a drag).
    Pull {
        /// Link index.
        link: usize,
        /// Where, world frame [m].
        point: Vector3<f64>,
        /// Force [N].
        force: Vector3<f64>,
    },
    /// A 0.1 kg ball at `speed` [m/s] at the base from `direction`.
    Ball {
        /// Travel direction, world frame.
        direction: Vector3<f64>,
        /// Speed [m/s].
        speed: f64,
    },
}

/// How long a push arrow stays on screen [s].
const PUSH_SHOWN: f64 = 0.4;

/// The simulation behind the viewer.
pub struct Session {
    /// The scenario as loaded.
    pub scenario: Scenario,
    runner: Runner,
    schedule: EventSchedule,
    /// Stance feet so far, oldest first.
    pub footsteps: Vec<Vector3<f64>>,
    /// Pushes and the time they were applied.
    pub pushes: Vec<(f64, PushMark)>,
    /// The spring of a drag and the tick it last pulled.
    spring: Option<(f64, PushMark)>,
    /// The last frame.
    pub frame: Option<Frame>,
    /// Scenario events and viewer actions, with their time, for the status line and plots.
    pub log: Vec<(f64, String)>,
    /// Times of every push and ball, the scenario's and the viewer's [s].
    pub push_times: Vec<f64>,
    /// Terrain amplitude override [m], kept across resets.
    terrain: Option<f64>,
    /// Torque-limit override [N·m], kept across resets.
    torque_limit: Option<f64>,
    /// What the controller's limits cost and how well the constraint holds.
    pub stats: LiveStats,
}

/// Since the last reset: ticks, ticks with a torque bound of the whole-body QP active, and the
/// peak |τ| of each joint; over the last second of stance: the virtual constraint as the
/// simulator's contacts realised it.
#[derive(Debug, Clone, Default)]
pub struct LiveStats {
    /// Control ticks.
    pub ticks: usize,
    /// Ticks on which a torque bound was active.
    pub bound_ticks: usize,
    /// Peak |τ| per joint [N·m].
    pub peak_torque: Vec<f64>,
    recent: VecDeque<ConstraintError>,
}

/// Stance ticks kept for the constraint's percentiles: one second.
const RECENT_TICKS: usize = 1000;

impl LiveStats {
    fn add(&mut self, f: &Frame) {
        self.ticks += 1;
        if f.wbc
            .inverse_dynamics
            .is_some_and(|s| s.torque_bound_active > 0)
        {
            self.bound_ticks += 1;
        }
        self.peak_torque.resize(f.wbc.torques.len(), 0.0);
        for (p, t) in self.peak_torque.iter_mut().zip(f.wbc.torques.iter()) {
            *p = p.max(t.abs());
        }
        if let Some(e) = f.constraint_error() {
            if self.recent.len() == RECENT_TICKS {
                self.recent.pop_front();
            }
            self.recent.push_back(e);
        }
    }

    /// 95th percentiles of the angle [°] and the relative magnitude error of the realised
    /// stance force over the last second of stance; `None` without stance ticks.
    pub fn constraint_p95(&self) -> Option<(f64, f64)> {
        if self.recent.is_empty() {
            return None;
        }
        let p95 = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[((v.len() - 1) as f64 * 0.95).round() as usize]
        };
        Some((
            p95(self.recent.iter().map(|e| e.angle_deg).collect()),
            p95(self.recent.iter().map(|e| e.magnitude).collect()),
        ))
    }
}

impl Session {
    /// Starts `scenario`.
    pub fn new(scenario: Scenario) -> anyhow::Result<Self> {
        let runner = Runner::new(RobotDescription::bolt(), scenario.runner_config())
            .with_context(|| format!("scenario `{}` cannot start", scenario.name))?;
        Ok(Self {
            schedule: EventSchedule::new(&scenario),
            scenario,
            runner,
            footsteps: Vec::new(),
            pushes: Vec::new(),
            spring: None,
            frame: None,
            log: Vec::new(),
            push_times: Vec::new(),
            terrain: None,
            torque_limit: None,
            stats: LiveStats::default(),
        })
    }

    /// The runner.
    pub fn runner(&self) -> &Runner {
        &self.runner
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.runner.time()
    }

    /// Pushes still on screen, and the spring while a drag pulls.
    pub fn recent_pushes(&self) -> Vec<PushMark> {
        let now = self.time();
        let dt = self.runner.config().sim.dt;
        self.pushes
            .iter()
            .filter(|(t, _)| now - t < PUSH_SHOWN)
            .chain(self.spring.iter().filter(|(t, _)| now - t <= 2.0 * dt))
            .map(|(_, p)| *p)
            .collect()
    }

    /// One control tick: the scenario's due events, then the runner.
    pub fn step(&mut self) -> anyhow::Result<&Frame> {
        let now = self.runner.time();
        let dt = self.runner.config().sim.dt;
        self.pushes.retain(|(t, _)| now - t < PUSH_SHOWN);
        while let Some(event) = self.schedule.next_due(now, dt) {
            let what = apply_event(&mut self.runner, event)?;
            if let EventSpec::Push {
                link,
                impulse,
                offset,
                ..
            } = event
                && let Some(l) = self.runner.robot().model.link_index(link)
            {
                let pose = self.runner.link_poses()[l];
                let point = pose * nalgebra::Point3::from(Vector3::from(*offset));
                self.pushes.push((
                    now,
                    PushMark {
                        point: point.coords,
                        vector: Vector3::from(*impulse),
                    },
                ));
            }
            if matches!(event, EventSpec::Push { .. } | EventSpec::Ball { .. }) {
                self.push_times.push(now);
            }
            self.log.push((now, what));
        }
        let frame = self.runner.step();
        self.stats.add(&frame);
        if frame.stepper.event == Some(StepEvent::Touchdown) || self.footsteps.is_empty() {
            self.footsteps.push(frame.stepper.stance_position);
        }
        Ok(self.frame.insert(frame))
    }

    /// Runs until `time` [s] (or a fall).
    pub fn run_until(&mut self, time: f64) -> anyhow::Result<()> {
        while self.time() < time - 1e-9 {
            if self.step()?.fall.is_some() {
                break;
            }
        }
        Ok(())
    }

    /// Applies a viewer command.
    pub fn apply(&mut self, command: Command) -> anyhow::Result<()> {
        let now = self.time();
        match command {
            Command::Reset => self.restart()?,
            Command::Load(name) => {
                // Both the file and its runner first: a refused scenario leaves this one running.
                let scenario = Scenario::load(&name)?;
                let runner = Runner::new(RobotDescription::bolt(), scenario.runner_config())
                    .with_context(|| format!("scenario `{}` cannot start", scenario.name))?;
                self.scenario = scenario;
                self.terrain = None;
                self.torque_limit = None;
                self.restart_with(runner);
            }
            Command::SetGait(gait) => {
                self.runner
                    .set_gait(gait)
                    .context("the viewer's gait is refused")?;
                self.log
                    .push((now, "gait set; applies at the next touchdown".into()));
            }
            Command::SetStepper(config) => {
                self.runner
                    .set_stepper_config(config)
                    .context("the viewer's stepper settings are refused")?;
            }
            Command::SetTerrain(amplitude) => {
                self.terrain = Some(amplitude);
                self.restart()?;
            }
            Command::SetTorqueLimit(limit) => {
                self.runner.set_torque_limit(limit)?;
                self.torque_limit = Some(limit);
                self.log.push((now, format!("torque limit {limit:.2} N·m")));
            }
            Command::Push {
                link,
                point,
                impulse,
            } => {
                self.check_push(link, &point, &impulse)?;
                self.runner.push_link(link, point, impulse);
                self.pushes.push((
                    now,
                    PushMark {
                        point,
                        vector: impulse,
                    },
                ));
                self.log
                    .push((now, format!("push {:.2} N·s", impulse.norm())));
                self.push_times.push(now);
            }
            Command::Pull { link, point, force } => {
                self.check_push(link, &point, &force)?;
                let dt = self.runner.config().sim.dt;
                self.runner.push_link(link, point, force * dt);
                let mark = PushMark {
                    point,
                    vector: force * 0.05,
                };
                self.spring = Some((now, mark));
            }
            Command::Ball { direction, speed } => {
                let dir = direction
                    .try_normalize(1e-9)
                    .filter(|d| d.iter().all(|v| v.is_finite()))
                    .context("a ball needs a non-zero, finite direction")?;
                if !(speed.is_finite() && speed > 0.0) {
                    anyhow::bail!("a ball needs a positive speed, not {speed}");
                }
                let base = self
                    .frame
                    .as_ref()
                    .map(|f| f.state.world_T_base.translation.vector)
                    .unwrap_or_else(Vector3::zeros);
                self.runner.throw_ball(base - 0.3 * dir, speed * dir, 0.1);
                self.log.push((now, format!("ball at {speed:.1} m/s")));
                self.push_times.push(now);
            }
        }
        Ok(())
    }

    /// Refuses a push on a link that does not exist or with a non-finite point or vector.
    fn check_push(
        &self,
        link: usize,
        point: &Vector3<f64>,
        vector: &Vector3<f64>,
    ) -> anyhow::Result<()> {
        let links = self.runner.robot().model.links().len();
        if link >= links {
            anyhow::bail!("no link {link}: the robot has {links}");
        }
        if !point.iter().chain(vector.iter()).all(|v| v.is_finite()) {
            anyhow::bail!("a push needs a finite point and vector");
        }
        Ok(())
    }

    fn restart_with(&mut self, runner: Runner) {
        self.runner = runner;
        self.schedule = EventSchedule::new(&self.scenario);
        self.footsteps.clear();
        self.pushes.clear();
        self.spring = None;
        self.frame = None;
        self.log.clear();
        self.push_times.clear();
        self.stats = LiveStats::default();
    }

    fn restart(&mut self) -> anyhow::Result<()> {
        let mut config = self.scenario.runner_config();
        if let Some(amplitude) = self.terrain {
            config.sim.terrain = (amplitude > 0.0).then(|| crate::sim::TerrainConfig {
                amplitude,
                ..config.sim.terrain.unwrap_or_default()
            });
        }
        if let Some(limit) = self.torque_limit {
            config.sim.torque_limit = Some(limit);
        }
        let runner = Runner::new(RobotDescription::bolt(), config)
            .with_context(|| format!("scenario `{}` cannot start", self.scenario.name))?;
        self.restart_with(runner);
        Ok(())
    }
}
