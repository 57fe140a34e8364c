//! The Jacobian-transpose baseline: f_vc tilted by a 3×3 least squares to hold base roll,
//! pitch and yaw, put in the friction cone, mapped by τ = −Jᵀf on the stance leg; Cartesian
//! impedances on the other legs with their weight compensated. It ignores the legs' inertia,
//! the swing leg's reaction and the torque limits.

use super::controller::WbcOutput;
use super::targets::{FootTarget, Targets, TickInputs};
use crate::gait::Foot;
use crate::robot::{JointVector, skew};
use nalgebra::{Matrix3, Vector3};

/// A force on a point fixed to a link, world frame.
#[derive(Debug, Clone, Copy)]
struct PointForce {
    link: usize,
    point: Vector3<f64>,
    force: Vector3<f64>,
}

/// The mapping's scratch: one Jacobian column per joint.
pub(super) struct JacobianTranspose {
    cols: Vec<Vector3<f64>>,
}

impl JacobianTranspose {
    /// Scratch for a robot with `joints` joints.
    pub fn new(joints: usize) -> Self {
        Self {
            cols: vec![Vector3::zeros(); joints],
        }
    }

    /// τ = −Jᵀf for the stance leg, impedances for the others.
    pub fn torques(&mut self, i: &TickInputs, targets: &Targets) -> WbcOutput {
        let (c, model, kin, state) = (i.config, i.model, i.kin, i.state);
        let mut torques = JointVector::zeros(model.dof_count());
        let stance = targets.stance_foot;
        let mut stance_force = None;
        if let Some(st) = &targets.stance {
            let gains = if st.running {
                &c.attitude_running
            } else {
                &c.attitude
            };
            let average = if gains.momentum_kd != 0.0 {
                let (momentum, locked) = kin.centroidal_momentum_about(model, &st.com, &st.com_vel);
                locked.lu().solve(&momentum).unwrap_or_else(Vector3::zeros)
            } else {
                Vector3::zeros()
            };
            let (tilt, wb) = (targets.tilt, &state.base_angular_velocity);
            let moment = Vector3::new(
                -gains.kp * tilt.x - gains.kd * wb.x - gains.momentum_kd * average.x,
                -gains.kp * tilt.y - gains.kd * wb.y - gains.momentum_kd * average.y,
                -gains.yaw_kp * targets.yaw_error - gains.yaw_kd * wb.z,
            );
            let s = skew(&(st.cop - st.com));
            let lhs = Matrix3::identity() + c.moment_weight * s.transpose() * s;
            let rhs = st.force + c.moment_weight * s.transpose() * moment;
            let mut f = lhs.lu().solve(&rhs).unwrap_or(st.force);
            f.z = f.z.max(0.0);
            let tangential = f.xy().norm();
            if tangential > c.friction * f.z && tangential > 0.0 {
                let scale = c.friction * f.z / tangential;
                f.x *= scale;
                f.y *= scale;
            }
            let at = PointForce {
                link: i.layout.leg(stance).foot_link,
                point: st.cop,
                force: -f,
            };
            self.add_leg_force(i, stance, at, &mut torques);
            stance_force = Some(f);
        }
        if let Some(hold) = targets.hold {
            self.track_foot(i, stance, hold, &mut torques);
        }
        self.track_foot(i, stance.other(), targets.swing, &mut torques);
        WbcOutput {
            torques,
            stance_force,
            swing_reference: targets.swing.position,
            constraint_force: None,
            foot_forces: None,
            inverse_dynamics: None,
            fallback: None,
        }
    }

    /// Adds Jᵀ·force to the torques of the leg of `foot`.
    fn add_leg_force(&mut self, i: &TickInputs, foot: Foot, at: PointForce, torques: &mut [f64]) {
        i.kin
            .point_jacobian(i.model, at.link, &at.point, &mut self.cols);
        for &d in &i.layout.leg(foot).dofs {
            torques[d] += self.cols[d].dot(&at.force);
        }
    }

    /// Cancels the weight of the links of the leg of `foot`.
    fn add_leg_gravity(&mut self, i: &TickInputs, foot: Foot, torques: &mut [f64]) {
        let (model, kin) = (i.model, i.kin);
        let leg = i.layout.leg(foot);
        for &l in &leg.links {
            let m = model.links()[l].mass;
            if m > 0.0 {
                let c = kin.link_com(model, l);
                kin.point_jacobian(model, l, &c, &mut self.cols);
                let force = Vector3::new(0.0, 0.0, m * i.config.gravity);
                for &d in &leg.dofs {
                    torques[d] += self.cols[d].dot(&force);
                }
            }
        }
    }

    /// Foot-frame impedance toward `target`.
    fn track_foot(&mut self, i: &TickInputs, foot: Foot, target: FootTarget, torques: &mut [f64]) {
        let c = i.config;
        let link = i.layout.leg(foot).foot_link;
        let p = i.layout.foot_frame(i.kin, foot);
        let v = i.kin.point_velocity(link, &p);
        let force = c.swing_kp * (target.position - p) + c.swing_kd * (target.velocity - v);
        let at = PointForce {
            link,
            point: p,
            force,
        };
        self.add_leg_force(i, foot, at, torques);
        if target.supported {
            self.add_leg_gravity(i, foot, torques);
        }
    }
}
