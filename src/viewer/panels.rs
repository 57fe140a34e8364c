//! The egui panels: gait, stepper, simulation, push, status, live plots and the help overlay.
//! Each panel edits [`Controls`] and returns the [`Command`]s the session must apply, so panel
//! logic is testable without a window.

use super::files::{FileAction, recording_path};
use super::scene::colors;
use super::session::Command;
use crate::gait::{Gait, GaitParams, Mode, Preset};
use crate::runner::Runner;
use crate::scenario::BUILT_IN;
use crate::stepper::StepperConfig;
use egui::{Color32, Ui};
use egui_plot::{Legend, Line, Plot, VLine};
use std::collections::VecDeque;

/// What the panels edit.
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    /// The gait being edited (sent when it changes).
    pub gait: GaitParams,
    /// The stepper's weights and bounds being edited.
    pub stepper: StepperConfig,
    /// Simulation paused.
    pub paused: bool,
    /// Ask for one control tick while paused.
    pub single_step: bool,
    /// Speed as a fraction of real time, 0.1–1.
    pub speed: f64,
    /// The scenario picked.
    pub scenario: String,
    /// The terrain being edited: its kind and each kind's parameters.
    pub terrain: TerrainControls,
    /// Torque limit of every joint [N·m], 0.5–10.
    pub torque_limit: f64,
    /// The physics engine.
    pub engine: crate::sim::Engine,
    /// Impulse of a click push [N·s].
    pub push_impulse: f64,
    /// Speed of a thrown ball [m/s].
    pub ball_speed: f64,
    /// The camera follows the robot.
    pub follow: bool,
    /// Ask to reset the camera.
    pub reset_view: bool,
    /// Help overlay shown.
    pub help: bool,
    /// Why the last gait or stepper edit was refused.
    pub refused: Option<String>,
    /// A file dialog asked for (by a button or a shortcut), for the window to open.
    pub file_request: Option<FileAction>,
    /// The recording in progress: its file and the simulated seconds it holds.
    pub recording: Option<(String, f64)>,
    /// What the robot can do, at the torque limit in force.
    pub capability: Option<crate::robot::Capability>,
    /// The gait the runner runs, which a new gait is a change from.
    pub in_force: GaitParams,
    /// The capability model's verdict on the last switch it judged (from, to): the limit
    /// exceeded.
    robot_verdict: Option<(GaitParams, GaitParams, Option<String>)>,
}

impl Controls {
    /// Controls for a session that runs `scenario` on `runner`.
    pub fn new(scenario: &str, runner: &Runner) -> Self {
        let config = runner.config();
        Self {
            gait: config.controller.gait,
            stepper: config.controller.stepper,
            torque_limit: runner.torque_limit(),
            engine: config.sim.engine,
            paused: false,
            single_step: false,
            speed: 1.0,
            scenario: scenario.to_string(),
            terrain: TerrainControls::new(config.sim.terrain.as_ref()),
            push_impulse: 0.15,
            ball_speed: 5.0,
            follow: true,
            reset_view: false,
            help: false,
            refused: None,
            file_request: None,
            recording: None,
            capability: Some(runner.capability().clone()),
            in_force: *runner.command(),
            robot_verdict: None,
        }
    }

    /// Follows the runner's capability: its torque limits, its motion or its settings may have
    /// changed (a torque slider, a scenario loaded).
    pub fn follow_capability(&mut self, capability: &crate::robot::Capability) {
        if self.capability.as_ref() != Some(capability) {
            self.capability = Some(capability.clone());
            self.robot_verdict = None;
        }
    }

