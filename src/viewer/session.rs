//! One scenario running in the viewer: the runner, the scenario's events on time, and what the
//! scene shows besides the robot (footsteps taken, recent pushes). The viewer changes the
//! simulation only through [`Command`]s.
//!
//! Every change a command makes to the run (a gait, stepper settings, a torque limit, a push, a
//! spring's pull, a ball) is turned into a scenario [`EventSpec`] at the current time and applied
//! through the same [`apply_event`] as a headless run. The session keeps these events, and the
//! scenario's own as they fire, since the last reset: [`Session::scenario_file`] writes them
//! with the start's settings, and `gaitlab run` replays the session tick for tick.

use super::scene::PushMark;
use crate::gait::GaitParams;
use crate::headless::{TickSink, apply_event};
use crate::record::Recorder;
use crate::robot::RobotDescription;
use crate::runner::{ConstraintError, Footsteps, Runner, RunnerConfig, TickRecord};
use crate::scenario::EventSchedule;
use crate::scenario::{EventSpec, Expectations, GaitSpec, Scenario, ScenarioFile, SpeedWindow};
use crate::stats::percentile;
use crate::stepper::StepperConfig;
use anyhow::Context;
use nalgebra::Vector3;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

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
    /// The ground (`None`: flat). Restarts the scenario on it.
    SetTerrain(Option<crate::sim::TerrainConfig>),
    /// The torque limit of every joint [N·m], in the simulator and the controller, from the
    /// next tick; kept across resets.
    SetTorqueLimit(f64),
    /// The physics engine. Restarts the scenario on it; kept across resets and loads.
    SetEngine(crate::sim::Engine),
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
    /// Writes the session since the last reset as a scenario file that `gaitlab run` replays.
    SaveScenario(PathBuf),
    /// Records the session from now on to this `.rrd` file (a recording in progress is closed
    /// first).
    StartRecording(PathBuf),
    /// Closes the recording.
    StopRecording,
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
    pub footsteps: Footsteps,
    /// Pushes and the time they were applied.
    pub pushes: Vec<(f64, PushMark)>,
    /// The spring of a drag and the tick it last pulled.
    spring: Option<(f64, PushMark)>,
    /// The record of the last tick.
    pub last_tick: Option<TickRecord>,
    /// Scenario events and viewer actions, with their time, for the status line and plots.
    pub log: Vec<(f64, String)>,
    /// Times of every push and ball, the scenario's and the viewer's [s].
    pub push_times: Vec<f64>,
    /// Terrain override (`Some(None)`: flat), kept across resets.
    terrain: Option<Option<crate::sim::TerrainConfig>>,
    /// Torque-limit override [N·m], kept across resets.
    torque_limit: Option<f64>,
    /// Engine override, kept across resets and loads.
    engine: Option<crate::sim::Engine>,
    /// What the controller's limits cost and how well the constraint holds.
    pub stats: LiveStats,
    /// The runner's settings at the last reset.
    start: RunnerConfig,
    /// What changed the run since the last reset, in the order applied.
    history: Vec<EventSpec>,
    /// The speed over the last 2 s, as the saved scenario's `[expect]` states it.
    speed: SpeedWindow,
    /// The spring of a drag in progress: when it began, and its peak force [N].
    drag: Option<(f64, f64)>,
    recording: Option<Recording>,
    /// The impulse of the last click push [N·s].
    last_push: Option<Vector3<f64>>,
}

/// A live recording: the file, and the simulated time it began [s].
struct Recording {
    recorder: Recorder,
    path: PathBuf,
    since: f64,
}

