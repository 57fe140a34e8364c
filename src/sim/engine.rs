//! Which physics engine simulates Bolt, and the one world type the runner steps: rapier (the
//! default), or MuJoCo in a build with the `mujoco` feature.

use super::{Ball, ContactReport, Sim, SimConfig, SimError, Terrain};
use crate::robot::{RobotDescription, RobotModel, RobotState};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

/// A physics engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// rapier 0.36, the default: f32 (rapier3d), or f64 (rapier3d-f64) in a build with
    /// `--features rapier-f64`.
    #[default]
    Rapier,
    /// MuJoCo 3.17 (f64); needs a build with `--features mujoco`.
    Mujoco,
}

impl Engine {
    /// Its name, as scenario files and the CLI write it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Rapier => "rapier",
            Self::Mujoco => "mujoco",
        }
    }

    /// The floating-point precision it simulates in, in this build.
    pub fn precision(&self) -> &'static str {
        match self {
            Self::Rapier if cfg!(feature = "rapier-f64") => "f64",
            Self::Rapier => "f32",
            Self::Mujoco => "f64",
        }
    }

    /// Whether this build can simulate on it.
    pub fn available(&self) -> bool {
        match self {
            Self::Rapier => true,
            Self::Mujoco => cfg!(feature = "mujoco"),
        }
    }
}

/// MuJoCo's friction cone (MJCF `option/cone`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MujocoCone {
    /// |f_t1| + |f_t2| ≤ μ·f_n, MuJoCo's default: a pyramid inside the Coulomb cone.
    Pyramidal,
    /// ‖f_t‖ ≤ μ·f_n, the Coulomb cone itself.
    Elliptic,
}

/// MuJoCo's constraint solver (MJCF `option/solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MujocoSolver {
    /// Projected Gauss–Seidel on the dual.
    Pgs,
    /// Conjugate gradient on the primal.
    Cg,
    /// Newton's method on the primal, MuJoCo's default.
    Newton,
}

/// MuJoCo's contact and solver settings (`[sim.mujoco]`), as MJCF's `solref`, `solimp`,
/// `cone`, `solver` and `iterations`
/// (<https://mujoco.readthedocs.io/en/stable/modeling.html#solver-parameters>). rapier ignores
/// them. Why each default: docs/measurements.md, "MuJoCo's contact parameters".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MujocoContact {
    /// solref: the contact's time constant [s] and damping ratio (default: [0.005, 1.0]: with
    /// MuJoCo's 0.02 a loaded foot sinks 17.5 mm, more than its 16 mm radius; at 0.005 it sinks
    /// 1.2 mm, as rapier's 1.5; critically damped, MuJoCo's).
    pub solref: [f64; 2],
    /// solimp: d0, d_width, width [m], midpoint, power (default: [0.9, 0.95, 0.001, 0.5, 2.0],
    /// MuJoCo's).
    pub solimp: [f64; 5],
    /// The friction cone (default: elliptic, the Coulomb cone rapier's contacts and the
    /// controller's friction bound are judged against).
    pub cone: MujocoCone,
    /// The solver (default: Newton, MuJoCo's).
    pub solver: MujocoSolver,
    /// The solver's iteration limit per step, in [1, 1000] (default: 100, MuJoCo's).
    pub iterations: usize,
}

impl Default for MujocoContact {
    fn default() -> Self {
        Self {
            solref: [0.005, 1.0],
            solimp: [0.9, 0.95, 0.001, 0.5, 2.0],
            cone: MujocoCone::Elliptic,
            solver: MujocoSolver::Newton,
            iterations: 100,
        }
    }
}

impl MujocoContact {
    /// Checks each value against MuJoCo's ranges, the time constant against the step.
    pub fn validate(&self, dt: f64) -> Result<(), crate::config::RangeError> {
        let check = crate::config::Checker::new("simulation");
        let [tc, ratio] = self.solref;
        check.check(
            "mujoco.solref[0]",
            tc,
            "at least 2·dt (MuJoCo's stable minimum) [s]",
            tc >= 2.0 * dt,
        )?;
        check.check("mujoco.solref[1]", ratio, "positive", ratio > 0.0)?;
        let [d0, dw, width, mid, power] = self.solimp;
        check.check("mujoco.solimp[0]", d0, "in (0, 1)", d0 > 0.0 && d0 < 1.0)?;
        check.check("mujoco.solimp[1]", dw, "in (0, 1)", dw > 0.0 && dw < 1.0)?;
        check.check("mujoco.solimp[2]", width, "positive [m]", width > 0.0)?;
        check.check("mujoco.solimp[3]", mid, "in (0, 1)", mid > 0.0 && mid < 1.0)?;
        check.check("mujoco.solimp[4]", power, "at least 1", power >= 1.0)?;
        check.check(
            "mujoco.iterations",
            self.iterations as f64,
            "in [1, 1000]",
            (1..=1000).contains(&self.iterations),
        )
    }
}

/// Bolt in its world, in the engine the configuration names.
// One per runner, built once and never moved in a loop: rapier's world stays inline.
#[allow(clippy::large_enum_variant)]
pub enum World {
    /// rapier.
    Rapier(Sim),
    /// MuJoCo.
    #[cfg(feature = "mujoco")]
    Mujoco(Box<super::mujoco::MujocoWorld>),
}

