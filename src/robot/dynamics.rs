//! Rigid-body dynamics of the floating-base tree: the mass matrix by CRBA, the bias forces and
//! inverse dynamics by RNEA, the centroidal momentum matrix and the drift J̇ν of points.
//!
//! Generalized velocities ν = [v_B, ω_B, q̇]: the world-frame velocity of the base frame's
//! origin B, the base's world-frame angular velocity, and the joint speeds (what
//! [`RobotState`] holds). The equations of motion are
//!
//! ```text
//! M(q)·ν̇ + h(q, ν) = Sᵀτ + Σ J_cᵀ f_c,    S = [0₆ₓₙ  1ₙ]
//! ```
//!
//! with the first six rows the base's: the total force on the robot and its total moment
//! about B, dual to v_B and ω_B. M includes the motors' reflected rotor inertia (armature) on
//! the joint diagonal, as rapier's multibody does.
//!
//! Everything is written in world axes about B, so one spatial inertia per link serves both
//! algorithms (Featherstone's [ω; v] order, ρ = c − B):
//!
//! ```text
//! I_i = [ I_c + m[ρ]×[ρ]×ᵀ   m[ρ]× ]      S_joint = [ a ; (o − B) × a ]   (axis a through o)
//!       [ m[ρ]×ᵀ             m·1   ]      S_v = [0; e_k],  S_ω = [e_k; 0]
//! CRBA:  I^C_i = Σ_{j ∈ subtree(i)} I_j,   M_jk = S_jᵀ I^C_{link(k)} S_k  for j ⪯ k
//! RNEA:  α_c = α_p + a·q̈ + ω_p × a·q̇,   a_c = a_p + α_p × r + ω_p × (ω_p × r)
//!        F_i = m(a_ci − g),   N_i = I_c α_i + ω_i × I_c ω_i,   τ_k = a·N̄_{link(k)} + I_a q̈_k
//! ```

use super::joints::MAX_DOFS;
use super::model::{JointKind, Kinematics, RobotModel, RobotState};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

/// Rows and columns of the floating base in ν.
pub const BASE_DOFS: usize = 6;

/// The most generalized velocities of a robot: the base's and [`MAX_DOFS`] joints.
pub const MAX_VELOCITIES: usize = BASE_DOFS + MAX_DOFS;

/// The cross-product matrix [v]×: [v]×·u = v × u.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Accelerations of every link for one ν̇: angular, and linear of the link frame's origin.
#[derive(Debug, Clone)]
struct LinkAccelerations {
    angular: Vec<Vector3<f64>>,
    linear: Vec<Vector3<f64>>,
}

/// The dynamics workspace of a [`RobotModel`]: buffers sized once, filled by
/// [`update`](Self::update) for one state without allocating.
#[derive(Debug, Clone)]
pub struct Dynamics {
    armature: f64,
    gravity: f64,
    /// Link of each column of ν (the root for the base's six).
    column_link: Vec<usize>,
    /// `ancestor[j * nv + k]`: column j's link is column k's link or one of its ancestors.
    ancestor: Vec<bool>,
    /// Composite spatial inertias about B.
    composite: Vec<Matrix6<f64>>,
    /// Motion subspace of each column, about B.
    subspace: Vec<Vector6<f64>>,
    /// I^C S per column: the spatial momentum about B per unit of that velocity.
    momentum: Vec<Vector6<f64>>,
    /// Accelerations at ν̇ = 0 without gravity: the velocity-product terms.
    drift: LinkAccelerations,
    /// Accelerations of the last inverse-dynamics pass.
    scratch: LinkAccelerations,
    /// Subtree force and moment about each link origin, of the last pass.
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
    mass: DMatrix<f64>,
    bias: DVector<f64>,
    base_origin: Vector3<f64>,
}

