//! Whole-body control: enforce the virtual constraint (4) on the multibody.
//!
//! Stance: the stance leg pushes with the force the virtual constraint asks for, pointed at the
//! CoM, its magnitude set by the CoM-height task on the closed-form reference (13):
//!
//! ```text
//! f_z/m = ω²(z − z_cop) + k_p(z_ref − z) + k_d(ż_ref − ż)
//! f_vc  = m·(f_z/m)/(z − z_cop)·(x − r_cop)              (points from the CoP at the CoM)
//! ```
//!
//! Base roll and pitch are held by a moment M about the CoM; with a point foot the only way to
//! make one is to tilt f away from the CoM, so f solves the small least-squares problem
//! min ‖f − f_vc‖² + w‖(p − x) × f − M‖², then sits in the friction cone. The stance leg's
//! torques are τ = −Jᵀf (J: the foot point's Jacobian in the leg's joints).
//!
//! Swing: a Cartesian impedance moves the swing foot from where it lifted to the stepper's adapted
//! footstep, arriving at the adapted touchdown time: horizontal motion on a minimum-jerk profile
//! toward the target of this tick, vertical lift 64σ³(1−σ)³ that leaves and lands with zero
//! vertical speed. In flight the other leg holds its foot under the hip, raised. The legs' own
//! weight is compensated on the swinging legs.

mod controller;
pub mod inverse_dynamics;
mod layout;

pub use controller::{
    Actuation, AttitudeGains, IdConfig, WbcConfig, WbcMethod, WbcOutput, WholeBodyController,
};
pub use layout::{BipedLayout, LegLayout};
