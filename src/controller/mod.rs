//! What a robot would run: the stepper, the whole-body controller, contact and state
//! estimation, the heading the stepper's frame keeps, and the velocity trim, built from one
//! validated [`ControllerConfig`].
//!
//! Its interface is what hardware gives a controller: [`Controller::step`] takes a measured
//! state (base pose and twist, joint angles and speeds) and the time, and returns the torques
//! and what it decided. It never sees the simulator.

use crate::centroidal::CentroidalState;
use crate::config::{Checker, RangeError};
use crate::gait::{Foot, GaitParams};
use crate::robot::capability::Motion;
use crate::robot::{Capability, CapabilityConfig, Kinematics, RobotModel, RobotState};
use crate::stepper::{
    StepEvent, Stepper, StepperConfig, StepperError, StepperInput, StepperOutput,
};
use crate::wbc::inverse_dynamics::WbcError;
use crate::wbc::{Actuation, BipedLayout, Measurement, WbcConfig, WbcOutput, WholeBodyController};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The velocity trim: an integrator on the velocity error over the last two steps adjusts the
/// velocity the nominal gait is computed for. A mechanism beyond the paper, off by default: the
/// inverse-dynamics controller meets every scenario's speed without it (docs/measurements.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrimConfig {
    /// Fraction of the two-step velocity error added to the trim at each touchdown; 0 turns it
    /// off (default: 0.0).
    pub gain: f64,
    /// Largest trim, per axis [m/s] (default: 0.2).
    pub limit: f64,
    /// Largest two-step velocity error that is integrated, per axis [m/s] (default: 0.1): a
    /// larger one is a push or a new command, which the stepper absorbs. A steady bias above it
    /// is not corrected.
    pub error_limit: f64,
}

impl TrimConfig {
    /// Checks gain ≥ 0, limit ≥ 0 and error_limit > 0, all finite.
    pub fn validate(&self) -> Result<(), RangeError> {
        let trim = Checker::new("trim");
        trim.check("gain", self.gain, "finite and ≥ 0", self.gain >= 0.0)?;
        trim.check("limit", self.limit, "finite and ≥ 0", self.limit >= 0.0)?;
        trim.check(
            "error_limit",
            self.error_limit,
            "finite and > 0",
            self.error_limit > 0.0,
        )
    }
}

impl Default for TrimConfig {
    fn default() -> Self {
        Self {
            gain: 0.0,
            limit: 0.2,
            error_limit: 0.1,
        }
    }
}

/// Everything the controller is configured with.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// The step-adaptation controller.
    pub stepper: StepperConfig,
    /// The whole-body controller.
    pub wbc: WbcConfig,
    /// The gait at the start.
    pub gait: GaitParams,
    /// The velocity trim.
    pub trim: TrimConfig,
    /// How gaits are judged against the robot's limits.
    pub capability: CapabilityConfig,
}

