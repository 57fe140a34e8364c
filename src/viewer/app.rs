//! The interactive window: winit events → camera, picking and panels; each redraw reads the
//! latest tick of the session, which [`Physics`] steps on its own thread, and draws the scene
//! and egui on top.

use super::camera::OrbitCamera;
use super::explorer::{Explorer, explorer_panel};
use super::files::{FileAction, FileDialogs};
use super::gpu::{Gpu, ViewerError};
use super::panels::{self, Controls, History, Status};
use super::physics::{Live, Physics, Spring};
use super::renderer::Renderer;
use super::robustness::{Envelope, Robustness, RobustnessAction, robustness_panel};
use super::scene::Scene;
use super::session::{Command, Session};
use crate::robot::Kinematics;
use crate::scenario::Scenario;
use crate::stepper::Phase;
use nalgebra::Vector3;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, ModifiersState, NamedKey};
use winit::window::{Window, WindowId};

/// Width of the side panel [logical px].
const PANEL_WIDTH: f32 = 330.0;

/// Opens the viewer on `scenario` and runs until the window closes, or for `quit_after`
/// seconds of wall time when given (demos, smoke tests). `engine`, when given, is kept for
/// every scenario loaded.
pub fn run(
    scenario: Scenario,
    engine: Option<crate::sim::Engine>,
    quit_after: Option<f64>,
) -> anyhow::Result<()> {
    let event_loop = EventLoop::new().map_err(|e| ViewerError::NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(scenario, engine)?;
    app.quit_after = quit_after.map(|s| (Instant::now(), s));
    let ran = event_loop.run_app(&mut app);
    // Quitting, or an error, closes a recording in progress cleanly.
    app.physics.stop();
    let mut live = app.physics.lock();
    let closed = live.session.stop_recording();
    let simulated = live.simulated;
    let stopped = live.error.take();
    drop(live);
    ran?;
    if let Some((start, _)) = app.quit_after {
        // For scripts: the real-time factor the simulation kept while the window drew.
        let wall = start.elapsed().as_secs_f64();
        println!(
            "viewer: {} frames drawn, {:.3} s simulated, {:.3} s wall ({:.2}× real time, {:.1} fps)",
            app.frames,
            simulated,
            wall,
            simulated / wall.max(1e-9),
            app.frames as f64 / wall.max(1e-9)
        );
    }
    match app.error.take().or(stopped) {
        Some(e) => Err(e),
        None => closed,
    }
}

struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    gpu: Gpu,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    egui: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
}

/// A drag in progress, ended by the release of the button that began it.
#[derive(Debug, Clone, Copy)]
enum Drag {
    Orbit,
    Pan(MouseButton),
    /// A spring from a point fixed to `link` (in its frame) to the cursor.
    Spring {
        link: usize,
        local: Vector3<f64>,
        depth: f64,
    },
    /// A press on the robot that becomes a push on release; the point is in the link's frame.
    Press {
        link: usize,
        local: Vector3<f64>,
        at: [f32; 2],
    },
}

struct App {
    physics: Physics,
    controls: Controls,
    history: History,
    camera: OrbitCamera,
    kin: Kinematics,
    gfx: Option<Gfx>,
    error: Option<anyhow::Error>,
    cursor: [f32; 2],
    /// The 3D view's rectangle between the panels: x, y, width, height [physical px].
    viewport: [f32; 4],
    drag: Option<Drag>,
    modifiers: ModifiersState,
    last_frame: Instant,
    fps: f64,
    cpu_ms: f64,
    /// When the window opened and how long it stays [s].
    quit_after: Option<(Instant, f64)>,
    /// Frames drawn since the window opened.
    frames: usize,
    files: FileDialogs,
    robustness: Robustness,
    explorer: Explorer,
}