    /// The robot's limit that `gait`, or the switch to it from `from`, exceeds, by the
    /// capability model, as the stepper will judge it; judged once per pair.
    pub fn robot_limit(&mut self, from: &GaitParams, gait: &Gait) -> Option<String> {
        let capability = self.capability.as_ref()?;
        if !capability.config().enforce || from == gait.params() {
            return None;
        }
        match &self.robot_verdict {
            Some((f, to, verdict)) if f == from && to == gait.params() => verdict.clone(),
            _ => {
                let verdict = Gait::try_from(*from)
                    .ok()
                    .map(|f| capability.judge_change(&f, gait))
                    .unwrap_or_else(|| capability.judge(gait))
                    .err()
                    .map(|e| e.to_string());
                self.robot_verdict = Some((*from, *gait.params(), verdict.clone()));
                verdict
            }
        }
    }

    /// Starts a recording, or stops the one in progress (the Record button, Ctrl+R).
    pub(crate) fn toggle_recording(&self) -> Command {
        match self.recording {
            Some(_) => Command::StopRecording,
            None => Command::StartRecording(recording_path(&self.scenario)),
        }
    }
}

/// What the status panel shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Status {
    /// Simulated time [s].
    pub time: f64,
    /// Mode of the gait in force.
    pub mode: Option<Mode>,
    /// "left" or "right".
    pub stance_foot: String,
    /// "stance" or "flight".
    pub phase: String,
    /// Stepper time of the last tick [µs].
    pub stepper_us: f64,
    /// Controller time of the last tick (kinematics, stepper, whole-body control) [µs].
    pub controller_us: f64,
    /// The torque limit in force [N·m].
    pub torque_limit: f64,
    /// The largest |τ| any joint was asked for since the reset [N·m].
    pub peak_torque: f64,
    /// Ticks with a torque bound active, and all ticks, since the reset.
    pub bound_ticks: (usize, usize),
    /// p95 of the realised stance force's angle [°] and magnitude error over the last second.
    pub constraint: Option<(f64, f64)>,
    /// ‖L‖ now [kg·m²/s].
    pub angular_momentum: f64,
    /// The base's heading now, from the simulator [rad].
    pub heading: f64,
    /// Simulated seconds per wall second over the last frames.
    pub real_time_factor: f64,
    /// The simulation runs below the speed asked for (the machine cannot keep up).
    pub lagging: bool,
    /// Frames per second.
    pub fps: f64,
    /// CPU time of a frame without waiting for the GPU: simulation, scene, egui, encoding [ms].
    pub cpu_ms: f64,
    /// The adapter.
    pub adapter: String,
    /// A fall, in words.
    pub fall: Option<String>,
    /// The last event or action.
    pub last_event: Option<String>,
    /// The recording in progress: its file and the simulated seconds it holds.
    pub recording: Option<(String, f64)>,
}