/// Why a controller cannot be built or reconfigured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The gait or stepper settings are invalid.
    #[error(transparent)]
    Stepper(#[from] StepperError),
    /// The whole-body controller could not be built.
    #[error(transparent)]
    Wbc(#[from] WbcError),
    /// The velocity trim's settings are out of range.
    #[error(transparent)]
    Trim(RangeError),
    /// The capability model's settings are out of range.
    #[error(transparent)]
    Capability(RangeError),
    /// The capability model cannot be built for this robot.
    #[error(transparent)]
    CapabilityModel(#[from] crate::robot::CapabilityError),
    /// Two parts of the configuration disagree on a value they must share.
    #[error("{what} must agree: {values}")]
    Disagree {
        /// The quantity, e.g. "gravity [m/s²]".
        what: &'static str,
        /// Who says what.
        values: String,
    },
}

impl ControllerConfig {
    /// Checks what no single part can: the trim's ranges, and that the gait and the
    /// whole-body controller assume the same gravity.
    pub fn validate(&self) -> Result<(), ControllerError> {
        self.trim.validate().map_err(ControllerError::Trim)?;
        self.capability
            .validate()
            .map_err(ControllerError::Capability)?;
        self.wbc.validate().map_err(WbcError::from)?;
        if (self.gait.gravity - self.wbc.gravity).abs() > 1e-12 {
            return Err(ControllerError::Disagree {
                what: "gravity [m/s²]",
                values: format!("gait {}, wbc {}", self.gait.gravity, self.wbc.gravity),
            });
        }
        Ok(())
    }
}

/// What the controller decided this tick.
#[derive(Debug, Clone)]
pub struct ControllerOutput {
    /// The measured CoM and its velocity.
    pub com: CentroidalState,
    /// Centroidal angular momentum L of the measured state, about the CoM, world frame
    /// [kg·m²/s].
    pub angular_momentum: Vector3<f64>,
    /// The stepper's decisions.
    pub stepper: StepperOutput,
    /// The whole-body controller's torques and what it planned.
    pub wbc: WbcOutput,
    /// Wall time of this tick, from the measured state to the torques [s].
    pub time: f64,
}

/// The controller of a biped: stepper, whole-body control, estimation.
pub struct Controller {
    model: RobotModel,
    config: ControllerConfig,
    kin: Kinematics,
    stepper: Stepper,
    wbc: WholeBodyController,
    /// What the robot can do, at the torque limits in force (the stepper's too).
    capability: std::sync::Arc<Capability>,
    /// The heading the gait's velocities and the stepper's frame refer to: the base's starting
    /// yaw. Bolt cannot turn on purpose (no hip yaw joint), and the base's own yaw wobbles; a
    /// fixed heading keeps the footsteps on course [rad].
    heading: f64,
    command: GaitParams,
    trim: [f64; 2],
    /// (time, CoM) at the last three touchdowns.
    touchdowns: Vec<(f64, Vector3<f64>)>,
}

impl Controller {
    /// A controller for `model` with the biped `layout`, starting in `initial` with the right
    /// foot as the stance foot; `actuation` is what its motors can do.
    pub fn new(
        model: &RobotModel,
        layout: BipedLayout,
        config: ControllerConfig,
        actuation: &Actuation,
        initial: &RobotState,
    ) -> Result<Self, ControllerError> {
        config.validate()?;
        let mut kin = Kinematics::new(model);
        kin.update(model, initial);
        let capability = Capability::new(
            model,
            &layout,
            initial,
            &actuation.torque_limits,
            actuation.armature,
            Motion {
                swing_height: config.wbc.swing_height,
                swing_descent_running: config.wbc.swing_descent_running,
                landing_rate: config.wbc.landing_rate,
                height_gains: crate::centroidal::HeightGains {
                    kp: config.wbc.height_kp,
                    kd: config.wbc.height_kd,
                },
                contact_force: config.wbc.inverse_dynamics.contact_force,
            },
            config.capability,
        )?;
        let wbc = WholeBodyController::new(config.wbc, layout, model, actuation, &initial.q)?;
        let right = wbc.foot_contact(&kin, Foot::Right);
        let capability = std::sync::Arc::new(capability);
        let stepper = Stepper::new(config.stepper, config.gait, Foot::Right, right)?
            .with_capability(capability.clone());
        let r = initial.world_T_base.rotation.to_rotation_matrix();
        Ok(Self {
            model: model.clone(),
            config,
            kin,
            stepper,
            wbc,
            capability,
            heading: r[(1, 0)].atan2(r[(0, 0)]),
            command: config.gait,
            trim: [0.0; 2],
            touchdowns: Vec::with_capacity(4),
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// What the robot can do at the torque limits in force.
    pub fn capability(&self) -> &Capability {
        &self.capability
    }

    /// The stepper (read-only).
    pub fn stepper(&self) -> &Stepper {
        &self.stepper
    }

    /// The gait commanded.
    pub fn command(&self) -> &GaitParams {
        &self.command
    }

    /// The velocity trim in force [m/s].
    pub fn trim(&self) -> [f64; 2] {
        self.trim
    }

    /// Replaces the stepper's weights and bounds from the next tick; an invalid set is refused
    /// and the old one kept.
    pub fn set_stepper_config(&mut self, config: StepperConfig) -> Result<(), ControllerError> {
        self.stepper.set_config(config)?;
        self.config.stepper = config;
        Ok(())
    }

    /// Keeps every torque within `limits` [N·m] (per joint) from the next tick; limits that
    /// are not positive, or not one per joint, are refused and the old ones kept.
    pub fn set_torque_limits(&mut self, limits: &[f64]) -> Result<(), ControllerError> {
        self.wbc.set_torque_limits(limits)?;
        self.capability = std::sync::Arc::new(self.capability.with_limits(limits)?);
        self.stepper.set_capability(self.capability.clone());
        Ok(())
    }

    /// Gives the stepper the terrain's foothold map, as perception would; `None`: a foot may
    /// land anywhere.
    pub fn set_footholds(&mut self, map: Option<crate::footholds::Footholds>) {
        self.stepper.set_footholds(map);
    }

    /// Sets the flat ground's height [m], `None` where it is not known (a heightfield): off a
    /// foothold map the swing foot then lands on its surface (`[wbc] swing_to_ground`).
    pub fn set_ground(&mut self, height: Option<f64>) {
        self.wbc.set_ground(height);
    }

    /// Sets the gait for the next touchdown.
    pub fn set_gait(&mut self, gait: GaitParams) -> Result<(), StepperError> {
        self.stepper.set_gait(self.trimmed(gait))?;
        self.command = gait;
        Ok(())
    }

    fn trimmed(&self, gait: GaitParams) -> GaitParams {
        GaitParams {
            vx: gait.vx + self.trim[0],
            vy: gait.vy + self.trim[1],
            ..gait
        }
    }

    /// Updates the velocity trim at a touchdown from the CoM's mean velocity over two steps, in
    /// the heading frame that the gait's velocity is given in.
    fn update_trim(&mut self, time: f64, com: Vector3<f64>) {
        self.touchdowns.push((time, com));
        if self.touchdowns.len() > 3 {
            self.touchdowns.remove(0);
        }
        let t = &self.config.trim;
        if t.gain <= 0.0 || self.touchdowns.len() < 3 {
            return;
        }
        let (t0, c0) = self.touchdowns[0];
        let world = (com - c0) / (time - t0);
        let (s, c) = self.heading.sin_cos();
        let v = [c * world.x + s * world.y, -s * world.x + c * world.y];
        let error = [self.command.vx - v[0], self.command.vy - v[1]];
        for (trim, e) in self.trim.iter_mut().zip(error) {
            if e.abs() > t.error_limit {
                continue;
            }
            *trim = (*trim + t.gain * e).clamp(-t.limit, t.limit);
        }
        // A trimmed gait the stepper refuses (out of its reach) keeps the previous one.
        let _ = self.stepper.set_gait(self.trimmed(self.command));
    }

    /// One control tick: the torques for the measured `state` at `time` [s].
    pub fn step(&mut self, state: &RobotState, time: f64) -> ControllerOutput {
        let started = std::time::Instant::now();
        let model = &self.model;
        self.kin.update(model, state);
        let com = CentroidalState::new(self.kin.com(model), self.kin.com_velocity(model));
        let (angular_momentum, _) =
            self.kin
                .centroidal_momentum_about(model, &com.com, &com.com_vel);
        let swing = self.stepper.stance_foot().other();
        let input = StepperInput {
            state: com,
            yaw: self.heading,
            swing_foot: Some(self.wbc.foot_contact(&self.kin, swing)),
            swing_velocity: Some(self.wbc.foot_velocity(&self.kin, swing)),
            stance_foot: Some(self.wbc.foot_contact(&self.kin, swing.other())),
            // Flights end at the stepper's planned time: no early landing is sensed. Sensing
            // one kinematically (the swing foot within a threshold of the last stance foot's
            // height) changed nothing on flat ground at 0.3 mm, slowed running at 2-5 mm
            // (run-forward 0.30 of 0.5 m/s) and cut run-rough's flights short (0.433 m/s at
            // 0.3 mm, 0.452 without); the controller's force estimate fires in mid-flight,
            // where the legs accelerate hard and the model's 5 % mismatch with rapier reads
            // as newtons.
            swing_contact: false,
        };
        let stepper = self.stepper.tick(&input);
        let measured = Measurement {
            time,
            com,
            angular_momentum,
        };
        let wbc = self
            .wbc
            .compute(model, &self.kin, state, &measured, &stepper);
        if stepper.event == Some(StepEvent::Touchdown) {
            self.update_trim(time, com.com);
        }
        ControllerOutput {
            com,
            angular_momentum,
            stepper,
            wbc,
            time: started.elapsed().as_secs_f64(),
        }
    }
}
