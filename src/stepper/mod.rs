//! Step adaptation (paper §IV): every control tick, the QP (30) adapts the next footstep, the
//! stance time (through Γ = e^{ωTs}), the flight time and the DCM offset to the measured state,
//! within the bounds (24)–(30f). The [`Stepper`] wraps it in the stance/flight state machine.

mod bounds;
mod config;
pub mod footholds;
mod limits;
mod machine;
pub mod qp;

pub use bounds::{
    FootholdRows, FootstepBox, Interval, MAX_FOOTHOLD_EDGES, PhaseClock, Prediction, Relaxations,
    StepBounds, predict_and_bound, predict_and_bound_onto,
};
pub use config::{PAPER_MIN_STANCE_TIME, StepperConfig, Weights};
pub use footholds::{FootholdChoice, FootholdConfig, Placement};
pub use machine::{
    Fallback, FallbackPlan, Phase, StepEvent, StepPlan, Stepper, StepperError, StepperInput,
    StepperOutput, check_nominal,
};
pub use qp::{KktResiduals, QpError, QpSolution, SolveMethod, StepQp};