impl Dynamics {
    /// A workspace for `model`, with `armature` [kg·m²] on every joint and gravity `gravity`
    /// [m/s²] along −z.
    pub fn new(model: &RobotModel, armature: f64, gravity: f64) -> Self {
        let links = model.links().len();
        let nv = BASE_DOFS + model.dof_count();
        let mut column_link = vec![model.root(); BASE_DOFS];
        column_link.extend((0..model.dof_count()).map(|d| model.dof_joint(d).child));
        let mut ancestor = vec![false; nv * nv];
        for j in 0..nv {
            for k in 0..nv {
                ancestor[j * nv + k] = j < BASE_DOFS
                    || (k >= BASE_DOFS
                        && (column_link[j] == column_link[k]
                            || model.is_ancestor(
                                model.dof_joint_index(j - BASE_DOFS),
                                column_link[k],
                            )));
            }
        }
        let zeros = LinkAccelerations {
            angular: vec![Vector3::zeros(); links],
            linear: vec![Vector3::zeros(); links],
        };
        Self {
            armature,
            gravity,
            column_link,
            ancestor,
            composite: vec![Matrix6::zeros(); links],
            subspace: vec![Vector6::zeros(); nv],
            momentum: vec![Vector6::zeros(); nv],
            drift: zeros.clone(),
            scratch: zeros,
            force: vec![Vector3::zeros(); links],
            moment: vec![Vector3::zeros(); links],
            mass: DMatrix::zeros(nv, nv),
            bias: DVector::zeros(nv),
            base_origin: Vector3::zeros(),
        }
    }

    /// Number of generalized velocities, 6 + joints.
    pub(crate) fn velocity_count(&self) -> usize {
        self.subspace.len()
    }

    /// The armature on every joint [kg·m²].
    pub fn armature(&self) -> f64 {
        self.armature
    }

    /// Gravity along −z [m/s²].
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// M, h, the centroidal momentum columns and the drift accelerations of `state`, whose
    /// kinematics `kin` holds (after [`Kinematics::update`]).
    pub fn update(&mut self, model: &RobotModel, kin: &Kinematics, state: &RobotState) {
        self.base_origin = state.world_T_base.translation.vector;
        self.crba(model, kin);
        let Self {
            drift,
            force,
            moment,
            bias,
            armature,
            gravity,
            ..
        } = self;
        forward(model, kin, state, None, drift);
        // h = RNEA(q, ν, 0): the velocity-product accelerations, with gravity.
        let pass = Pass {
            armature: *armature,
            gravity: *gravity,
            nu_dot: None,
        };
        pass.backward(model, kin, drift, force, moment, bias.as_mut_slice());
    }

    /// The mass matrix M(q) of the last [`update`](Self::update), armature included.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }

    /// The bias forces h(q, ν) of the last update: gravity, Coriolis and centrifugal terms.
    pub fn bias(&self) -> &DVector<f64> {
        &self.bias
    }

    /// Inverse dynamics by RNEA: the generalized forces M·ν̇ + h that produce `nu_dot` in
    /// `state` (base force, base moment about B, joint torques), into `out`. Independent of
    /// [`update`](Self::update).
    pub fn inverse_dynamics(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        nu_dot: &[f64],
        out: &mut [f64],
    ) {
        let Self {
            scratch,
            force,
            moment,
            armature,
            gravity,
            ..
        } = self;
        forward(model, kin, state, Some(nu_dot), scratch);
        let pass = Pass {
            armature: *armature,
            gravity: *gravity,
            nu_dot: Some(nu_dot),
        };
        pass.backward(model, kin, scratch, force, moment, out);
    }

