//! MuJoCo 3.17 (through mujoco-rs 7.0.0), the second engine, behind the `mujoco` feature: Bolt
//! built from the same [`RobotModel`] as the controller's, so that what is compared between the
//! engines is the engines.
//!
//! The model is generated MJCF, one body per link:
//! - the body's frame is the URDF joint's frame in its parent (`pos`, `quat`);
//! - its `inertial` is the link's mass, CoM and full inertia (`inertiafromgeom="false"`: shapes
//!   carry no mass, as in the URDF);
//! - a revolute joint is a `hinge` with its axis, range and the motor's armature;
//! - a fixed joint is a body without a joint;
//! - the root has a free joint.
//!
//! Every link's URDF collision shapes touch the ground and the balls, with the scenario's
//! friction and contact parameters, never each other (as in rapier). The ground is a plane, or
//! the terrain as an `hfield` with flat ground around its patch. A thrown ball is a free body:
//! MuJoCo's model is fixed once compiled, so a throw (and a ball's removal) rebuilds it and
//! carries the state over. Each joint has a `motor` whose `ctrlrange` is its torque limit, so
//! MuJoCo clamps as rapier's joint limit does.
//!
//! Coordinates: MuJoCo's free joint has qpos = (p, q_wxyz) and qvel = (v_world, ω_body). The
//! controller's ν = (v_B, ω_world, q̇), so ν = T·qvel with T = diag(1₃, R, P) (R the base's
//! rotation, P the joint order), and M_mujoco = Tᵀ·M·T.

use crate::robot::{JointKind, RobotModel, RobotState};
use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::fmt::Write;
use std::sync::Arc;

/// Why the MuJoCo model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MujocoError {
    /// MuJoCo refused the generated MJCF.
    #[error("MuJoCo refused Bolt's MJCF: {0}")]
    Model(String),
    /// A joint of the robot model is missing from the MuJoCo model.
    #[error("the MuJoCo model has no joint `{0}`")]
    Joint(String),
    /// The library that was loaded is not the one mujoco-rs binds.
    #[error("MuJoCo {found} was loaded, gaitlab needs 3.17.0 (run `source scripts/mujoco-env.sh`)")]
    Version {
        /// `mj_version()` of the library, e.g. 3017000.
        found: i32,
    },
}

/// What the generated model takes besides the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct MujocoSettings {
    /// Time step [s].
    pub dt: f64,
    /// Gravity, pointing down [m/s²].
    pub gravity: f64,
    /// Sliding friction coefficient of every contact.
    pub friction: f64,
    /// Rotor inertia added to every joint [kg·m²].
    pub armature: f64,
    /// Viscous damping of every joint [N·m·s/rad].
    pub joint_damping: f64,
    /// Torque limit of each joint, by degree of freedom [N·m].
    pub torque_limits: Vec<f64>,
    /// The contact and solver parameters of every contact (robot, ground, balls).
    pub contact: super::MujocoContact,
    /// The ground's heightfield; a plane at z = 0 without one.
    pub terrain: Option<super::Terrain>,
    /// Thrown balls, free bodies.
    pub balls: Vec<BallBody>,
}

/// A thrown ball: a free body with a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallBody {
    /// Where it was thrown from, its pose in the MJCF; the world sets each ball's state after
    /// every build [m].
    pub position: Vector3<f64>,
    /// Mass [kg].
    pub mass: f64,
    /// Radius [m].
    pub radius: f64,
}

/// What collides with what (MJCF's contype and conaffinity bits): the ground with the robot and
/// the balls, the balls with the robot; never the robot with itself (rapier's multibody is built
/// with self-contacts off) nor a ball with a ball.
const GROUND_BITS: (u32, u32) = (1, 0);
const ROBOT_BITS: (u32, u32) = (2, 1);
const BALL_BITS: (u32, u32) = (4, 3);

