//! The whole-body controller: joint torques from the stepper's decisions and the measured state.
//!
//! Each tick: the references ([`super::targets`]), then the torques, by the inverse-dynamics QP
//! (assembled once, solved exact, else relaxed, else the Jacobian-transpose mapping within the
//! limits) or by the Jacobian-transpose mapping alone.

use super::config::{WbcConfig, WbcMethod, check_torque_limits};
use super::inverse_dynamics::{InverseDynamicsSolution, WbcError};
use super::targets::{References, Targets, TickInputs};
use super::transpose::JacobianTranspose;
use super::workspace::{Assembled, Problem, Workspace};
use crate::centroidal::CentroidalState;
use crate::gait::Foot;
use crate::robot::BipedLayout;
use crate::robot::{JointVector, Kinematics, RobotModel, RobotState};
use crate::stepper::StepperOutput;
use nalgebra::Vector3;

/// What this tick's measurement says about the whole robot, computed once by its caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Measurement {
    /// The time of the measured state [s].
    pub time: f64,
    /// The CoM and its velocity, world frame.
    pub com: CentroidalState,
    /// The centroidal angular momentum L about the CoM, world frame [kg·m²/s].
    pub angular_momentum: Vector3<f64>,
}

/// What the motors can do: the controller keeps its torques within these itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuation {
    /// Largest |τ| per joint [N·m].
    pub torque_limits: JointVector,
    /// Reflected rotor inertia of every joint [kg·m²].
    pub armature: f64,
    /// The control period each torque is held for [s].
    pub period: f64,
}

/// What the controller commanded this tick.
#[derive(Debug, Clone, PartialEq)]
pub struct WbcOutput {
    /// Joint torques by degree of freedom, before the simulator's clamp [N·m].
    pub torques: JointVector,
    /// The ground force the stance leg pushes for, world frame; `None` in flight [N].
    pub stance_force: Option<Vector3<f64>>,
    /// The swing foot's reference position (foot frame), world frame [m].
    pub swing_reference: Vector3<f64>,
    /// The ground force the virtual constraint asks for, m·λ·(x − r_cop) with the height task,
    /// before any attitude or momentum task bends it; `None` in flight and when the stance foot
    /// was found off the ground and no force was asked of it; zero in sneaking's ballistic
    /// phase [N].
    pub constraint_force: Option<Vector3<f64>>,
    /// The inverse-dynamics QP's answer, when it computed the torques.
    pub inverse_dynamics: Option<InverseDynamicsSolution>,
    /// The ground force on the left and the right foot as the controller estimates it from
    /// its dynamics and its last torques, world frame [N]; `None` before it can (the first
    /// tick, or the Jacobian-transpose method).
    pub foot_forces: Option<[Vector3<f64>; 2]>,
    /// Why the exact inverse-dynamics QP gave no answer this tick: the relaxed QP stood in
    /// (then `inverse_dynamics` holds its answer), or, when that failed too, the
    /// Jacobian-transpose mapping (then it is `None`).
    pub fallback: Option<WbcError>,
}

/// Enforces the virtual constraint on the robot; holds the swing state between ticks.
pub(crate) struct WholeBodyController {
    config: WbcConfig,
    layout: BipedLayout,
    references: References,
    transpose: JacobianTranspose,
    /// The inverse-dynamics workspace (built with the `inverse-dynamics` method).
    id: Option<Box<Workspace>>,
    /// The flat ground's height where it is known and the swing lands on it
    /// ([`WbcConfig::swing_to_ground`]) [m].
    ground: Option<f64>,
}

