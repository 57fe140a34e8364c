//! The inverse-dynamics workspace: each tick, [`Workspace::assemble`] measures the dynamics and
//! writes the tasks; [`Workspace::solve`] then solves the exact QP or, when that is infeasible,
//! the relaxed one on the same data.

use super::config::{InverseDynamicsConfig, WbcConfig};
use super::controller::Actuation;
use super::estimator::{FootForceEstimator, foot_index};
use super::inverse_dynamics::{
    ContactState, InverseDynamicsLayout, InverseDynamicsLimits, InverseDynamicsQp,
    InverseDynamicsSolution, TaskCost, TickDynamics, WbcError,
};
use super::targets::{FootTarget, Targets, TickInputs};
use crate::robot::{BASE_DOFS, Dynamics, JointKind, JointVector, RobotModel, skew};
use nalgebra::{DMatrix, DVector, Vector3};

/// Which of the two problems to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Problem {
    /// The contact and the joint limits as hard constraints.
    Exact,
    /// A slack on the contact rows and no joint limits: always feasible.
    Relaxed,
}

/// This tick's problem, assembled: only [`Workspace::assemble`] makes one (its field is
/// private to this module), and [`Workspace::solve`] asks for it.
pub(super) struct Assembled {
    contact: bool,
}

impl Assembled {
    /// Whether the stance foot is a contact this tick (false in flight and when the stance
    /// foot was found off the ground).
    pub fn contact(&self) -> bool {
        self.contact
    }
}

/// Built once, overwritten every tick.
pub(super) struct Workspace {
    dynamics: Dynamics,
    qp: InverseDynamicsQp,
    /// The same problem with a slack on the contact rows, for ticks where `qp` is infeasible.
    relaxed: InverseDynamicsQp,
    data: TickDynamics,
    limits: InverseDynamicsLimits,
    tasks: TaskCost,
    /// A 3 × variables task block.
    rows: DMatrix<f64>,
    /// A 3 × nv point Jacobian.
    jacobian: DMatrix<f64>,
    nu: DVector<f64>,
    /// The joint angles the posture task returns to [rad].
    posture: JointVector,
    estimator: FootForceEstimator,
}

impl Workspace {
    /// The workspace for `model`, its motors and the standing `posture`.
    pub fn new(
        config: &WbcConfig,
        model: &RobotModel,
        actuation: &Actuation,
        posture: &[f64],
    ) -> Result<Self, WbcError> {
        let idc = &config.inverse_dynamics;
        let layout = InverseDynamicsLayout {
            joints: model.dof_count(),
            relaxed: false,
        };
        let position = (0..model.dof_count())
            .map(|d| match model.dof_joint(d).kind {
                JointKind::Revolute { range, .. } => range,
                JointKind::Fixed => [f64::NEG_INFINITY, f64::INFINITY],
            })
            .collect();
        let nv = layout.velocities();
        Ok(Self {
            dynamics: Dynamics::new(model, actuation.armature, config.gravity),
            qp: InverseDynamicsQp::new(layout)?,
            relaxed: InverseDynamicsQp::new(InverseDynamicsLayout {
                relaxed: true,
                ..layout
            })?,
            data: TickDynamics::new(layout),
            limits: InverseDynamicsLimits {
                torque: actuation.torque_limits.to_vec(),
                position,
                horizon: idc.joint_limit_horizon,
                friction: config.friction,
                normal_min: idc.normal_min,
                normal_max: idc.normal_max,
                contact_damping: idc.contact_damping,
            },
            tasks: TaskCost::new(layout),
            rows: DMatrix::zeros(3, layout.variables()),
            jacobian: DMatrix::zeros(3, nv),
            nu: DVector::zeros(nv),
            posture: JointVector::from_slice(posture),
            estimator: FootForceEstimator::new(nv, model.dof_count(), actuation.period),
        })
    }