    /// The composite rigid-body algorithm about B.
    fn crba(&mut self, model: &RobotModel, kin: &Kinematics) {
        let b = self.base_origin;
        for (i, link) in model.links().iter().enumerate() {
            let rot = kin.pose(i).rotation.to_rotation_matrix();
            let ic = rot * link.inertia * rot.transpose();
            let rx = skew(&(kin.link_com(model, i) - b));
            let m = link.mass;
            let mut s = Matrix6::zeros();
            s.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(ic + m * rx * rx.transpose()));
            s.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * rx));
            s.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&(m * rx.transpose()));
            s.fixed_view_mut::<3, 3>(3, 3)
                .copy_from(&(Matrix3::identity() * m));
            self.composite[i] = s;
        }
        for &link in model.order()[1..].iter().rev() {
            if let Some(j) = model.links()[link].parent_joint {
                let c = self.composite[link];
                self.composite[model.joints()[j].parent] += c;
            }
        }
        let nv = self.velocity_count();
        for k in 0..nv {
            self.subspace[k] = if k < 3 {
                let mut s = Vector6::zeros();
                s[3 + k] = 1.0;
                s
            } else if k < BASE_DOFS {
                let mut s = Vector6::zeros();
                s[k - 3] = 1.0;
                s
            } else {
                let link = self.column_link[k];
                let joint = model.dof_joint(k - BASE_DOFS);
                let JointKind::Revolute { axis, .. } = joint.kind else {
                    unreachable!("a degree of freedom belongs to a revolute joint")
                };
                let a = kin.pose(link).rotation * axis;
                let v = (kin.pose(link).translation.vector - b).cross(&a);
                Vector6::new(a.x, a.y, a.z, v.x, v.y, v.z)
            };
            self.momentum[k] = self.composite[self.column_link[k]] * self.subspace[k];
        }
        for k in 0..nv {
            for j in 0..=k {
                let value = if self.ancestor[j * nv + k] {
                    self.subspace[j].dot(&self.momentum[k])
                } else if self.ancestor[k * nv + j] {
                    self.subspace[k].dot(&self.momentum[j])
                } else {
                    0.0
                };
                self.mass[(j, k)] = value;
                self.mass[(k, j)] = value;
            }
            if k >= BASE_DOFS {
                self.mass[(k, k)] += self.armature;
            }
        }
    }

    /// The centroidal momentum matrix A_G of the last update, 6 × nv: rows [m·ċ; L_G], the
    /// linear momentum and the angular momentum about the CoM `com`, with [m·ċ; L_G] = A_G·ν.
    pub fn centroidal_momentum_matrix(&self, com: &Vector3<f64>, out: &mut DMatrix<f64>) {
        let r = com - self.base_origin;
        for (k, h) in self.momentum.iter().enumerate() {
            let p = Vector3::new(h[3], h[4], h[5]);
            let l = Vector3::new(h[0], h[1], h[2]) - r.cross(&p);
            for i in 0..3 {
                out[(i, k)] = p[i];
                out[(3 + i, k)] = l[i];
            }
        }
    }

    /// The linear Jacobian of a point fixed to `link`, 3 × nv: ṗ = J·ν, into `out`.
    pub fn point_jacobian(
        &self,
        model: &RobotModel,
        kin: &Kinematics,
        link: usize,
        point: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let r = point - self.base_origin;
        out.fill(0.0);
        for i in 0..3 {
            out[(i, i)] = 1.0;
        }
        // ω × r = −[r]× ω
        let rx = skew(&r);
        for i in 0..3 {
            for k in 0..3 {
                out[(i, 3 + k)] = -rx[(i, k)];
            }
        }
        for k in BASE_DOFS..self.velocity_count() {
            let joint_link = self.column_link[k];
            if joint_link == link || model.is_ancestor(model.dof_joint_index(k - BASE_DOFS), link) {
                let JointKind::Revolute { axis, .. } = model.dof_joint(k - BASE_DOFS).kind else {
                    continue;
                };
                let pose = kin.pose(joint_link);
                let col = (pose.rotation * axis).cross(&(point - pose.translation.vector));
                for i in 0..3 {
                    out[(i, k)] = col[i];
                }
            }
        }
    }

    /// J̇·ν of a point fixed to `link`: its acceleration when ν̇ = 0 [m/s²].
    pub fn point_drift(&self, kin: &Kinematics, link: usize, point: &Vector3<f64>) -> Vector3<f64> {
        let r = point - kin.pose(link).translation.vector;
        let w = kin.angular_velocity(link);
        self.drift.linear[link] + self.drift.angular[link].cross(&r) + w.cross(&w.cross(&r))
    }
}

