//! gaitlab: one controller that makes the biped Bolt walk and run.
//!
//! It implements "A unified framework for walking and running of bipedal robots": a virtual
//! constraint f = m·ω²·(x − r_cop) makes the centroidal dynamics linear in 3D, a nominal periodic
//! gait follows from a desired velocity, ω, stance time and CoM height, and a small QP adapts the
//! next footstep, the stance and flight times and the DCM offset every control tick.
//!
//! Dependencies point one way: [`centroidal`] (§II dynamics) → [`gait`] (§III nominal gaits and
//! modes) → [`stepper`] (§IV bounds, the QP on clarabel, the stance/flight state machine) →
//! [`template`] (the point-mass closed loop). [`robot`] turns a URDF into the controller's model
//! (kinematics, Jacobians, CoM, rigid-body dynamics); [`wbc`] enforces the virtual constraint on
//! it; [`controller`] is what a robot would run (stepper, whole-body control, estimation, from
//! a measured state); [`sim`] is the only module that knows rapier; [`runner`] owns the
//! fixed-rate loop that both front-ends share;
//! [`scenario`] reads TOML scenarios, [`headless`] runs them, [`record`] writes rerun recordings,
//! [`viewer`] shows them (winit, wgpu, egui) and renders them offscreen.
//! Nothing before [`sim`] needs a simulator, a window, a GPU or a recorder; only [`viewer`]
//! touches a GPU.

// Poses are named `a_T_b`, the pose of frame b in frame a (README, conventions).
#![allow(non_snake_case)]
// Units are written in brackets, "[m]", "[s]": they are not intra-doc links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod centroidal;
pub mod config;
pub mod controller;
pub mod footholds;
pub mod gait;
pub mod headless;
pub mod qp;
pub mod record;
pub mod robot;
pub mod runner;
pub mod scenario;
pub mod sim;
pub mod stats;
pub mod stepper;
pub mod style;
pub mod sweep;
pub mod template;
pub mod viewer;
pub mod wbc;
