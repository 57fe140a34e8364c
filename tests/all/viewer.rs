//! The viewer: WGSL validation, GPU layouts, the camera, offscreen rendering on the software
//! adapter (pixel checks), picking, the session's commands and the panels (egui_kittest).

use gaitlab::gait::GaitParams;
use gaitlab::gait::Preset;
use gaitlab::robot::Kinematics;
use gaitlab::scenario::Scenario;
use gaitlab::sweep::gait::Outcome;
use gaitlab::viewer::mesh::{MeshKind, Vertex};
use gaitlab::viewer::panels::{self, Controls};
use gaitlab::viewer::renderer::{CameraUniform, InstanceRaw, PRELUDE, SHADERS};
use gaitlab::viewer::{Command, Offscreen, OrbitCamera, Physics, Scene, Session};
use nalgebra::Vector3;

#[test]
fn every_wgsl_file_validates_with_naga() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    files.sort();
    let mut listed: Vec<String> = SHADERS
        .iter()
        .chain([&PRELUDE])
        .map(|(n, _)| n.to_string())
        .collect();
    listed.sort();
    assert_eq!(
        files, listed,
        "every file in shaders/ is built into a pipeline"
    );
    for (name, source) in SHADERS {
        assert!(
            source.starts_with(PRELUDE.1),
            "{name} is built on the prelude"
        );
    }
    for (name, source) in SHADERS {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        for entry in ["vs_main", "fs_main"] {
            assert!(
                module.entry_points.iter().any(|e| e.name == entry),
                "{name} has {entry}"
            );
        }
    }
}

#[test]
fn gpu_structs_have_the_layouts_the_shaders_read() {
    // Camera: mat4x4 + 3 vec4 = 112 bytes; instance: mat4x4 + vec4 = 80; vertex: 2 vec3.
    assert_eq!(std::mem::size_of::<CameraUniform>(), 112);
    assert_eq!(std::mem::size_of::<InstanceRaw>(), 80);
    assert_eq!(std::mem::size_of::<Vertex>(), 24);
    for kind in MeshKind::ALL {
        let m = kind.mesh();
        assert!(m.indices.len() % 3 == 0 && !m.indices.is_empty());
        assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
        for v in &m.vertices {
            let n = Vector3::from(v.normal);
            assert!((n.norm() - 1.0).abs() < 1e-5, "{kind:?}: unit normals");
        }
        // Counter-clockwise seen from outside (back faces are culled): each triangle's winding
        // normal agrees with its vertices' normals.
        for t in m.indices.chunks(3) {
            let p = |i: u32| Vector3::from(m.vertices[i as usize].position);
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let winding = (b - a).cross(&(c - a));
            // The sphere's pole triangles are degenerate (f32 noise of sin π).
            if winding.norm() < 1e-6 {
                continue;
            }
            let n: Vector3<f32> = t
                .iter()
                .map(|&i| Vector3::from(m.vertices[i as usize].normal))
                .sum();
            assert!(
                winding.dot(&n) > 0.0,
                "{kind:?}: triangle {t:?} faces inward"
            );
        }
    }
}

#[test]
fn the_camera_ray_through_a_projected_point_passes_through_it() {
    let mut cam = OrbitCamera::default();
    cam.orbit(120.0, -40.0);
    cam.zoom(2.0);
    let p = Vector3::new(0.3f32, -0.2, 0.25);
    let px = cam.project(&p, 800, 600).unwrap();
    let (origin, dir) = cam.ray(px, 800, 600);
    let t = (p - origin).dot(&dir);
    assert!((origin + dir * t - p).norm() < 1e-4);
    // The target projects to the image centre.
    let c = cam.project(&cam.target, 800, 600).unwrap();
    assert!((c[0] - 400.0).abs() < 0.5 && (c[1] - 300.0).abs() < 0.5);
    // Pitch stays below the pole, zoom within its range.
    cam.orbit(0.0, 1e5);
    assert!(cam.pitch < 1.51);
    cam.zoom(1e3);
    assert!(cam.distance >= 0.2);
}

