//! The one loop owner: simulation and control at a fixed rate, shared by the headless command
//! and the viewer. Each [`Runner::step`] measures the robot, hands the measurement to the
//! [`Controller`], applies its torques in the simulation, watches for a fall and returns a
//! plain [`TickRecord`].

use crate::centroidal::CentroidalState;
use crate::controller::{Controller, ControllerConfig, ControllerError};
use crate::gait::{Foot, GaitParams};
use crate::robot::{JointVector, Kinematics, RobotDescription, RobotError, RobotState};
use crate::sim::{ContactReport, SimConfig, SimError, World};
use crate::stepper::{Phase, StepEvent, Stepper, StepperConfig, StepperError, StepperOutput};
use crate::wbc::{Actuation, BipedLayout, WbcOutput};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

pub use crate::controller::TrimConfig;

/// Everything a run is configured with.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunnerConfig {
    /// The simulated world.
    pub sim: SimConfig,
    /// What the robot runs: the stepper, the whole-body controller, the gait at the start and
    /// the velocity trim.
    pub controller: ControllerConfig,
}

impl RunnerConfig {
    /// Checks everything that needs no robot: each section's ranges, and that the parts agree
    /// on the values they share (the control period, gravity). The gait and the stepper's
    /// own settings are checked by the stepper, which refuses them with their ranges.
    pub fn validate(&self) -> Result<(), RunnerError> {
        self.sim.validate()?;
        let c = &self.controller;
        if (c.stepper.dt - self.sim.dt).abs() > 1e-12 {
            return Err(RunnerError::Periods {
                control: c.stepper.dt,
                sim: self.sim.dt,
            });
        }
        if (self.sim.gravity - c.wbc.gravity).abs() > 1e-12 {
            return Err(RunnerError::Gravity {
                sim: self.sim.gravity,
                controller: c.wbc.gravity,
            });
        }
        c.validate()?;
        Ok(())
    }
}

/// Why a run could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunnerError {
    /// The robot description is unusable.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The simulation settings are invalid.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The controller's settings are invalid.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The stepper's and the simulation's periods differ.
    #[error("the control period ({control} s) must equal the simulation step ({sim} s)")]
    Periods {
        /// Stepper dt [s].
        control: f64,
        /// Simulation dt [s].
        sim: f64,
    },
    /// The robot would not start on a foothold of the terrain's map.
    #[error(
        "the robot's {foot} foot starts at ({x:.3}, {y:.3}) m, on no foothold of the terrain \
         (each foot needs a foothold under it, {margin:.3} m inside its edges)"
    )]
    StartOffFoothold {
        /// Which foot.
        foot: Foot,
        /// Where, world frame [m].
        x: f64,
        /// Where, world frame [m].
        y: f64,
        /// How far inside a foothold's edges the foot must be: its radius [m].
        margin: f64,
    },
    /// The simulation and the controller assume different gravity.
    #[error(
        "the simulation's gravity ({sim} m/s²) must equal the controller's ({controller} m/s²)"
    )]
    Gravity {
        /// Simulation gravity [m/s²].
        sim: f64,
        /// Controller gravity [m/s²].
        controller: f64,
    },
}

/// Why the robot is considered fallen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Fall {
    /// The base came below 60 % of its starting height above the ground.
    BaseTooLow {
        /// Base height above the ground [m].
        height: f64,
    },
    /// A link other than the feet touched the ground.
    LinkOnGround {
        /// The link's name.
        link: String,
    },
}

/// One control tick, as plain data.
#[derive(Debug, Clone)]
pub struct TickRecord {
    /// Time at the start of the tick [s].
    pub time: f64,
    /// The measured robot state.
    pub state: RobotState,
    /// World pose of every link at the tick's start, by model link index.
    pub link_poses: Vec<Isometry3<f64>>,
    /// Measured CoM and its velocity.
    pub com: CentroidalState,
    /// The stepper's decisions.
    pub stepper: StepperOutput,
    /// The whole-body controller's commands.
    pub wbc: WbcOutput,
    /// Torques applied after the simulator's clamp [N·m].
    pub applied_torques: JointVector,
    /// The torque limit of each joint this tick, as the simulator and the controller enforce
    /// it [N·m].
    pub torque_limits: JointVector,
    /// Thrown balls still in the world, after the step: centre [m] and radius [m].
    pub balls: Vec<(Vector3<f64>, f64)>,
    /// Contacts after the step.
    pub contacts: ContactReport,
    /// Wall time of the controller this tick, from the measured state to the torques
    /// (kinematics, stepper, whole-body control; not the simulation) [s].
    pub controller_time: f64,
    /// Wall time of the simulator's step this tick (rapier, with the torques and pushes) [s].
    pub sim_time: f64,
    /// Centroidal angular momentum L of the measured state, about the CoM, world frame
    /// [kg·m²/s].
    pub angular_momentum: Vector3<f64>,
    /// Set once the robot has fallen.
    pub fall: Option<Fall>,
    /// The gait commanded (the stepper runs it with the velocity trim added).
    pub command: GaitParams,
    /// The velocity trim in force [m/s].
    pub trim: [f64; 2],
}

