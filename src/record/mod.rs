//! Recording runs to rerun (`.rrd`), the project's public format. Entity paths are defined here,
//! once; the README documents them.
//!
//! - timeline `sim_time` [s];
//! - `world/bolt/<link>`: each link's geometry (static) and its Transform3D at every recorded
//!   frame (100 Hz by default);
//! - `world/com`, `world/dcm`, `world/vrp`: Points3D;
//! - `world/footsteps/past` (stance feet so far) and `world/footsteps/planned` (the adapted next
//!   footstep); `world/contacts/left|right`: Arrows3D of the ground force, friction included (0.02 m/N);
//! - `plots/com/x|y|z`, `plots/dcm/x|y|z`, `plots/vrp/x|y|z`, `plots/step_time` (planned T),
//!   `plots/contact/left|right` (1 in contact, 0 not), `plots/stepper/gamma`,
//!   `plots/stepper/flight_time`, `plots/stepper/dcm_offset/x|y`, `plots/stepper/qp_time_us`;
//! - `events`: TextLog of pushes, balls and gait changes (also `plots/events` as a marker);
//! - a blueprint: a 3D view that follows the base, and the time series of the paper's Figs. 2–3.

use crate::headless::FrameSink;
use crate::robot::{RobotModel, Shape};
use crate::runner::{Frame, Runner};
use anyhow::Context;
use nalgebra::{Isometry3, Vector3};
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
};
use std::path::Path;

/// Entity paths of the recording.
pub mod paths {
    /// Root of the robot's links.
    pub const BOLT: &str = "world/bolt";
    /// CoM.
    pub const COM: &str = "world/com";
    /// DCM.
    pub const DCM: &str = "world/dcm";
    /// VRP.
    pub const VRP: &str = "world/vrp";
    /// Stance feet so far.
    pub const FOOTSTEPS_PAST: &str = "world/footsteps/past";
    /// The adapted next footstep.
    pub const FOOTSTEPS_PLANNED: &str = "world/footsteps/planned";
    /// Contact force arrows, per foot.
    pub const CONTACTS: &str = "world/contacts";
    /// Text log of events.
    pub const EVENTS: &str = "events";
    /// Planned step time T.
    pub const STEP_TIME: &str = "plots/step_time";
    /// Event markers in the plots.
    pub const EVENT_MARKERS: &str = "plots/events";
}

fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn transform(p: &Isometry3<f64>) -> rerun::Transform3D {
    let q = p.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        f32x3(&p.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

fn quaternion(p: &Isometry3<f64>) -> rerun::Quaternion {
    let q = p.rotation.quaternion();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// The default blueprint: the robot in 3D, following the base, and the paper's plots.
pub fn blueprint() -> Blueprint {
    let axis = |a: &str| {
        ContainerLike::from(
            TimeSeriesView::new(format!("CoM, DCM, VRP — {a}")).with_contents([
                format!("/plots/com/{a}"),
                format!("/plots/dcm/{a}"),
                format!("/plots/vrp/{a}"),
                "/plots/events".into(),
            ]),
        )
    };
    let step = TimeSeriesView::new("Step time T (Fig. 3)")
        .with_contents(["/plots/step_time", "/plots/events"]);
    let stepper =
        TimeSeriesView::new("Stepper").with_contents(["/plots/stepper/**", "/plots/contact/**"]);
    let robot = Spatial3DView::new("Bolt")
        .with_origin("/world/bolt/base_link")
        .with_contents(["/world/**"]);
    Blueprint::new(Horizontal::new([
        ContainerLike::from(robot),
        ContainerLike::from(Vertical::new([
            axis("x"),
            axis("y"),
            axis("z"),
            step.into(),
            stepper.into(),
        ])),
    ]))
}

/// Writes frames to an `.rrd` file.
pub struct Recorder {
    rec: rerun::RecordingStream,
    every: usize,
    count: usize,
    footsteps: Vec<[f32; 3]>,
}

impl Recorder {
    /// A recording to `path`, with the robot's geometry logged once; a frame is kept every
    /// `every` ticks.
    pub fn create(path: &Path, model: &RobotModel, every: usize) -> anyhow::Result<Self> {
        let rec = rerun::RecordingStreamBuilder::new("gaitlab")
            .with_blueprint(blueprint())
            .save(path)
            .with_context(|| format!("cannot create recording {}", path.display()))?;
        for link in model.links() {
            for (k, v) in link.visuals.iter().enumerate() {
                let entity = format!("{}/{}/geometry/{k}", paths::BOLT, link.name);
                let center = [f32x3(&v.origin.translation.vector)];
                let color = [rerun::Color::from_unmultiplied_rgba(
                    (v.rgba[0] * 255.0) as u8,
                    (v.rgba[1] * 255.0) as u8,
                    (v.rgba[2] * 255.0) as u8,
                    (v.rgba[3] * 255.0) as u8,
                )];
                let rot = [quaternion(&v.origin)];
                match v.shape {
                    Shape::Box { half_extents } => rec.log_static(
                        entity,
                        &rerun::Boxes3D::from_centers_and_half_sizes(
                            center,
                            [f32x3(&half_extents)],
                        )
                        .with_quaternions(rot)
                        .with_colors(color)
                        .with_fill_mode(rerun::FillMode::Solid),
                    )?,
                    Shape::Cylinder { radius, length } => rec.log_static(
                        entity,
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [length as f32],
                            [radius as f32],
                        )
                        .with_centers(center)
                        .with_quaternions(rot)
                        .with_colors(color)
                        .with_fill_mode(rerun::FillMode::Solid),
                    )?,
                    Shape::Capsule { radius, length } => rec.log_static(
                        entity,
                        &rerun::Capsules3D::from_lengths_and_radii(
                            [length as f32],
                            [radius as f32],
                        )
                        .with_translations(center)
                        .with_quaternions(rot)
                        .with_colors(color),
                    )?,
                    Shape::Sphere { radius } => rec.log_static(
                        entity,
                        &rerun::Ellipsoids3D::from_centers_and_radii(center, [radius as f32])
                            .with_colors(color)
                            .with_fill_mode(rerun::FillMode::Solid),
                    )?,
                }
            }
        }
        rec.log_static(
            "world/ground",
            &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[3.0, 3.0, 0.005]])
                .with_colors([rerun::Color::from_rgb(200, 200, 190)]),
        )?;
        Ok(Self {
            rec,
            every: every.max(1),
            count: 0,
            footsteps: Vec::new(),
        })
    }

    /// Flushes everything to the file.
    pub fn finish(self) -> anyhow::Result<()> {
        self.rec
            .flush_blocking()
            .context("cannot flush the recording")?;
        Ok(())
    }

    fn scalar(&self, path: &str, v: f64) -> anyhow::Result<()> {
        if v.is_finite() {
            self.rec.log(path, &rerun::Scalars::single(v))?;
        }
        Ok(())
    }
}