/// The gait panel: ω with ω0 and the resulting mode, stance time, velocity, presets.
pub fn gait_panel(ui: &mut Ui, c: &mut Controls) -> Vec<Command> {
    // Edits are found by comparing values: a slider set through accesskit changes without
    // reporting `changed`.
    let before = c.gait;
    ui.heading("Gait");
    let g = &mut c.gait;
    let omega0 = (g.gravity / g.com_height).sqrt();
    ui.add(egui::Slider::new(&mut g.omega, 3.0..=14.0).text("ω [rad/s]"));
    ui.add(egui::Slider::new(&mut g.stance_time, 0.05..=0.5).text("stance time [s]"));
    ui.add(egui::Slider::new(&mut g.vx, -0.6..=1.5).text("vx [m/s]"));
    ui.add(egui::Slider::new(&mut g.vy, -0.3..=0.3).text("vy [m/s]"));
    // A slider edit lets ω decide the mode again (LIPM walking at ω0, walking below, running
    // above); only sneaking is asked for explicitly.
    if *g != before && g.mode != Some(Mode::Sneaking) {
        g.mode = None;
    }
    let sneaking = g.mode == Some(Mode::Sneaking);
    let mut ask_sneaking = sneaking;
    if ui
        .checkbox(&mut ask_sneaking, "sneaking (ω > ω0 without flight)")
        .changed()
    {
        g.mode = ask_sneaking.then_some(Mode::Sneaking);
    }
    match Gait::try_from(*g) {
        Ok(gait) => {
            let n = gait.nominal(crate::gait::Foot::Right);
            ui.label(format!(
                "ω0 = {omega0:.3} rad/s: {}; {} {:.3} s, step {:.3} s",
                n.mode.label(),
                n.mode.ballistic_label(),
                n.ballistic_time,
                n.step_time
            ));
            // While the slider moves, not only once it is let go: the bound that refuses it.
            if let Err(e) = crate::stepper::check_nominal(&gait, &c.stepper) {
                ui.colored_label(
                    Color32::from_rgb(230, 150, 40),
                    format!("the stepper will refuse this gait: {e}"),
                );
            } else if let Some(limit) = c.robot_limit(&c.in_force.clone(), &gait) {
                ui.colored_label(
                    Color32::from_rgb(230, 150, 40),
                    format!("the stepper will refuse this gait, beyond the robot: {limit}"),
                );
            }
        }
        Err(e) => {
            ui.colored_label(Color32::from_rgb(220, 60, 60), format!("{e}"));
        }
    }
    ui.horizontal_wrapped(|ui| {
        for preset in Preset::ALL {
            if ui.button(preset.label()).clicked() {
                c.gait = preset.params(&c.gait);
            }
        }
    });
    ui.small("Changes apply at the next touchdown, as in the paper.");
    if c.gait != before && Gait::try_from(c.gait).is_ok() {
        vec![Command::SetGait(c.gait)]
    } else {
        Vec::new()
    }
}

/// The stepper panel: cost weights and bounds of the QP (30).
pub(crate) fn stepper_panel(ui: &mut Ui, c: &mut Controls) -> Vec<Command> {
    let before = c.stepper;
    let s = &mut c.stepper;
    ui.heading("Stepper");
    let w = &mut s.weights;
    let log_slider = |ui: &mut Ui, v: &mut f64, range: std::ops::RangeInclusive<f64>, text| {
        ui.add(egui::Slider::new(v, range).logarithmic(true).text(text));
    };
    log_slider(ui, &mut w.step, 0.01..=100.0, "α1 step [1/m²]");
    log_slider(ui, &mut w.stance_time, 0.01..=1e4, "α2 stance time [1/s²]");
    log_slider(
        ui,
        &mut w.stance_time_flight,
        0.01..=1e4,
        "α2 running [1/s²]",
    );
    log_slider(ui, &mut w.flight_time, 0.1..=1e4, "α3 flight time [1/s²]");
    log_slider(ui, &mut w.dcm_offset, 1.0..=1e5, "α4 DCM offset [1/m²]");
    ui.add(egui::Slider::new(&mut s.min_stance_time, 0.02..=0.3).text("min stance [s]"));
    ui.add(egui::Slider::new(&mut s.max_stance_time, 0.2..=1.0).text("max stance [s]"));
    ui.add(egui::Slider::new(&mut s.step_length[1], 0.05..=0.4).text("max step length [m]"));
    if *s != before {
        s.step_length[0] = -s.step_length[1];
        vec![Command::SetStepper(c.stepper)]
    } else {
        Vec::new()
    }
}

/// The simulation panel: pause, step, speed, reset, scenario, terrain.
pub fn simulation_panel(ui: &mut Ui, c: &mut Controls) -> Vec<Command> {
    let mut out = Vec::new();
    ui.heading("Simulation");
    ui.horizontal(|ui| {
        let label = if c.paused { "Play" } else { "Pause" };
        if ui.button(label).clicked() {
            c.paused = !c.paused;
        }
        if ui.button("Step").clicked() {
            c.paused = true;
            c.single_step = true;
        }
        if ui.button("Reset").clicked() {
            out.push(Command::Reset);
        }
    });
    ui.add(egui::Slider::new(&mut c.speed, 0.1..=1.0).text("× real time"));
    let mut picked = c.scenario.clone();
    egui::ComboBox::from_label("scenario")
        .selected_text(picked.clone())
        .show_ui(ui, |ui| {
            for (name, _) in BUILT_IN {
                ui.selectable_value(&mut picked, name.to_string(), name);
            }
        });
    if picked != c.scenario {
        c.scenario = picked.clone();
        out.push(Command::Load(picked));
    }
    file_buttons(ui, c, &mut out);
    world_controls(ui, c, &mut out);
    ui.horizontal(|ui| {
        ui.checkbox(&mut c.follow, "follow");
        if ui.button("Reset view").clicked() {
            c.reset_view = true;
        }
    });
    out
}