/// How far the ground force the simulator applied is from the one the virtual constraint
/// asked for, on one stance tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintError {
    /// Angle between the realised and the commanded force [°].
    pub angle_deg: f64,
    /// |‖f‖ − ‖f_cmd‖| / ‖f_cmd‖.
    pub magnitude: f64,
}

/// The stance feet of a run so far: where each step's stance foot stood, from the first tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Footsteps {
    positions: Vec<Vector3<f64>>,
}

impl Footsteps {
    /// Adds the stance foot of `tick` when it landed then (or is the first).
    pub(crate) fn add(&mut self, tick: &TickRecord) {
        if tick.stepper.event == Some(StepEvent::Touchdown) || self.positions.is_empty() {
            self.positions.push(tick.stepper.stance_position);
        }
    }

    /// The stance feet in order [m].
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    /// Forgets them (a reset).
    pub fn clear(&mut self) {
        self.positions.clear();
    }
}

impl TickRecord {
    /// A stance tick more than 20 ms after the touchdown, before a fall.
    fn settled_stance(&self) -> bool {
        self.stepper.phase == Phase::Stance && self.stepper.phase_time >= 0.02
    }

    /// A settled stance tick on which the controller found its stance foot off the ground (a
    /// late landing, a bounce) and reached down for it instead of asking for the force. Such
    /// ticks have no [`constraint_error`](Self::constraint_error); the summary counts them.
    pub(crate) fn reaching_for_ground(&self) -> bool {
        self.settled_stance() && self.fall.is_none() && self.wbc.constraint_force.is_none()
    }

    /// The realised ground force (both feet, from the simulator's contacts) against the
    /// commanded m·λ·(x − r_cop), on stance ticks more than 20 ms after the touchdown (the
    /// landing impact is not the constraint's) and before a fall; `None` on other ticks.
    pub fn constraint_error(&self) -> Option<ConstraintError> {
        let commanded = self.wbc.constraint_force?;
        let settled = self.settled_stance();
        let norm = commanded.norm();
        if !settled || self.fall.is_some() || norm < 1e-9 {
            return None;
        }
        let realised: Vector3<f64> = [&self.contacts.left, &self.contacts.right]
            .into_iter()
            .flatten()
            .map(|c| c.force)
            .sum();
        let angle_deg = if realised.norm() > 1e-12 {
            realised.angle(&commanded).to_degrees()
        } else {
            180.0
        };
        Some(ConstraintError {
            angle_deg,
            magnitude: (realised.norm() - norm).abs() / norm,
        })
    }
}

/// The simulation and the controller, advanced together.
pub struct Runner {
    robot: RobotDescription,
    config: RunnerConfig,
    sim: World,
    controller: Controller,
    start_height: f64,
    fall: Option<Fall>,
}

/// Bolt's capability at `torque_limit` [N·m] (default: its URDF's), judging as `judged` says,
/// from a runner standing in LIPM walking: what `gaitlab gait` and the gait sweeps judge with.
pub fn bolt_capability(
    torque_limit: Option<f64>,
    judged: crate::robot::CapabilityConfig,
) -> Result<crate::robot::Capability, RunnerError> {
    let mut config = RunnerConfig::default();
    config.controller.capability = judged;
    config.controller.gait = crate::gait::Preset::LipmWalking.gait();
    config.sim.torque_limit = torque_limit;
    Ok(Runner::new(RobotDescription::bolt(), config)?
        .capability()
        .clone())
}