    /// The torque limits the QP keeps [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        &self.limits.torque
    }

    /// Sets the torque limits, one per joint (checked by the caller).
    pub fn set_torque_limits(&mut self, limits: &[f64]) -> Result<(), WbcError> {
        if limits.len() != self.limits.torque.len() {
            return Err(WbcError::Config(format!(
                "{} torque limits for {} joints",
                limits.len(),
                self.limits.torque.len()
            )));
        }
        self.limits.torque.copy_from_slice(limits);
        Ok(())
    }

    /// This tick's ground-force estimate (left, right) [N].
    pub fn foot_forces(&self) -> Option<[Vector3<f64>; 2]> {
        self.estimator.forces()
    }

    /// Keeps the torques commanded this tick for the next tick's estimate [N·m].
    pub(crate) fn set_commanded(&mut self, torques: &JointVector) {
        self.estimator.set_commanded(torques);
    }

    /// Measures this tick (the dynamics, ν, the foot-force estimate) and writes its tasks:
    /// contact, attitude, feet, posture.
    pub(crate) fn assemble(&mut self, i: &TickInputs, targets: &Targets) -> Assembled {
        let idc = &i.config.inverse_dynamics;
        let state = i.state;
        self.dynamics.update(i.model, i.kin, state);
        self.nu
            .fixed_rows_mut::<3>(0)
            .copy_from(&state.base_linear_velocity);
        self.nu
            .fixed_rows_mut::<3>(3)
            .copy_from(&state.base_angular_velocity);
        for (k, v) in state.qd.iter().enumerate() {
            self.nu[BASE_DOFS + k] = *v;
        }
        self.estimator.update(
            i.model,
            i.kin,
            i.layout,
            &self.dynamics,
            &self.nu,
            i.measured.time,
        );
        let d = &mut self.data;
        d.mass.copy_from(self.dynamics.mass_matrix());
        d.bias.copy_from(self.dynamics.bias());
        d.q.copy_from_slice(&state.q);
        d.qd.copy_from_slice(&state.qd);
        self.tasks.clear(idc.regularisation);
        let stance_hold = self.contact_tasks(i, targets);
        self.attitude_task(i, targets);
        let stance = targets.stance_foot;
        let feet = [
            (stance.other(), Some(targets.swing)),
            (stance, targets.hold.or(stance_hold)),
        ];
        for (foot, target) in feet {
            if let Some(target) = target {
                self.foot_task(i, i.layout.leg(foot).foot_link, &target, targets.running);
            }
        }
        self.posture_task(i);
        Assembled {
            contact: self.data.contact == ContactState::Stance,
        }
    }

    /// Solves the assembled tick.
    pub fn solve(
        &mut self,
        _: &Assembled,
        problem: Problem,
    ) -> Result<InverseDynamicsSolution, WbcError> {
        let qp = match problem {
            Problem::Exact => &mut self.qp,
            Problem::Relaxed => &mut self.relaxed,
        };
        qp.solve(&self.data, &self.limits, &self.tasks)
    }

    /// The contact of this tick and the stance tasks: the force f = f_vc and L̇ = (p − x) × f
    /// → −k_L·L. A stance foot the estimate finds unloaded (a step cut short, a landing late)
    /// gets no force and no contact; the target it should reach down to is returned.
    fn contact_tasks(&mut self, i: &TickInputs, targets: &Targets) -> Option<FootTarget> {
        let idc = &i.config.inverse_dynamics;
        let fcol = self.qp.layout().force();
        // A touchdown's force shows in the estimate a tick later, and builds up over a few:
        // the stance foot is trusted for `contact_grace` after it.
        let stance = targets.stance_foot;
        let settled = targets
            .stance
            .is_some_and(|st| !st.resting && st.since_touchdown >= idc.contact_grace);
        let supported = !settled
            || self
                .estimator
                .forces()
                .is_none_or(|e| e[foot_index(stance)].z >= idc.contact_force);
        let d = &mut self.data;
        match targets.stance.as_ref() {
            Some(st) if supported => {
                let link = i.layout.leg(stance).foot_link;
                d.contact = ContactState::Stance;
                self.dynamics.point_jacobian(
                    i.model,
                    i.kin,
                    link,
                    &st.cop,
                    &mut d.contact_jacobian,
                );
                d.contact_drift = self.dynamics.point_drift(i.kin, link, &st.cop);
                d.contact_velocity = i.kin.point_velocity(link, &st.cop);
                for k in 0..3 {
                    self.tasks
                        .add_variable(fcol + k, st.force[k], idc.force_weight);
                }
                let l = targets.angular_momentum;
                let lever = skew(&(st.cop - st.com));
                self.rows.fill(0.0);
                for r in 0..3 {
                    for k in 0..3 {
                        self.rows[(r, fcol + k)] = lever[(r, k)];
                    }
                }
                let target = -idc.momentum_gain * l;
                // Roll and pitch, then the vertical row with its own weight (a zero row adds
                // nothing to the cost).
                let vertical: [f64; 3] = std::array::from_fn(|k| self.rows[(2, fcol + k)]);
                for k in 0..3 {
                    self.rows[(2, fcol + k)] = 0.0;
                }
                let target = [target.x, target.y, 0.0];
                self.tasks.add(&self.rows, &target, idc.momentum_weight);
                for (k, v) in vertical.into_iter().enumerate() {
                    self.rows[(0, fcol + k)] = 0.0;
                    self.rows[(1, fcol + k)] = 0.0;
                    self.rows[(2, fcol + k)] = v;
                }
                let target = [0.0, 0.0, -idc.momentum_gain * l.z];
                self.tasks.add(&self.rows, &target, idc.momentum_weight_yaw);
                None
            }
            stance_targets => {
                d.contact = ContactState::Flight;
                d.contact_jacobian.fill(0.0);
                d.contact_drift = Vector3::zeros();
                d.contact_velocity = Vector3::zeros();
                stance_targets.map(|st| FootTarget {
                    position: st.cop + Vector3::new(0.0, 0.0, i.layout.foot_radius),
                    velocity: Vector3::new(0.0, 0.0, -idc.ground_search_speed),
                    acceleration: Vector3::zeros(),
                    supported: true,
                })
            }
        }
    }

    /// Base roll, pitch and heading on ω̇_B.
    fn attitude_task(&mut self, i: &TickInputs, targets: &Targets) {
        let idc: &InverseDynamicsConfig = &i.config.inverse_dynamics;
        let (tilt, wb) = (targets.tilt, i.state.base_angular_velocity);
        let alpha = Vector3::new(
            -idc.attitude_kp * tilt.x - idc.attitude_kd * wb.x,
            -idc.attitude_kp * tilt.y - idc.attitude_kd * wb.y,
            -idc.yaw_kp * targets.yaw_error - idc.yaw_kd * wb.z,
        );
        let weight = if targets.running {
            idc.attitude_weight_running
        } else {
            idc.attitude_weight
        };
        for k in 0..3 {
            self.tasks.add_variable(3 + k, alpha[k], weight);
        }
    }

    /// A foot off the ground: J·ν̇ = a_ref + k_p·e + k_d·ė − J̇ν.
    fn foot_task(&mut self, i: &TickInputs, link: usize, target: &FootTarget, running: bool) {
        let idc = &i.config.inverse_dynamics;
        let nv = self.qp.layout().velocities();
        let p = i.kin.pose(link).translation.vector;
        self.dynamics
            .point_jacobian(i.model, i.kin, link, &p, &mut self.jacobian);
        let v = i.kin.point_velocity(link, &p);
        let drift = self.dynamics.point_drift(i.kin, link, &p);
        let a = target.acceleration
            + idc.swing_kp * (target.position - p)
            + idc.swing_kd * (target.velocity - v)
            - drift;
        self.rows.fill(0.0);
        self.rows
            .view_mut((0, 0), (3, nv))
            .copy_from(&self.jacobian);
        let weight = if running {
            idc.swing_weight_running
        } else {
            idc.swing_weight
        };
        self.tasks.add(&self.rows, a.as_slice(), weight);
    }

    /// The joints toward the standing posture, weakly.
    fn posture_task(&mut self, i: &TickInputs) {
        let idc = &i.config.inverse_dynamics;
        let state = i.state;
        for k in 0..self.qp.layout().joints {
            let target =
                idc.posture_kp * (self.posture[k] - state.q[k]) - idc.posture_kd * state.qd[k];
            self.tasks
                .add_variable(BASE_DOFS + k, target, idc.posture_weight);
        }
    }
}