/// A session of `name` run to `at` seconds, and its scene.
fn scene_at(name: &str, at: f64) -> (Session, Scene) {
    let mut session = Session::new(Scenario::load(name).unwrap()).unwrap();
    session.run_until(at).unwrap();
    let mut kin = Kinematics::new(&session.runner().robot().model);
    let frame = session.last_tick.clone().unwrap();
    let scene = Scene::build(
        session.runner(),
        &mut kin,
        &frame,
        session.footsteps.positions(),
        &session.recent_pushes(),
    );
    (session, scene)
}

fn offscreen(w: u32, h: u32) -> Offscreen {
    Offscreen::new(w, h).unwrap_or_else(|e| {
        panic!("{e}\n(the rendering tests need a GPU or Mesa's lavapipe; .ci/run installs it)")
    })
}

fn differs(a: [u8; 4], b: [u8; 4]) -> u32 {
    (0..3).map(|i| a[i].abs_diff(b[i]) as u32).sum()
}

#[test]
fn offscreen_render_draws_the_robot_where_the_camera_says_and_the_markers() {
    let (w, h) = (320, 240);
    let (session, scene) = scene_at("walk-in-place", 0.5);
    let camera = OrbitCamera {
        target: scene.focus,
        ..OrbitCamera::default()
    };
    let mut r = offscreen(w, h);
    let with = r.render(&scene, &camera).unwrap();
    let mut empty = scene.clone();
    empty.instances.clear();
    let without = r.render(&empty, &camera).unwrap();
    if let Ok(dir) = std::env::var("GAITLAB_RENDER_DEBUG") {
        with.save_png(&std::path::Path::new(&dir).join("with.png"))
            .unwrap();
    }
    assert_eq!(with.rgba.len(), (w * h * 4) as usize);

    // The robot's base (the first instance, a box) covers the pixels around its projection;
    // without the robot they are ground and sky.
    let base = scene.instances[0].model.column(3).xyz();
    let [bx, by] = camera.project(&base, w, h).unwrap();
    let changed = |x0: f32, y0: f32, r: i64| {
        let mut n = 0;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (x0 as i64 + dx, y0 as i64 + dy);
                if let (Some(a), Some(b)) = (with.pixel(x, y), without.pixel(x, y))
                    && differs(a, b) > 15
                {
                    n += 1;
                }
            }
        }
        n
    };
    assert!(
        changed(bx, by, 3) >= 40,
        "the base is drawn at ({bx}, {by})"
    );
    assert!(changed(5.0, 5.0, 3) == 0, "the corner is sky in both");

    // The markers are drawn over the robot: the DCM (blue) at its projection, and the larger
    // CoM marker (amber) around it.
    let dcm = session
        .last_tick
        .as_ref()
        .unwrap()
        .stepper
        .dcm
        .cast::<f32>();
    let [dx, dy] = camera.project(&dcm, w, h).unwrap();
    let p = with.pixel(dx.round() as i64, dy.round() as i64).unwrap();
    assert!(
        p[2] > 150 && p[0] < 90,
        "the DCM marker at ({dx}, {dy}): {p:?}"
    );
    let [cx, cy] = camera.project(&scene.focus, w, h).unwrap();
    let amber = (-8..=8)
        .flat_map(|y| (-8..=8).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            with.pixel(cx as i64 + x, cy as i64 + y)
                .is_some_and(|q| q[0] > 150 && q[1] > 90 && q[2] < 90)
        })
        .count();
    assert!(
        amber >= 5,
        "the CoM marker around ({cx}, {cy}): {amber} amber pixels"
    );
}

