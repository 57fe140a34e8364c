//! Flight: no contact force, the CoM is ballistic.
//!
//! ```text
//! x_t = ½τ²g + τ ẋ_Ts + x_Ts                          τ = t − Ts ∈ [0, Tf]       (14)
//! ξ_t = ½τ²g + τ(ẋ_Ts + g/ω) + ξ_Ts                                             (15)
//! ```
//!
//! Running (14) backwards projects a measurement in flight to the take-off instant, the flight
//! cases of (22) and (23).

use super::{CentroidalState, gravity_vector};
use nalgebra::Vector3;

/// The state `tau` seconds after `takeoff` in ballistic flight (14), velocity ẋ_Ts + τg.
pub fn flight_state(takeoff: &CentroidalState, gravity: f64, tau: f64) -> CentroidalState {
    let g = gravity_vector(gravity);
    CentroidalState {
        com: 0.5 * tau * tau * g + tau * takeoff.com_vel + takeoff.com,
        com_vel: takeoff.com_vel + tau * g,
    }
}

/// The DCM `tau` seconds after take-off in ballistic flight (15).
pub fn flight_dcm(takeoff: &CentroidalState, omega: f64, gravity: f64, tau: f64) -> Vector3<f64> {
    let g = gravity_vector(gravity);
    0.5 * tau * tau * g + tau * (takeoff.com_vel + g / omega) + takeoff.dcm(omega)
}

/// The take-off state of a flight phase measured `tau` seconds after take-off:
/// ṽ = ẋ_t − τg (22, flight case), and ξ̃ = x_t − ½τ²g + ṽ(1/ω − τ) follows (23, flight case).
pub fn project_to_takeoff(measured: &CentroidalState, gravity: f64, tau: f64) -> CentroidalState {
    flight_state(measured, gravity, -tau)
}
