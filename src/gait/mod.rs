//! Nominal periodic gaits (paper §III and Appendix A).
//!
//! A gait is chosen by a desired mean velocity v, the frequency ω of the virtual constraint, the
//! stance time Ts and the CoM touchdown height z0. [`GaitParams`] is the raw, serialisable input;
//! [`Gait`] is the validated form, and [`Gait::nominal`] gives the periodic step for either stance
//! foot: flight time, step, DCM offset and take-off velocity.

mod foot;
mod mode;
mod nominal;
mod params;
mod preset;
pub mod swing;

pub use foot::Foot;
pub use mode::Mode;
pub use nominal::NominalStep;
pub use params::{Gait, GaitError, GaitParams, LIPM_TOLERANCE};
pub use preset::Preset;