impl App {
    fn new(scenario: Scenario, engine: Option<crate::sim::Engine>) -> anyhow::Result<Self> {
        let name = scenario.name.clone();
        let session = match engine {
            Some(engine) => Session::on_engine(scenario, engine)?,
            None => Session::new(scenario)?,
        };
        let controls = Controls::new(&name, session.runner());
        let kin = Kinematics::new(&session.runner().robot().model);
        Ok(Self {
            physics: Physics::new(session)?,
            controls,
            history: History::new(4.0),
            camera: OrbitCamera::default(),
            kin,
            gfx: None,
            error: None,
            cursor: [0.0; 2],
            viewport: [0.0, 0.0, 1280.0, 720.0],
            drag: None,
            modifiers: ModifiersState::empty(),
            last_frame: Instant::now(),
            fps: 0.0,
            cpu_ms: 0.0,
            quit_after: None,
            frames: 0,
            files: FileDialogs::default(),
            robustness: Robustness::default(),
            explorer: Explorer::default(),
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Gfx> {
        let attributes = Window::default_attributes()
            .with_title(format!(
                "gaitlab — {}",
                self.physics.lock().session.scenario.name
            ))
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 720.0));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| ViewerError::NoDisplay(e.to_string()))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| ViewerError::NoDisplay(e.to_string()))?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| ViewerError::NoDisplay("the surface fits no adapter format".into()))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        if let Some(srgb) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *srgb;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&gpu.device, &config);
        let mut renderer = Renderer::new(&gpu.device, config.format);
        renderer.set_terrain(&gpu.device, self.physics.lock().session.runner().terrain());
        let egui = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &gpu.device,
            config.format,
            egui_wgpu::RendererOptions::default(),
        );
        Ok(Gfx {
            window,
            surface,
            gpu,
            config,
            renderer,
            egui,
            egui_state,
            egui_renderer,
        })
    }

    /// Applies a command; a refused one is shown, not fatal.
    fn command(&mut self, command: Command) {
        let reloads = matches!(
            command,
            Command::Reset | Command::Load(_) | Command::SetTerrain(_) | Command::SetEngine(_)
        );
        let mut live = self.physics.lock();
        let applied = live.session.apply(command);
        let session = &live.session;
        let config = session.runner().config();
        if reloads || applied.is_err() {
            // The panels show what runs, not what was refused.
            self.controls.stepper = config.controller.stepper;
            self.controls.torque_limit = session.runner().torque_limit();
            self.controls.scenario = session.scenario.name.clone();
            self.controls.engine = config.sim.engine;
        }
        match applied {
            Ok(()) => {
                self.controls.refused = None;
                if reloads {
                    self.controls.gait = config.controller.gait;
                    self.controls.terrain.show(config.sim.terrain.as_ref());
                    if let Some(g) = &mut self.gfx {
                        g.renderer
                            .set_terrain(&g.gpu.device, session.runner().terrain());
                        g.window
                            .set_title(&format!("gaitlab — {}", session.scenario.name));
                    }
                    self.history = History::new(self.history.span);
                    self.drag = None;
                    live.spring = None;
                    live.samples.clear();
                    live.backlog = 0.0;
                    live.clock = Instant::now();
                }
            }
            Err(e) => self.controls.refused = Some(format!("{e:#}")),
        }
    }

    /// Hands the window's pace and spring to the simulation thread, and takes the plot samples
    /// and the real-time factor it measured.
    fn exchange(&mut self, live: &mut Live, wall: f64) {
        live.pace.paused = self.controls.paused;
        live.pace.speed = self.controls.speed;
        if std::mem::take(&mut self.controls.single_step) {
            live.pace.single_step = true;
        }
        live.spring = self.spring();
        for s in live.samples.drain(..) {
            self.history.push(s);
        }
        let from = live.session.time() - self.history.span;
        self.history.pushes.clear();
        self.history
            .pushes
            .extend(live.session.push_times.iter().filter(|&&t| t >= from));
        if wall > 0.0 {
            let a = 0.1;
            self.fps = (1.0 - a) * self.fps + a / wall;
        }
    }

    /// The spring of a Ctrl+drag: toward the point under the cursor at the grab's depth.
    fn spring(&self) -> Option<Spring> {
        let Some(Drag::Spring { link, local, depth }) = self.drag else {
            return None;
        };
        let (eye, dir) = self.ray(self.cursor);
        Some(Spring {
            link,
            local,
            goal: eye.cast::<f64>() + dir.cast::<f64>() * depth,
        })
    }

    fn status(&self, live: &Live, adapter: String) -> Status {
        let session = &live.session;
        let frame = session.last_tick.as_ref();
        let running = !self.controls.paused && frame.is_some_and(|f| f.fall.is_none());
        Status {
            time: session.time(),
            mode: frame.map(|f| f.stepper.nominal.mode),
            stance_foot: frame
                .map(|f| f.stepper.stance_foot.to_string())
                .unwrap_or_default(),
            phase: frame
                .map(|f| match f.stepper.phase {
                    Phase::Stance => "stance".to_string(),
                    Phase::Ballistic => f.stepper.nominal.mode.ballistic_label().to_string(),
                })
                .unwrap_or_default(),
            stepper_us: frame.map_or(0.0, |f| f.stepper.solve_time * 1e6),
            controller_us: frame.map_or(0.0, |f| f.controller_time * 1e6),
            torque_limit: frame
                .map_or(0.0, |f| f.torque_limits.iter().copied().fold(0.0, f64::max)),
            peak_torque: session
                .stats
                .peak_torque
                .iter()
                .copied()
                .fold(0.0, f64::max),
            bound_ticks: (session.stats.bound_ticks, session.stats.ticks),
            constraint: session.stats.constraint_p95(),
            angular_momentum: frame.map_or(0.0, |f| f.angular_momentum.norm()),
            heading: frame.map_or(0.0, |f| f.state.heading()),
            real_time_factor: live.real_time_factor.unwrap_or(0.0),
            // The simulation thread dropped time in the last second: the CPU cannot keep up.
            lagging: running
                && live
                    .dropped
                    .is_some_and(|t| t.elapsed() < std::time::Duration::from_secs(1)),
            fps: self.fps,
            cpu_ms: self.cpu_ms,
            adapter,
            fall: frame.and_then(|f| f.fall.as_ref().map(|x| format!("{x:?}"))),
            recording: self.controls.recording.clone(),
            last_event: self
                .controls
                .refused
                .clone()
                .or_else(|| session.log.last().map(|(t, e)| format!("{t:.2} s: {e}"))),
        }
    }

    /// The panels follow the session: the gait in force, the recording, the background jobs.
    fn sync_panels(&mut self, session: &Session) {
        // The scenario's own events change the gait too: the panel shows the one in force.
        self.controls.gait = *session.runner().command();
        self.controls.in_force = self.controls.gait;
        self.controls
            .follow_capability(session.runner().capability());
        self.controls.recording = session
            .recording()
            .map(|(file, length)| (file.display().to_string(), length));
        if let Some(action) = self.controls.file_request.take() {
            self.files.request(action, &session.scenario.name);
        }
        self.robustness.poll();
        self.explorer.poll();
    }

    /// A camera reset asked for, and the eased follow of the robot.
    fn follow(&mut self, focus: nalgebra::Vector3<f32>, wall: f64) {
        if self.controls.reset_view {
            self.controls.reset_view = false;
            self.camera = OrbitCamera {
                follow: self.controls.follow,
                ..OrbitCamera::default()
            };
        }
        self.camera.follow = self.controls.follow;
        if self.camera.follow {
            // Eased over 0.2 s, so that the view does not bob with every step and flight.
            let k = 1.0 - (-wall as f32 / 0.2).exp();
            self.camera.target += k * (focus - self.camera.target);
        }
    }

    fn redraw(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let wall = now.duration_since(self.last_frame).as_secs_f64();
        self.last_frame = now;
        self.frames += 1;
        // What the frame needs is read under the lock; the drawing happens without it.
        if self.physics.ended() && self.physics.lock().error.is_none() {
            anyhow::bail!("the simulation thread stopped (it panicked)");
        }
        let shared = self.physics.shared();
        let Some((scene, views)) = self.read(&mut shared.lock(), wall)? else {
            return Ok(());
        };
        self.follow(scene.focus, wall);
        let gfx = self.gfx.as_mut().expect("checked above");
        let raw = gfx.egui_state.take_egui_input(&gfx.window);
        let mut requests = Requests::default();
        let mut central = egui::Rect::NOTHING;
        let mut state = PanelState {
            controls: &mut self.controls,
            history: &self.history,
            files: &mut self.files,
            robustness: &mut self.robustness,
            explorer: &mut self.explorer,
        };
        let output = gfx.egui.run_ui(raw, |ui| {
            requests = draw_panels(ui, &mut state, &views);
            central = ui.available_rect_before_wrap();
        });
        let ppp = output.pixels_per_point;
        self.viewport = [
            central.min.x * ppp,
            central.min.y * ppp,
            central.width() * ppp,
            central.height() * ppp,
        ];
        gfx.egui_state
            .handle_platform_output(&gfx.window, output.platform_output);
        let paint = gfx.egui.tessellate(output.shapes, output.pixels_per_point);
        let drawn = present(
            gfx,
            output.textures_delta,
            &paint,
            output.pixels_per_point,
            self.viewport,
            &scene,
            &self.camera,
        );
        if let Some(cpu) = drawn {
            let cpu = (now.elapsed() - cpu.gpu_wait).as_secs_f64() * 1e3;
            self.cpu_ms = 0.9 * self.cpu_ms + 0.1 * cpu;
        }
        // What the panels asked for, whether or not the frame reached the screen.
        self.handle(requests);
        Ok(())
    }

    /// The scene and the panels' views of the latest tick, read under the simulation's lock
    /// (`None` before the window has a GPU).
    fn read(&mut self, live: &mut Live, wall: f64) -> anyhow::Result<Option<(Scene, PanelViews)>> {
        if let Some(e) = live.error.take() {
            return Err(e.context("the simulation stopped"));
        }
        self.exchange(live, wall);
        if live.session.last_tick.is_none() {
            // A reset clears the last tick; the thread may not have stepped since.
            live.session.step()?;
        }
        self.sync_panels(&live.session);
        let Some(adapter) = self.gfx.as_ref().map(|g| g.gpu.describe()) else {
            return Ok(None);
        };
        let status = self.status(live, adapter);
        let session = &live.session;
        let frame = session.last_tick.as_ref().expect("stepped above");
        let scene = Scene::build(
            session.runner(),
            &mut self.kin,
            frame,
            session.footsteps.positions(),
            &session.recent_pushes(),
        );
        let views = PanelViews {
            status,
            last_push: session.last_push_mark(),
            torque_limit: session
                .runner()
                .torque_limits()
                .iter()
                .copied()
                .fold(0.0, f64::max),
        };
        Ok(Some((scene, views)))
    }

    /// Carries out what the panels asked for.
    fn handle(&mut self, requests: Requests) {
        for c in requests.commands {
            self.command(c);
        }
        if let Some(g) = requests.gait {
            self.controls.gait = g;
            self.command(Command::SetGait(g));
        }
        match requests.robustness {
            Some(RobustnessAction::Compute) => match self.physics.lock().session.envelope_spec() {
                Ok(spec) => self
                    .robustness
                    .compute(spec, "the current gait, computed here".into()),
                Err(e) => self.robustness.error = Some(format!("{e:#}")),
            },
            Some(RobustnessAction::Load) => {
                let name = self.physics.lock().session.scenario.name.clone();
                self.files.request(FileAction::LoadEnvelope, &name);
            }
            None => {}
        }
        match requests.file {
            Some((FileAction::LoadEnvelope, path)) => match Envelope::from_file(&path) {
                Ok(env) => {
                    self.robustness.envelope = Some(env);
                    self.robustness.error = None;
                }
                Err(e) => self.robustness.error = Some(format!("{e:#}")),
            },
            Some((action, path)) => {
                if let Some(c) = super::files::command(action, path) {
                    self.command(c);
                }
            }
            None => {}
        }
    }

    /// The 3D viewport's size in physical pixels, and whether the cursor is over it (not over a
    /// panel).
    fn over_viewport(&self) -> bool {
        self.gfx
            .as_ref()
            .is_some_and(|g| !g.egui.egui_wants_pointer_input() && !g.egui.is_pointer_over_egui())
    }

    /// The camera ray through a window pixel.
    fn ray(&self, pixel: [f32; 2]) -> (Vector3<f32>, Vector3<f32>) {
        let [x, y, w, h] = self.viewport;
        self.camera.ray(
            [pixel[0] - x, pixel[1] - y],
            w.max(1.0) as u32,
            h.max(1.0) as u32,
        )
    }

    fn pick(&self) -> Option<(usize, Vector3<f64>)> {
        let (eye, dir) = self.ray(self.cursor);
        self.physics
            .lock()
            .session
            .runner()
            .ray_cast(&eye.cast(), &dir.cast(), 50.0)
    }

    fn mouse(&mut self, button: MouseButton, state: ElementState) {
        match state {
            ElementState::Pressed => {
                if !self.over_viewport() || self.drag.is_some() {
                    return;
                }
                self.drag = match button {
                    MouseButton::Left => match self.pick() {
                        Some((link, point)) if self.modifiers.control_key() => {
                            let pose = self.physics.lock().session.runner().link_poses()[link];
                            let local = pose.inverse() * nalgebra::Point3::from(point);
                            let eye = self.camera.eye().cast::<f64>();
                            Some(Drag::Spring {
                                link,
                                local: local.coords,
                                depth: (point - eye).norm(),
                            })
                        }
                        Some((link, point)) => {
                            let pose = self.physics.lock().session.runner().link_poses()[link];
                            let local = pose.inverse() * nalgebra::Point3::from(point);
                            Some(Drag::Press {
                                link,
                                local: local.coords,
                                at: self.cursor,
                            })
                        }
                        None => Some(Drag::Orbit),
                    },
                    b @ (MouseButton::Right | MouseButton::Middle) => Some(Drag::Pan(b)),
                    _ => None,
                };
            }
            ElementState::Released => {
                let began_with = match self.drag {
                    Some(Drag::Pan(b)) => Some(b),
                    Some(_) => Some(MouseButton::Left),
                    None => None,
                };
                if began_with != Some(button) {
                    return;
                }
                if let Some(Drag::Press { link, local, at }) = self.drag {
                    // Where that point of the link is now: the robot moved since the press.
                    let pose = self.physics.lock().session.runner().link_poses()[link];
                    let point = (pose * nalgebra::Point3::from(local)).coords;
                    // Along the view, or along the drag when the mouse moved.
                    let (eye, _) = self.ray(at);
                    let (_, now) = self.ray(self.cursor);
                    let view = (point - eye.cast::<f64>()).normalize();
                    let moved = ((self.cursor[0] - at[0]).powi(2)
                        + (self.cursor[1] - at[1]).powi(2))
                    .sqrt();
                    let dir = if moved > 8.0 {
                        let end = eye.cast::<f64>()
                            + now.cast::<f64>() * (point - eye.cast::<f64>()).norm();
                        (end - point).normalize()
                    } else {
                        view
                    };
                    self.command(Command::Push {
                        link,
                        point,
                        impulse: dir * self.controls.push_impulse,
                    });
                }
                self.drag = None;
            }
        }
    }

    fn cursor_moved(&mut self, x: f32, y: f32) {
        let (dx, dy) = (x - self.cursor[0], y - self.cursor[1]);
        self.cursor = [x, y];
        let height = self.viewport[3].max(1.0) as u32;
        match self.drag {
            Some(Drag::Orbit) => self.camera.orbit(dx, dy),
            Some(Drag::Pan(_)) => {
                self.camera.pan(dx, dy, height);
                self.controls.follow = false;
            }
            _ => {}
        }
    }

    fn key(&mut self, key: &Key) {
        match key {
            Key::Named(NamedKey::Space) => self.controls.paused = !self.controls.paused,
            Key::Named(NamedKey::F1) => self.controls.help = !self.controls.help,
            Key::Character(c) => match c.as_str() {
                "r" | "R" => self.command(Command::Reset),
                "." => {
                    self.controls.paused = true;
                    self.controls.single_step = true;
                }
                "f" | "F" => self.controls.follow = !self.controls.follow,
                "v" | "V" => self.controls.reset_view = true,
                "h" | "H" | "?" => self.controls.help = !self.controls.help,
                _ => {}
            },
            _ => {}
        }
    }
}

