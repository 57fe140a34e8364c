//! The kinematic tree and its kinematics.
//!
//! A link's frame is its parent's frame composed with the joint origin and the joint's rotation:
//! `world_T_child = world_T_parent · parent_T_joint · R(axis, q)`. Velocities run down the tree:
//! ω_child = ω_parent + a·q̇, v_child = v_parent + ω_parent × (p_child − p_parent), with the joint
//! at the child frame's origin. A point's Jacobian column for joint j is a_j × (p − p_j) when j is
//! an ancestor of the point's link.

use super::joints::{JointVector, MAX_DOFS};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

/// A primitive shape for collision and drawing, in its own frame (cylinders and capsules along z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these half extents [m].
    Box {
        /// Half extents along x, y, z [m].
        half_extents: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius [m].
        radius: f64,
        /// Length along z [m].
        length: f64,
    },
    /// A capsule along z; `length` is the cylinder part.
    Capsule {
        /// Radius [m].
        radius: f64,
        /// Length of the cylinder part along z [m].
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius [m].
        radius: f64,
    },
}

/// A visual shape of a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visual {
    /// The shape.
    pub shape: Shape,
    /// Pose of the shape in the link frame.
    pub origin: Isometry3<f64>,
    /// Colour, linear RGBA in [0, 1].
    pub rgba: [f32; 4],
}

/// A collision shape of a link (the URDF's `<collision>`): what an engine that builds its own
/// model of the robot (MuJoCo) gives the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// The shape.
    pub shape: Shape,
    /// Pose of the shape in the link frame.
    pub origin: Isometry3<f64>,
}

/// A rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkModel {
    /// URDF name.
    pub name: String,
    /// Mass [kg].
    pub mass: f64,
    /// CoM in the link frame [m].
    pub com: Vector3<f64>,
    /// Inertia about the CoM, link axes [kg·m²].
    pub inertia: Matrix3<f64>,
    /// The joint whose child this link is; `None` for the root (the floating base).
    pub parent_joint: Option<usize>,
    /// Shapes to draw.
    pub visuals: Vec<Visual>,
    /// Shapes that collide.
    pub collisions: Vec<Collision>,
}

/// What a joint allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// One rotational degree of freedom about `axis` (unit, joint frame).
    Revolute {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
        /// Torque limit from the URDF [N·m]; infinite for continuous joints.
        effort_limit: f64,
        /// Position range [rad].
        range: [f64; 2],
    },
    /// No motion.
    Fixed,
}

/// A joint between two links.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    /// URDF name.
    pub name: String,
    /// What it allows.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Index of its degree of freedom in q, for revolute joints.
    pub dof: Option<usize>,
}

/// An articulated robot with a floating base, built once from a URDF and shared by reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    name: String,
    links: Vec<LinkModel>,
    joints: Vec<JointModel>,
    root: usize,
    /// Links, parents before children.
    order: Vec<usize>,
    /// Joint index of each degree of freedom.
    dofs: Vec<usize>,
    total_mass: f64,
}

/// The measured state of a floating-base robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Pose of the root link in the world.
    pub world_T_base: Isometry3<f64>,
    /// Linear velocity of the root link's origin, world frame [m/s].
    pub base_linear_velocity: Vector3<f64>,
    /// Angular velocity of the root link, world frame [rad/s].
    pub base_angular_velocity: Vector3<f64>,
    /// Joint positions, by degree of freedom [rad].
    pub q: JointVector,
    /// Joint velocities, by degree of freedom [rad/s].
    pub qd: JointVector,
}

impl RobotState {
    /// The base's heading: its yaw about the world's z axis [rad].
    pub fn heading(&self) -> f64 {
        self.world_T_base.rotation.euler_angles().2
    }

    /// The base's heading less `reference`, wrapped into [−π, π) [rad].
    pub fn heading_from(&self, reference: f64) -> f64 {
        use std::f64::consts::{PI, TAU};
        (self.heading() - reference + PI).rem_euclid(TAU) - PI
    }

    /// The robot at rest with the base at `world_T_base` and the joints at `q`.
    pub fn at_rest(world_T_base: Isometry3<f64>, q: impl Into<JointVector>) -> Self {
        let q = q.into();
        Self {
            world_T_base,
            base_linear_velocity: Vector3::zeros(),
            base_angular_velocity: Vector3::zeros(),
            qd: JointVector::zeros(q.len()),
            q,
        }
    }
}