#[test]
fn the_terrain_renders_and_the_png_is_written() {
    let (session, scene) = scene_at("rough-terrain", 0.2);
    let mut r = offscreen(160, 120);
    r.set_terrain(session.runner().sim().terrain());
    let camera = OrbitCamera {
        target: scene.focus,
        ..OrbitCamera::default()
    };
    let image = r.render(&scene, &camera).unwrap();
    let path = std::env::temp_dir().join(format!("gaitlab-render-{}.png", std::process::id()));
    image.save_png(&path).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (160, 120));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_ray_at_a_link_picks_it_and_the_push_moves_that_body() {
    let (mut session, scene) = scene_at("walk-in-place", 0.3);
    let camera = OrbitCamera {
        target: scene.focus,
        ..OrbitCamera::default()
    };
    let model = session.runner().robot().model.clone();
    let base = model.root();
    let poses = session.runner().link_poses();
    let base_at = poses[base].translation.vector.cast::<f32>();
    // Through the base's projection, as a click there would cast it.
    let px = camera.project(&base_at, 640, 480).unwrap();
    let (eye, dir) = camera.ray(px, 640, 480);
    let (link, point) = session
        .runner()
        .sim()
        .ray_cast(&eye.cast(), &dir.cast(), 10.0)
        .expect("the ray hits the robot");
    assert_eq!(model.links()[link].name, "base_link");
    assert!((point - poses[base].translation.vector).norm() < 0.1);
    // A ray that misses the robot picks nothing (the ground is not pickable).
    assert!(
        session
            .runner()
            .sim()
            .ray_cast(
                &Vector3::new(3.0, 3.0, 1.0),
                &Vector3::new(0.0, 0.0, -1.0),
                10.0
            )
            .is_none()
    );
    // The push goes to that body: its velocity changes along the impulse.
    let v0 = session
        .last_tick
        .as_ref()
        .unwrap()
        .state
        .base_linear_velocity;
    let impulse = dir.cast::<f64>() * 0.2;
    session
        .apply(Command::Push {
            link,
            point,
            impulse,
        })
        .unwrap();
    // The frame measures before its step, and rapier's link velocities lag one step.
    for _ in 0..3 {
        session.step().unwrap();
    }
    let v1 = session
        .last_tick
        .as_ref()
        .unwrap()
        .state
        .base_linear_velocity;
    let dv = v1 - v0;
    assert!(
        dv.dot(&impulse.normalize()) > 0.05,
        "base velocity change {dv:?} along {impulse:?}"
    );
    assert_eq!(session.recent_pushes().len(), 1);
}

#[test]
fn bad_viewer_commands_are_refused_and_the_session_keeps_running() {
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(0.1).unwrap();
    let ball = |direction| Command::Ball {
        direction,
        speed: 5.0,
    };
    assert!(s.apply(ball(Vector3::zeros())).is_err());
    assert!(s.apply(ball(Vector3::new(f64::NAN, 0.0, 0.0))).is_err());
    let push = |link, impulse| Command::Push {
        link,
        point: Vector3::new(0.0, 0.0, 0.3),
        impulse,
    };
    assert!(s.apply(push(99, Vector3::x())).is_err());
    assert!(
        s.apply(push(0, Vector3::new(f64::INFINITY, 0.0, 0.0)))
            .is_err()
    );
    // A refused scenario leaves the running one as it was.
    assert!(s.apply(Command::Load("no-such-scenario".into())).is_err());
    assert_eq!(s.scenario.name, "walk-in-place");
    assert!(s.time() > 0.09);
    // A spring pulling every tick shows as one arrow, gone once it stops.
    for _ in 0..50 {
        s.apply(Command::Pull {
            link: 0,
            point: Vector3::new(0.0, 0.0, 0.3),
            force: Vector3::new(5.0, 0.0, 0.0),
        })
        .unwrap();
        s.step().unwrap();
    }
    assert_eq!(s.recent_pushes().len(), 1);
    for _ in 0..5 {
        s.step().unwrap();
    }
    assert!(s.recent_pushes().is_empty());
    assert!(s.last_tick.as_ref().unwrap().fall.is_none());
}

#[test]
fn session_commands_reset_load_and_change_the_terrain() {
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(0.2).unwrap();
    s.apply(Command::Reset).unwrap();
    assert_eq!(s.time(), 0.0);
    assert!(s.footsteps.positions().is_empty());
    let rough = gaitlab::sim::HeightfieldConfig {
        amplitude: 0.02,
        ..Default::default()
    };
    s.apply(Command::SetTerrain(Some(
        gaitlab::sim::TerrainConfig::Heightfield(rough),
    )))
    .unwrap();
    let t = s.runner().sim().terrain().expect("terrain on");
    let field = t.field.as_ref().expect("a heightfield");
    let peak = field.heights.iter().fold(0.0f64, |a, h| a.max(h.abs()));
    assert!(peak > 0.005 && peak <= 0.02 + 1e-9);
    s.apply(Command::SetTerrain(None)).unwrap();
    assert!(s.runner().sim().terrain().is_none());
    s.apply(Command::Load("run-in-place".into())).unwrap();
    assert_eq!(s.scenario.name, "run-in-place");
    assert!(s.apply(Command::Load("no-such-scenario".into())).is_err());
    // A bad gait is refused and the running one kept.
    let before = *s.runner().command();
    let bad = GaitParams {
        stance_time: -1.0,
        ..before
    };
    assert!(s.apply(Command::SetGait(bad)).is_err());
    assert_eq!(*s.runner().command(), before);
}