impl FrameSink for Recorder {
    fn frame(&mut self, runner: &Runner, f: &Frame) -> anyhow::Result<()> {
        let s = &f.stepper;
        if s.event == Some(crate::stepper::StepEvent::Touchdown) || self.footsteps.is_empty() {
            self.footsteps.push(f32x3(&s.stance_position));
        }
        self.count += 1;
        if !(self.count - 1).is_multiple_of(self.every) {
            return Ok(());
        }
        let rec = &self.rec;
        rec.set_duration_secs("sim_time", f.time);
        let model = &runner.robot().model;
        for (link, pose) in model.links().iter().zip(runner.sim().link_poses()) {
            rec.log(format!("{}/{}", paths::BOLT, link.name), &transform(&pose))?;
        }
        let com = f.com.com;
        let dcm = s.dcm;
        rec.log(
            paths::COM,
            &rerun::Points3D::new([f32x3(&com)])
                .with_radii([0.012])
                .with_colors([rerun::Color::from_rgb(240, 200, 40)]),
        )?;
        rec.log(
            paths::DCM,
            &rerun::Points3D::new([f32x3(&dcm)])
                .with_radii([0.01])
                .with_colors([rerun::Color::from_rgb(220, 60, 60)]),
        )?;
        if let Some(vrp) = s.vrp {
            rec.log(
                paths::VRP,
                &rerun::Points3D::new([f32x3(&vrp)])
                    .with_radii([0.01])
                    .with_colors([rerun::Color::from_rgb(60, 160, 220)]),
            )?;
        } else {
            rec.log(paths::VRP, &rerun::Clear::flat())?;
        }
        rec.log(
            paths::FOOTSTEPS_PAST,
            &rerun::Points3D::new(self.footsteps.iter().copied())
                .with_radii([0.012])
                .with_colors([rerun::Color::from_rgb(90, 90, 90)]),
        )?;
        rec.log(
            paths::FOOTSTEPS_PLANNED,
            &rerun::Points3D::new([f32x3(&s.plan.next_foot)])
                .with_radii([0.015])
                .with_colors([rerun::Color::from_rgb(60, 200, 90)]),
        )?;
        for (name, contact) in [("left", f.contacts.left), ("right", f.contacts.right)] {
            let path = format!("{}/{name}", paths::CONTACTS);
            match contact {
                Some(c) => rec.log(
                    path,
                    &rerun::Arrows3D::from_vectors([f32x3(&(0.02 * c.force))])
                        .with_origins([f32x3(&c.point)])
                        .with_colors([rerun::Color::from_rgb(230, 120, 30)]),
                )?,
                None => rec.log(path, &rerun::Clear::flat())?,
            }
            self.scalar(
                &format!("plots/contact/{name}"),
                f64::from(u8::from(contact.is_some())),
            )?;
        }
        let vrp = s.vrp.unwrap_or(Vector3::new(f64::NAN, f64::NAN, f64::NAN));
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            self.scalar(&format!("plots/com/{axis}"), com[k])?;
            self.scalar(&format!("plots/dcm/{axis}"), dcm[k])?;
            self.scalar(&format!("plots/vrp/{axis}"), vrp[k])?;
        }
        self.scalar(paths::STEP_TIME, s.plan.step_time)?;
        self.scalar("plots/stepper/gamma", s.plan.gamma)?;
        self.scalar("plots/stepper/flight_time", s.plan.flight_time)?;
        self.scalar("plots/stepper/dcm_offset/x", s.plan.dcm_offset.x)?;
        self.scalar("plots/stepper/dcm_offset/y", s.plan.dcm_offset.y)?;
        self.scalar("plots/stepper/qp_time_us", s.solve_time * 1e6)?;
        Ok(())
    }

    fn event(&mut self, time: f64, what: &str) -> anyhow::Result<()> {
        self.rec.set_duration_secs("sim_time", time);
        self.rec.log(
            paths::EVENTS,
            &rerun::TextLog::new(what.to_string()).with_level(rerun::TextLogLevel::INFO),
        )?;
        self.rec
            .log(paths::EVENT_MARKERS, &rerun::Scalars::single(1.0))?;
        Ok(())
    }
}

/// What a recording holds: each entity path of the recording (not the blueprint), with the
/// timelines it was logged on (empty for static data).
pub fn recorded_entities(
    path: &Path,
) -> anyhow::Result<std::collections::BTreeMap<String, std::collections::BTreeSet<String>>> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut entities =
        std::collections::BTreeMap::<String, std::collections::BTreeSet<String>>::new();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.with_context(|| format!("{} is not a valid recording", path.display()))?;
        if let LogMsg::ArrowMsg(store, arrow) = msg {
            if store.kind() != rerun::StoreKind::Recording {
                continue;
            }
            let chunk = Chunk::from_arrow_msg(&arrow)?;
            let timelines = entities.entry(chunk.entity_path().to_string()).or_default();
            timelines.extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    Ok(entities)
}
