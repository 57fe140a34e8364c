//! Recording runs to rerun (`.rrd`), the project's public format. Entity paths are defined here,
//! once; the README documents them.
//!
//! - timeline `sim_time` [s];
//! - `world/bolt/<link>`: each link's geometry (static) and its Transform3D at every recorded
//!   kept tick (100 Hz by default);
//! - `world/com`, `world/dcm`, `world/vrp`: Points3D;
//! - `world/footsteps/past` (stance feet so far) and `world/footsteps/planned` (the adapted next
//!   footstep); `world/contacts/left|right`: Arrows3D of the ground force, friction included (`style::FORCE_SCALE`, 0.01 m/N);
//! - `plots/com/x|y|z`, `plots/dcm/x|y|z`, `plots/vrp/x|y|z`, `plots/step_time` (planned T),
//!   `plots/contact/left|right` (1 in contact, 0 not), `plots/stepper/gamma`,
//!   `plots/stepper/ballistic_time`, `plots/stepper/dcm_offset/x|y`, `plots/stepper/qp_time_us`;
//! - `plots/constraint/angle|magnitude` (the realised stance force against the commanded one,
//!   stance ticks 20 ms after touchdown), `plots/momentum/angular` (‖L‖),
//!   `plots/torque/<joint>/commanded|applied|limit`;
//! - `events`: TextLog of pushes, balls and gait changes;
//! - `world/terrain`: the terrain as a static Mesh3D (a heightfield every 8 cm, steps and stones
//!   near the course; absent on flat ground); on stairs and stones `world/footholds/all` (static LineStrips3D, every foothold region's outline at its
//!   height), `world/footholds/tried` (the regions the stepper tried this tick: yellow where
//!   (30) was feasible, grey where not) and `world/footholds/chosen` (the one it chose, green);
//! - a blueprint ([`blueprint`]): a 3D view that follows the base beside the events, and a grid
//!   of time series, one unit each: the paper's Figs. 2–3, the stepper, the constraint as
//!   realised, a view per joint's torque with its limit.

use crate::headless::TickSink;
use crate::robot::{RobotModel, Shape};
use crate::runner::{Footsteps, Runner, TickRecord};
use crate::style::{FORCE_SCALE, colors, srgb8};
use anyhow::Context;
use nalgebra::{Isometry3, Vector3};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial3DView,
    TextLogView, TimePanel, TimeSeriesView, Vertical, components::PanelState,
};
use std::path::Path;

