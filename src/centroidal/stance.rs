//! Stance: the VRP is fixed and the dynamics are ẍ = ω²(x − r_vrp).
//!
//! ```text
//! ξ_t = e^{ωt}(ξ_0 − r_vrp) + r_vrp                                            (12)
//! x_t = ½(ξ_t + r_vrp + e^{−ωt}(2x_0 − ξ_0 − r_vrp))                           (13)
//! ```
//!
//! Shifting (12)–(13) in time gives the take-off state from a measurement at t with the remaining
//! growth G = Γ·e^{−ωt}, Γ = e^{ωTs} (34); [`stance_grow`] is that shift for any G > 0.

use super::CentroidalState;
use nalgebra::Vector3;

/// DCM after `t` seconds of stance on a fixed VRP (12).
pub fn stance_dcm(dcm0: &Vector3<f64>, vrp: &Vector3<f64>, omega: f64, t: f64) -> Vector3<f64> {
    (omega * t).exp() * (dcm0 - vrp) + vrp
}

/// CoM after `t` seconds of stance on a fixed VRP (13).
pub fn stance_com(
    com0: &Vector3<f64>,
    dcm0: &Vector3<f64>,
    vrp: &Vector3<f64>,
    omega: f64,
    t: f64,
) -> Vector3<f64> {
    let xi_t = stance_dcm(dcm0, vrp, omega, t);
    0.5 * (xi_t + vrp + (-omega * t).exp() * (2.0 * com0 - dcm0 - vrp))
}

/// The state after the DCM's distance to the VRP has grown by the factor `growth` = e^{ωΔt}
/// (12), (13), (34). `growth` < 1 runs the stance backwards in time.
pub fn stance_grow(
    state: &CentroidalState,
    vrp: &Vector3<f64>,
    omega: f64,
    growth: f64,
) -> CentroidalState {
    let e = state.dcm(omega) - vrp;
    let d = state.com - vrp;
    let dcm = growth * e + vrp;
    let com = 0.5 * (growth * e + (2.0 * d - e) / growth) + vrp;
    CentroidalState::from_com_dcm(com, dcm, omega)
}

/// The state after `t` seconds of stance on a fixed VRP, (12)–(13) with velocity from (11b).
pub fn stance_state(
    state: &CentroidalState,
    vrp: &Vector3<f64>,
    omega: f64,
    t: f64,
) -> CentroidalState {
    stance_grow(state, vrp, omega, (omega * t).exp())
}
