//! The simulated world: Bolt in rapier3d or MuJoCo. This is the only module that imports a
//! physics engine: rapier, and MuJoCo behind the `mujoco` feature (`mujoco`); the runner steps
//! either through [`World`].
//!
//! - The robot is a reduced-coordinate multibody built from the robot model (module
//!   `multibody`, after rapier3d-urdf's loader), with a dynamic root (a 6-DoF floating base).
//!   Joints are driven by pure torques: rapier has no generalised-force setter, so a joint
//!   torque τ is applied as +τ·axis on the child link and −τ·axis on the parent, which rapier
//!   maps into the joint's generalised force. Each joint carries the motor's reflected rotor
//!   inertia as armature. Massless leaf links on fixed joints (Bolt's feet) are folded into their
//!   parents for rapier: 7 bodies instead of 9, and rapier's step 12 % shorter; their poses,
//!   contacts and pushes still answer by their own link.
//! - The ground is a flat box, a heightfield of random terrain, stairs or stepping stones
//!   ([`Terrain`], one description for every engine and the controller's map), with
//!   configurable friction.
//! - Pushes: an impulse at a point on a link (applied as a force over one step), or a thrown ball.
//! - [`Sim::measure`] returns what the robot's sensors would: base pose and twist, joint angles
//!   and speeds. Contacts are read for logging and fall detection only.

mod engine;
#[cfg(feature = "mujoco")]
pub mod mujoco;
mod multibody;
mod terrain;
mod world;

#[cfg(not(feature = "rapier-f64"))]
use rapier3d as rapier;
#[cfg(feature = "rapier-f64")]
use rapier3d_f64 as rapier;

pub use engine::{Engine, MujocoCone, MujocoContact, MujocoSolver, World};
pub use terrain::{
    Block, HeightField, HeightfieldConfig, StairDirection, StairsConfig, Stone, StonesConfig,
    Terrain, TerrainConfig, TerrainError, TerrainMesh,
};
pub use world::{
    Ball, ContactReport, FLOATING_ORIGIN_RADIUS, FootContact, Sim, SimConfig, SimError,
};
