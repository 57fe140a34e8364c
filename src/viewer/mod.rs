//! The viewer: winit + wgpu + egui, and the same renderer offscreen.
//!
//! The 3D scene is plain data ([`scene::Scene`], built from a runner [`TickRecord`](crate::runner::TickRecord))
//! drawn by our own pipelines ([`renderer::Renderer`], WGSL in `shaders/`): lit links from the
//! URDF geometry, a ground grid or the terrain, planar ground shadows, CoM/DCM/VRP markers,
//! footsteps, the stance force and pushes. [`session::Session`] owns the simulation and changes it
//! only through [`session::Command`]s; the window ([`app`]) and `gaitlab render`
//! ([`offscreen`]) both draw a session. In the window, [`physics::Physics`] steps the session on
//! its own thread to the wall clock, and each frame reads its latest tick under a brief lock, as
//! MuJoCo's `simulate` does.

pub mod app;
pub mod background;
pub mod camera;
pub mod explorer;
pub mod files;
pub mod gpu;
pub mod mesh;
pub mod offscreen;
pub mod panels;
pub mod physics;
pub mod renderer;
pub mod robustness;
pub mod scene;
pub mod session;

pub use camera::OrbitCamera;
pub use gpu::ViewerError;
pub use offscreen::{Image, Offscreen};
pub use physics::Physics;
pub use scene::Scene;
pub use session::{Command, Session};

use crate::robot::Kinematics;
use crate::scenario::Scenario;

/// Runs `scenario` headless to `at` seconds and renders that instant with the default camera
/// following the robot, as the viewer would show it.
pub fn render_scenario(
    scenario: Scenario,
    at: f64,
    width: u32,
    height: u32,
) -> anyhow::Result<(Image, OrbitCamera, Scene, String)> {
    use anyhow::Context;
    if !(at.is_finite() && at >= 0.0) {
        anyhow::bail!("--at {at} must be a non-negative number of seconds");
    }
    if width == 0 || height == 0 || width > 8192 || height > 8192 {
        anyhow::bail!("--size {width}x{height} must be between 1x1 and 8192x8192");
    }
    // The GPU first: without one, fail before simulating.
    let mut offscreen = Offscreen::new(width, height)?;
    let mut session = Session::new(scenario)?;
    session.step()?;
    session.run_until(at)?;
    let frame = session
        .last_tick
        .as_ref()
        .context("no tick was simulated")?;
    let model = &session.runner().robot().model;
    let mut kin = Kinematics::new(model);
    let scene = Scene::build(
        session.runner(),
        &mut kin,
        frame,
        session.footsteps.positions(),
        &session.recent_pushes(),
    );
    let camera = OrbitCamera {
        target: scene.focus,
        ..OrbitCamera::default()
    };
    offscreen.set_terrain(session.runner().terrain());
    let image = offscreen.render(&scene, &camera)?;
    Ok((image, camera, scene, offscreen.describe()))
}
