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
    /// Torque limit of each joint, by degree of freedom [N·m].
    pub torque_limits: Vec<f64>,
    /// The feet: the links whose spheres touch the ground.
    pub feet: Vec<usize>,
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
         contype=\"1\" conaffinity=\"1\"/>",
        settings.friction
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
            "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\" armature=\"{}\"/>",
            j.name,
            vec3(&axis),
            range[0],
            range[1],
            settings.armature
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
                     0.0001\" contype=\"1\" conaffinity=\"1\"/>",
                    vec3(&v.origin.translation.vector),
                    settings.friction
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
    pub fn mass_matrix(&self, state: &RobotState) -> DMatrix<f64> {
        let nv = 6 + self.dofs.len();
        let mut full = vec![0.0; nv * nv];
        self.data
            .full_m(&mut full)
            .expect("a buffer of nv × nv for mj_fullM");
        let m = DMatrix::from_row_slice(nv, nv, &full);
        // qvel = T⁻¹·ν: v the same, ω_body = Rᵀ·ω_world, the joints by address.
        let mut t_inv = DMatrix::zeros(nv, nv);
        let r = state.world_T_base.rotation.to_rotation_matrix();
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