/// The averaging window of a saved scenario's speed [s]: the [`Expectations`] default.
const SPEED_WINDOW: f64 = 2.0;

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
    fn add(&mut self, f: &TickRecord) {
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
        let p95 = |mut v: Vec<f64>| percentile(&mut v, 0.95).unwrap_or(0.0);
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
        let start = runner.config().clone();
        Ok(Self {
            schedule: EventSchedule::new(&scenario),
            scenario,
            runner,
            footsteps: Footsteps::default(),
            pushes: Vec::new(),
            spring: None,
            last_tick: None,
            log: Vec::new(),
            push_times: Vec::new(),
            terrain: None,
            torque_limit: None,
            engine: None,
            stats: LiveStats::default(),
            start,
            history: Vec::new(),
            speed: SpeedWindow::new(SPEED_WINDOW),
            drag: None,
            recording: None,
            last_push: None,
        })
    }

    /// The last click push as the robustness panel plots it: the CoM's horizontal Δv = J/m and
    /// its direction from the heading.
    pub fn last_push_mark(&self) -> Option<super::robustness::PushMark> {
        let j = self.last_push?;
        let mass = self.runner.robot().model.total_mass();
        let heading = self.last_tick.as_ref().map_or(0.0, |f| f.state.heading());
        Some(super::robustness::PushMark {
            dv: j.xy().norm() / mass,
            direction_deg: (j.y.atan2(j.x) - heading).to_degrees().rem_euclid(360.0),
        })
    }

    /// The push sweep of the current gait for the robustness panel: LIPM walking in place at
    /// its CoM height for 1 s, then the gait, with the current stepper settings, torque limit
    /// and terrain; pushed 2 s later in 8 directions at 2 phases, up to 2 N·s in steps of 0.25.
    pub fn envelope_spec(&self) -> anyhow::Result<crate::sweep::SweepSpec> {
        let gait = *self.runner.command();
        let mut file = ScenarioFile::switching_to(
            &gait,
            1.0,
            6.0,
            format!("the viewer's gait: {}", self.scenario.name),
        )
        .context("no preset has this gravity")?;
        file.sim = self.start.sim.clone();
        file.sim.torque_limit = Some(
            self.runner
                .torque_limits()
                .iter()
                .copied()
                .fold(0.0, f64::max),
        );
        file.stepper = self.runner.config().controller.stepper;
        file.wbc = self.start.controller.wbc;
        file.trim = self.start.controller.trim;
        file.expect = Expectations {
            speed: file.expect.speed,
            ..self.scenario.file.expect
        };
        Ok(crate::sweep::SweepSpec::Push(
            crate::sweep::push::PushSpec {
                scenario: format!("{} (viewer's gait)", self.scenario.name),
                scenario_toml: toml::to_string(&file)?,
                model: crate::sweep::push::Model::Robot,
                directions: 8,
                phases: 2,
                steps: 1,
                max_impulse: 2.0,
                resolution: 0.25,
                after: Some(3.0),
                window: crate::sweep::push::WINDOW,
            },
        ))
    }

    /// The recording in progress: its file and the simulated seconds it holds.
    pub fn recording(&self) -> Option<(&Path, f64)> {
        self.recording
            .as_ref()
            .map(|r| (r.path.as_path(), self.time() - r.since))
    }

    /// The events applied since the last reset, in order.
    pub fn history(&self) -> &[EventSpec] {
        &self.history
    }

    /// The session since the last reset as a scenario: the start's gait and settings, every
    /// event applied since, and expectations from what happened (no fall; the speed over the
    /// last 2 s). Replayed headless, it gives this session's trajectory.
    pub(crate) fn scenario_file(&self) -> anyhow::Result<ScenarioFile> {
        let now = self.time();
        if now <= 0.0 {
            anyhow::bail!("nothing to save yet: the session has not run");
        }
        let (sim, start) = (self.start.sim.clone(), &self.start.controller);
        let gait = GaitSpec::exact(&start.gait).with_context(|| {
            format!(
                "the starting gait (mode {:?}, g = {}) matches no preset",
                start.gait.mode, start.gait.gravity
            )
        })?;
        let fell = self.last_tick.as_ref().is_some_and(|f| f.fall.is_some());
        let (pushes, changes) = self.history.iter().fold((0, 0), |(p, c), e| match e {
            EventSpec::Push { .. } | EventSpec::Ball { .. } => (p + 1, c),
            _ => (p, c + 1),
        });
        Ok(ScenarioFile {
            description: format!(
                "Saved from the viewer: `{}` for {now:.3} s, with {pushes} pushes and balls and \
                 {changes} changes of settings",
                self.scenario.name
            ),
            duration: now,
            gait,
            sim,
            stepper: start.stepper,
            wbc: start.wbc,
            trim: start.trim,
            capability: start.capability,
            events: self.history.clone(),
            expect: Expectations {
                no_fall: !fell,
                speed: if fell { None } else { self.speed.speed() },
                window: SPEED_WINDOW,
                ..Expectations::default()
            },
        })
    }

    /// Writes [`Self::scenario_file`] to `path` as TOML, once it has read back as a valid
    /// scenario.
    pub(crate) fn save_scenario(&self, path: &Path) -> anyhow::Result<()> {
        let file = self.scenario_file()?;
        let text = toml::to_string(&file).context("the session cannot be written as TOML")?;
        let text = format!(
            "# Saved by the gaitlab viewer; replay with `gaitlab run --scenario {}`.\n{text}",
            path.display()
        );
        Scenario::parse(&text, &path.display().to_string())
            .context("the saved scenario does not read back")?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
    }

    /// Records from now on to `path`, with the recording's entity paths and blueprint of
    /// `gaitlab run --rrd`.
    pub(crate) fn start_recording(&mut self, path: &Path) -> anyhow::Result<()> {
        self.stop_recording()?;
        let recorder = Recorder::create(
            path,
            &self.runner.robot().model,
            crate::record::RECORD_EVERY,
        )?;
        self.recording = Some(Recording {
            recorder,
            path: path.to_path_buf(),
            since: self.time(),
        });
        self.note(format!("recording to {}", path.display()));
        Ok(())
    }

    /// Closes the recording, if one runs, flushing it to its file.
    pub(crate) fn stop_recording(&mut self) -> anyhow::Result<()> {
        let Some(r) = self.recording.take() else {
            return Ok(());
        };
        let length = self.time() - r.since;
        r.recorder.finish()?;
        self.log.push((
            self.time(),
            format!("recorded {length:.2} s to {}", r.path.display()),
        ));
        Ok(())
    }

    /// Ends a recording that failed to write: the file keeps what was written, the session runs
    /// on, and the log says why.
    fn abandon_recording(&mut self, error: anyhow::Error) {
        if let Some(r) = self.recording.take() {
            let _ = r.recorder.finish();
        }
        self.log
            .push((self.time(), format!("recording stopped: {error:#}")));
    }

    /// A line for the log, and for the recording's events.
    fn note(&mut self, what: String) {
        let now = self.time();
        if let Some(r) = &mut self.recording
            && let Err(e) = r.recorder.event(now, &what)
        {
            self.abandon_recording(e);
        }
        self.log.push((now, what));
    }

    /// Applies a change to the run as a scenario event at the current time, and keeps it for
    /// [`Self::scenario_file`].
    fn apply_now(&mut self, event: EventSpec) -> anyhow::Result<String> {
        let what = apply_event(&mut self.runner, &event)?;
        self.history.push(event);
        Ok(what)
    }

    /// The push event that applies `impulse` at the world `point` of `link` now.
    fn push_event(
        &self,
        link: usize,
        point: &Vector3<f64>,
        impulse: &Vector3<f64>,
    ) -> anyhow::Result<EventSpec> {
        self.check_push(link, point, impulse)?;
        let origin = self.runner.link_poses()[link].translation.vector;
        Ok(EventSpec::Push {
            time: self.time(),
            link: self.runner.robot().model.links()[link].name.clone(),
            impulse: (*impulse).into(),
            offset: (point - origin).into(),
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
    pub fn step(&mut self) -> anyhow::Result<&TickRecord> {
        let now = self.runner.time();
        let dt = self.runner.config().sim.dt;
        self.pushes.retain(|(t, _)| now - t < PUSH_SHOWN);
        while let Some(event) = self.schedule.next_due(now, dt) {
            let event = event.clone();
            let what = self.apply_now(event.clone())?;
            if let EventSpec::Push {
                link,
                impulse,
                offset,
                ..
            } = &event
                && let Some(l) = self.runner.robot().model.link_index(link)
            {
                // The offset is in world axes from the link's origin, as apply_event reads it.
                let point = self.runner.link_poses()[l].translation.vector + Vector3::from(*offset);
                self.pushes.push((
                    now,
                    PushMark {
                        point,
                        vector: Vector3::from(*impulse),
                    },
                ));
            }
            if matches!(event, EventSpec::Push { .. } | EventSpec::Ball { .. }) {
                self.push_times.push(now);
            }
            self.note(what);
        }
        if let Some((since, peak)) = self.drag
            && self.spring.is_none_or(|(t, _)| t < now)
        {
            self.drag = None;
            self.note(format!(
                "spring drag ended: {:.2} s, peak {peak:.1} N",
                now - since
            ));
        }
        let frame = self.runner.step();
        self.stats.add(&frame);
        self.speed.add(&frame);
        if let Some(r) = &mut self.recording
            && let Err(e) = r.recorder.tick(&self.runner, &frame)
        {
            self.abandon_recording(e);
        }
        self.footsteps.add(&frame);
        Ok(self.last_tick.insert(frame))
    }

    /// A session on `engine` instead of the scenario's, kept for every reset and scenario
    /// loaded.
    pub fn on_engine(mut scenario: Scenario, engine: crate::sim::Engine) -> anyhow::Result<Self> {
        scenario.file.sim.engine = engine;
        let mut session = Self::new(scenario)?;
        session.engine = Some(engine);
        Ok(session)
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
            Command::Load(name) => self.load(&name)?,
            Command::SetGait(gait) => {
                let spec = GaitSpec::exact(&gait)
                    .context("the viewer's gait matches no preset's mode and gravity")?;
                self.apply_now(EventSpec::SetGait {
                    time: now,
                    gait: spec,
                })
                .context("the viewer's gait is refused")?;
                self.note("gait set; applies at the next touchdown".into());
            }
            Command::SetStepper(stepper) => {
                let what = self
                    .apply_now(EventSpec::SetStepper { time: now, stepper })
                    .context("the viewer's stepper settings are refused")?;
                self.note(what);
            }
            Command::SetTerrain(terrain) => {
                self.terrain = Some(terrain);
                self.restart()?;
            }
            Command::SetTorqueLimit(limit) => {
                let what = self.apply_now(EventSpec::SetTorqueLimit { time: now, limit })?;
                self.torque_limit = Some(limit);
                self.note(what);
            }
            Command::SetEngine(engine) => {
                // A refused engine (a build without it) leaves the run as it was.
                let before = self.engine.replace(engine);
                if let Err(e) = self.restart() {
                    self.engine = before;
                    return Err(e);
                }
                self.note(format!("restarted on {}", engine.name()));
            }
            Command::Push {
                link,
                point,
                impulse,
            } => self.click_push(link, point, impulse)?,
            Command::Pull { link, point, force } => self.pull(link, point, force)?,
            Command::Ball { direction, speed } => self.ball(direction, speed)?,
            Command::SaveScenario(path) => {
                self.save_scenario(&path)?;
                self.log.push((now, format!("saved {}", path.display())));
            }
            Command::StartRecording(path) => self.start_recording(&path)?,
            Command::StopRecording => self.stop_recording()?,
        }
        Ok(())
    }

    /// Loads a scenario: the file and its runner first, so that a refused scenario leaves
    /// this one running.
    fn load(&mut self, name: &str) -> anyhow::Result<()> {
        let scenario = Scenario::load(name)?;
        let mut config = scenario.runner_config();
        if let Some(engine) = self.engine {
            config.sim.engine = engine;
        }
        let runner = Runner::new(RobotDescription::bolt(), config)
            .with_context(|| format!("scenario `{}` cannot start", scenario.name))?;
        self.scenario = scenario;
        self.terrain = None;
        self.torque_limit = None;
        self.restart_with(runner);
        Ok(())
    }

    /// A click's push: an impulse [N·s] at `point` on `link`, marked in the scene.
    fn click_push(
        &mut self,
        link: usize,
        point: Vector3<f64>,
        impulse: Vector3<f64>,
    ) -> anyhow::Result<()> {
        let now = self.time();
        let event = self.push_event(link, &point, &impulse)?;
        self.apply_now(event)?;
        self.last_push = Some(impulse);
        self.pushes.push((
            now,
            PushMark {
                point,
                vector: impulse,
            },
        ));
        self.note(format!(
            "push {}: [{:+.2}, {:+.2}, {:+.2}] N·s (click)",
            self.runner.robot().model.links()[link].name,
            impulse.x,
            impulse.y,
            impulse.z
        ));
        self.push_times.push(now);
        Ok(())
    }

    /// One tick of a spring drag: `force` [N] at `point` on `link` for one control period.
    fn pull(
        &mut self,
        link: usize,
        point: Vector3<f64>,
        force: Vector3<f64>,
    ) -> anyhow::Result<()> {
        let now = self.time();
        let dt = self.runner.config().sim.dt;
        let event = self.push_event(link, &point, &(force * dt))?;
        self.apply_now(event)?;
        let mark = PushMark {
            point,
            vector: force * 0.05,
        };
        self.spring = Some((now, mark));
        match &mut self.drag {
            Some((_, peak)) => *peak = peak.max(force.norm()),
            None => {
                self.drag = Some((now, force.norm()));
                self.note(format!(
                    "spring drag on {}",
                    self.runner.robot().model.links()[link].name
                ));
                self.push_times.push(now);
            }
        }
        Ok(())
    }

    /// A 0.1 kg ball thrown along `direction` at `speed` [m/s].
    fn ball(&mut self, direction: Vector3<f64>, speed: f64) -> anyhow::Result<()> {
        let dir = direction
            .try_normalize(1e-9)
            .filter(|d| d.iter().all(|v| v.is_finite()))
            .context("a ball needs a non-zero, finite direction")?;
        if !(speed.is_finite() && speed > 0.0) {
            anyhow::bail!("a ball needs a positive speed, not {speed}");
        }
        let now = self.time();
        let what = self.apply_now(EventSpec::Ball {
            time: now,
            direction: dir.into(),
            speed,
            mass: 0.1,
        })?;
        self.note(what);
        self.push_times.push(now);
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
        // A reset starts the clock again: the recording ends with the run it recorded.
        let stopped = self
            .recording
            .as_ref()
            .map(|r| r.path.display().to_string());
        let stopped = stopped.map(|file| match self.stop_recording() {
            Ok(()) => format!("the reset closed the recording {file}"),
            Err(e) => format!("{e:#}"),
        });
        self.start = runner.config().clone();
        self.history.clear();
        self.speed = SpeedWindow::new(SPEED_WINDOW);
        self.drag = None;
        self.last_push = None;
        self.runner = runner;
        self.schedule = EventSchedule::new(&self.scenario);
        self.footsteps.clear();
        self.pushes.clear();
        self.spring = None;
        self.last_tick = None;
        self.log.clear();
        self.log.extend(stopped.map(|s| (0.0, s)));
        self.push_times.clear();
        self.stats = LiveStats::default();
    }

    fn restart(&mut self) -> anyhow::Result<()> {
        let mut config = self.scenario.runner_config();
        if let Some(terrain) = &self.terrain {
            config.sim.terrain = terrain.clone();
        }
        if let Some(limit) = self.torque_limit {
            config.sim.torque_limit = Some(limit);
        }
        if let Some(engine) = self.engine {
            config.sim.engine = engine;
        }
        let runner = Runner::new(RobotDescription::bolt(), config)
            .with_context(|| format!("scenario `{}` cannot start", self.scenario.name))?;
        self.restart_with(runner);
        Ok(())
    }
}
