//! The robot model the controller uses: URDF → kinematic tree, forward kinematics, point
//! Jacobians, centre of mass. No simulator here: the controller reads a measured state and this
//! model, as on hardware.

mod model;
mod urdf;

pub use model::{
    JointKind, JointModel, Kinematics, LinkModel, RobotModel, RobotState, Shape, Visual,
};
pub use urdf::RobotError;

/// Path of Bolt's URDF, relative to the repository root.
pub const BOLT_URDF: &str = "assets/bolt/bolt.urdf";

/// Bolt's URDF, built into the binary so that it runs from any directory.
pub const BOLT_URDF_TEXT: &str = include_str!("../../assets/bolt/bolt.urdf");