/// What the panels show besides the controls.
struct PanelViews {
    status: Status,
    last_push: Option<super::robustness::PushMark>,
    torque_limit: f64,
}

/// What the panels edit.
struct PanelState<'a> {
    controls: &'a mut Controls,
    history: &'a History,
    files: &'a mut FileDialogs,
    robustness: &'a mut Robustness,
    explorer: &'a mut Explorer,
}

/// What the panels ask of the window, once the frame is drawn.
#[derive(Default)]
struct Requests {
    commands: Vec<Command>,
    robustness: Option<RobustnessAction>,
    gait: Option<crate::gait::GaitParams>,
    file: Option<(FileAction, std::path::PathBuf)>,
}

/// The side panels, the help and the file dialog.
fn draw_panels(ui: &mut egui::Ui, s: &mut PanelState, v: &PanelViews) -> Requests {
    let mut r = Requests::default();
    egui::Panel::left("controls")
        .default_size(PANEL_WIDTH)
        .resizable(true)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                let c = &mut *s.controls;
                r.commands.extend(panels::status_panel(ui, &v.status));
                ui.separator();
                r.commands.extend(panels::gait_panel(ui, c));
                ui.separator();
                r.commands.extend(panels::simulation_panel(ui, c));
                ui.separator();
                r.commands.extend(panels::push_panel(ui, c));
                ui.separator();
                egui::CollapsingHeader::new("Stepper").show(ui, |ui| {
                    r.commands.extend(panels::stepper_panel(ui, c));
                });
                egui::CollapsingHeader::new("Robustness: push envelope").show(ui, |ui| {
                    r.robustness = robustness_panel(ui, s.robustness, v.last_push);
                });
                egui::CollapsingHeader::new("Gait explorer").show(ui, |ui| {
                    s.explorer.capability = c
                        .capability
                        .as_ref()
                        .map(|k| *k.config())
                        .unwrap_or_default();
                    s.explorer.engine = c.engine;
                    r.gait = explorer_panel(ui, s.explorer, &c.gait, &c.stepper, v.torque_limit);
                });
                if let Some(refused) = &c.refused {
                    ui.colored_label(egui::Color32::from_rgb(220, 60, 60), refused);
                }
                ui.small("H: help");
            });
        });
    egui::Panel::right("plots")
        .default_size(380.0)
        .resizable(true)
        .show(ui, |ui| {
            ui.heading("CoM / DCM / VRP (Fig. 2), step time (Fig. 3)");
            panels::plots(ui, s.history);
        });
    panels::help_window(ui.ctx(), &mut s.controls.help);
    r.file = s.files.show(ui.ctx());
    r
}