impl WholeBodyController {
    /// A controller for the biped `layout`.
    ///
    /// `actuation` holds what the motors can do, `posture` the joint angles the posture task
    /// returns to (the standing posture).
    pub fn new(
        config: WbcConfig,
        layout: BipedLayout,
        model: &RobotModel,
        actuation: &Actuation,
        posture: &[f64],
    ) -> Result<Self, WbcError> {
        config.validate()?;
        let n = model.dof_count();
        if posture.len() != n || actuation.torque_limits.len() != n {
            return Err(WbcError::Config(format!(
                "the robot has {n} joints, the posture {} and the torque limits {}",
                posture.len(),
                actuation.torque_limits.len()
            )));
        }
        check_torque_limits(&actuation.torque_limits)?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(actuation.period)
            && actuation.armature.is_finite()
            && actuation.armature >= 0.0)
        {
            return Err(WbcError::Config(format!(
                "the control period must be positive ({} s) and the armature non-negative ({} kg·m²)",
                actuation.period, actuation.armature
            )));
        }
        let id = match config.method {
            WbcMethod::JacobianTranspose => None,
            WbcMethod::InverseDynamics => Some(Box::new(Workspace::new(
                &config, model, actuation, posture,
            )?)),
        };
        Ok(Self {
            config,
            layout,
            references: References::default(),
            transpose: JacobianTranspose::new(n),
            id,
            ground: None,
        })
    }

    /// Sets the flat ground's height [m], `None` where it is not known (a heightfield): off a
    /// foothold map the swing foot then lands on its surface ([`WbcConfig::swing_to_ground`]).
    pub fn set_ground(&mut self, height: Option<f64>) {
        self.ground = height.filter(|z| z.is_finite() && self.config.swing_to_ground);
    }

    /// Keeps every torque within `limits` [N·m] from the next tick (per joint); limits that
    /// are not positive, or not one per joint, are refused and the old ones kept.
    pub fn set_torque_limits(&mut self, limits: &[f64]) -> Result<(), WbcError> {
        check_torque_limits(limits)?;
        match self.id.as_mut() {
            Some(id) => id.set_torque_limits(limits),
            None => Ok(()),
        }
    }

    /// The contact point of a foot: its sphere's lowest point [m].
    pub(crate) fn foot_contact(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        self.layout.foot_contact(kin, foot)
    }

    /// The velocity of the foot's contact point, world frame [m/s].
    pub(crate) fn foot_velocity(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        let point = self.layout.foot_contact(kin, foot);
        kin.point_velocity(self.layout.leg(foot).foot_link, &point)
    }

    /// Joint torques for this tick.
    pub fn compute(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        measured: &Measurement,
        step: &StepperOutput,
    ) -> WbcOutput {
        let i = TickInputs {
            config: &self.config,
            layout: &self.layout,
            model,
            kin,
            state,
            measured,
            step,
            ground: self.ground,
        };
        let targets = self.references.targets(&i);
        let mut output = match self.id.as_deref_mut() {
            None => self.transpose.torques(&i, &targets),
            Some(id) => {
                let assembled = id.assemble(&i, &targets);
                match id.solve(&assembled, Problem::Exact) {
                    Ok(solution) => id_output(solution, &assembled, &targets),
                    Err(error) => {
                        // The contact gives way first: the relaxed problem lets the contact
                        // point accelerate at a price. Should that fail too, the
                        // Jacobian-transpose mapping of the same references stands in, within
                        // the limits. Either way the output says why.
                        let mut out = match id.solve(&assembled, Problem::Relaxed) {
                            Ok(solution) => id_output(solution, &assembled, &targets),
                            Err(_) => {
                                let mut out = self.transpose.torques(&i, &targets);
                                for (t, l) in out.torques.iter_mut().zip(id.torque_limits()) {
                                    *t = t.clamp(-l, *l);
                                }
                                out
                            }
                        };
                        out.fallback = Some(error);
                        out
                    }
                }
            }
        };
        // A stance foot found off the ground is not asked for the force.
        output.constraint_force = targets
            .stance
            .map(|st| st.force)
            .filter(|_| output.stance_force.is_some());
        if let Some(id) = self.id.as_mut() {
            id.set_commanded(&output.torques);
            output.foot_forces = id.foot_forces();
        }
        output
    }
}

/// What the inverse-dynamics QP's answer commands.
fn id_output(
    solution: InverseDynamicsSolution,
    assembled: &Assembled,
    targets: &Targets,
) -> WbcOutput {
    WbcOutput {
        torques: solution.torques,
        stance_force: targets
            .stance
            .as_ref()
            .filter(|_| assembled.contact())
            .map(|_| solution.force),
        swing_reference: targets.swing.position,
        constraint_force: None,
        foot_forces: None,
        inverse_dynamics: Some(solution),
        fallback: None,
    }
}