/// Entity paths of the recording.
pub mod paths {
    /// Root of the robot's links.
    pub(crate) const BOLT: &str = "world/bolt";
    /// CoM.
    pub(crate) const COM: &str = "world/com";
    /// DCM.
    pub const DCM: &str = "world/dcm";
    /// VRP.
    pub const VRP: &str = "world/vrp";
    /// Stance feet so far.
    pub(crate) const FOOTSTEPS_PAST: &str = "world/footsteps/past";
    /// The adapted next footstep.
    pub(crate) const FOOTSTEPS_PLANNED: &str = "world/footsteps/planned";
    /// Contact force arrows, per foot.
    pub(crate) const CONTACTS: &str = "world/contacts";
    /// Text log of events.
    pub(crate) const EVENTS: &str = "events";
    /// Planned step time T.
    pub(crate) const STEP_TIME: &str = "plots/step_time";
    /// Angle between the realised and the commanded stance force [°].
    pub(crate) const CONSTRAINT_ANGLE: &str = "plots/constraint/angle";
    /// Relative magnitude error of the realised stance force.
    pub(crate) const CONSTRAINT_MAGNITUDE: &str = "plots/constraint/magnitude";
    /// ‖L‖, the centroidal angular momentum [kg·m²/s].
    pub(crate) const ANGULAR_MOMENTUM: &str = "plots/momentum/angular";
    /// Per joint: `<joint>/commanded`, `<joint>/applied` and `<joint>/limit` [N·m].
    pub(crate) const TORQUE: &str = "plots/torque";
    /// The ground plane (static).
    pub(crate) const GROUND: &str = "world/ground";
    /// The terrain as a mesh (static).
    pub(crate) const TERRAIN: &str = "world/terrain";
    /// Every foothold region's outline (static).
    pub(crate) const FOOTHOLDS_ALL: &str = "world/footholds/all";
    /// The regions the stepper tried this tick.
    pub(crate) const FOOTHOLDS_TRIED: &str = "world/footholds/tried";
    /// The region it chose.
    pub(crate) const FOOTHOLD_CHOSEN: &str = "world/footholds/chosen";
    /// Per axis `x|y|z`: the CoM's coordinates [m].
    pub(crate) const COM_PLOT: &str = "plots/com";
    /// Per axis: the DCM's.
    pub(crate) const DCM_PLOT: &str = "plots/dcm";
    /// Per axis: the VRP's (NaN in flight, so absent).
    pub(crate) const VRP_PLOT: &str = "plots/vrp";
    /// Per foot `left|right`: 1 in contact, 0 not.
    pub(crate) const CONTACT_PLOT: &str = "plots/contact";
    /// The stepper's QP: `gamma`, `ballistic_time`, `dcm_offset/x|y`, `qp_time_us`.
    pub(crate) const STEPPER: &str = "plots/stepper";
    /// The feet, as the paths name them.
    pub(crate) const FEET: [&str; 2] = ["left", "right"];
    /// The axes of the per-axis plots.
    pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];
    /// The stepper's plotted quantities under [`STEPPER`].
    pub(crate) const STEPPER_PLOTS: [&str; 5] = [
        "gamma",
        "ballistic_time",
        "dcm_offset/x",
        "dcm_offset/y",
        "qp_time_us",
    ];

    /// Every entity a recording of `model` holds once a stance tick, a touchdown and an event
    /// have been recorded: the README's table, spelled out.
    pub fn all(model: &crate::robot::RobotModel) -> Vec<String> {
        let mut out: Vec<String> = [
            COM,
            DCM,
            VRP,
            FOOTSTEPS_PAST,
            FOOTSTEPS_PLANNED,
            EVENTS,
            STEP_TIME,
            CONSTRAINT_ANGLE,
            CONSTRAINT_MAGNITUDE,
            ANGULAR_MOMENTUM,
            GROUND,
        ]
        .map(String::from)
        .into();
        for foot in FEET {
            out.push(format!("{CONTACTS}/{foot}"));
            out.push(format!("{CONTACT_PLOT}/{foot}"));
        }
        for axis in AXES {
            for plot in [COM_PLOT, DCM_PLOT, VRP_PLOT] {
                out.push(format!("{plot}/{axis}"));
            }
        }
        out.extend(STEPPER_PLOTS.iter().map(|p| format!("{STEPPER}/{p}")));
        for link in model.links() {
            out.push(format!("{BOLT}/{}", link.name));
            out.extend(
                (0..link.visuals.len()).map(|k| format!("{BOLT}/{}/geometry/{k}", link.name)),
            );
        }
        for d in 0..model.dof_count() {
            for what in ["commanded", "applied", "limit"] {
                out.push(format!("{TORQUE}/{}/{what}", model.dof_joint(d).name));
            }
        }
        out
    }

    /// The entities a recording on a terrain with footholds holds besides [`all`]'s.
    pub fn terrain() -> Vec<String> {
        [TERRAIN, FOOTHOLDS_ALL, FOOTHOLDS_TRIED, FOOTHOLD_CHOSEN]
            .map(String::from)
            .into()
    }
}