/// Calls the same method on whichever engine holds the world.
macro_rules! each {
    ($self:ident, $w:ident => $e:expr) => {
        match $self {
            World::Rapier($w) => $e,
            #[cfg(feature = "mujoco")]
            World::Mujoco($w) => $e,
        }
    };
}

impl World {
    /// Builds the world with the robot in `initial` (at rest), in `config.engine`.
    pub fn new(
        robot: &RobotDescription,
        config: SimConfig,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, SimError> {
        let terrain = super::Terrain::for_sim(config.terrain.as_ref())?;
        Self::with_terrain(robot, config, terrain, initial, left_foot, right_foot)
    }

    /// [`Self::new`] on `terrain`, which [`Terrain::build`] made from `config.terrain`.
    pub fn with_terrain(
        robot: &RobotDescription,
        config: SimConfig,
        terrain: Option<Terrain>,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, SimError> {
        match config.engine {
            Engine::Rapier => Ok(Self::Rapier(Sim::with_terrain(
                robot, config, terrain, initial, left_foot, right_foot,
            )?)),
            #[cfg(feature = "mujoco")]
            Engine::Mujoco => Ok(Self::Mujoco(Box::new(
                super::mujoco::MujocoWorld::with_terrain(
                    robot, config, terrain, initial, left_foot, right_foot,
                )?,
            ))),
            #[cfg(not(feature = "mujoco"))]
            Engine::Mujoco => {
                let _ = terrain;
                Err(SimError::EngineUnavailable)
            }
        }
    }

    /// The engine.
    pub fn engine(&self) -> Engine {
        self.config().engine
    }

    /// Settings.
    pub fn config(&self) -> &SimConfig {
        each!(self, w => w.config())
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        each!(self, w => w.time())
    }

    /// The terrain, when the ground is uneven.
    pub fn terrain(&self) -> Option<&Terrain> {
        each!(self, w => w.terrain())
    }

    /// The ground's height at (x, y) [m].
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        each!(self, w => w.ground_height(x, y))
    }

    /// The torque limit of each joint [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        each!(self, w => w.torque_limits())
    }

    /// Sets the torque limit of every joint [N·m].
    pub(crate) fn set_torque_limit(&mut self, limit: f64) -> Result<(), SimError> {
        each!(self, w => w.set_torque_limit(limit))
    }

    /// The torques applied in the last step, after clamping [N·m].
    pub fn applied_torques(&self) -> &[f64] {
        each!(self, w => w.applied_torques())
    }

    /// What the robot's sensors read: base pose and twist, joint angles and speeds.
    pub fn measure(&self, model: &RobotModel) -> RobotState {
        each!(self, w => w.measure(model))
    }

    /// World pose of every link, by model link index.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        each!(self, w => w.link_poses())
    }

    /// Applies `impulse` [N·s] at `point` (world) on `link`, spread over the next step.
    pub fn push_link(&mut self, link: usize, point: Vector3<f64>, impulse: Vector3<f64>) {
        each!(self, w => w.push_link(link, point, impulse))
    }

    /// Throws a ball (see [`Sim::throw_ball`]); non-finite or non-positive values are refused.
    pub fn throw_ball(
        &mut self,
        from: Vector3<f64>,
        velocity: Vector3<f64>,
        mass: f64,
        radius: f64,
        lifetime: f64,
    ) -> Result<(), SimError> {
        let check = super::world::SIM;
        check.check("ball.from", from.norm(), "finite [m]", true)?;
        check.check("ball.velocity", velocity.norm(), "finite [m/s]", true)?;
        check.check("ball.mass", mass, "positive [kg]", mass > 0.0)?;
        check.check("ball.radius", radius, "positive [m]", radius > 0.0)?;
        check.check("ball.lifetime", lifetime, "positive [s]", lifetime > 0.0)?;
        match self {
            World::Rapier(w) => {
                w.throw_ball(from, velocity, mass, radius, lifetime);
                Ok(())
            }
            #[cfg(feature = "mujoco")]
            World::Mujoco(w) => w.throw_ball(from, velocity, mass, radius, lifetime),
        }
    }

    /// Balls in flight: centre [m] and radius [m].
    pub fn balls(&self) -> Vec<(Vector3<f64>, f64)> {
        match self {
            World::Rapier(w) => w
                .balls()
                .iter()
                .filter_map(|b: &Ball| Some((w.ball_position(b)?, b.radius)))
                .collect(),
            #[cfg(feature = "mujoco")]
            World::Mujoco(w) => w.balls(),
        }
    }

    /// The first robot link hit by a ray (see [`Sim::ray_cast`]).
    pub fn ray_cast(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        max: f64,
    ) -> Option<(usize, Vector3<f64>)> {
        each!(self, w => w.ray_cast(origin, direction, max))
    }

    /// What touches the ground, from the last step's contacts.
    pub fn contacts(&self) -> ContactReport {
        each!(self, w => w.contacts())
    }

    /// One step with joint torques `torques` [N·m], clamped to the limits.
    pub fn step(&mut self, model: &RobotModel, torques: &[f64]) {
        each!(self, w => w.step(model, torques))
    }
}