/// How long a presented frame waited for the surface and for its presentation.
struct Presented {
    gpu_wait: std::time::Duration,
}

/// Draws the scene and egui's shapes to the window; `None` when the surface gave no texture
/// this frame (it is reconfigured when outdated). egui's textures are updated and freed either
/// way.
// Over 80 lines by design: one frame's acquire, scene pass, egui pass and present on the same
// encoder and surface texture.
fn present(
    gfx: &mut Gfx,
    mut textures: egui::TexturesDelta,
    paint: &[egui::ClippedPrimitive],
    pixels_per_point: f32,
    viewport: [f32; 4],
    scene: &Scene,
    camera: &OrbitCamera,
) -> Option<Presented> {
    for (id, deltas) in textures.set.drain() {
        for delta in &deltas {
            gfx.egui_renderer
                .update_texture(&gfx.gpu.device, &gfx.gpu.queue, id, delta);
        }
    }
    let freed: Vec<egui::TextureId> = textures.free.drain().collect();
    let free = |gfx: &mut Gfx| {
        for id in &freed {
            gfx.egui_renderer.free_texture(id);
        }
    };
    let waiting = Instant::now();
    let texture = match gfx.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            gfx.surface.configure(&gfx.gpu.device, &gfx.config);
            free(gfx);
            return None;
        }
        _ => {
            free(gfx);
            return None;
        }
    };
    let gpu_wait = waiting.elapsed();
    let view = texture.texture.create_view(&Default::default());
    let device = &gfx.gpu.device;
    let queue = &gfx.gpu.queue;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("viewer frame"),
    });
    let size = [gfx.config.width, gfx.config.height];
    gfx.renderer.render(
        device,
        queue,
        &mut encoder,
        &view,
        size,
        Some(viewport),
        scene,
        camera,
    );
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: size,
        pixels_per_point,
    };
    let extra = gfx
        .egui_renderer
        .update_buffers(device, queue, &mut encoder, paint, &screen);
    {
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("egui pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let mut pass = pass.forget_lifetime();
        gfx.egui_renderer.render(&mut pass, paint, &screen);
    }
    queue.submit(extra.into_iter().chain([encoder.finish()]));
    // Presenting waits for the GPU (on a software rasteriser, for the drawing itself).
    let presenting = Instant::now();
    queue.present(texture);
    let gpu_wait = gpu_wait + presenting.elapsed();
    free(gfx);
    Some(Presented { gpu_wait })
}

