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
//! Only the feet's spheres touch the ground, with the scenario's friction. Each joint has a
//! `motor` whose `ctrlrange` is its torque limit, so MuJoCo clamps as rapier's joint limit does.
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
    /// Sliding friction coefficient of the feet on the ground.
    pub friction: f64,
    /// Rotor inertia added to every joint [kg·m²].
    pub armature: f64,
    /// Viscous damping of every joint [N·m·s/rad].
    pub joint_damping: f64,
    /// Torque limit of each joint, by degree of freedom [N·m].
    pub torque_limits: Vec<f64>,
    /// The feet: the links whose spheres touch the ground.
    pub feet: Vec<usize>,
    /// The contact parameters of the feet and the ground.
    pub contact: super::MujocoContact,
}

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

/// Bolt's MJCF, generated from `model` (see the module doc).
pub fn mjcf(model: &RobotModel, settings: &MujocoSettings) -> String {
    let mut xml = String::new();
    let _ = writeln!(xml, "<mujoco model=\"{}\">", model.name());
    let _ = writeln!(
        xml,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>"
    );
    let _ = writeln!(
        xml,
        "  <option timestep=\"{}\" gravity=\"0 0 {}\"/>",
        settings.dt, -settings.gravity
    );
    let _ = writeln!(xml, "  <worldbody>");
    let _ = writeln!(
        xml,
        "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" friction=\"{} 0.005 0.0001\" \
         contype=\"1\" conaffinity=\"1\" {}/>",
        settings.friction,
        contact_attributes(&settings.contact)
    );
    body(model, settings, model.root(), None, 2, &mut xml);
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
    if settings.feet.contains(&link) {
        for v in &l.visuals {
            if let crate::robot::Shape::Sphere { radius } = v.shape {
                let _ = writeln!(
                    xml,
                    "{pad}  <geom type=\"sphere\" size=\"{radius}\" pos=\"{}\" friction=\"{} 0.005 \
                     0.0001\" contype=\"1\" conaffinity=\"1\" {}/>",
                    vec3(&v.origin.translation.vector),
                    settings.friction,
                    contact_attributes(&settings.contact)
                );
            }
        }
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
}

impl MujocoSim {
    /// Builds Bolt in MuJoCo from the controller's model.
    pub fn new(model: &RobotModel, settings: &MujocoSettings) -> Result<Self, MujocoError> {
        let found = unsafe { mujoco_rs::mujoco_c::mj_version() };
        if found != 3017 && found != 3_017_000 {
            return Err(MujocoError::Version { found });
        }
        let mj = MjModel::from_xml_string(&mjcf(model, settings))
            .map_err(|e| MujocoError::Model(e.to_string()))?;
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
        Ok(Self {
            data: MjData::new(Arc::new(mj)),
            dofs,
            actuators,
        })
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

    /// The summed normal force of every contact of the last step [N].
    pub fn normal_force(&self) -> f64 {
        (0..self.data.ncon() as usize)
            .map(|i| self.data.contact_force(i)[0])
            .sum()
    }

    /// MuJoCo's mass matrix of the last [`Self::set_state`], in the controller's ν
    /// (the module doc): T⁻ᵀ·M_mujoco·T⁻¹.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let nv = 6 + self.dofs.len();
        let mut full = vec![0.0; nv * nv];
        self.data
            .full_m(&mut full)
            .expect("a buffer of nv × nv for mj_fullM");
        let m = DMatrix::from_row_slice(nv, nv, &full);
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

/// Bolt's world in MuJoCo, as the runner steps it: the same calls as rapier's [`super::Sim`].
pub struct MujocoWorld {
    config: super::SimConfig,
    sim: MujocoSim,
    time: f64,
    /// The body of each model link.
    bodies: Vec<usize>,
    /// The link of each geom that is a foot, by geom id.
    foot_geoms: Vec<Option<usize>>,
    feet: [usize; 2],
    torque_limits: Vec<f64>,
    /// The limit MuJoCo's motors clamp to, which a limit may not exceed [N·m].
    ctrl_limits: Vec<f64>,
    applied: Vec<f64>,
    /// (body, force [N], point [m]) to apply during the next step.
    pending: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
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
        use super::SimError;
        config.validate()?;
        if config.terrain.is_some() {
            return Err(SimError::Unsupported {
                engine: "MuJoCo",
                what: "simulate terrain yet (its heightfield is issue 18's next step)",
            });
        }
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
            feet: feet.to_vec(),
            contact: config.mujoco,
        };
        let mut sim =
            MujocoSim::new(model, &settings).map_err(|e| SimError::Mujoco(e.to_string()))?;
        let mj = sim.data.model().clone();
        let bodies = model
            .links()
            .iter()
            .map(|l| {
                mj.name_to_id(MjtObjBase::mjOBJ_BODY, &l.name)
                    .ok_or_else(|| SimError::MissingLink {
                        source_name: robot.source.clone(),
                        link: l.name.clone(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let foot_geoms = mj
            .geom_bodyid()
            .iter()
            .map(|&b| feet.iter().copied().find(|&f| bodies[f] == b as usize))
            .collect();
        sim.set_state(initial);
        Ok(Self {
            config,
            sim,
            time: 0.0,
            bodies,
            foot_geoms,
            feet,
            ctrl_limits: torque_limits.clone(),
            applied: vec![0.0; model.dof_count()],
            torque_limits,
            pending: Vec::new(),
        })
    }

    /// Settings.
    pub fn config(&self) -> &super::SimConfig {
        &self.config
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The terrain: none, the ground is flat.
    pub fn terrain(&self) -> Option<&super::Terrain> {
        None
    }

    /// The ground's height: 0, flat.
    pub fn ground_height(&self, _x: f64, _y: f64) -> f64 {
        0.0
    }

    /// The torque limit of each joint [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        &self.torque_limits
    }

    /// Sets the torque limit of every joint, up to the motors' ctrlrange [N·m].
    pub(crate) fn set_torque_limit(&mut self, limit: f64) -> Result<(), super::SimError> {
        super::world::SIM.check("torque_limit", limit, "positive", limit > 0.0)?;
        if self.ctrl_limits.iter().any(|&c| limit > c + 1e-12) {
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

    /// Picking by ray is not on MuJoCo yet: nothing is hit.
    pub fn ray_cast(
        &self,
        _origin: &Vector3<f64>,
        _direction: &Vector3<f64>,
        _max: f64,
    ) -> Option<(usize, Vector3<f64>)> {
        None
    }

    /// What touches the ground, from the last step's contacts: only the feet have geoms that
    /// collide.
    pub fn contacts(&self) -> super::ContactReport {
        let mut sums = [(Vector3::zeros(), Vector3::zeros(), 0usize); 2];
        let data = &self.sim.data;
        for (i, c) in data.contact().iter().enumerate() {
            let (g1, g2) = (c.geom1 as usize, c.geom2 as usize);
            let (foot, sign) = match (self.foot_geoms.get(g1), self.foot_geoms.get(g2)) {
                (_, Some(Some(f))) => (*f, 1.0),
                (Some(Some(f)), _) => (*f, -1.0),
                _ => continue,
            };
            // The force in the contact frame (normal first) acts on geom2 along the frame.
            let f = data.contact_force(i);
            let r = &c.frame;
            let world = Vector3::new(
                f[0] * r[0] + f[1] * r[3] + f[2] * r[6],
                f[0] * r[1] + f[1] * r[4] + f[2] * r[7],
                f[0] * r[2] + f[1] * r[5] + f[2] * r[8],
            );
            let k = usize::from(foot != self.feet[0]);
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
        super::ContactReport {
            left: foot(sums[0]),
            right: foot(sums[1]),
            other_links: Vec::new(),
            ball_hits: Vec::new(),
        }
    }

    /// One step with joint torques `torques` [N·m], clamped to the limits.
    pub fn step(&mut self, _model: &RobotModel, torques: &[f64]) {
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