impl RobotModel {
    pub(super) fn assemble(
        name: String,
        links: Vec<LinkModel>,
        mut joints: Vec<JointModel>,
        root: usize,
    ) -> Result<Self, (String, String)> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        for (j, joint) in joints.iter().enumerate() {
            children[joint.parent].push(j);
        }
        let mut order = vec![root];
        let mut k = 0;
        while k < order.len() {
            for &j in &children[order[k]] {
                order.push(joints[j].child);
            }
            k += 1;
        }
        if order.len() != links.len() {
            let stray = (0..links.len())
                .find(|i| !order.contains(i))
                .unwrap_or(root);
            return Err((
                format!("link \"{}\"", links[stray].name),
                "is not reachable from the root: the joints form a cycle".into(),
            ));
        }
        let mut dofs = Vec::new();
        for (j, joint) in joints.iter_mut().enumerate() {
            if matches!(joint.kind, JointKind::Revolute { .. }) {
                if dofs.len() == MAX_DOFS {
                    return Err((
                        format!("joint \"{}\"", joint.name),
                        format!(
                            "the robot has more than {MAX_DOFS} moving joints, the most gaitlab handles"
                        ),
                    ));
                }
                joint.dof = Some(dofs.len());
                dofs.push(j);
            }
        }
        let total_mass = links.iter().map(|l| l.mass).sum();
        Ok(Self {
            name,
            links,
            joints,
            root,
            order,
            dofs,
            total_mass,
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All links, in URDF order.
    pub fn links(&self) -> &[LinkModel] {
        &self.links
    }

    /// All joints, in URDF order.
    pub fn joints(&self) -> &[JointModel] {
        &self.joints
    }

    /// Index of the root link (the floating base).
    pub fn root(&self) -> usize {
        self.root
    }

    /// Number of joint degrees of freedom.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// The joint of a degree of freedom.
    pub(crate) fn dof_joint(&self, dof: usize) -> &JointModel {
        &self.joints[self.dofs[dof]]
    }

    /// Index (in [`joints`](Self::joints)) of the joint of a degree of freedom.
    pub(crate) fn dof_joint_index(&self, dof: usize) -> usize {
        self.dofs[dof]
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Degree of freedom of a joint by name.
    pub fn dof_index(&self, joint: &str) -> Option<usize> {
        self.joints.iter().find(|j| j.name == joint)?.dof
    }

    /// Link indices, parents before children (the root first).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// The largest effort limit of its joints in the URDF [N·m] (Bolt's motors: 2.7 each);
    /// `None` when no joint has one.
    pub fn effort_limit(&self) -> Option<f64> {
        self.joints
            .iter()
            .filter_map(|j| match j.kind {
                JointKind::Revolute { effort_limit, .. } if effort_limit.is_finite() => {
                    Some(effort_limit)
                }
                _ => None,
            })
            .reduce(f64::max)
    }

    /// Total mass [kg].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// True when joint `j` lies on the path from the root to `link`.
    pub(crate) fn is_ancestor(&self, j: usize, mut link: usize) -> bool {
        while let Some(p) = self.links[link].parent_joint {
            if p == j {
                return true;
            }
            link = self.joints[p].parent;
        }
        false
    }
}

/// Poses and velocities of every link for one state: the mutable workspace of a [`RobotModel`].
#[derive(Debug, Clone)]
pub struct Kinematics {
    poses: Vec<Isometry3<f64>>,
    linear: Vec<Vector3<f64>>,
    angular: Vec<Vector3<f64>>,
}

impl Kinematics {
    /// A workspace sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let n = model.links.len();
        Self {
            poses: vec![Isometry3::identity(); n],
            linear: vec![Vector3::zeros(); n],
            angular: vec![Vector3::zeros(); n],
        }
    }

    /// Forward kinematics and link velocities of `state`.
    pub fn update(&mut self, model: &RobotModel, state: &RobotState) {
        let root = model.root;
        self.poses[root] = state.world_T_base;
        self.linear[root] = state.base_linear_velocity;
        self.angular[root] = state.base_angular_velocity;
        for &link in &model.order[1..] {
            let Some(j) = model.links[link].parent_joint else {
                continue;
            };
            let joint = &model.joints[j];
            let parent = joint.parent;
            let joint_frame = self.poses[parent] * joint.origin;
            let (pose, extra) = match (joint.kind, joint.dof) {
                (JointKind::Revolute { axis, .. }, Some(dof)) => {
                    let rot = UnitQuaternion::from_axis_angle(
                        &nalgebra::Unit::new_unchecked(axis),
                        state.q[dof],
                    );
                    let world_axis = joint_frame.rotation * axis;
                    (joint_frame * rot, world_axis * state.qd[dof])
                }
                _ => (joint_frame, Vector3::zeros()),
            };
            let lever = pose.translation.vector - self.poses[parent].translation.vector;
            self.linear[link] = self.linear[parent] + self.angular[parent].cross(&lever);
            self.angular[link] = self.angular[parent] + extra;
            self.poses[link] = pose;
        }
    }

    /// Pose of a link in the world, after [`update`](Self::update).
    pub fn pose(&self, link: usize) -> &Isometry3<f64> {
        &self.poses[link]
    }

    /// All link poses, by link index.
    pub fn poses(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// Angular velocity of a link, world frame [rad/s].
    pub fn angular_velocity(&self, link: usize) -> Vector3<f64> {
        self.angular[link]
    }

    /// Velocity of a point fixed to `link`, given in world coordinates [m/s].
    pub fn point_velocity(&self, link: usize, point: &Vector3<f64>) -> Vector3<f64> {
        self.linear[link] + self.angular[link].cross(&(point - self.poses[link].translation.vector))
    }

    /// World position of a link's CoM.
    pub fn link_com(&self, model: &RobotModel, link: usize) -> Vector3<f64> {
        (self.poses[link] * nalgebra::Point3::from(model.links[link].com)).coords
    }

    /// The robot's centre of mass [m].
    pub fn com(&self, model: &RobotModel) -> Vector3<f64> {
        let sum: Vector3<f64> = (0..model.links.len())
            .map(|i| model.links[i].mass * self.link_com(model, i))
            .sum();
        sum / model.total_mass
    }

    /// The robot's CoM velocity [m/s].
    pub fn com_velocity(&self, model: &RobotModel) -> Vector3<f64> {
        let sum: Vector3<f64> = (0..model.links.len())
            .map(|i| model.links[i].mass * self.point_velocity(i, &self.link_com(model, i)))
            .sum();
        sum / model.total_mass
    }

    /// Centroidal angular momentum L about the CoM and the locked (composite rigid-body)
    /// inertia I_c about the CoM, both world frame:
    ///
    /// ```text
    /// L   = Σᵢ Rᵢ Iᵢ Rᵢᵀ ωᵢ + mᵢ (cᵢ − c) × (ċᵢ − ċ)
    /// I_c = Σᵢ Rᵢ Iᵢ Rᵢᵀ + mᵢ (‖rᵢ‖² 1 − rᵢ rᵢᵀ),   rᵢ = cᵢ − c
    /// ```
    ///
    /// I_c⁻¹L is the robot's average angular velocity: what a rigid body with the same momentum
    /// would turn at. Gravity exerts no moment about the CoM, so L is constant in flight.
    pub fn centroidal_momentum(&self, model: &RobotModel) -> (Vector3<f64>, Matrix3<f64>) {
        self.centroidal_momentum_about(model, &self.com(model), &self.com_velocity(model))
    }

    /// [`centroidal_momentum`](Self::centroidal_momentum) with the CoM `c` and its velocity
    /// `cd` already known.
    pub(crate) fn centroidal_momentum_about(
        &self,
        model: &RobotModel,
        c: &Vector3<f64>,
        cd: &Vector3<f64>,
    ) -> (Vector3<f64>, Matrix3<f64>) {
        let (c, cd) = (*c, *cd);
        let mut l = Vector3::zeros();
        let mut inertia = Matrix3::zeros();
        for (i, link) in model.links.iter().enumerate() {
            if link.mass <= 0.0 {
                continue;
            }
            let rot = self.poses[i].rotation.to_rotation_matrix();
            let world_inertia = rot * link.inertia * rot.transpose();
            let ci = self.link_com(model, i);
            let r = ci - c;
            let v = self.point_velocity(i, &ci) - cd;
            l += world_inertia * self.angular[i] + link.mass * r.cross(&v);
            inertia += world_inertia
                + link.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
        }
        (l, inertia)
    }

    /// Jacobian of a point fixed to `link` (world coordinates) with respect to the joint
    /// velocities, one column per degree of freedom: ṗ = v_point(base) + Σ cols[k]·q̇_k.
    pub fn point_jacobian(
        &self,
        model: &RobotModel,
        link: usize,
        point: &Vector3<f64>,
        cols: &mut [Vector3<f64>],
    ) {
        for (k, col) in cols.iter_mut().enumerate() {
            let j = model.dofs[k];
            let joint = &model.joints[j];
            *col = match joint.kind {
                JointKind::Revolute { axis, .. } if model.is_ancestor(j, link) => {
                    let frame = self.poses[joint.child];
                    (frame.rotation * axis).cross(&(point - frame.translation.vector))
                }
                _ => Vector3::zeros(),
            };
        }
    }

    /// Jacobian of the CoM with respect to the joint velocities, one column per degree of
    /// freedom.
    pub fn com_jacobian(&self, model: &RobotModel, cols: &mut [Vector3<f64>]) {
        cols.iter_mut().for_each(|c| *c = Vector3::zeros());
        for (k, col) in cols.iter_mut().enumerate() {
            let j = model.dofs[k];
            let joint = &model.joints[j];
            let JointKind::Revolute { axis, .. } = joint.kind else {
                continue;
            };
            let frame = self.poses[joint.child];
            let a = frame.rotation * axis;
            for (i, link) in model.links.iter().enumerate() {
                if link.mass > 0.0 && model.is_ancestor(j, i) {
                    *col +=
                        link.mass * a.cross(&(self.link_com(model, i) - frame.translation.vector));
                }
            }
            *col /= model.total_mass;
        }
    }
}