impl App {
    /// Ctrl+S, Ctrl+O, Ctrl+R.
    fn control_key(&mut self, key: &Key) {
        let Key::Character(c) = key else { return };
        match c.to_lowercase().as_str() {
            "s" => self.controls.file_request = Some(FileAction::SaveScenario),
            "o" => self.controls.file_request = Some(FileAction::LoadScenario),
            "r" => self.command(self.controls.toggle_recording()),
            _ => {}
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.init(event_loop) {
            Ok(g) => {
                g.window.request_redraw();
                self.gfx = Some(g);
                self.last_frame = Instant::now();
                // The simulation starts with the window, not while the GPU is set up.
                if let Err(e) = self.physics.start() {
                    self.fail(event_loop, e);
                }
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(g) = self.gfx.as_mut() else {
            return;
        };
        let response = g.egui_state.on_window_event(&g.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                g.config.width = size.width.max(1);
                g.config.height = size.height.max(1);
                g.surface.configure(&g.gpu.device, &g.config);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            _ if response.consumed => {}
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed
                    && !event.repeat
                    && self.modifiers.control_key() =>
            {
                // The logical key carries the control character (Ctrl+S is "\u{13}" on X11).
                use winit::platform::modifier_supplement::KeyEventExtModifierSupplement;
                self.control_key(&event.key_without_modifiers())
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                let chorded = self.modifiers.control_key() || self.modifiers.alt_key();
                let steps = event.logical_key == Key::Character(".".into());
                if !chorded && (!event.repeat || steps) {
                    self.key(&event.logical_key)
                }
            }
            WindowEvent::Focused(false) => self.drag = None,
            WindowEvent::MouseInput { state, button, .. } => self.mouse(button, state),
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor_moved(position.x as f32, position.y as f32)
            }
            WindowEvent::MouseWheel { delta, .. } if self.over_viewport() => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom(steps);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if let Some((start, seconds)) = self.quit_after
            && start.elapsed().as_secs_f64() >= seconds
        {
            event_loop.exit();
            return;
        }
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }
}