/// Save and load a scenario, start and stop a recording.
fn file_buttons(ui: &mut Ui, c: &mut Controls, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        if ui
            .button("Save scenario…")
            .on_hover_text(
                "the session since the last reset, replayable with `gaitlab run` (Ctrl+S)",
            )
            .clicked()
        {
            c.file_request = Some(FileAction::SaveScenario);
        }
        if ui
            .button("Load scenario…")
            .on_hover_text("Ctrl+O")
            .clicked()
        {
            c.file_request = Some(FileAction::LoadScenario);
        }
        let label = if c.recording.is_some() {
            "Stop recording"
        } else {
            "Record"
        };
        if ui
            .button(label)
            .on_hover_text("record the session from now on to an .rrd (Ctrl+R)")
            .clicked()
        {
            out.push(c.toggle_recording());
        }
    });
}

/// The engine, the torque limit and the terrain.
fn world_controls(ui: &mut Ui, c: &mut Controls, out: &mut Vec<Command>) {
    use crate::sim::Engine;
    ui.horizontal(|ui| {
        ui.label("engine");
        for engine in [Engine::Rapier, Engine::Mujoco] {
            let available = engine.available();
            let button = ui
                .add_enabled(
                    available,
                    egui::RadioButton::new(c.engine == engine, engine.name()),
                )
                .on_disabled_hover_text(
                    "this build has no MuJoCo: build with `--features mujoco` after \
                     `source scripts/mujoco-env.sh` (README)",
                );
            if button.clicked() && c.engine != engine {
                c.engine = engine;
                out.push(Command::SetEngine(engine));
            }
        }
    });
    let limit = ui.add(
        egui::Slider::new(&mut c.torque_limit, 0.5..=10.0)
            .text("torque limit [N·m]")
            .logarithmic(true),
    );
    if limit.changed() {
        out.push(Command::SetTorqueLimit(c.torque_limit));
    }
    if terrain_controls(ui, &mut c.terrain) {
        out.push(Command::SetTerrain(c.terrain.config()));
    }
}

/// Which ground the terrain picker shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TerrainKind {
    /// Flat ground.
    Flat,
    /// Random uneven ground.
    Heightfield,
    /// A staircase.
    Stairs,
    /// Stepping stones.
    Stones,
}

/// The terrain picker's state: the kind and every kind's parameters, so that switching kinds
/// keeps what was set for each.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainControls {
    /// The kind picked.
    pub kind: TerrainKind,
    /// The heightfield's parameters.
    pub heightfield: crate::sim::HeightfieldConfig,
    /// The staircase's.
    pub stairs: crate::sim::StairsConfig,
    /// The stones' (always generated here; a list comes from a scenario file).
    pub stones: crate::sim::StonesConfig,
}

impl TerrainControls {
    /// The picker showing `config` (`None`: flat), every other kind at its defaults.
    pub fn new(config: Option<&crate::sim::TerrainConfig>) -> Self {
        let mut c = Self {
            kind: TerrainKind::Flat,
            heightfield: Default::default(),
            stairs: Default::default(),
            stones: Default::default(),
        };
        c.show(config);
        c
    }