#[test]
fn the_torque_limit_changes_live_in_the_simulator_and_the_controller() {
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(1.0).unwrap();
    s.apply(Command::SetTorqueLimit(1.5)).unwrap();
    assert!(s.runner().sim().torque_limits().iter().all(|l| *l == 1.5));
    for _ in 0..500 {
        let f = s.step().unwrap();
        // The controller keeps within the new limit itself: nothing left for the clamp.
        for (c, a) in f.wbc.torques.iter().zip(f.applied_torques.iter()) {
            assert!(c.abs() <= 1.5 + 1e-9 && (c - a).abs() < 1e-12, "{c} {a}");
        }
    }
    assert!(s.stats.ticks > 1000 && s.stats.bound_ticks > 0);
    assert!(s.stats.constraint_p95().is_some());
    // Bad limits are refused and the old one kept; a reset keeps the viewer's limit.
    assert!(s.apply(Command::SetTorqueLimit(f64::NAN)).is_err());
    assert!(s.apply(Command::SetTorqueLimit(-1.0)).is_err());
    assert!(s.runner().sim().torque_limits().iter().all(|l| *l == 1.5));
    s.apply(Command::Reset).unwrap();
    assert!(s.runner().sim().torque_limits().iter().all(|l| *l == 1.5));
    assert_eq!(s.stats.ticks, 0);
}

struct PanelState {
    controls: Controls,
    sent: Vec<Command>,
}

fn gait_harness(gait: GaitParams) -> egui_kittest::Harness<'static, PanelState> {
    let state = PanelState {
        controls: Controls::new(
            "walk-in-place",
            &gaitlab::runner::Runner::new(
                gaitlab::robot::RobotDescription::bolt(),
                gaitlab::runner::RunnerConfig {
                    controller: gaitlab::controller::ControllerConfig {
                        gait,
                        ..Default::default()
                    },
                    ..Default::default()
                },
            )
            .expect("the gait under test runs"),
        ),
        sent: Vec::new(),
    };
    egui_kittest::Harness::new_ui_state(
        |ui, s: &mut PanelState| {
            let c = panels::gait_panel(ui, &mut s.controls);
            s.sent.extend(c);
        },
        state,
    )
}

#[test]
fn moving_the_omega_slider_sends_the_new_gait() {
    use egui_kittest::kittest::Queryable;
    let mut h = gait_harness(GaitParams::bolt_lipm_walking());
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ω [rad/s]")
        .set_value_accesskit(8.0);
    h.run();
    let sent = &h.state().sent;
    let Some(Command::SetGait(g)) = sent.last() else {
        panic!("no gait sent: {sent:?}");
    };
    assert!((g.omega - 8.0).abs() < 1e-9, "{g:?}");
    assert_eq!(g.stance_time, GaitParams::bolt_lipm_walking().stance_time);
}

#[test]
fn a_preset_sets_its_values_and_keeps_the_velocity() {
    use egui_kittest::kittest::Queryable;
    let mut h = gait_harness(GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0));
    h.run();
    h.get_by_label("Running").click();
    h.run();
    let expected = Preset::Running.params(&GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0));
    assert_eq!(expected.omega, GaitParams::hardware_running().omega);
    assert_eq!(expected.vx, 0.3);
    assert_eq!(h.state().controls.gait, expected);
    assert_eq!(h.state().sent.last(), Some(&Command::SetGait(expected)));
}

#[test]
fn the_help_lists_every_shortcut_the_issue_names() {
    let keys: Vec<&str> = panels::SHORTCUTS.iter().map(|(k, _)| *k).collect();
    for k in ["Space", "R", ". (period)"] {
        assert!(keys.contains(&k), "{k}");
    }
}