/// Link accelerations for `nu_dot` (zero when `None`), velocity-product terms included.
fn forward(
    model: &RobotModel,
    kin: &Kinematics,
    state: &RobotState,
    nu_dot: Option<&[f64]>,
    acc: &mut LinkAccelerations,
) {
    let root = model.root();
    let (a0, al0) = match nu_dot {
        Some(nd) => (
            Vector3::new(nd[0], nd[1], nd[2]),
            Vector3::new(nd[3], nd[4], nd[5]),
        ),
        None => (Vector3::zeros(), Vector3::zeros()),
    };
    acc.linear[root] = a0;
    acc.angular[root] = al0;
    for &link in &model.order()[1..] {
        let Some(j) = model.links()[link].parent_joint else {
            continue;
        };
        let joint = &model.joints()[j];
        let p = joint.parent;
        let wp = kin.angular_velocity(p);
        let r = kin.pose(link).translation.vector - kin.pose(p).translation.vector;
        acc.linear[link] = acc.linear[p] + acc.angular[p].cross(&r) + wp.cross(&wp.cross(&r));
        acc.angular[link] = acc.angular[p];
        if let (JointKind::Revolute { axis, .. }, Some(dof)) = (joint.kind, joint.dof) {
            let a = kin.pose(link).rotation * axis;
            let qdd = nu_dot.map_or(0.0, |nd| nd[BASE_DOFS + dof]);
            acc.angular[link] += a * qdd + wp.cross(&(a * state.qd[dof]));
        }
    }
}

/// The backward pass of RNEA.
struct Pass<'a> {
    armature: f64,
    gravity: f64,
    nu_dot: Option<&'a [f64]>,
}

impl Pass<'_> {
    /// Subtree wrenches from the link accelerations `acc`, with gravity, into generalized
    /// forces `out`.
    fn backward(
        &self,
        model: &RobotModel,
        kin: &Kinematics,
        acc: &LinkAccelerations,
        force: &mut [Vector3<f64>],
        moment: &mut [Vector3<f64>],
        out: &mut [f64],
    ) {
        let g = Vector3::new(0.0, 0.0, -self.gravity);
        for (i, link) in model.links().iter().enumerate() {
            let o = kin.pose(i).translation.vector;
            let w = kin.angular_velocity(i);
            let rho = kin.link_com(model, i) - o;
            let alpha = acc.angular[i];
            let a_com = acc.linear[i] + alpha.cross(&rho) + w.cross(&w.cross(&rho));
            let rot = kin.pose(i).rotation.to_rotation_matrix();
            let inertia = rot * link.inertia * rot.transpose();
            let f = link.mass * (a_com - g);
            let n = inertia * alpha + w.cross(&(inertia * w));
            force[i] = f;
            moment[i] = n + rho.cross(&f);
        }
        for &link in model.order()[1..].iter().rev() {
            let Some(j) = model.links()[link].parent_joint else {
                continue;
            };
            let joint = &model.joints()[j];
            if let (JointKind::Revolute { axis, .. }, Some(dof)) = (joint.kind, joint.dof) {
                let a = kin.pose(link).rotation * axis;
                let qdd = self.nu_dot.map_or(0.0, |nd| nd[BASE_DOFS + dof]);
                out[BASE_DOFS + dof] = a.dot(&moment[link]) + self.armature * qdd;
            }
            let p = joint.parent;
            let r = kin.pose(link).translation.vector - kin.pose(p).translation.vector;
            let (f, n) = (force[link], moment[link]);
            force[p] += f;
            moment[p] += n + r.cross(&f);
        }
        let root = model.root();
        out[..3].copy_from_slice(force[root].as_slice());
        out[3..6].copy_from_slice(moment[root].as_slice());
    }
}
