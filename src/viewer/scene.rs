//! What the renderer draws, as plain data built from a runner frame: instanced unit meshes with
//! a pose, a scale and a colour. No GPU here, so the scene is testable on its own.

use super::mesh::MeshKind;
use crate::robot::{Kinematics, RobotModel, Shape};
use crate::runner::{Runner, TickRecord};
use nalgebra::{Isometry3, Matrix4, Translation3, UnitQuaternion, Vector3};

/// Marker colours, shared with the plots and the recorder.
pub use crate::style::colors;

/// One drawn mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Which unit mesh.
    pub mesh: MeshKind,
    /// Model → world, scale included.
    pub model: Matrix4<f32>,
    /// Linear RGBA.
    pub color: [f32; 4],
    /// Whether it casts a ground shadow.
    pub shadow: bool,
    /// Drawn over everything (markers inside the robot stay visible, as in MuJoCo's viewer).
    pub overlay: bool,
}

/// A push to draw: an arrow that ends at the point it was applied to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushMark {
    /// Where it acted, world frame [m].
    pub point: Vector3<f64>,
    /// Its impulse [N·s] (or force [N] for a spring).
    pub vector: Vector3<f64>,
}

/// Everything to draw in one frame.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// The meshes.
    pub instances: Vec<Instance>,
    /// Where a following camera looks: the CoM [m].
    pub focus: Vector3<f32>,
    /// Height of the ground under the robot, where shadows fall: the stance foot's contact [m].
    pub ground: f32,
}

fn scaled(pose: &Isometry3<f64>, scale: Vector3<f64>) -> Matrix4<f32> {
    let m = pose.to_homogeneous() * Matrix4::new_nonuniform_scaling(&scale);
    m.cast::<f32>()
}

/// A pose whose z axis points along `dir`.
fn along(from: &Vector3<f64>, dir: &Vector3<f64>) -> Isometry3<f64> {
    // rotation_between has no answer for exactly opposite vectors: straight down.
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(Translation3::from(*from), rot)
}

impl Scene {
    fn add(&mut self, mesh: MeshKind, model: Matrix4<f32>, color: [f32; 4], shadow: bool) {
        self.instances.push(Instance {
            mesh,
            model,
            color,
            shadow,
            overlay: false,
        });
    }

    /// The outline of a foothold region, a thin bar along each edge just above its surface.
    pub(crate) fn outline(&mut self, region: &crate::footholds::Foothold, color: [f32; 4]) {
        let n = region.corners.len();
        let z = region.height + 0.002;
        for k in 0..n {
            let (a, b) = (region.corners[k], region.corners[(k + 1) % n]);
            let d = b - a;
            let mid = 0.5 * (a + b);
            let pose = Isometry3::from_parts(
                Translation3::new(mid.x, mid.y, z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.y.atan2(d.x)),
            );
            let m = scaled(&pose, Vector3::new(0.5 * d.norm(), 0.003, 0.002));
            self.add(MeshKind::Box, m, color, false);
        }
    }

    /// A sphere marker of radius `r` at `p`, drawn over the robot.
    pub fn marker(&mut self, p: &Vector3<f64>, r: f64, color: [f32; 4]) {
        let pose = Isometry3::translation(p.x, p.y, p.z);
        self.add(
            MeshKind::Sphere,
            scaled(&pose, Vector3::repeat(r)),
            color,
            false,
        );
        if let Some(last) = self.instances.last_mut() {
            last.overlay = true;
        }
    }

    /// A ball in the world (a solid sphere, with a shadow).
    pub fn ball(&mut self, p: &Vector3<f64>, r: f64) {
        let pose = Isometry3::translation(p.x, p.y, p.z);
        self.add(
            MeshKind::Sphere,
            scaled(&pose, Vector3::repeat(r)),
            colors::BALL,
            true,
        );
    }

    /// A flat disc on the ground at `p`.
    pub(crate) fn disc(&mut self, p: &Vector3<f64>, r: f64, color: [f32; 4]) {
        let pose = Isometry3::translation(p.x, p.y, p.z + 0.002);
        self.add(
            MeshKind::Cylinder,
            scaled(&pose, Vector3::new(r, r, 0.004)),
            color,
            false,
        );
    }

