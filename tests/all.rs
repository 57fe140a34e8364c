//! gaitlab's integration tests: one binary, one module per concept.

mod all {
    pub mod alloc;
    pub mod browser;
    pub mod capability;
    pub mod centroidal;
    pub mod cli;
    pub mod dynamics;
    pub mod gait;
    #[cfg(feature = "mujoco")]
    pub mod mujoco;
    pub mod replay;
    pub mod rng;
    pub mod robot;
    pub mod scenarios;
    pub mod sim;
    pub mod stepper;
    pub mod sweep;
    pub mod template;
    pub mod terrain;
    pub mod viewer;
    pub mod wbc;
}
