//! The virtual constraint as a force law, with the CoM-height task on (13).
//!
//! ```text
//! f/m = λ·(x − r_cop),   λ = ω² + (k_p·(z_ref − d_z) + k_d·(ż_ref − ż)) / d_z,   d = x − r_cop
//! ```
//!
//! λ = ω² is (4) itself. With a fixed stance time the vertical motion under (4) alone is
//! unstable (it grows by cosh(ωTs) per step), so the height follows the nominal stance's z(t)
//! of (13) by a PD on the vertical component, scaling the whole force so that it still points
//! from the CoP through the CoM: the horizontal dynamics keep the form (10), with ω² replaced by
//! λ ≈ ω² while the height tracks. The template model and the whole-body controller both use it.

use super::CentroidalState;
use nalgebra::Vector3;

/// Below this CoM height above the CoP [m] the force is vertical: the direction x − r_cop is
/// no longer meaningful.
pub const MIN_LEVER_HEIGHT: f64 = 0.02;

/// Gains of the CoM-height task on (13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightGains {
    /// Stiffness k_p [1/s²].
    pub kp: f64,
    /// Damping k_d [1/s].
    pub kd: f64,
}

/// The ground force per unit mass [m/s²] that realises the virtual constraint under `omega`
/// while the CoM height tracks `reference` (relative to the CoP): `state` is the CoM relative to
/// the CoP.
pub fn constraint_acceleration(
    omega: f64,
    state: &CentroidalState,
    reference: &CentroidalState,
    gains: HeightGains,
) -> Vector3<f64> {
    let d = state.com;
    let fz = omega * omega * d.z
        + gains.kp * (reference.com.z - d.z)
        + gains.kd * (reference.com_vel.z - state.com_vel.z);
    if d.z > MIN_LEVER_HEIGHT {
        fz / d.z * d
    } else {
        Vector3::new(0.0, 0.0, fz)
    }
}