fn color(c: [f32; 4]) -> rerun::Color {
    let [r, g, b, a] = srgb8(c);
    rerun::Color::from_unmultiplied_rgba(r, g, b, a)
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

/// The default blueprint, one screen with no view mixing units:
///
/// ```text
/// ┌──────────────┬─ Fig. 2: CoM, DCM, VRP ── x ─┬──── y ────┬──── z ────┐
/// │ Bolt (3D,    ├─ step time T (Fig. 3) ─┬─ Γ ─┬─ T_f ─┬─ b ─┬─ QP time ┤
/// │ follows the  ├─ constraint angle ─┬─ magnitude ─┬─ ‖L‖ ─┬─ contacts ──┤
/// │ base)        ├─ torque per joint, left leg: HAA │ HFE │ KFE ──────────┤
/// ├──────────────┤                    right leg: HAA │ HFE │ KFE          │
/// │ events (log) │                                                        │
/// └──────────────┴────────────────────────────────────────────────────────┘
/// ```
///
/// Each title leads with its unit, so that it still reads in a narrow view.
pub fn blueprint(model: &RobotModel) -> Blueprint {
    let series = |name: String, contents: Vec<String>| {
        ContainerLike::from(TimeSeriesView::new(name).with_contents(contents))
    };
    let one = |name: &str, path: &str| series(name.into(), vec![format!("/{path}")]);
    let fig2 = paths::AXES.map(|a| {
        series(
            format!("{a} [m]: CoM, DCM, VRP (Fig. 2)"),
            [paths::COM_PLOT, paths::DCM_PLOT, paths::VRP_PLOT]
                .iter()
                .map(|p| format!("/{p}/{a}"))
                .collect(),
        )
    });
    let stepper = |name: &str, plots: &[&str]| {
        series(
            name.into(),
            plots
                .iter()
                .map(|p| format!("/{}/{p}", paths::STEPPER))
                .collect(),
        )
    };
    let steps = Horizontal::new([
        one("T [s]: step time (Fig. 3)", paths::STEP_TIME),
        stepper("Γ = e^(ωTs)", &["gamma"]),
        stepper("T_f [s]: ballistic time", &["ballistic_time"]),
        stepper("b [m]: DCM offset", &["dcm_offset/x", "dcm_offset/y"]),
        stepper("[µs]: QP time", &["qp_time_us"]),
    ]);
    let constraint = Horizontal::new([
        one("[°]: stance force angle error", paths::CONSTRAINT_ANGLE),
        one(
            "[1]: stance force magnitude error",
            paths::CONSTRAINT_MAGNITUDE,
        ),
        one("[kg·m²/s]: ‖L‖", paths::ANGULAR_MOMENTUM),
        series(
            "[1]: foot on the ground".into(),
            vec![format!("/{}/**", paths::CONTACT_PLOT)],
        ),
    ]);
    let torques = Grid::new((0..model.dof_count()).map(|d| {
        let joint = &model.dof_joint(d).name;
        series(
            format!("{joint} [N·m]: torque"),
            vec![format!("/{}/{joint}/**", paths::TORQUE)],
        )
    }))
    .with_grid_columns(3);
    // The ground is left out of the 3D view: its extent would frame the camera on it, and
    // the view draws a grid of its own.
    let robot = Spatial3DView::new("Bolt")
        .with_origin(format!("/{}/base_link", paths::BOLT))
        .with_contents(["/world/**".to_string(), format!("- /{}", paths::GROUND)]);
    let left = Vertical::new([
        ContainerLike::from(robot),
        TextLogView::new("Events")
            .with_contents([format!("/{}", paths::EVENTS)])
            .into(),
    ])
    .with_row_shares([3.0, 1.0]);
    let plots = Vertical::new([
        Horizontal::new(fig2).into(),
        steps.into(),
        constraint.into(),
        torques.into(),
    ])
    .with_row_shares([1.3, 1.0, 1.0, 1.6]);
    // rerun's own panels start collapsed: the views get the screen.
    Blueprint::new(Horizontal::new([left.into(), plots.into()]).with_column_shares([1.0, 1.6]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

/// Ticks kept in a recording: one control tick in 10, 100 Hz.
pub const RECORD_EVERY: usize = 10;

/// Writes tick records to an `.rrd` file.
pub struct Recorder {
    rec: rerun::RecordingStream,
    every: usize,
    count: usize,
    footsteps: Footsteps,
}

impl Recorder {
    /// A recording to `path`, with the robot's geometry logged once; a tick is kept every
    /// `every` ticks.
    pub fn create(path: &Path, model: &RobotModel, every: usize) -> anyhow::Result<Self> {
        let rec = rerun::RecordingStreamBuilder::new("gaitlab")
            .with_blueprint(blueprint(model))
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
            paths::GROUND,
            &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[3.0, 3.0, 0.005]])
                .with_colors([rerun::Color::from_rgb(200, 200, 190)]),
        )?;
        Ok(Self {
            rec,
            every: every.max(1),
            count: 0,
            footsteps: Footsteps::default(),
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

impl TickSink for Recorder {
    fn tick(&mut self, runner: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        self.footsteps.add(f);
        self.count += 1;
        if self.count == 1 {
            self.log_terrain(runner)?;
        }
        if !(self.count - 1).is_multiple_of(self.every) {
            return Ok(());
        }
        self.rec.set_duration_secs("sim_time", f.time);
        let model = &runner.robot().model;
        self.log_world(model, f)?;
        self.log_footholds(runner, f)?;
        self.log_plots(model, f)
    }

    fn event(&mut self, time: f64, what: &str) -> anyhow::Result<()> {
        self.rec.set_duration_secs("sim_time", time);
        self.rec.log(
            paths::EVENTS,
            &rerun::TextLog::new(what.to_string()).with_level(rerun::TextLogLevel::INFO),
        )?;
        Ok(())
    }
}

/// A foothold region's outline, closed, at its height.
fn outline(region: &crate::footholds::Foothold) -> Vec<[f32; 3]> {
    let z = region.height as f32 + 0.002;
    let mut points: Vec<[f32; 3]> = region
        .corners
        .iter()
        .map(|c| [c.x as f32, c.y as f32, z])
        .collect();
    points.push(points[0]);
    points
}

impl Recorder {
    /// The terrain as a mesh (its heightfield at every 4th sample, 8 cm; its steps and stones
    /// near the course) and every foothold's outline, once (static); nothing on flat ground.
    fn log_terrain(&mut self, runner: &Runner) -> anyhow::Result<()> {
        let Some(t) = runner.sim().terrain() else {
            return Ok(());
        };
        let m = t.mesh(2.0, 4);
        self.rec.log_static(
            paths::TERRAIN,
            &rerun::Mesh3D::new(m.positions)
                .with_vertex_normals(m.normals)
                .with_triangle_indices(m.triangles)
                .with_albedo_factor(rerun::Rgba32::from_rgb(160, 145, 125)),
        )?;
        if let Some(map) = runner.footholds() {
            self.rec.log_static(
                paths::FOOTHOLDS_ALL,
                &rerun::LineStrips3D::new(map.regions().iter().map(outline))
                    .with_colors([rerun::Color::from_rgb(90, 80, 70)]),
            )?;
        }
        Ok(())
    }

    /// The footholds the stepper tried this tick and the one it chose.
    fn log_footholds(&mut self, runner: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        let (Some(map), Some(choice)) = (runner.footholds(), f.stepper.footholds) else {
            return Ok(());
        };
        let tried = choice
            .tried()
            .iter()
            .filter(|(i, _)| choice.chosen != Some(*i));
        let (strips, tints): (Vec<_>, Vec<_>) = tried
            .map(|&(i, cost)| {
                let c = if cost.is_some() {
                    colors::FOOTHOLD_TRIED
                } else {
                    colors::FOOTHOLD_INFEASIBLE
                };
                (outline(&map.regions()[i]), color(c))
            })
            .unzip();
        self.rec.log(
            paths::FOOTHOLDS_TRIED,
            &rerun::LineStrips3D::new(strips).with_colors(tints),
        )?;
        match choice.chosen {
            Some(i) => self.rec.log(
                paths::FOOTHOLD_CHOSEN,
                &rerun::LineStrips3D::new([outline(&map.regions()[i])])
                    .with_colors([color(colors::PLANNED_STEP)])
                    .with_radii([0.004]),
            )?,
            None => self
                .rec
                .log(paths::FOOTHOLD_CHOSEN, &rerun::Clear::flat())?,
        }
        Ok(())
    }

    /// The 3D entities of one kept tick: the links, CoM, DCM, VRP, footsteps, contact forces.
    fn log_world(&mut self, model: &RobotModel, f: &TickRecord) -> anyhow::Result<()> {
        let (rec, s) = (&self.rec, &f.stepper);
        for (link, pose) in model.links().iter().zip(&f.link_poses) {
            rec.log(format!("{}/{}", paths::BOLT, link.name), &transform(pose))?;
        }
        let com = f.com.com;
        let dcm = s.dcm;
        rec.log(
            paths::COM,
            &rerun::Points3D::new([f32x3(&com)])
                .with_radii([0.012])
                .with_colors([color(colors::COM)]),
        )?;
        rec.log(
            paths::DCM,
            &rerun::Points3D::new([f32x3(&dcm)])
                .with_radii([0.01])
                .with_colors([color(colors::DCM)]),
        )?;
        if let Some(vrp) = s.vrp {
            rec.log(
                paths::VRP,
                &rerun::Points3D::new([f32x3(&vrp)])
                    .with_radii([0.01])
                    .with_colors([color(colors::VRP)]),
            )?;
        } else {
            rec.log(paths::VRP, &rerun::Clear::flat())?;
        }
        rec.log(
            paths::FOOTSTEPS_PAST,
            &rerun::Points3D::new(self.footsteps.positions().iter().map(f32x3))
                .with_radii([0.012])
                .with_colors([color(colors::PAST_STEP)]),
        )?;
        rec.log(
            paths::FOOTSTEPS_PLANNED,
            &rerun::Points3D::new([f32x3(&s.plan.next_foot)])
                .with_radii([0.015])
                .with_colors([color(colors::PLANNED_STEP)]),
        )?;
        for (name, contact) in paths::FEET
            .into_iter()
            .zip([f.contacts.left, f.contacts.right])
        {
            let path = format!("{}/{name}", paths::CONTACTS);
            match contact {
                Some(c) => rec.log(
                    path,
                    &rerun::Arrows3D::from_vectors([f32x3(&(FORCE_SCALE * c.force))])
                        .with_origins([f32x3(&c.point)])
                        .with_colors([color(colors::FORCE)]),
                )?,
                None => rec.log(path, &rerun::Clear::flat())?,
            }
        }
        Ok(())
    }

    /// The time series of one kept tick: Figs. 2–3, the contacts, the stepper, the constraint
    /// as realised, the torques.
    fn log_plots(&mut self, model: &RobotModel, f: &TickRecord) -> anyhow::Result<()> {
        let s = &f.stepper;
        let (com, dcm) = (f.com.com, s.dcm);
        for (name, contact) in paths::FEET
            .into_iter()
            .zip([f.contacts.left, f.contacts.right])
        {
            self.scalar(
                &format!("{}/{name}", paths::CONTACT_PLOT),
                f64::from(u8::from(contact.is_some())),
            )?;
        }
        let vrp = s.vrp.unwrap_or(Vector3::new(f64::NAN, f64::NAN, f64::NAN));
        for (k, axis) in paths::AXES.iter().enumerate() {
            self.scalar(&format!("{}/{axis}", paths::COM_PLOT), com[k])?;
            self.scalar(&format!("{}/{axis}", paths::DCM_PLOT), dcm[k])?;
            self.scalar(&format!("{}/{axis}", paths::VRP_PLOT), vrp[k])?;
        }
        self.scalar(paths::STEP_TIME, s.plan.step_time)?;
        let stepper = [
            s.plan.gamma,
            s.plan.ballistic_time,
            s.plan.dcm_offset.x,
            s.plan.dcm_offset.y,
            s.solve_time * 1e6,
        ];
        for (name, v) in paths::STEPPER_PLOTS.iter().zip(stepper) {
            self.scalar(&format!("{}/{name}", paths::STEPPER), v)?;
        }
        if let Some(error) = f.constraint_error() {
            self.scalar(paths::CONSTRAINT_ANGLE, error.angle_deg)?;
            self.scalar(paths::CONSTRAINT_MAGNITUDE, error.magnitude)?;
        }
        self.scalar(paths::ANGULAR_MOMENTUM, f.angular_momentum.norm())?;
        for (d, limit) in f.torque_limits.iter().enumerate() {
            let joint = &model.dof_joint(d).name;
            self.scalar(
                &format!("{}/{joint}/commanded", paths::TORQUE),
                f.wbc.torques[d],
            )?;
            self.scalar(
                &format!("{}/{joint}/applied", paths::TORQUE),
                f.applied_torques[d],
            )?;
            self.scalar(&format!("{}/{joint}/limit", paths::TORQUE), *limit)?;
        }
        Ok(())
    }
}

/// Calls `each` with every chunk of the recording (not the blueprint) in `path`.
fn for_each_chunk(path: &Path, mut each: impl FnMut(&rerun::log::Chunk)) -> anyhow::Result<()> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.with_context(|| format!("{} is not a valid recording", path.display()))?;
        if let LogMsg::ArrowMsg(store, arrow) = msg {
            if store.kind() != rerun::StoreKind::Recording {
                continue;
            }
            each(&Chunk::from_arrow_msg(&arrow)?);
        }
    }
    Ok(())
}

/// What a recording holds: each entity path of the recording (not the blueprint), with the
/// timelines it was logged on (empty for static data).
pub fn recorded_entities(
    path: &Path,
) -> anyhow::Result<std::collections::BTreeMap<String, std::collections::BTreeSet<String>>> {
    let mut entities =
        std::collections::BTreeMap::<String, std::collections::BTreeSet<String>>::new();
    for_each_chunk(path, |chunk| {
        let timelines = entities.entry(chunk.entity_path().to_string()).or_default();
        timelines.extend(chunk.timelines().keys().map(|t| t.to_string()));
    })?;
    Ok(entities)
}

/// The text of every event a recording logged on [`paths::EVENTS`], in the file's order.
pub fn recorded_events(path: &Path) -> anyhow::Result<Vec<String>> {
    let component = rerun::TextLog::descriptor_text().component;
    let mut events = Vec::new();
    for_each_chunk(path, |chunk| {
        if chunk.entity_path().to_string().trim_start_matches('/') == paths::EVENTS {
            for batch in chunk.iter_slices::<String>(component) {
                events.extend(batch.iter().map(|s| s.as_str().to_string()));
            }
        }
    })?;
    Ok(events)
}