impl Runner {
    /// Places the robot at rest with its CoM at the gait's touchdown height above the feet, the
    /// feet at ±l_p/2 under it, and the right foot as the first stance foot.
    pub fn new(robot: RobotDescription, config: RunnerConfig) -> Result<Self, RunnerError> {
        config.validate()?;
        let model = &robot.model;
        let layout = BipedLayout::bolt(model, &robot.source)?;
        let half_width = 0.5 * config.controller.gait.pelvis_width;
        let mut q = vec![0.0; model.dof_count()];
        // Knees bent forward, as Bolt stands; the IK below refines this.
        for foot in [Foot::Left, Foot::Right] {
            let leg = layout.leg(foot);
            q[leg.dofs[1]] = 0.6;
            q[leg.dofs[2]] = -1.2;
        }
        let terrain = crate::sim::Terrain::for_sim(config.sim.terrain.as_ref())
            .map_err(crate::sim::SimError::from)?;
        let footholds = terrain.as_ref().and_then(|t| t.footholds());
        let start = [Foot::Left, Foot::Right].map(|foot| (foot, foot.lateral_sign() * half_width));
        // The feet start on the ground under them: a foothold's height, with a map.
        let ground = |x: f64, y: f64| terrain.as_ref().map_or(0.0, |t| t.height_at(x, y));
        let floor = start
            .iter()
            .map(|&(_, y)| ground(0.0, y))
            .fold(f64::NEG_INFINITY, f64::max);
        let mut base = Isometry3::translation(0.0, 0.0, floor + 0.35);
        let mut kin = Kinematics::new(model);
        let mut foot_x = 0.0;
        for _ in 0..5 {
            let r = layout.foot_radius;
            let left = Vector3::new(foot_x, half_width, floor + r);
            let right = Vector3::new(foot_x, -half_width, floor + r);
            let mut state = RobotState::at_rest(base, q);
            layout.place_feet(
                model,
                &mut kin,
                &mut state,
                &[(Foot::Left, left), (Foot::Right, right)],
                50,
            );
            q = state.q.to_vec();
            let com = kin.com(model);
            base.translation.vector.z += floor + config.controller.gait.com_height - com.z;
            foot_x = com.x;
        }
        if let Some(map) = &footholds {
            for (foot, y) in start {
                let p = nalgebra::Vector2::new(foot_x, y);
                let margin = layout.foot_radius;
                let on = map.containing(&p, margin, 1e-9);
                if on.is_none_or(|i| (map.regions()[i].height - floor).abs() > 1e-9) {
                    return Err(RunnerError::StartOffFoothold {
                        foot,
                        x: p.x,
                        y: p.y,
                        margin,
                    });
                }
            }
        }
        let initial = RobotState::at_rest(base, q);
        // Without terrain the ground is the plane z = 0, and the controller knows it.
        let flat_ground = terrain.is_none().then_some(0.0);
        let sim = World::with_terrain(
            &robot,
            config.sim.clone(),
            terrain,
            &initial,
            &model.links()[layout.left.foot_link].name,
            &model.links()[layout.right.foot_link].name,
        )?;
        let actuation = Actuation {
            torque_limits: JointVector::from_slice(sim.torque_limits()),
            armature: config.sim.armature,
            period: config.sim.dt,
        };
        let mut controller =
            Controller::new(model, layout, config.controller, &actuation, &initial)?;
        controller.set_footholds(footholds);
        controller.set_ground(flat_ground);
        let start_height = base.translation.vector.z
            - sim.ground_height(base.translation.vector.x, base.translation.vector.y);
        Ok(Self {
            robot,
            config,
            sim,
            controller,
            start_height,
            fall: None,
        })
    }

    /// The terrain's foothold map that the controller reads; `None` on flat ground and the
    /// heightfield.
    pub fn footholds(&self) -> Option<&crate::footholds::Footholds> {
        self.controller.stepper().footholds()
    }

    /// What the robot can do at the torque limits in force.
    pub fn capability(&self) -> &crate::robot::Capability {
        self.controller.capability()
    }

    /// The robot.
    pub fn robot(&self) -> &RobotDescription {
        &self.robot
    }

    /// The configuration in force: the run's, with the stepper settings of the last
    /// [`set_stepper_config`](Self::set_stepper_config).
    pub fn config(&self) -> &RunnerConfig {
        &self.config
    }

    /// The simulation (read-only).
    pub fn sim(&self) -> &World {
        &self.sim
    }

    /// The stepper (read-only).
    pub fn stepper(&self) -> &Stepper {
        self.controller.stepper()
    }

