//! The robot model the controller uses: URDF → kinematic tree, forward kinematics, point
//! Jacobians, centre of mass, and its rigid-body dynamics (CRBA, RNEA, centroidal momentum). No simulator here: the controller reads a measured state and this
//! model, as on hardware.

pub mod capability;
mod dynamics;
mod joints;
mod layout;
mod model;
mod urdf;

pub use capability::{
    Capability, CapabilityConfig, CapabilityError, Limit, LimitKind, OnlineBounds, Shin, StepLimits,
};
pub use dynamics::{BASE_DOFS, Dynamics, MAX_VELOCITIES, skew};
pub use joints::{JointVector, MAX_DOFS};
pub use layout::{BipedLayout, LegLayout};
pub use model::{
    Collision, JointKind, JointModel, Kinematics, LinkModel, RobotModel, RobotState, Shape, Visual,
};
pub use urdf::RobotError;

/// Path of Bolt's URDF, relative to the repository root.
pub const BOLT_URDF: &str = "assets/bolt/bolt.urdf";

/// Bolt's URDF, built into the binary so that it runs from any directory.
pub(crate) const BOLT_URDF_TEXT: &str = include_str!("../../assets/bolt/bolt.urdf");

/// A robot as both the controller and the simulators need it: the model built from its URDF,
/// loaded once.
#[derive(Debug, Clone)]
pub struct RobotDescription {
    /// Where it came from, for messages.
    pub source: String,
    /// The controller's model.
    pub model: RobotModel,
}

impl RobotDescription {
    /// Parses URDF text; `source` names it in errors.
    pub fn from_urdf_str(text: &str, source: &str) -> Result<Self, RobotError> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            file: source.into(),
            message: e.to_string(),
        })?;
        let model = RobotModel::from_urdf(&urdf, source)?;
        Ok(Self {
            source: source.into(),
            model,
        })
    }

    /// Reads a URDF file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Self, RobotError> {
        let (text, source) = urdf::read_urdf(path.as_ref())?;
        Self::from_urdf_str(&text, &source)
    }

    /// Bolt, from the URDF built into the binary.
    pub fn bolt() -> Self {
        Self::from_urdf_str(BOLT_URDF_TEXT, BOLT_URDF).expect("the built-in Bolt URDF is valid")
    }
}