/// solref and solimp as MJCF attributes.
fn contact_attributes(c: &super::MujocoContact) -> String {
    let [a, b] = c.solref;
    let [d0, dw, w, m, p] = c.solimp;
    format!("solref=\"{a} {b}\" solimp=\"{d0} {dw} {w} {m} {p}\"")
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> String {
    format!("{} {} {} {}", q.w, q.i, q.j, q.k)
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

/// A shape as MJCF geom attributes (cylinders and capsules along z in both).
fn geom_shape(shape: &crate::robot::Shape) -> String {
    use crate::robot::Shape;
    match *shape {
        Shape::Box { half_extents } => format!("type=\"box\" size=\"{}\"", vec3(&half_extents)),
        Shape::Cylinder { radius, length } => {
            format!("type=\"cylinder\" size=\"{radius} {}\"", length / 2.0)
        }
        Shape::Capsule { radius, length } => {
            format!("type=\"capsule\" size=\"{radius} {}\"", length / 2.0)
        }
        Shape::Sphere { radius } => format!("type=\"sphere\" size=\"{radius}\""),
    }
}

/// The terrain's lowest height and its span [m]: MuJoCo scales elevations in [0, 1] by the
/// span and puts the geom's origin at the lowest point.
fn elevation_range(t: &super::HeightField) -> (f64, f64) {
    let lo = t.heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = t.heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // A flat field still needs a positive elevation scale.
    (lo, (hi - lo).max(1e-6))
}

/// The terrain's hfield asset: its grid and size only. The heights are written into the
/// compiled model ([`fill_hfield`]), since several megabytes of MJCF text would be parsed again
/// at every rebuild.
fn hfield(t: &super::HeightField) -> String {
    let (_, span) = elevation_range(t);
    let half = t.half_side();
    format!(
        "    <hfield name=\"terrain\" nrow=\"{n}\" ncol=\"{n}\" size=\"{half} {half} {span} 0.1\"/>",
        n = t.samples
    )
}

/// Writes the terrain's heights into the compiled model's hfield, normalised to [0, 1]. MuJoCo's
/// `hfield_data` rows run along +y from −size, as [`super::HeightField`]'s (MJCF's `elevation`
/// attribute would be an image, its first row at +y).
fn fill_hfield(mj: &mut MjModel, t: &super::HeightField) {
    let (lo, span) = elevation_range(t);
    for (d, h) in mj.hfield_data_mut().iter_mut().zip(&t.heights) {
        *d = ((h - lo) / span) as f32;
    }
}

/// Bolt's MJCF, generated from `model` (see the module doc).
pub fn mjcf(model: &RobotModel, settings: &MujocoSettings) -> String {
    let mut xml = String::new();
    let _ = writeln!(xml, "<mujoco model=\"{}\">", model.name());
    let _ = writeln!(
        xml,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>"
    );
    let c = &settings.contact;
    let cone = match c.cone {
        super::MujocoCone::Pyramidal => "pyramidal",
        super::MujocoCone::Elliptic => "elliptic",
    };
    let solver = match c.solver {
        super::MujocoSolver::Pgs => "PGS",
        super::MujocoSolver::Cg => "CG",
        super::MujocoSolver::Newton => "Newton",
    };
    let _ = writeln!(
        xml,
        "  <option timestep=\"{}\" gravity=\"0 0 {}\" cone=\"{cone}\" solver=\"{solver}\" \
         iterations=\"{}\"/>",
        settings.dt, -settings.gravity, c.iterations
    );
    let _ = writeln!(
        xml,
        "  <default><geom friction=\"{} 0.005 0.0001\" {}/></default>",
        settings.friction,
        contact_attributes(&settings.contact)
    );
    let (ct, ca) = GROUND_BITS;
    let ground = match &settings.terrain {
        None => format!(
            "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" contype=\"{ct}\" \
             conaffinity=\"{ca}\" group=\"0\"/>"
        ),
        Some(t) => {
            let mut geoms = String::new();
            if let Some(f) = &t.field {
                let (lowest, _) = elevation_range(f);
                let _ = writeln!(xml, "  <asset>\n{}\n  </asset>", hfield(f));
                let _ = write!(
                    geoms,
                    "    <geom name=\"ground\" type=\"hfield\" hfield=\"terrain\" \
                     pos=\"0 0 {lowest}\" contype=\"{ct}\" conaffinity=\"{ca}\" group=\"0\"/>"
                );
            }
            // The boxes: the flat ground around a patch, stair steps, stones, a pit's floor.
            for b in &t.blocks {
                let (c, h) = (b.centre, b.half);
                let _ = write!(
                    geoms,
                    "\n    <geom type=\"box\" pos=\"{} {} {}\" size=\"{} {} {}\" contype=\"{ct}\" \
                     conaffinity=\"{ca}\" group=\"0\"/>",
                    c[0], c[1], c[2], h[0], h[1], h[2]
                );
            }
            geoms
        }
    };
    let _ = writeln!(xml, "  <worldbody>\n{ground}");
    body(model, settings, model.root(), None, 2, &mut xml);
    let (ct, ca) = BALL_BITS;
    for (k, b) in settings.balls.iter().enumerate() {
        let inertia = 0.4 * b.mass * b.radius * b.radius;
        let _ = writeln!(
            xml,
            "    <body name=\"ball{k}\" pos=\"{}\">\n      <freejoint name=\"ball{k}\"/>\n      \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{inertia} {inertia} {inertia}\"/>\n      \
             <geom type=\"sphere\" size=\"{}\" contype=\"{ct}\" conaffinity=\"{ca}\" group=\"2\"/>\n    \
             </body>",
            vec3(&b.position),
            b.mass,
            b.radius
        );
    }
    let _ = writeln!(xml, "  </worldbody>");
    let _ = writeln!(xml, "  <actuator>");
    for joint in model.joints() {
        if let (JointKind::Revolute { .. }, Some(dof)) = (joint.kind, joint.dof) {
            let limit = settings.torque_limits[dof];
            let _ = writeln!(
                xml,
                "    <motor name=\"{0}\" joint=\"{0}\" ctrlrange=\"{1} {2}\"/>",
                joint.name, -limit, limit
            );
        }
    }
    let _ = writeln!(xml, "  </actuator>");
    let _ = writeln!(xml, "</mujoco>");
    xml
}

/// One link's body and, recursively, its children's.
fn body(
    model: &RobotModel,
    settings: &MujocoSettings,
    link: usize,
    origin: Option<&Isometry3<f64>>,
    depth: usize,
    xml: &mut String,
) {
    let pad = "  ".repeat(depth);
    let l = &model.links()[link];
    let pose = origin.copied().unwrap_or(Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.0),
        UnitQuaternion::identity(),
    ));
    let _ = writeln!(
        xml,
        "{pad}<body name=\"{}\" pos=\"{}\" quat=\"{}\">",
        l.name,
        vec3(&pose.translation.vector),
        quat_wxyz(&pose.rotation)
    );
    if origin.is_none() {
        let _ = writeln!(xml, "{pad}  <freejoint name=\"root\"/>");
    }
    if let Some(j) = l.parent_joint.map(|j| &model.joints()[j])
        && let JointKind::Revolute { axis, range, .. } = j.kind
    {
        let _ = writeln!(
            xml,
            "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\" armature=\"{}\" \
             damping=\"{}\"/>",
            j.name,
            vec3(&axis),
            range[0],
            range[1],
            settings.armature,
            settings.joint_damping
        );
    }
    if l.mass > 0.0 {
        let i = &l.inertia;
        let _ = writeln!(
            xml,
            "{pad}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            vec3(&l.com),
            l.mass,
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
    }
    let (ct, ca) = ROBOT_BITS;
    for c in &l.collisions {
        let _ = writeln!(
            xml,
            "{pad}  <geom {} pos=\"{}\" quat=\"{}\" contype=\"{ct}\" conaffinity=\"{ca}\" group=\"1\"/>",
            geom_shape(&c.shape),
            vec3(&c.origin.translation.vector),
            quat_wxyz(&c.origin.rotation)
        );
    }
    for j in model.joints().iter().filter(|j| j.parent == link) {
        body(model, settings, j.child, Some(&j.origin), depth + 1, xml);
    }
    let _ = writeln!(xml, "{pad}</body>");
}

/// Bolt in MuJoCo: the model, its data, and where each of the controller's degrees of freedom
/// lives in MuJoCo's qpos and qvel.
pub struct MujocoSim {
    data: MjData<Arc<MjModel>>,
    /// (qpos address, qvel address) of each degree of freedom, in the controller's order.
    dofs: Vec<(usize, usize)>,
    /// The motor of each degree of freedom.
    actuators: Vec<usize>,
    /// (qpos address, qvel address) of each ball's free joint, in the settings' order.
    balls: Vec<(usize, usize)>,
}

/// A ball's free-joint state: position [m], orientation (w, x, y, z), linear velocity [m/s],
/// angular velocity in its own frame [rad/s], as MuJoCo holds them.
pub type BallState = ([f64; 7], [f64; 6]);

impl MujocoSim {
    /// Builds Bolt in MuJoCo from the controller's model.
    pub fn new(model: &RobotModel, settings: &MujocoSettings) -> Result<Self, MujocoError> {
        let found = unsafe { mujoco_rs::mujoco_c::mj_version() };
        if found != 3017 && found != 3_017_000 {
            return Err(MujocoError::Version { found });
        }
        let mut mj = MjModel::from_xml_string(&mjcf(model, settings))
            .map_err(|e| MujocoError::Model(e.to_string()))?;
        if let Some(f) = settings.terrain.as_ref().and_then(|t| t.field.as_ref()) {
            fill_hfield(&mut mj, f);
        }
        let mut dofs = vec![(0, 0); model.dof_count()];
        let mut actuators = vec![0; model.dof_count()];
        for joint in model.joints() {
            if let Some(dof) = joint.dof {
                let missing = || MujocoError::Joint(joint.name.clone());
                let id = mj
                    .name_to_id(MjtObjBase::mjOBJ_JOINT, &joint.name)
                    .ok_or_else(missing)?;
                dofs[dof] = (mj.jnt_qposadr()[id] as usize, mj.jnt_dofadr()[id] as usize);
                actuators[dof] = mj
                    .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &joint.name)
                    .ok_or_else(missing)?;
            }
        }
        let balls = (0..settings.balls.len())
            .map(|k| {
                let name = format!("ball{k}");
                let id = mj
                    .name_to_id(MjtObjBase::mjOBJ_JOINT, &name)
                    .ok_or(MujocoError::Joint(name))?;
                Ok((mj.jnt_qposadr()[id] as usize, mj.jnt_dofadr()[id] as usize))
            })
            .collect::<Result<_, MujocoError>>()?;
        let mut data = MjData::new(Arc::new(mj));
        // The poses of the initial state, for a ray before the first step.
        data.forward();
        Ok(Self {
            data,
            dofs,
            actuators,
            balls,
        })
    }

    /// Ball `k`'s state.
    pub fn ball(&self, k: usize) -> BallState {
        let (p, v) = self.balls[k];
        let (mut pos, mut vel) = ([0.0; 7], [0.0; 6]);
        pos.copy_from_slice(&self.data.qpos()[p..p + 7]);
        vel.copy_from_slice(&self.data.qvel()[v..v + 6]);
        (pos, vel)
    }

    /// Sets ball `k`'s state and runs the forward pass.
    pub fn set_ball(&mut self, k: usize, (pos, vel): &BallState) {
        let (p, v) = self.balls[k];
        self.data.qpos_mut()[p..p + 7].copy_from_slice(pos);
        self.data.qvel_mut()[v..v + 6].copy_from_slice(vel);
        self.data.forward();
    }

    /// Sets MuJoCo's state to `state` and runs its forward pass.
    pub fn set_state(&mut self, state: &RobotState) {
        let p = state.world_T_base.translation.vector;
        let r = state.world_T_base.rotation;
        let omega_body = r.inverse() * state.base_angular_velocity;
        {
            let qpos = self.data.qpos_mut();
            qpos[..3].copy_from_slice(p.as_slice());
            qpos[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
            for (k, &(a, _)) in self.dofs.iter().enumerate() {
                qpos[a] = state.q[k];
            }
        }
        {
            let qvel = self.data.qvel_mut();
            qvel[..3].copy_from_slice(state.base_linear_velocity.as_slice());
            qvel[3..6].copy_from_slice(omega_body.as_slice());
            for (k, &(_, a)) in self.dofs.iter().enumerate() {
                qvel[a] = state.qd[k];
            }
        }
        self.data.forward();
    }

    /// One step with joint torques `torques` [N·m], by degree of freedom (the motors clamp
    /// them to their ctrlrange).
    pub fn step(&mut self, torques: &[f64]) {
        let ctrl = self.data.ctrl_mut();
        for (&a, &t) in self.actuators.iter().zip(torques) {
            ctrl[a] = t;
        }
        self.data.step();
    }

    /// The state, as the controller's [`RobotState`].
    pub fn state(&self) -> RobotState {
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            qpos[3], qpos[4], qpos[5], qpos[6],
        ));
        let mut state = RobotState::at_rest(
            Isometry3::from_parts(Translation3::new(qpos[0], qpos[1], qpos[2]), rotation),
            self.dofs
                .iter()
                .map(|&(a, _)| qpos[a])
                .collect::<crate::robot::JointVector>(),
        );
        state.base_linear_velocity = Vector3::new(qvel[0], qvel[1], qvel[2]);
        state.base_angular_velocity = rotation * Vector3::new(qvel[3], qvel[4], qvel[5]);
        state.qd = self.dofs.iter().map(|&(_, a)| qvel[a]).collect();
        state
    }

    /// The first geom of the `group` (0 the ground, 1 the robot, 2 the balls) that a ray from
    /// `origin` along the unit `direction` meets, and how far away [m] (MuJoCo's `mj_ray`;
    /// `statics`: whether geoms of the world body count).
    fn ray(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        group: usize,
        statics: bool,
    ) -> Option<(usize, f64)> {
        let mut groups = [0u8; 6];
        groups[group] = 1;
        let mut geom = -1;
        // SAFETY: the model and data are MuJoCo's own, alive for the call; mj_ray only reads
        // them and writes `geom`; the normal is not asked for.
        let distance = unsafe {
            mujoco_rs::mujoco_c::mj_ray(
                self.data.model().ffi(),
                self.data.ffi(),
                &[origin.x, origin.y, origin.z],
                &[direction.x, direction.y, direction.z],
                groups.as_ptr(),
                statics,
                -1,
                &mut geom,
                std::ptr::null_mut(),
            )
        };
        (geom >= 0 && distance >= 0.0).then_some((geom as usize, distance))
    }

    /// The ground's height under (x, y), as MuJoCo's ray from 10 m above finds it [m]; `None`
    /// off the ground.
    pub fn ground_height(&self, x: f64, y: f64) -> Option<f64> {
        let top = 10.0;
        self.ray(&Vector3::new(x, y, top), &-Vector3::z(), 0, true)
            .map(|(_, d)| top - d)
    }

    /// The summed normal force of every contact of the last step [N].
    pub fn normal_force(&self) -> f64 {
        (0..self.data.ncon() as usize)
            .map(|i| self.data.contact_force(i)[0])
            .sum()
    }

    /// MuJoCo's mass matrix of the last [`Self::set_state`], in the controller's ν
    /// (the module doc): T⁻ᵀ·M_mujoco·T⁻¹.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let all = self.data.model().ffi().nv as usize;
        let mut full = vec![0.0; all * all];
        self.data
            .full_m(&mut full)
            .expect("a buffer of nv × nv for mj_fullM");
        // The robot's block: its free joint and hinges come first, the balls after.
        let nv = 6 + self.dofs.len();
        let m = DMatrix::from_row_slice(all, all, &full)
            .view((0, 0), (nv, nv))
            .into_owned();
        // qvel = T⁻¹·ν: v the same, ω_body = Rᵀ·ω_world, the joints by address.
        let mut t_inv = DMatrix::zeros(nv, nv);
        let r = self.state().world_T_base.rotation.to_rotation_matrix();
        for i in 0..3 {
            t_inv[(i, i)] = 1.0;
            for j in 0..3 {
                t_inv[(3 + i, 3 + j)] = r[(j, i)];
            }
        }
        for (k, &(_, a)) in self.dofs.iter().enumerate() {
            t_inv[(a, 6 + k)] = 1.0;
        }
        t_inv.transpose() * m * t_inv
    }
}

