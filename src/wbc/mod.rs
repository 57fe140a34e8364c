//! Whole-body control: enforce the virtual constraint (4) on the multibody.
//!
//! Stance: the force the virtual constraint asks for, pointed at the CoM, its magnitude set by
//! the CoM-height task on the closed-form reference (13) (`centroidal::constraint_acceleration`):
//!
//! ```text
//! f_z/m = ω²(z − z_cop) + k_p(z_ref − z) + k_d(ż_ref − ż)
//! f_vc  = m·(f_z/m)/(z − z_cop)·(x − r_cop)              (points from the CoP at the CoM)
//! ```
//!
//! The swing foot moves from where it lifted to the stepper's adapted footstep, arriving at the
//! adapted touchdown time: horizontal motion on a minimum-jerk profile, vertical lift
//! σ³(1−σ)^b that leaves and lands with zero vertical speed (64σ³(1−σ)³ in walking;
//! `swing_descent_running` sets b in running). In flight the other leg holds its foot under the
//! hip, raised.
//!
//! Two methods turn these references into torques ([`WbcMethod`]):
//! - `inverse-dynamics` (the default): one QP over the generalized accelerations and the
//!   stance force with the rigid-body dynamics, the contact, the friction pyramid, the torque
//!   and joint limits as constraints, and the force, angular momentum, base attitude, feet and
//!   posture as weighted tasks ([`inverse_dynamics`]). The ground force on each foot is
//!   estimated from the dynamics and the last torques; a stance foot found unloaded reaches
//!   down instead of being pushed on.
//! - `jacobian-transpose`: f_vc tilted by a 3×3 least squares to hold base roll, pitch and yaw,
//!   put in the friction cone, mapped by τ = −Jᵀf on the stance leg; Cartesian impedances on
//!   the others with their weight compensated. It ignores the legs' inertia, the swing leg's
//!   reaction and the torque limits, and stays as the baseline the benchmarks and the ablations
//!   compare with.

mod config;
mod controller;
mod estimator;
pub mod inverse_dynamics;
mod swing;
mod targets;
mod transpose;
mod workspace;

pub use crate::robot::{BipedLayout, LegLayout};
pub use config::{AttitudeGains, InverseDynamicsConfig, WbcConfig, WbcMethod};
pub use controller::{Actuation, WbcOutput};
pub(crate) use controller::{Measurement, WholeBodyController};