#[test]
fn the_robustness_panel_computes_an_envelope_in_the_background_and_marks_the_last_push() {
    use gaitlab::sweep::SweepSpec;
    use gaitlab::viewer::robustness::{Envelope, Robustness};
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(0.5).unwrap();
    // A push to the robot's left is marked at 90° with Δv = J/m.
    let base = s.runner().link_poses()[0].translation.vector;
    s.apply(Command::Push {
        link: 0,
        point: base,
        impulse: Vector3::new(0.0, 0.2, 0.0),
    })
    .unwrap();
    s.step().unwrap();
    let mark = s.last_push_mark().unwrap();
    assert!((mark.direction_deg - 90.0).abs() < 2.0, "{mark:?}");
    assert!((mark.dv - 0.2 / 1.25387789).abs() < 1e-6, "{mark:?}");

    // The current gait's sweep, made smaller for the test, computed on the background thread.
    let SweepSpec::Push(mut spec) = s.envelope_spec().unwrap() else {
        panic!("a push sweep")
    };
    spec.directions = 2;
    spec.phases = 1;
    spec.max_impulse = 0.5;
    let mut r = Robustness::default();
    r.compute(SweepSpec::Push(spec), "test".into());
    let start = std::time::Instant::now();
    while r.job.is_some() {
        assert!(
            start.elapsed().as_secs() < 300,
            "the background sweep never ended"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        r.poll();
    }
    assert!(r.error.is_none(), "{:?}", r.error);
    let env = r.envelope.as_ref().unwrap();
    assert_eq!(env.cells.len(), 2);
    // Walking in place recovers 0.5 N·s forward and to the left.
    for c in &env.cells {
        assert!((c.max_dv - 0.5 / 1.25387789).abs() < 1e-6, "{c:?}");
    }
    let at = env.at(45.0).unwrap();
    assert!((at - env.cells[0].max_dv).abs() < 1e-9);

    // A sweep file loads; a gait map is refused.
    let dir = std::env::temp_dir().join(format!("gaitlab-envelope-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let template = gaitlab::sweep::push::PushSpec {
        model: gaitlab::sweep::push::Model::Template,
        directions: 4,
        phases: 1,
        max_impulse: 1.0,
        resolution: 0.5,
        ..match s.envelope_spec().unwrap() {
            SweepSpec::Push(p) => p,
            _ => unreachable!(),
        }
    };
    let options = gaitlab::sweep::RunOptions {
        threads: Some(2),
        ..Default::default()
    };
    gaitlab::sweep::run(&SweepSpec::Push(template), &dir, &options).unwrap();
    let loaded = Envelope::from_file(&dir.join("sweep.json")).unwrap();
    assert_eq!(loaded.cells.len(), 4);
    assert!(loaded.source.contains("Template"));
    assert!(Envelope::from_file(&dir.join("sweep-spec.json")).is_err());
}

#[test]
fn the_gait_explorer_shows_refusals_at_once_and_runs_the_accepted_gaits() {
    use gaitlab::viewer::explorer::{Axis, Explorer};
    let gait = GaitParams::bolt_lipm_walking();
    let mut e = Explorer::default();
    // At the gait's ω0: across ω, Bolt's torque refuses all but LIPM walking's neighbourhood.
    (e.rows, e.cols, e.n) = (Axis::StanceTime, Axis::Vx, 5);
    // Judged by the stepper settings the panel has, not the defaults: a tighter reach refuses
    // more.
    let tight = gaitlab::stepper::StepperConfig {
        step_length: [-0.1, 0.1],
        ..Default::default()
    };
    e.compute(&gait, &tight, 2.7);
    assert!(e.error.is_none(), "{:?}", e.error);
    {
        let map = e.map.as_ref().unwrap();
        let cells = &map.cells;
        assert_eq!(map.spec.stepper, tight);
        assert_eq!(cells.len(), 25);
        // vx 1.5 m/s is out of the stepper's reach at once.
        let refused: Vec<_> = cells
            .values()
            .filter(|c| c.outcome == Outcome::Refused)
            .collect();
        assert!(!refused.is_empty());
        assert!(refused.iter().all(|c| {
            let why = c.refused.as_ref().unwrap();
            why.contains("bound") || why.starts_with("gait") || c.beyond_robot()
        }));
    }
    let start = std::time::Instant::now();
    while e.progress().is_some() {
        assert!(start.elapsed().as_secs() < 300, "the runs never ended");
        std::thread::sleep(std::time::Duration::from_millis(20));
        e.poll();
    }
    // Changing the boxes after the map is computed does not redraw it on other axes.
    e.rows = Axis::Omega;
    let map = e.map.as_ref().unwrap();
    assert_eq!((map.rows, map.cols), (Axis::StanceTime, Axis::Vx));
    let cells = &map.cells;
    for c in cells.values() {
        // Every accepted cell was run: none is left nominal.
        assert_ne!(c.outcome, Outcome::Nominal, "{c:?}");
    }
    assert!(cells.values().any(|c| c.outcome != Outcome::Refused));
}

/// Polls `done` every millisecond for up to 20 s of wall time (a busy CI machine).
fn wait_for(physics: &Physics, done: impl Fn(&gaitlab::viewer::physics::Live) -> bool) {
    let start = std::time::Instant::now();
    while !done(&physics.lock()) {
        assert!(
            start.elapsed().as_secs() < 20,
            "the physics thread never got there"
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

#[test]
fn the_physics_thread_pauses_single_steps_runs_pulls_and_stops() {
    use gaitlab::viewer::physics::Spring;
    let session = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    let mut physics = Physics::new(session).unwrap();
    let dt = physics.lock().session.runner().config().sim.dt;
    let t0 = physics.lock().session.time();
    assert!(physics.lock().session.last_tick.is_some(), "a tick to draw");
    physics.lock().pace.paused = true;
    physics.start().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(50));
    assert_eq!(physics.lock().session.time(), t0, "paused, nothing steps");

    physics.lock().pace.single_step = true;
    wait_for(&physics, |l| !l.pace.single_step);
    std::thread::sleep(std::time::Duration::from_millis(20));
    assert!(
        (physics.lock().session.time() - (t0 + dt)).abs() < 1e-9,
        "one tick for one single step"
    );

    // Running with a spring that pulls the base up: the session shows the spring's pull.
    let base = physics.lock().session.runner().link_poses()[0]
        .translation
        .vector;
    {
        let mut l = physics.lock();
        l.spring = Some(Spring {
            link: 0,
            local: Vector3::zeros(),
            goal: base + Vector3::new(0.0, 0.0, 1.0),
        });
        l.pace.paused = false;
    }
    wait_for(&physics, |l| l.session.time() > t0 + 0.05);
    {
        let l = physics.lock();
        let pulls = l.session.recent_pushes();
        assert!(
            pulls
                .iter()
                .any(|p| p.vector.z > 0.1 && p.vector.xy().norm() < 0.01),
            "the spring pulls up: {pulls:?}"
        );
        assert!(!l.samples.is_empty(), "plot samples for the window");
        assert!(l.simulated >= 0.05 - 1e-9);
    }
    physics.stop();
    let stopped = physics.lock().session.time();
    std::thread::sleep(std::time::Duration::from_millis(20));
    assert_eq!(
        physics.lock().session.time(),
        stopped,
        "stopped, nothing steps"
    );
}

#[test]
fn the_gait_panel_says_which_limit_of_the_robot_a_gait_exceeds() {
    use egui_kittest::kittest::Queryable;
    // LIPM walking at z0 0.3, where ω 9.6 is within the paper's bounds and beyond Bolt's knees.
    let mut h = gait_harness(gaitlab::gait::Preset::LipmWalking.gait());
    h.run();
    assert!(h.query_by_label_contains("beyond the robot").is_none());
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "ω [rad/s]")
        .set_value_accesskit(9.6);
    h.run();
    // One label: the refusal, with the joint and its torque.
    let node = h.get_by_label_contains("beyond the robot");
    let text = format!("{node:?}");
    assert!(
        text.contains("_KFE needs") && text.contains("N·m"),
        "{text}"
    );
}

#[test]
fn choosing_mujoco_restarts_the_scenario_on_it_and_is_kept_across_loads() {
    use gaitlab::sim::Engine;
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(0.1).unwrap();
    let applied = s.apply(Command::SetEngine(Engine::Mujoco));
    if cfg!(feature = "mujoco") {
        applied.unwrap();
        assert_eq!(s.time(), 0.0, "restarted");
        assert_eq!(s.runner().sim().engine(), Engine::Mujoco);
        s.apply(Command::Load("run-in-place".into())).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Mujoco);
        s.apply(Command::Reset).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Mujoco);
        s.run_until(0.1).unwrap();
        s.apply(Command::SetEngine(Engine::Rapier)).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Rapier);
        // `gaitlab view --engine mujoco`: the first scenario and every one loaded after it.
        let mut s =
            Session::on_engine(Scenario::load("walk-in-place").unwrap(), Engine::Mujoco).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Mujoco);
        s.apply(Command::Load("walking".into())).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Mujoco);
    } else {
        let e = Session::on_engine(Scenario::load("walk-in-place").unwrap(), Engine::Mujoco);
        assert!(format!("{:#}", e.err().unwrap()).contains("--features mujoco"));
        // Refused with how to enable it; the run goes on, on rapier, and a reset stays there.
        let e = format!("{:#}", applied.unwrap_err());
        assert!(e.contains("--features mujoco"), "{e}");
        assert!(s.time() > 0.09);
        assert_eq!(s.runner().sim().engine(), Engine::Rapier);
        s.apply(Command::Reset).unwrap();
        assert_eq!(s.runner().sim().engine(), Engine::Rapier);
    }
}

