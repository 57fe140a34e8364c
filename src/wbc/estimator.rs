//! The ground force on each foot, estimated from the dynamics and the last tick's torques, as
//! hardware without foot sensors would: the external generalized force M·ν̇ + h − Sᵀτ on each
//! leg's joints is J_legᵀf for that leg's foot point, a 3 × 3 solve.

use crate::gait::Foot;
use crate::robot::BipedLayout;
use crate::robot::{BASE_DOFS, Dynamics, JointVector, Kinematics, RobotModel};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// The foot-force estimator: ν̇ by differencing ν between ticks, preallocated.
pub(super) struct FootForceEstimator {
    /// The control period, the step of ν̇ when the time since the last tick is implausible [s].
    period: f64,
    /// ν of the last tick, for the acceleration the last torques produced.
    last_nu: DVector<f64>,
    /// Whether `last_nu` holds a tick.
    has_last: bool,
    /// The last tick's time [s].
    last_time: f64,
    /// Scratch: M·ν̇ + h − Sᵀτ.
    external: DVector<f64>,
    /// Scratch: ν̇.
    acceleration: DVector<f64>,
    /// A 3 × nv point Jacobian.
    jacobian: DMatrix<f64>,
    /// The torques commanded at the last tick [N·m].
    last_torques: JointVector,
    /// This tick's estimate (left, right) [N].
    forces: Option<[Vector3<f64>; 2]>,
}

/// The index of a foot in the estimate's (left, right).
pub(super) fn foot_index(foot: Foot) -> usize {
    match foot {
        Foot::Left => 0,
        Foot::Right => 1,
    }
}

impl FootForceEstimator {
    /// An estimator for `nv` generalized velocities and `joints` joints, at the control
    /// `period` [s].
    pub fn new(nv: usize, joints: usize, period: f64) -> Self {
        Self {
            period,
            last_nu: DVector::zeros(nv),
            has_last: false,
            last_time: 0.0,
            external: DVector::zeros(nv),
            acceleration: DVector::zeros(nv),
            jacobian: DMatrix::zeros(3, nv),
            last_torques: JointVector::zeros(joints),
            forces: None,
        }
    }

    /// This tick's estimate ([`Self::forces`]), from `dynamics` and `nu` already updated for
    /// the tick at `time`; none on the first tick, which has no last one.
    pub fn update(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        layout: &BipedLayout,
        dynamics: &Dynamics,
        nu: &DVector<f64>,
        time: f64,
    ) {
        let had_last = self.has_last;
        // ν̇ over the time since the last tick (the control period when that is not a
        // plausible one), into `external`, then M·ν̇ + h − Sᵀτ.
        let elapsed = time - self.last_time;
        let dt = if elapsed > 0.0 && elapsed < 10.0 * self.period {
            elapsed
        } else {
            self.period
        };
        self.last_time = time;
        self.external.copy_from(nu);
        self.external -= &self.last_nu;
        self.external /= dt;
        self.last_nu.copy_from(nu);
        self.has_last = true;
        if !had_last {
            self.forces = None;
            return;
        }
        self.acceleration.copy_from(&self.external);
        self.external
            .gemv(1.0, dynamics.mass_matrix(), &self.acceleration, 0.0);
        self.external += dynamics.bias();
        for (k, t) in self.last_torques.iter().enumerate() {
            self.external[BASE_DOFS + k] -= t;
        }
        let mut forces = [Vector3::zeros(); 2];
        for foot in [Foot::Left, Foot::Right] {
            let leg = layout.leg(foot);
            let p = layout.foot_contact(kin, foot);
            dynamics.point_jacobian(model, kin, leg.foot_link, &p, &mut self.jacobian);
            let mut jt = Matrix3::zeros();
            let mut rhs = Vector3::zeros();
            for (r, &dof) in leg.dofs.iter().enumerate() {
                for i in 0..3 {
                    jt[(r, i)] = self.jacobian[(i, BASE_DOFS + dof)];
                }
                rhs[r] = self.external[BASE_DOFS + dof];
            }
            // A singular leg (a straight knee) says nothing about its foot: the last estimate
            // stands.
            let k = foot_index(foot);
            forces[k] = match jt.lu().solve(&rhs) {
                Some(f) if f.iter().all(|v| v.is_finite()) => f,
                _ => self.forces.map_or_else(Vector3::zeros, |last| last[k]),
            };
        }
        self.forces = Some(forces);
    }

    /// This tick's estimate (left, right) [N], once `update` ran.
    pub fn forces(&self) -> Option<[Vector3<f64>; 2]> {
        self.forces
    }

    /// Keeps the torques commanded this tick, for the next tick's estimate [N·m].
    pub(crate) fn set_commanded(&mut self, torques: &JointVector) {
        self.last_torques = *torques;
    }
}