    /// Shows `config` (`None`: flat); the other kinds keep their parameters.
    pub fn show(&mut self, config: Option<&crate::sim::TerrainConfig>) {
        use crate::sim::TerrainConfig as T;
        match config {
            None => self.kind = TerrainKind::Flat,
            Some(T::Heightfield(h)) => {
                (self.kind, self.heightfield) = (TerrainKind::Heightfield, *h)
            }
            Some(T::Stairs(s)) => (self.kind, self.stairs) = (TerrainKind::Stairs, *s),
            Some(T::Stones(s)) => (self.kind, self.stones) = (TerrainKind::Stones, s.clone()),
        }
    }

    /// The terrain picked; `None` is flat.
    pub fn config(&self) -> Option<crate::sim::TerrainConfig> {
        use crate::sim::TerrainConfig as T;
        match self.kind {
            TerrainKind::Flat => None,
            TerrainKind::Heightfield => Some(T::Heightfield(self.heightfield)),
            TerrainKind::Stairs => Some(T::Stairs(self.stairs)),
            TerrainKind::Stones => Some(T::Stones(self.stones.clone())),
        }
    }
}

/// The terrain picker: a kind and its parameters. True when the terrain changed: at once for a
/// click or a key, once a drag ends (a new terrain restarts the scenario).
fn terrain_controls(ui: &mut Ui, t: &mut TerrainControls) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("terrain");
        for (kind, name) in [
            (TerrainKind::Flat, "flat"),
            (TerrainKind::Heightfield, "rough"),
            (TerrainKind::Stairs, "stairs"),
            (TerrainKind::Stones, "stones"),
        ] {
            if ui.radio(t.kind == kind, name).clicked() && t.kind != kind {
                t.kind = kind;
                changed = true;
            }
        }
    });
    let slider = |ui: &mut Ui, value: &mut f64, range: std::ops::RangeInclusive<f64>, text| {
        let r = ui.add(egui::Slider::new(value, range).text(text));
        r.drag_stopped() || (r.changed() && !r.dragged())
    };
    match t.kind {
        TerrainKind::Flat => {}
        TerrainKind::Heightfield => {
            changed |= slider(
                ui,
                &mut t.heightfield.amplitude,
                0.0..=0.04,
                "amplitude [m]",
            );
        }
        TerrainKind::Stairs => {
            use crate::sim::StairDirection;
            let s = &mut t.stairs;
            ui.horizontal(|ui| {
                for (d, name) in [(StairDirection::Up, "up"), (StairDirection::Down, "down")] {
                    if ui.radio(s.direction == d, name).clicked() && s.direction != d {
                        s.direction = d;
                        changed = true;
                    }
                }
            });
            changed |= slider(ui, &mut s.rise, 0.005..=0.08, "rise [m]");
            changed |= slider(ui, &mut s.tread, 0.1..=1.0, "tread [m]");
            let mut count = s.count as f64;
            changed |= slider(ui, &mut count, 1.0..=20.0, "steps");
            s.count = count.round() as usize;
        }
        TerrainKind::Stones => {
            let s = &mut t.stones;
            changed |= slider(ui, &mut s.size[0], 0.05..=0.4, "stone length [m]");
            changed |= slider(ui, &mut s.gap[0], 0.0..=0.2, "gap min [m]");
            s.gap[1] = s.gap[1].max(s.gap[0]);
            changed |= slider(ui, &mut s.gap[1], 0.0..=0.2, "gap max [m]");
            s.gap[0] = s.gap[0].min(s.gap[1]);
            changed |= slider(ui, &mut s.jitter, 0.0..=0.05, "height jitter [m]");
            let mut seed = s.seed as f64;
            changed |= slider(ui, &mut seed, 1.0..=99.0, "seed");
            s.seed = seed.round() as u64;
        }
    }
    changed
}

