//! The nominal periodic step (paper §III, corrected).
//!
//! Notation: Γ = e^{ωTs}, h = z0 − g/ω² (CoM above the VRP at touchdown), T = Ts + Tf, and
//! s = (−1)^n = −1 for right stance, +1 for left stance (n′ is the other foot).
//!
//! ```text
//! Tf     = 2ω(Γ−1)/(g(Γ+1))·h        running and sneaking; 0 when walking      (17)
//! Δu     = [v_x·T, v_y·T − s·l_p]                                               (18)
//! ẋ_Ts   = v_x·T / (Tf + 2(Γ−1)/(ω(Γ+1)))                                       (20a)
//! ẏ_Ts,n = v_y·T / (Tf + 2(Γ−1)/(ω(Γ+1))) − s·l_p / (Tf + 2(Γ+1)/(ω(Γ−1)))      (20b, corrected)
//! ż_Ts   = ω·tanh(ωTs/2)·h
//! b_x    = (Δu_x − ẋ_Ts·Tf)/(Γ−1)                                               (19a)
//! b_y,n  = v_y·T/(Γ−1) + s·l_p/(Γ+1) − (ẏ_Ts,n + Γ·ẏ_Ts,n′)·Tf/(Γ²−1)          (19b, corrected)
//! b_z    = 2h/(Γ+1)                                                              (19c)
//! ```
//!
//! The printed (19b) is wrong in every case and the printed (20b) whenever v_y ≠ 0: the lateral
//! motion is a one-step-periodic drift plus a two-step-periodic sway, and the forms above follow
//! from the recurrence b_k = Γ·b_{k−1} − (Δu_k − ẏ_k·Tf) over two steps.
//!
//! b is the DCM offset at the *end* of the step, ξ_T − r_vrp,T, relative to the next foot's VRP;
//! the step with stance foot n therefore starts from the offset b_n′ of the step before.
//!
//! Without a flight the vertical CoM velocity must reverse between steps, in the double support
//! of Appendix A, and b_z is the offset after that reversal. Walking (ω < ω0) lands falling and
//! leaves rising: the ground pushes the CoM up, as briefly as the feet allow. Sneaking (ω > ω0)
//! leaves *rising* at ż_Ts and must land *falling* at −ż_Ts. A ground that only pushes cannot
//! pull the CoM down faster than gravity, so that reversal takes at least 2ż_Ts/g, which is the
//! Tf of (17): sneaking's reversal is the ballistic phase of running, spent with the stance foot
//! left on the ground, unloaded. The paper's sneaking without it (T = Ts) asks for a downward
//! ground impulse of 2m·ż_Ts at every touchdown.

use super::{Foot, Gait, Mode};
use crate::centroidal::CentroidalState;
use nalgebra::{Vector2, Vector3};

/// One step of the nominal periodic gait, for a given stance foot. All positions are relative to
/// the stance foot's CoP (on flat ground, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalStep {
    /// The stance foot of this step.
    pub stance_foot: Foot,
    /// Mode of motion.
    pub mode: Mode,
    /// Frequency ω [rad/s].
    pub omega: f64,
    /// Natural frequency ω0 = √(g/z0) [rad/s].
    pub omega0: f64,
    /// Gravity g [m/s²].
    pub gravity: f64,
    /// Γ = e^{ωTs}.
    pub gamma: f64,
    /// Stance time Ts [s].
    pub stance_time: f64,
    /// Time of the ballistic phase Tf [s] (17): running's flight, sneaking's reversal on an
    /// unloaded foot; 0 when walking.
    pub ballistic_time: f64,
    /// Step time T = Ts + Tf [s].
    pub step_time: f64,
    /// CoM height above the CoP at touchdown z0 [m].
    pub com_height: f64,
    /// VRP height above the CoP, g/ω² [m] (9).
    pub vrp_height: f64,
    /// Step Δu = u_T − u_0 [m] (18): x is the step length, y the step width.
    pub step: Vector2<f64>,
    /// DCM offset at the end of this step b = ξ_T − r_vrp,T [m] (19).
    pub dcm_offset: Vector3<f64>,
    /// DCM offset at the start of this step, the previous step's b [m].
    pub initial_dcm_offset: Vector3<f64>,
    /// CoM velocity at take-off ẋ_Ts [m/s] (20).
    pub takeoff_velocity: Vector3<f64>,
    /// CoM velocity at touchdown, at the start of this step's stance [m/s].
    pub touchdown_velocity: Vector3<f64>,
}

struct Lateral {
    takeoff_velocity: f64,
    dcm_offset: f64,
}