/// Who owns a geom of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owner {
    Ground,
    Link(usize),
    Ball,
}

/// A ball in flight.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Thrown {
    /// When it is removed [s].
    expires: f64,
}

/// Bolt's world in MuJoCo, as the runner steps it: the same calls as rapier's [`super::Sim`].
pub struct MujocoWorld {
    config: super::SimConfig,
    /// The robot, kept to rebuild the model when a ball comes or goes.
    model: RobotModel,
    settings: MujocoSettings,
    sim: MujocoSim,
    time: f64,
    /// The body of each model link.
    bodies: Vec<usize>,
    /// The owner of each geom, by geom id.
    owners: Vec<Owner>,
    feet: [usize; 2],
    torque_limits: Vec<f64>,
    applied: Vec<f64>,
    /// (body, force [N], point [m]) to apply during the next step.
    pending: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    /// The balls in flight, in the settings' order.
    thrown: Vec<Thrown>,
}

impl MujocoWorld {
    /// Builds the world with the robot in `initial`, at rest.
    pub fn new(
        robot: &crate::robot::RobotDescription,
        config: super::SimConfig,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, super::SimError> {
        let terrain = super::Terrain::for_sim(config.terrain.as_ref())?;
        Self::with_terrain(robot, config, terrain, initial, left_foot, right_foot)
    }

    /// [`Self::new`] on `terrain`, built from `config.terrain` already.
    pub(super) fn with_terrain(
        robot: &crate::robot::RobotDescription,
        config: super::SimConfig,
        terrain: Option<super::Terrain>,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, super::SimError> {
        config.validate()?;
        let model = &robot.model;
        let feet = super::world::foot_links(robot, left_foot, right_foot)?;
        let torque_limits = config.torque_limits(model);
        let settings = MujocoSettings {
            dt: config.dt,
            gravity: config.gravity,
            friction: config.friction,
            armature: config.armature,
            joint_damping: config.joint_damping,
            torque_limits: torque_limits.clone(),
            contact: config.mujoco,
            // rapier's terrain, sampled as rapier samples it.
            terrain,
            balls: Vec::new(),
        };
        let mut sim = MujocoSim::new(model, &settings).map_err(mujoco_error)?;
        sim.set_state(initial);
        let (bodies, owners) = owners(model, &sim, &robot.source)?;
        Ok(Self {
            config,
            model: model.clone(),
            settings,
            sim,
            time: 0.0,
            bodies,
            owners,
            feet,
            applied: vec![0.0; model.dof_count()],
            torque_limits,
            pending: Vec::new(),
            thrown: Vec::new(),
        })
    }

    /// Rebuilds MuJoCo's model from the settings (a ball came or went) and carries over the
    /// robot's state, its controls and its part of the solver's warm start, and the state of
    /// the balls listed in `kept` (old indices) as the first balls of the new model.
    fn rebuild(&mut self, kept: &[usize]) -> Result<(), super::SimError> {
        let robot = self.sim.state();
        let balls: Vec<BallState> = kept.iter().map(|&k| self.sim.ball(k)).collect();
        let mut sim = MujocoSim::new(&self.model, &self.settings).map_err(mujoco_error)?;
        let nv = 6 + self.model.dof_count();
        sim.data.qacc_warmstart_mut()[..nv].copy_from_slice(&self.sim.data.qacc_warmstart()[..nv]);
        sim.data.ctrl_mut().copy_from_slice(self.sim.data.ctrl());
        sim.set_state(&robot);
        for (k, b) in balls.iter().enumerate() {
            sim.set_ball(k, b);
        }
        let (bodies, owners) = owners(&self.model, &sim, "the rebuilt model")?;
        self.sim = sim;
        self.bodies = bodies;
        self.owners = owners;
        Ok(())
    }

    /// Removes the balls whose time is up, before a step (so that the last step's contacts
    /// stay readable until the next). Should the smaller model not compile, which it did with
    /// the balls, they stay for good.
    fn remove_expired(&mut self) {
        if !self.thrown.iter().any(|b| b.expires <= self.time) {
            return;
        }
        let kept: Vec<usize> = (0..self.thrown.len())
            .filter(|&k| self.thrown[k].expires > self.time)
            .collect();
        let balls = kept.iter().map(|&k| self.settings.balls[k]).collect();
        let all = std::mem::replace(&mut self.settings.balls, balls);
        if self.rebuild(&kept).is_ok() {
            self.thrown = kept.iter().map(|&k| self.thrown[k]).collect();
        } else {
            self.settings.balls = all;
            self.thrown
                .iter_mut()
                .for_each(|b| b.expires = f64::INFINITY);
        }
    }

    /// Settings.
    pub fn config(&self) -> &super::SimConfig {
        &self.config
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The terrain, if the ground is not flat.
    pub fn terrain(&self) -> Option<&super::Terrain> {
        self.settings.terrain.as_ref()
    }

    /// Ground height at (x, y) [m].
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        self.terrain().map_or(0.0, |t| t.height_at(x, y))
    }

    /// The torque limit of each joint [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        &self.torque_limits
    }

    /// Sets the torque limit of every joint, up to the motors' ctrlrange [N·m].
    pub(crate) fn set_torque_limit(&mut self, limit: f64) -> Result<(), super::SimError> {
        super::world::SIM.check("torque_limit", limit, "positive", limit > 0.0)?;
        if self
            .settings
            .torque_limits
            .iter()
            .any(|&c| limit > c + 1e-12)
        {
            return Err(super::SimError::Unsupported {
                engine: "MuJoCo",
                what: "raise a torque limit above the one its motors were built with",
            });
        }
        self.torque_limits.fill(limit);
        self.config.torque_limit = Some(limit);
        Ok(())
    }

    /// The torques applied in the last step, after clamping [N·m].
    pub fn applied_torques(&self) -> &[f64] {
        &self.applied
    }

    /// What the robot's sensors read.
    pub fn measure(&self, _model: &RobotModel) -> RobotState {
        self.sim.state()
    }

    /// World pose of every link, by model link index.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        let (xpos, xquat) = (self.sim.data.xpos(), self.sim.data.xquat());
        self.bodies
            .iter()
            .map(|&b| {
                let (p, q) = (xpos[b], xquat[b]);
                Isometry3::from_parts(
                    Translation3::new(p[0], p[1], p[2]),
                    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        q[0], q[1], q[2], q[3],
                    )),
                )
            })
            .collect()
    }

    /// Applies `impulse` [N·s] at `point` (world) on `link`, spread over the next step.
    pub fn push_link(&mut self, link: usize, point: Vector3<f64>, impulse: Vector3<f64>) {
        self.pending
            .push((self.bodies[link], impulse / self.config.dt, point));
    }

    /// Throws a ball of `mass` [kg] and `radius` [m] from `from` with `velocity` [m/s]; it is
    /// removed after `lifetime` seconds.
    pub fn throw_ball(
        &mut self,
        from: Vector3<f64>,
        velocity: Vector3<f64>,
        mass: f64,
        radius: f64,
        lifetime: f64,
    ) -> Result<(), super::SimError> {
        self.settings.balls.push(BallBody {
            position: from,
            mass,
            radius,
        });
        let kept: Vec<usize> = (0..self.thrown.len()).collect();
        if let Err(e) = self.rebuild(&kept) {
            self.settings.balls.pop();
            return Err(e);
        }
        let k = self.thrown.len();
        let state = (
            [from.x, from.y, from.z, 1.0, 0.0, 0.0, 0.0],
            [velocity.x, velocity.y, velocity.z, 0.0, 0.0, 0.0],
        );
        self.sim.set_ball(k, &state);
        self.thrown.push(Thrown {
            expires: self.time + lifetime,
        });
        Ok(())
    }

    /// Balls in flight: centre [m] and radius [m].
    pub fn balls(&self) -> Vec<(Vector3<f64>, f64)> {
        (0..self.thrown.len())
            .map(|k| {
                let (p, _) = self.sim.ball(k);
                (
                    Vector3::new(p[0], p[1], p[2]),
                    self.settings.balls[k].radius,
                )
            })
            .collect()
    }

    /// The first robot link hit by a ray from `origin` along `direction` within `max` metres:
    /// the link's index and the hit point, world frame (MuJoCo's `mj_ray` on the robot's geoms).
    pub fn ray_cast(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        max: f64,
    ) -> Option<(usize, Vector3<f64>)> {
        let norm = direction.norm();
        if !(norm.is_finite() && norm > 0.0 && origin.iter().all(|v| v.is_finite())) {
            return None;
        }
        let dir = direction / norm;
        // The robot's geoms; no geom of the world body (the ground).
        let (geom, distance) = self.sim.ray(origin, &dir, 1, false)?;
        if distance > max {
            return None;
        }
        match self.owners.get(geom) {
            Some(&Owner::Link(link)) => Some((link, origin + dir * distance)),
            _ => None,
        }
    }

    /// What touches the ground and what the balls touch, from the last step's contacts.
    pub fn contacts(&self) -> super::ContactReport {
        let mut report = super::ContactReport::default();
        let mut sums = [(Vector3::zeros(), Vector3::zeros(), 0usize); 2];
        let data = &self.sim.data;
        let owner = |g: i32| self.owners.get(g as usize).copied();
        for (i, c) in data.contact().iter().enumerate() {
            let (link, sign, ground) = match (owner(c.geom1), owner(c.geom2)) {
                (Some(Owner::Ground), Some(Owner::Link(l))) => (l, 1.0, true),
                (Some(Owner::Link(l)), Some(Owner::Ground)) => (l, -1.0, true),
                (Some(Owner::Ball), Some(Owner::Link(l)))
                | (Some(Owner::Link(l)), Some(Owner::Ball)) => (l, 1.0, false),
                _ => continue,
            };
            if !ground {
                if !report.ball_hits.contains(&link) {
                    report.ball_hits.push(link);
                }
                continue;
            }
            let Some(k) = self.feet.iter().position(|&f| f == link) else {
                if !report.other_links.contains(&link) {
                    report.other_links.push(link);
                }
                continue;
            };
            // The force in the contact frame (normal first) acts on geom2 along the frame.
            let f = data.contact_force(i);
            let r = &c.frame;
            let world = Vector3::new(
                f[0] * r[0] + f[1] * r[3] + f[2] * r[6],
                f[0] * r[1] + f[1] * r[4] + f[2] * r[7],
                f[0] * r[2] + f[1] * r[5] + f[2] * r[8],
            );
            sums[k].0 += Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
            sums[k].1 += sign * world;
            sums[k].2 += 1;
        }
        let foot = |(p, f, n): (Vector3<f64>, Vector3<f64>, usize)| {
            (n > 0).then(|| super::FootContact {
                point: p / n as f64,
                force: f,
            })
        };
        report.left = foot(sums[0]);
        report.right = foot(sums[1]);
        report
    }

    /// One step with joint torques `torques` [N·m], clamped to the limits.
    pub fn step(&mut self, _model: &RobotModel, torques: &[f64]) {
        self.remove_expired();
        for ((a, &t), &l) in self
            .applied
            .iter_mut()
            .zip(torques)
            .zip(&self.torque_limits)
        {
            *a = t.clamp(-l, l);
        }
        let pushed = !self.pending.is_empty();
        for (b, force, point) in self.pending.drain(..) {
            let c = Vector3::from(self.sim.data.xipos()[b]);
            let torque = (point - c).cross(&force);
            let xfrc = &mut self.sim.data.xfrc_applied_mut()[b];
            for k in 0..3 {
                xfrc[k] += force[k];
                xfrc[3 + k] += torque[k];
            }
        }
        self.sim.step(&self.applied);
        if pushed {
            self.sim
                .data
                .xfrc_applied_mut()
                .iter_mut()
                .for_each(|f| *f = [0.0; 6]);
        }
        // mj_step leaves the poses of the state it started from; the contacts and their forces
        // stay those of the step just taken, as in rapier's report.
        self.sim.data.kinematics();
        self.time += self.config.dt;
    }
}

fn mujoco_error(e: MujocoError) -> super::SimError {
    super::SimError::Mujoco(e.to_string())
}

/// The body of each model link and the owner of each geom.
fn owners(
    model: &RobotModel,
    sim: &MujocoSim,
    source: &str,
) -> Result<(Vec<usize>, Vec<Owner>), super::SimError> {
    let mj = sim.data.model();
    let bodies = model
        .links()
        .iter()
        .map(|l| {
            mj.name_to_id(MjtObjBase::mjOBJ_BODY, &l.name)
                .ok_or_else(|| super::SimError::MissingLink {
                    source_name: source.into(),
                    link: l.name.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let owners = mj
        .geom_bodyid()
        .iter()
        .map(|&b| match bodies.iter().position(|&x| x == b as usize) {
            Some(link) => Owner::Link(link),
            None if b == 0 => Owner::Ground,
            None => Owner::Ball,
        })
        .collect();
    Ok((bodies, owners))
}