/// The push panel: click impulse and thrown balls.
pub(crate) fn push_panel(ui: &mut Ui, c: &mut Controls) -> Vec<Command> {
    let mut out = Vec::new();
    ui.heading("Push");
    ui.add(egui::Slider::new(&mut c.push_impulse, 0.01..=0.5).text("click impulse [N·s]"));
    ui.add(egui::Slider::new(&mut c.ball_speed, 1.0..=10.0).text("ball speed [m/s]"));
    ui.horizontal(|ui| {
        for (label, dir) in [
            ("ball from right", [0.0, 1.0, 0.0]),
            ("from left", [0.0, -1.0, 0.0]),
            ("from behind", [1.0, 0.0, 0.0]),
            ("from front", [-1.0, 0.0, 0.0]),
        ] {
            if ui.button(label).clicked() {
                out.push(Command::Ball {
                    direction: nalgebra::Vector3::from(dir),
                    speed: c.ball_speed,
                });
            }
        }
    });
    ui.small("Click the robot to push it along the view; Ctrl+drag pulls it with a spring.");
    out
}

/// The status panel; returns `Reset` when the fall's reset button is pressed.
pub(crate) fn status_panel(ui: &mut Ui, s: &Status) -> Vec<Command> {
    let mut out = Vec::new();
    ui.heading("Status");
    ui.label(format!("t = {:.3} s", s.time));
    if let Some((file, length)) = &s.recording {
        ui.colored_label(
            Color32::from_rgb(220, 60, 60),
            format!("REC {file} · {length:.1} s"),
        );
    }
    ui.label(format!(
        "mode {}, {} foot, {}",
        s.mode.map(Mode::label).unwrap_or("–"),
        s.stance_foot,
        s.phase
    ));
    ui.label(format!(
        "controller {:.1} µs/tick (stepper {:.1}) · {:.2}× real time",
        s.controller_us, s.stepper_us, s.real_time_factor
    ));
    if s.lagging {
        ui.colored_label(
            Color32::from_rgb(230, 150, 40),
            format!(
                "slower than real time: {:.2}× (the CPU cannot keep up)",
                s.real_time_factor
            ),
        );
    }
    let (bound, ticks) = s.bound_ticks;
    ui.label(format!(
        "torque peak {:.2} / {:.2} N·m · at a bound on {:.1} % of ticks",
        s.peak_torque,
        s.torque_limit,
        100.0 * bound as f64 / ticks.max(1) as f64
    ));
    match s.constraint {
        Some((angle, magnitude)) => ui.label(format!(
            "virtual constraint (1 s): angle p95 {angle:.1}°, magnitude p95 {:.1} % · |L| {:.4}",
            100.0 * magnitude,
            s.angular_momentum
        )),
        None => ui.label(format!("|L| {:.4} kg·m²/s", s.angular_momentum)),
    };
    // Bolt has no hip yaw: a spin about the CoM shows here first.
    ui.label(format!("base heading {:+.2} rad", s.heading));
    ui.label(format!(
        "{:.0} fps · CPU {:.1} ms/frame without the GPU wait",
        s.fps, s.cpu_ms
    ));
    ui.small(&s.adapter);
    if let Some(e) = &s.last_event {
        ui.small(e);
    }
    if let Some(fall) = &s.fall {
        ui.colored_label(Color32::from_rgb(230, 50, 50), format!("Fell: {fall}"));
        if ui.button("Reset").clicked() {
            out.push(Command::Reset);
        }
    }
    out
}

/// One sample of the live plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// CoM [m].
    pub com: [f64; 3],
    /// DCM [m].
    pub dcm: [f64; 3],
    /// VRP [m], NaN in flight.
    pub vrp: [f64; 3],
    /// Planned step time T [s].
    pub step_time: f64,
}

/// The last seconds of CoM, DCM, VRP and step time, and the pushes, for the plots.
#[derive(Debug, Clone, Default)]
pub(crate) struct History {
    /// Samples, oldest first.
    pub samples: VecDeque<Sample>,
    /// Times of pushes and balls [s].
    pub pushes: Vec<f64>,
    /// Seconds kept.
    pub span: f64,
}