    /// An arrow from `from` along `v`, `length` long.
    pub fn arrow(&mut self, from: &Vector3<f64>, v: &Vector3<f64>, length: f64, color: [f32; 4]) {
        if length < 1e-4 || v.norm() < 1e-9 {
            return;
        }
        let dir = v.normalize();
        let head = (0.25 * length).min(0.04);
        let shaft = length - head;
        let r = 0.006;
        let mid = from + dir * (shaft / 2.0);
        self.add(
            MeshKind::Cylinder,
            scaled(&along(&mid, &dir), Vector3::new(r, r, shaft)),
            color,
            true,
        );
        let tip = from + dir * shaft;
        self.add(
            MeshKind::Cone,
            scaled(&along(&tip, &dir), Vector3::new(2.5 * r, 2.5 * r, head)),
            color,
            true,
        );
    }

    /// The robot's links at the state of `frame`.
    pub fn robot(&mut self, model: &RobotModel, kin: &mut Kinematics, frame: &TickRecord) {
        kin.update(model, &frame.state);
        for (i, link) in model.links().iter().enumerate() {
            let pose = kin.pose(i);
            for v in &link.visuals {
                let at = pose * v.origin;
                match v.shape {
                    Shape::Box { half_extents } => {
                        self.add(MeshKind::Box, scaled(&at, half_extents), v.rgba, true)
                    }
                    Shape::Cylinder { radius, length } => self.add(
                        MeshKind::Cylinder,
                        scaled(&at, Vector3::new(radius, radius, length)),
                        v.rgba,
                        true,
                    ),
                    Shape::Sphere { radius } => self.add(
                        MeshKind::Sphere,
                        scaled(&at, Vector3::repeat(radius)),
                        v.rgba,
                        true,
                    ),
                    Shape::Capsule { radius, length } => {
                        self.add(
                            MeshKind::Cylinder,
                            scaled(&at, Vector3::new(radius, radius, length)),
                            v.rgba,
                            true,
                        );
                        for end in [-0.5, 0.5] {
                            let cap = at * Isometry3::translation(0.0, 0.0, end * length);
                            self.add(
                                MeshKind::Sphere,
                                scaled(&cap, Vector3::repeat(radius)),
                                v.rgba,
                                true,
                            );
                        }
                    }
                }
            }
        }
    }

    /// The whole scene of one frame: robot, CoM/DCM/VRP, footsteps (`past` in order), the
    /// stance force, thrown balls and `pushes`.
    pub fn build(
        runner: &Runner,
        kin: &mut Kinematics,
        frame: &TickRecord,
        past: &[Vector3<f64>],
        pushes: &[PushMark],
    ) -> Self {
        let mut s = Scene::default();
        let model = &runner.robot().model;
        s.robot(model, kin, frame);
        let st = &frame.stepper;
        s.marker(&frame.com.com, 0.018, colors::COM);
        s.marker(&st.dcm, 0.014, colors::DCM);
        if let Some(vrp) = st.vrp {
            s.marker(&vrp, 0.012, colors::VRP);
        }
        for p in past {
            s.disc(p, 0.02, colors::PAST_STEP);
        }
        s.disc(&st.plan.next_foot, 0.025, colors::PLANNED_STEP);
        if let (Some(map), Some(choice)) = (runner.footholds(), st.footholds) {
            for &(i, cost) in choice.tried() {
                let color = match (choice.chosen == Some(i), cost) {
                    (true, _) => colors::PLANNED_STEP,
                    (false, Some(_)) => colors::FOOTHOLD_TRIED,
                    (false, None) => colors::FOOTHOLD_INFEASIBLE,
                };
                s.outline(&map.regions()[i], color);
            }
        }
        if let Some(f) = frame.wbc.stance_force {
            s.arrow(
                &st.stance_position,
                &f,
                crate::style::FORCE_SCALE * f.norm(),
                colors::FORCE,
            );
        }
        for (p, radius) in &frame.balls {
            s.ball(p, *radius);
        }
        for p in pushes {
            let length = (0.6 * p.vector.norm()).clamp(0.05, 0.3);
            let dir = p.vector.normalize();
            s.arrow(&(p.point - dir * length), &p.vector, length, colors::PUSH);
        }
        s.focus = frame.com.com.cast::<f32>();
        s.ground = st.stance_position.z as f32;
        s
    }
}