impl NominalStep {
    pub(super) fn new(gait: &Gait, stance: Foot) -> Self {
        let p = gait.params();
        let omega = p.omega;
        let g = p.gravity;
        let mode = gait.mode();
        let gamma = (omega * p.stance_time).exp();
        let vrp_height = gait.vrp_height();
        let h = p.com_height - vrp_height;
        let ballistic_time = if mode.is_ballistic() {
            2.0 * omega * (gamma - 1.0) / (g * (gamma + 1.0)) * h
        } else {
            0.0
        };
        let step_time = p.stance_time + ballistic_time;
        let s = stance.lateral_sign();

        // (20a) and the drift part of (20b) share this denominator.
        let drift_den = ballistic_time + 2.0 * (gamma - 1.0) / (omega * (gamma + 1.0));
        let sway_den = ballistic_time + 2.0 * (gamma + 1.0) / (omega * (gamma - 1.0));
        let xdot = p.vx * step_time / drift_den;
        let lateral = |foot: Foot| {
            let s = foot.lateral_sign();
            let ydot = |f: Foot| {
                p.vy * step_time / drift_den - f.lateral_sign() * p.pelvis_width / sway_den
            };
            let (own, other) = (ydot(foot), ydot(foot.other()));
            Lateral {
                takeoff_velocity: own,
                dcm_offset: p.vy * step_time / (gamma - 1.0) + s * p.pelvis_width / (gamma + 1.0)
                    - (own + gamma * other) * ballistic_time / (gamma * gamma - 1.0),
            }
        };
        let this = lateral(stance);
        let previous = lateral(stance.other());
        let zdot = omega * (0.5 * omega * p.stance_time).tanh() * h;
        let step = Vector2::new(p.vx * step_time, p.vy * step_time - s * p.pelvis_width);
        let bx = (step.x - xdot * ballistic_time) / (gamma - 1.0);
        let bz = 2.0 * h / (gamma + 1.0);
        Self {
            stance_foot: stance,
            mode,
            omega,
            omega0: gait.omega0(),
            gravity: g,
            gamma,
            stance_time: p.stance_time,
            ballistic_time,
            step_time,
            com_height: p.com_height,
            vrp_height,
            step,
            dcm_offset: Vector3::new(bx, this.dcm_offset, bz),
            initial_dcm_offset: Vector3::new(bx, previous.dcm_offset, bz),
            takeoff_velocity: Vector3::new(xdot, this.takeoff_velocity, zdot),
            touchdown_velocity: Vector3::new(xdot, previous.takeoff_velocity, -zdot),
        }
    }

    /// The time both feet are planned off the ground [s]: the ballistic phase of running, 0 in
    /// the other modes (sneaking's ballistic phase keeps a foot down).
    pub fn flight(&self) -> f64 {
        if self.mode.has_flight() {
            self.ballistic_time
        } else {
            0.0
        }
    }

    /// The VRP of this step relative to the stance foot's CoP, [0, 0, g/ω²] (9).
    pub fn vrp(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.vrp_height)
    }

    /// How far the DCM of `com` is from where this step wants it at its touchdown, horizontally
    /// [m]: ξ − r_vrp against the nominal offset b, the VRP above the stance CoP `stance`
    /// (world frame). What "the DCM offset back within 1 cm" measures (Fig. 3, push sweeps).
    pub fn dcm_offset_error(&self, com: &CentroidalState, stance: &Vector3<f64>) -> f64 {
        let vrp = stance + Vector3::new(0.0, 0.0, self.vrp_height);
        (com.dcm(self.omega) - vrp - self.initial_dcm_offset)
            .xy()
            .norm()
    }

    /// The CoM state at touchdown, relative to the stance foot's CoP: ξ_0 = r_vrp + b_n′ with the
    /// touchdown velocity.
    pub fn touchdown_state(&self) -> CentroidalState {
        let dcm = self.vrp() + self.initial_dcm_offset;
        let vel = self.touchdown_velocity;
        CentroidalState::new(dcm - vel / self.omega, vel)
    }

    /// The nominal CoM state `t` seconds into stance, relative to the stance foot's CoP.
    pub fn stance_state_at(&self, t: f64) -> CentroidalState {
        crate::centroidal::stance_state(&self.touchdown_state(), &self.vrp(), self.omega, t)
    }

    /// This step onto a next foot `rise` Δz above this stance's foot [m], in the walking modes:
    /// the stance's vertical motion starts z0 above this foot and ends z0 above the next, so that
    /// the next step starts as on flat ground. Under (10), z − g/ω² = h·cosh ωt + B·sinh ωt:
    ///
    /// ```text
    /// B      = (h + Δz − h·cosh ωTs)/sinh ωTs
    /// ż_0    = ωB,   ż_Ts = ω(h·sinh ωTs + B·cosh ωTs)
    /// b_z    = h + ż_Ts/ω      (relative to the next VRP, Δz higher), b_z,0 = h + B
    /// ```
    ///
    /// Δz = 0 gives back ż_Ts of (20) and b_z of (19c). The horizontal motion does not depend
    /// on z (10), so the step, Γ and the horizontal offsets are unchanged. In the ballistic
    /// modes the flight absorbs Δz instead (the stepper lands it Δz higher, (29)): the step is
    /// returned as it is.
    pub fn rising(&self, rise: f64) -> Self {
        if self.mode.is_ballistic() || rise == 0.0 {
            return *self;
        }
        let (w, ts) = (self.omega, self.stance_time);
        let h = self.com_height - self.vrp_height;
        let b = (h + rise - h * (w * ts).cosh()) / (w * ts).sinh();
        let zdot_end = w * (h * (w * ts).sinh() + b * (w * ts).cosh());
        let mut out = *self;
        out.touchdown_velocity.z = w * b;
        out.initial_dcm_offset.z = h + b;
        out.takeoff_velocity.z = zdot_end;
        out.dcm_offset.z = h + zdot_end / w;
        out
    }
}