    /// The controller (read-only).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// World pose of every link now, by model link index: where a push or a ball lands.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.sim.link_poses()
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Replaces the stepper's weights and bounds from the next tick; an invalid set, or one
    /// with another control period than the simulation's, is refused and the old one kept.
    pub fn set_stepper_config(&mut self, config: StepperConfig) -> Result<(), RunnerError> {
        if (config.dt - self.config.sim.dt).abs() > 1e-12 {
            return Err(RunnerError::Periods {
                control: config.dt,
                sim: self.config.sim.dt,
            });
        }
        self.controller.set_stepper_config(config)?;
        self.config.controller.stepper = config;
        Ok(())
    }

    /// Enforces `limit` [N·m] on every joint, in the simulator and in the controller, from the
    /// next tick; an invalid one is refused and the old kept.
    pub(crate) fn set_torque_limit(&mut self, limit: f64) -> Result<(), RunnerError> {
        self.sim.set_torque_limit(limit)?;
        // The simulator checked the value; the controller takes one per joint of it.
        self.controller
            .set_torque_limits(self.sim.torque_limits())?;
        self.config.sim.torque_limit = Some(limit);
        Ok(())
    }

    /// Sets the gait for the next touchdown.
    pub fn set_gait(&mut self, gait: GaitParams) -> Result<(), StepperError> {
        self.controller.set_gait(gait)
    }

    /// The gait commanded.
    pub fn command(&self) -> &GaitParams {
        self.controller.command()
    }

    /// Pushes `link` at `point` (world) with `impulse` [N·s] during the next step.
    pub fn push_link(&mut self, link: usize, point: Vector3<f64>, impulse: Vector3<f64>) {
        self.sim.push_link(link, point, impulse);
    }

    /// Throws a ball of `mass` [kg] from `from` with `velocity` [m/s]; non-finite or
    /// non-positive values are refused.
    pub fn throw_ball(
        &mut self,
        from: Vector3<f64>,
        velocity: Vector3<f64>,
        mass: f64,
    ) -> Result<(), SimError> {
        self.sim.throw_ball(from, velocity, mass, 0.03, 1.5)
    }

    /// The terrain of this run, when the ground is uneven (fixed for the run).
    pub fn terrain(&self) -> Option<&crate::sim::Terrain> {
        self.sim.terrain()
    }

    /// The torque limit in force: the largest of the joints' finite limits [N·m] (Bolt's are
    /// all the same); infinite when no joint has one.
    pub fn torque_limit(&self) -> f64 {
        self.torque_limits()
            .iter()
            .copied()
            .filter(|l| l.is_finite())
            .reduce(f64::max)
            .unwrap_or(f64::INFINITY)
    }

    /// The torque limit of each joint [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        self.sim.torque_limits()
    }

    /// The first robot link hit by a ray from `origin` along `direction` within `max` metres:
    /// its index and the hit point, world frame (picking in the viewer).
    pub fn ray_cast(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        max: f64,
    ) -> Option<(usize, Vector3<f64>)> {
        self.sim.ray_cast(origin, direction, max)
    }

    /// One control period: measure, control, simulate.
    pub fn step(&mut self) -> TickRecord {
        let model = &self.robot.model;
        let time = self.sim.time();
        let state = self.sim.measure(model);
        let link_poses = self.sim.link_poses();
        let out = self.controller.step(&state, time);
        let start = std::time::Instant::now();
        self.sim.step(model, &out.wbc.torques);
        let sim_time = start.elapsed().as_secs_f64();
        let contacts = self.sim.contacts();
        let balls = self.sim.balls();
        if self.fall.is_none() {
            let p = state.world_T_base.translation.vector;
            let height = p.z - self.sim.ground_height(p.x, p.y);
            if height < 0.6 * self.start_height {
                self.fall = Some(Fall::BaseTooLow { height });
            } else if let Some(&link) = contacts.other_links.first() {
                self.fall = Some(Fall::LinkOnGround {
                    link: model.links()[link].name.clone(),
                });
            }
        }
        TickRecord {
            time,
            state,
            link_poses,
            com: out.com,
            stepper: out.stepper,
            wbc: out.wbc,
            applied_torques: JointVector::from_slice(self.sim.applied_torques()),
            torque_limits: JointVector::from_slice(self.sim.torque_limits()),
            balls,
            contacts,
            angular_momentum: out.angular_momentum,
            controller_time: out.time,
            sim_time,
            fall: self.fall.clone(),
            command: *self.controller.command(),
            trim: self.controller.trim(),
        }
    }
}