/// The simulation panel on a default runner, collecting the commands it sends.
fn simulation_harness() -> egui_kittest::Harness<'static, PanelState> {
    let runner =
        gaitlab::runner::Runner::new(gaitlab::robot::RobotDescription::bolt(), Default::default())
            .unwrap();
    let state = PanelState {
        controls: Controls::new("walk-in-place", &runner),
        sent: Vec::new(),
    };
    egui_kittest::Harness::new_ui_state(
        |ui, s: &mut PanelState| {
            let c = panels::simulation_panel(ui, &mut s.controls);
            s.sent.extend(c);
        },
        state,
    )
}

#[test]
fn the_simulation_panel_offers_mujoco_where_the_build_has_it() {
    use egui_kittest::kittest::Queryable;
    let mut h = simulation_harness();
    h.run();
    h.get_by_label("mujoco").click();
    h.run();
    let sent = &h.state().sent;
    if cfg!(feature = "mujoco") {
        assert_eq!(
            sent.as_slice(),
            &[Command::SetEngine(gaitlab::sim::Engine::Mujoco)]
        );
    } else {
        assert!(sent.is_empty(), "a disabled choice sent {sent:?}");
    }
}

/// The terrain picker restarts on the kind clicked, with that kind's parameters, and a session
/// on it builds the terrain, footholds included.
#[test]
fn the_terrain_picker_sends_stairs_and_stones_and_the_session_builds_them() {
    use egui_kittest::kittest::Queryable;
    use gaitlab::sim::TerrainConfig;
    let mut h = simulation_harness();
    h.run();
    h.get_by_label("stairs").click();
    h.run();
    h.get_by_label("stones").click();
    h.run();
    let sent = h.state().sent.clone();
    assert!(
        matches!(
            sent.as_slice(),
            [
                Command::SetTerrain(Some(TerrainConfig::Stairs(_))),
                Command::SetTerrain(Some(TerrainConfig::Stones(_)))
            ]
        ),
        "{sent:?}"
    );
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    for command in sent {
        s.apply(command).unwrap();
        assert!(s.runner().footholds().is_some());
        s.run_until(0.3).unwrap();
    }
    // Saved, the terrain reads back as it was.
    let file = std::env::temp_dir().join(format!("gaitlab-stones-{}.toml", std::process::id()));
    s.apply(Command::SaveScenario(file.clone())).unwrap();
    let saved = Scenario::load(file.to_str().unwrap()).unwrap();
    assert_eq!(
        saved.runner_config().sim.terrain,
        s.runner().config().sim.terrain
    );
    assert!(matches!(
        saved.runner_config().sim.terrain,
        Some(TerrainConfig::Stones(_))
    ));
}
