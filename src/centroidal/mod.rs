//! Centroidal dynamics under the virtual constraint (paper §II).
//!
//! The stance force is constrained to point from the CoP to the CoM (4):
//!
//! ```text
//! f = m·ω²·(x − r_cop)          ⇒   ẍ = ω²·(x − r_vrp)                        (10)
//! r_vrp = r_cop + [0, 0, g/ω²]                                                 (9)
//! ξ = x + ẋ/ω                   ⇒   ξ̇ = ω(ξ − r_vrp),  ẋ = ω(ξ − x)            (11)
//! ```
//!
//! In flight the CoM is ballistic and so is the DCM (14)–(15). This module gives the closed-form
//! solutions in both phases and the projections the stepper uses to predict the take-off state
//! from a measurement at any instant (22), (23), (34).

mod constraint;
mod flight;
mod stance;

pub use constraint::{HeightGains, MIN_LEVER_HEIGHT, constraint_acceleration};
pub use flight::{flight_dcm, flight_state, project_to_takeoff};
pub use stance::{stance_com, stance_dcm, stance_grow, stance_state};

use nalgebra::Vector3;

/// Position and velocity of the centre of mass, in whatever frame the caller works in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentroidalState {
    /// CoM position x [m].
    pub com: Vector3<f64>,
    /// CoM velocity ẋ [m/s].
    pub com_vel: Vector3<f64>,
}

impl CentroidalState {
    /// A state from CoM position and velocity.
    pub fn new(com: Vector3<f64>, com_vel: Vector3<f64>) -> Self {
        Self { com, com_vel }
    }

    /// The 3D divergent component of motion ξ = x + ẋ/ω (11).
    pub fn dcm(&self, omega: f64) -> Vector3<f64> {
        self.com + self.com_vel / omega
    }

    /// The state whose CoM is `com` and whose DCM is `dcm`: ẋ = ω(ξ − x) (11b).
    pub(crate) fn from_com_dcm(com: Vector3<f64>, dcm: Vector3<f64>, omega: f64) -> Self {
        Self {
            com,
            com_vel: omega * (dcm - com),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.com
            .iter()
            .chain(self.com_vel.iter())
            .all(|v| v.is_finite())
    }
}

/// The virtual repellent point of a CoP under frequency ω: r_vrp = r_cop + [0, 0, g/ω²] (9).
pub fn vrp_from_cop(cop: &Vector3<f64>, omega: f64, gravity: f64) -> Vector3<f64> {
    cop + Vector3::new(0.0, 0.0, gravity / (omega * omega))
}

/// The gravity vector g = [0, 0, −g] for a gravity magnitude g [m/s²].
pub(crate) fn gravity_vector(gravity: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -gravity)
}