impl History {
    /// A history of the last `span` seconds.
    pub fn new(span: f64) -> Self {
        Self {
            samples: VecDeque::new(),
            pushes: Vec::new(),
            span,
        }
    }

    /// Adds a sample and forgets what is older than the span.
    pub fn push(&mut self, s: Sample) {
        if self.samples.back().is_some_and(|b| s.t < b.t) {
            self.samples.clear();
            self.pushes.clear();
        }
        self.samples.push_back(s);
        while self.samples.front().is_some_and(|f| s.t - f.t > self.span) {
            self.samples.pop_front();
        }
        let from = s.t - self.span;
        self.pushes.retain(|&p| p >= from);
    }
}

/// Splits a series at its non-finite points.
pub(crate) fn finite_runs(points: impl Iterator<Item = [f64; 2]>) -> Vec<Vec<[f64; 2]>> {
    let mut runs = vec![Vec::new()];
    for p in points {
        if p[0].is_finite() && p[1].is_finite() {
            runs.last_mut().expect("never empty").push(p);
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

fn rgb(c: [f32; 4]) -> Color32 {
    Color32::from_rgb(
        (255.0 * c[0]) as u8,
        (255.0 * c[1]) as u8,
        (255.0 * c[2]) as u8,
    )
}

/// The paper's Fig. 2 (CoM, DCM, VRP per axis) and Fig. 3 (step time with pushes).
pub(crate) fn plots(ui: &mut Ui, h: &History) {
    let height = ((ui.available_height() - 40.0) / 4.0).max(60.0);
    let link = egui::Id::unique("gaitlab time axis");
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        Plot::new(format!("plot {name}"))
            .height(height)
            .legend(Legend::default())
            .link_axis(link, [true, false])
            .allow_scroll(false)
            .show(ui, |p| {
                for (label, color, pick) in [
                    ("CoM", colors::COM, 0usize),
                    ("DCM", colors::DCM, 1),
                    ("VRP", colors::VRP, 2),
                ] {
                    // The VRP does not exist in flight: one line per run of finite samples.
                    let values = h
                        .samples
                        .iter()
                        .map(|s| [s.t, [s.com, s.dcm, s.vrp][pick][axis]]);
                    for run in finite_runs(values) {
                        p.line(
                            Line::new(format!("{label} {name} [m]"), run)
                                .color(rgb(color))
                                .width(1.5),
                        );
                    }
                }
                for &t in &h.pushes {
                    p.vline(VLine::new("push", t).color(rgb(colors::PUSH)));
                }
            });
    }
    Plot::new("plot step time")
        .height(height)
        .legend(Legend::default())
        .link_axis(link, [true, false])
        .allow_scroll(false)
        .show(ui, |p| {
            for run in finite_runs(h.samples.iter().map(|s| [s.t, s.step_time])) {
                p.line(Line::new("step time T [s]", run).width(1.5));
            }
            for &t in &h.pushes {
                p.vline(VLine::new("push", t).color(rgb(colors::PUSH)));
            }
        });
}

/// Every shortcut, for the help overlay.
pub const SHORTCUTS: [(&str, &str); 12] = [
    ("Space", "pause / play"),
    ("R", "reset the scenario"),
    (". (period)", "one control tick (pauses)"),
    ("F", "follow the robot on / off"),
    ("V", "reset the view"),
    ("H or F1", "this help"),
    (
        "left drag",
        "orbit; click on the robot: push along the view",
    ),
    ("right or middle drag", "pan; wheel: zoom"),
    ("Ctrl + left drag on the robot", "pull it with a spring"),
    ("Ctrl+S", "save the session as a scenario"),
    ("Ctrl+O", "load a scenario file"),
    ("Ctrl+R", "record to .rrd / stop recording"),
];

/// The help overlay.
pub(crate) fn help_window(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Help")
        .open(open)
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (key, what) in SHORTCUTS {
                    ui.strong(key);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
}
