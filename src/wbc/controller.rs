//! The whole-body controller: joint torques from the stepper's decisions and the measured state.

use super::inverse_dynamics::{
    ContactState, IdDynamics, IdError, IdLayout, IdLimits, IdSolution, IdTasks, InverseDynamicsQp,
};
use super::layout::BipedLayout;
use crate::centroidal::{CentroidalState, HeightGains, constraint_acceleration};
use crate::gait::Foot;
use crate::robot::{BASE_DOFS, Dynamics, JointVector, Kinematics, RobotModel, RobotState, skew};
use crate::stepper::{Phase, StepEvent, StepperOutput};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Gains and limits of the whole-body controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WbcConfig {
    /// CoM-height stiffness k_p [1/s²] (default: 400.0).
    pub height_kp: f64,
    /// CoM-height damping k_d [1/s] (default: 40.0).
    pub height_kd: f64,
    /// Base attitude gains in the modes without flight (LIPM walking, walking, sneaking)
    /// (default: roll/pitch 6.0 and 0.3, no momentum damping, yaw 3.0 and 0.4).
    pub attitude: AttitudeGains,
    /// Base attitude gains in running (default: roll/pitch 6.0 and 0.3, momentum damping 0.6,
    /// yaw 1.0 and 0.1). A yaw moment needs a stance force across the lever from the foot to
    /// the CoM; in a 0.1 s running stance that force is large and upsets the CoM: the walking
    /// yaw gains made Bolt fall within 30 s of running.
    pub attitude_running: AttitudeGains,
    /// Weight of the attitude moment against the virtual-constraint force in the stance-force
    /// least squares [1/m²] (default: 20.0).
    pub moment_weight: f64,
    /// Friction coefficient the stance force respects (default: 0.8).
    pub friction: f64,
    /// Swing-foot stiffness [N/m] (default: 800.0).
    pub swing_kp: f64,
    /// Swing-foot damping [N·s/m] (default: 20.0).
    pub swing_kd: f64,
    /// Swing-foot lift at mid-swing [m] (default: 0.05).
    pub swing_height: f64,
    /// How far below the ground the swing foot aims, so that it lands on time [m]
    /// (default: 0.0).
    pub touchdown_depth: f64,
    /// How far the leg that took off lifts its foot during flight [m] (default: 0.03).
    pub flight_lift: f64,
    /// Rate λ at which the height reference joins (13) after a touchdown that deviates from the
    /// nominal one, (δz + (δż + λδz)t)·e^{−λt} [1/s] (default: 20.0).
    pub landing_rate: f64,
    /// Gravity g [m/s²] (default: 9.81).
    pub gravity: f64,
    /// How the references become joint torques (default: `inverse-dynamics`).
    pub method: WbcMethod,
    /// The inverse-dynamics QP's weights, gains and limits (used by `inverse-dynamics`).
    pub inverse_dynamics: IdConfig,
}

/// How the whole-body controller turns its references into joint torques.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WbcMethod {
    /// The stance leg maps the tilted virtual-constraint force through τ = −Jᵀf; the swing
    /// leg is a Cartesian impedance with its weight compensated. Ignores the legs' inertia,
    /// the swing leg's reaction and the torque limits.
    JacobianTranspose,
    /// The task-space inverse-dynamics QP ([`super::inverse_dynamics`]): the rigid-body
    /// dynamics, the contact and the torque limits as constraints.
    InverseDynamics,
}

/// Weights, gains and limits of the inverse-dynamics QP. A weight multiplies the squared error
/// of its task in the task's units; the force task is the reference, at 1 per N².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdConfig {
    /// Weight of the ground-force task f = f_vc, the virtual constraint itself [1/N²]
    /// (default: 1.0).
    pub force_weight: f64,
    /// Weight of the centroidal angular-momentum task L̇ = (p − x) × f = −k_L·L, the paper's
    /// premise L ≈ 0 [1/(N·m)²] (default: 1.0).
    pub momentum_weight: f64,
    /// Rate k_L at which L is driven to zero [1/s] (default: 5.0).
    pub momentum_gain: f64,
    /// Weight of the base roll, pitch and heading task on ω̇_B in the modes without flight
    /// [s⁴/rad²] (default: 0.0015): 1 rad/s² of the base is about 0.05 N of tilted stance
    /// force. At 0.02 the walking scenarios realised the constraint's direction within
    /// 6.6-9.7° (p95), at 0.001-0.003 within 3-6°. paper-fig2's recovery from its second ball
    /// is sensitive to it: in a sweep of 0.0005, 0.001, 0.0015, 0.002, 0.003 and 0.02 its DCM
    /// offset returned within 1 cm in 5 steps only at 0.0015 and 0.02.
    pub attitude_weight: f64,
    /// The same in running [s⁴/rad²] (default: 0.02). The tilt it asks for moves the CoM:
    /// running in place drifted +0.057 m/s at 0.001, +0.029 at 0.01, +0.014 at 0.02, +0.003 at
    /// 0.03 and −0.104 at 0.1; paper-fig2 falls after its second ball at 0.03.
    pub attitude_weight_running: f64,
    /// Base roll and pitch stiffness [1/s²] (default: 100.0).
    pub attitude_kp: f64,
    /// Base roll and pitch damping [1/s] (default: 20.0).
    pub attitude_kd: f64,
    /// Base heading stiffness [1/s²] (default: 50.0).
    pub yaw_kp: f64,
    /// Base heading damping [1/s] (default: 10.0).
    pub yaw_kd: f64,
    /// Weight of the feet's acceleration tasks off the ground [s⁴/m²] (default: 0.1): 1 m/s²
    /// of a 0.18 kg leg is about 0.2 N.
    pub swing_weight: f64,
    /// Swing-foot stiffness [1/s²] (default: 900.0).
    pub swing_kp: f64,
    /// Swing-foot damping [1/s] (default: 60.0).
    pub swing_kd: f64,
    /// Weight of the posture regulariser toward the standing joint angles [s⁴/rad²]
    /// (default: 1e-5).
    pub posture_weight: f64,
    /// Posture stiffness [1/s²] (default: 25.0).
    pub posture_kp: f64,
    /// Posture damping [1/s] (default: 10.0).
    pub posture_kd: f64,
    /// ε of ε‖x‖², which makes the QP strictly convex (default: 1e-8).
    pub regularisation: f64,
    /// Smallest stance normal force [N] (default: 0.5).
    pub normal_min: f64,
    /// Largest stance normal force [N] (default: 80.0, about 6.5 body weights).
    pub normal_max: f64,
    /// Horizon over which the joint limits are kept [s] (default: 0.05).
    pub joint_limit_horizon: f64,
    /// Damping of the contact point's velocity, so that a slip does not persist [1/s]
    /// (default: 0.0).
    pub contact_damping: f64,
    /// Estimated normal force above which the stance foot carries the robot [N] (default: 2.0,
    /// a sixth of Bolt's weight). Below it the stance foot is treated as off the ground.
    pub contact_force: f64,
    /// Speed at which a stance foot that is off the ground reaches down for it [m/s]
    /// (default: 0.3).
    pub ground_search_speed: f64,
    /// Time after a touchdown during which the stance foot is trusted to carry the robot
    /// whatever the estimate says [s] (default: 0.02).
    pub contact_grace: f64,
}

/// Torque limits must be positive (infinite for a joint without one).
fn check_torque_limits(limits: &[f64]) -> Result<(), IdError> {
    match limits.iter().find(|l| l.is_nan() || **l <= 0.0) {
        Some(l) => Err(IdError::Config(format!(
            "torque limits must be positive, got {l} N·m"
        ))),
        None => Ok(()),
    }
}

impl WbcConfig {
    /// Checks every gain, weight and limit: finite, non-negative where a sign matters,
    /// positive where it divides, f_min ≤ f_max.
    pub fn validate(&self) -> Result<(), IdError> {
        let c = self;
        let i = &c.inverse_dynamics;
        let non_negative = [
            ("height_kp", c.height_kp),
            ("height_kd", c.height_kd),
            ("moment_weight", c.moment_weight),
            ("friction", c.friction),
            ("swing_kp", c.swing_kp),
            ("swing_kd", c.swing_kd),
            ("swing_height", c.swing_height),
            ("flight_lift", c.flight_lift),
            ("landing_rate", c.landing_rate),
            ("inverse_dynamics.force_weight", i.force_weight),
            ("inverse_dynamics.momentum_weight", i.momentum_weight),
            ("inverse_dynamics.momentum_gain", i.momentum_gain),
            ("inverse_dynamics.attitude_weight", i.attitude_weight),
            (
                "inverse_dynamics.attitude_weight_running",
                i.attitude_weight_running,
            ),
            ("inverse_dynamics.attitude_kp", i.attitude_kp),
            ("inverse_dynamics.attitude_kd", i.attitude_kd),
            ("inverse_dynamics.yaw_kp", i.yaw_kp),
            ("inverse_dynamics.yaw_kd", i.yaw_kd),
            ("inverse_dynamics.swing_weight", i.swing_weight),
            ("inverse_dynamics.swing_kp", i.swing_kp),
            ("inverse_dynamics.swing_kd", i.swing_kd),
            ("inverse_dynamics.posture_weight", i.posture_weight),
            ("inverse_dynamics.posture_kp", i.posture_kp),
            ("inverse_dynamics.posture_kd", i.posture_kd),
            ("inverse_dynamics.normal_min", i.normal_min),
            ("inverse_dynamics.contact_damping", i.contact_damping),
            (
                "inverse_dynamics.ground_search_speed",
                i.ground_search_speed,
            ),
            ("inverse_dynamics.contact_grace", i.contact_grace),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(IdError::Config(format!(
                    "wbc.{name} = {v} must be finite and ≥ 0"
                )));
            }
        }
        let positive = [
            ("gravity", c.gravity),
            ("inverse_dynamics.regularisation", i.regularisation),
            (
                "inverse_dynamics.joint_limit_horizon",
                i.joint_limit_horizon,
            ),
            ("inverse_dynamics.normal_max", i.normal_max),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(IdError::Config(format!(
                    "wbc.{name} = {v} must be finite and > 0"
                )));
            }
        }
        if i.normal_min > i.normal_max {
            return Err(IdError::Config(format!(
                "wbc.inverse_dynamics.normal_min ({}) must not exceed normal_max ({})",
                i.normal_min, i.normal_max
            )));
        }
        if !c.inverse_dynamics.contact_force.is_finite() || !c.touchdown_depth.is_finite() {
            return Err(IdError::Config(
                "wbc.inverse_dynamics.contact_force and wbc.touchdown_depth must be finite".into(),
            ));
        }
        Ok(())
    }
}

impl Default for IdConfig {
    fn default() -> Self {
        Self {
            force_weight: 1.0,
            momentum_weight: 1.0,
            momentum_gain: 5.0,
            attitude_weight: 0.0015,
            attitude_weight_running: 0.02,
            attitude_kp: 100.0,
            attitude_kd: 20.0,
            yaw_kp: 50.0,
            yaw_kd: 10.0,
            swing_weight: 0.1,
            swing_kp: 900.0,
            swing_kd: 60.0,
            posture_weight: 1e-5,
            posture_kp: 25.0,
            posture_kd: 10.0,
            regularisation: 1e-8,
            normal_min: 0.5,
            normal_max: 80.0,
            joint_limit_horizon: 0.05,
            contact_damping: 0.0,
            contact_force: 2.0,
            ground_search_speed: 0.3,
            contact_grace: 0.02,
        }
    }
}

/// Gains of the base attitude task in stance: the moment the stance force is tilted to make.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeGains {
    /// Base roll and pitch stiffness [N·m/rad].
    pub kp: f64,
    /// Roll and pitch damping on the base's own angular velocity [N·m·s/rad].
    pub kd: f64,
    /// Roll and pitch damping on the robot's average angular velocity I_c⁻¹L [N·m·s/rad]. The
    /// ground's moment is the only thing that changes L, and whatever L is left at take-off
    /// spins the light base through the whole flight: with base-rate damping alone the base
    /// rolled ±1 rad per flight.
    pub momentum_kd: f64,
    /// Base yaw stiffness toward the starting heading [N·m/rad]. Bolt has no hip yaw joint and
    /// point feet: only the stance force's lever about the CoM can turn it.
    pub yaw_kp: f64,
    /// Base yaw damping [N·m·s/rad].
    pub yaw_kd: f64,
}

impl Default for WbcConfig {
    fn default() -> Self {
        Self {
            height_kp: 400.0,
            height_kd: 40.0,
            attitude: AttitudeGains {
                kp: 6.0,
                kd: 0.3,
                momentum_kd: 0.0,
                yaw_kp: 3.0,
                yaw_kd: 0.4,
            },
            attitude_running: AttitudeGains {
                kp: 6.0,
                kd: 0.3,
                momentum_kd: 0.6,
                yaw_kp: 1.0,
                yaw_kd: 0.1,
            },
            moment_weight: 20.0,
            friction: 0.8,
            swing_kp: 800.0,
            swing_kd: 20.0,
            swing_height: 0.05,
            touchdown_depth: 0.0,
            flight_lift: 0.03,
            landing_rate: 20.0,
            gravity: 9.81,
            method: WbcMethod::InverseDynamics,
            inverse_dynamics: IdConfig::default(),
        }
    }
}

/// What this tick's measurement says about the whole robot, computed once by its caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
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
    pub inverse_dynamics: Option<IdSolution>,
    /// The ground force on the left and the right foot as the controller estimates it from
    /// its dynamics and its last torques, world frame [N]; `None` before it can (the first
    /// tick, or the Jacobian-transpose method).
    pub foot_forces: Option<[Vector3<f64>; 2]>,
    /// Why the exact inverse-dynamics QP gave no answer this tick: the relaxed QP stood in
    /// (then `inverse_dynamics` holds its answer), or, when that failed too, the
    /// Jacobian-transpose mapping (then it is `None`).
    pub fallback: Option<IdError>,
}

/// Where a foot should be, and whether its leg carries its own weight (not in free fall).
#[derive(Debug, Clone, Copy)]
struct FootTarget {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    supported: bool,
}

/// What the stance phase asks for.
#[derive(Debug, Clone, Copy)]
struct StanceTargets {
    /// Time since the touchdown [s].
    since_touchdown: f64,
    /// A foot resting on the ground unloaded (sneaking's ballistic phase): a contact whatever
    /// the load estimate reads.
    resting: bool,
    /// The stance foot's contact point [m].
    cop: Vector3<f64>,
    /// The measured CoM and its velocity.
    com: Vector3<f64>,
    com_vel: Vector3<f64>,
    /// The virtual-constraint force with the height task [N].
    force: Vector3<f64>,
    /// Whether the gait has flights (the running attitude gains).
    running: bool,
}

/// This tick's references, before they become torques.
#[derive(Debug, Clone, Copy)]
struct Targets {
    stance_foot: Foot,
    stance: Option<StanceTargets>,
    /// In flight: the foot of the leg that took off.
    hold: Option<FootTarget>,
    swing: FootTarget,
    /// Base roll and pitch relative to the heading, as a rotation vector [rad].
    tilt: Vector3<f64>,
    /// Base yaw minus the starting heading [rad].
    yaw_error: f64,
    /// Whether the gait in force has flights.
    running: bool,
    /// The measured centroidal angular momentum [kg·m²/s].
    angular_momentum: Vector3<f64>,
}

/// The inverse-dynamics workspace: built once, overwritten every tick.
struct IdWorkspace {
    dynamics: Dynamics,
    qp: InverseDynamicsQp,
    /// The same problem with a slack on the contact rows, for ticks where `qp` is infeasible.
    relaxed: InverseDynamicsQp,
    data: IdDynamics,
    limits: IdLimits,
    tasks: IdTasks,
    /// A 3 × variables task block.
    rows: DMatrix<f64>,
    /// A 3 × nv point Jacobian.
    jacobian: DMatrix<f64>,
    nu: DVector<f64>,
    /// The joint angles the posture task returns to [rad].
    posture: JointVector,
    /// The control period the torques are held for [s].
    period: f64,
    /// ν of the last tick, for the acceleration the last torques produced.
    last_nu: DVector<f64>,
    /// Whether `last_nu` holds a tick.
    has_last: bool,
    /// Scratch: M·ν̇ + h − Sᵀτ.
    external: DVector<f64>,
    /// Scratch: ν̇.
    acceleration: DVector<f64>,
    /// The torques commanded at the last tick [N·m].
    last_torques: JointVector,
    /// This tick's foot-force estimate (left, right) [N].
    foot_forces: Option<[Vector3<f64>; 2]>,
    /// Whether `measure` ran for this tick.
    measured: bool,
    /// This tick's time and the last one's [s].
    time: f64,
    last_time: f64,
}

fn foot_index(foot: Foot) -> usize {
    match foot {
        Foot::Left => 0,
        Foot::Right => 1,
    }
}

impl IdWorkspace {
    /// The contact of this tick and the stance tasks: the force f = f_vc and L̇ = (p − x) × f
    /// → −k_L·L. A stance foot the estimate finds unloaded (a step cut short, a landing late)
    /// gets no force and no contact; the target it should reach down to is returned.
    fn contact_tasks(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        layout: &BipedLayout,
        targets: &Targets,
        idc: &IdConfig,
    ) -> Option<FootTarget> {
        let fcol = self.qp.layout().force();
        // A touchdown's force shows in the estimate a tick later, and builds up over a few:
        // the stance foot is trusted for `contact_grace` after it.
        let stance = targets.stance_foot;
        let settled = targets
            .stance
            .is_some_and(|st| !st.resting && st.since_touchdown >= idc.contact_grace);
        let supported = !settled
            || self
                .foot_forces
                .is_none_or(|e| e[foot_index(stance)].z >= idc.contact_force);
        let d = &mut self.data;
        match targets.stance.as_ref() {
            Some(st) if supported => {
                let link = layout.leg(stance).foot_link;
                d.contact = ContactState::Stance;
                self.dynamics
                    .point_jacobian(model, kin, link, &st.cop, &mut d.contact_jacobian);
                d.contact_drift = self.dynamics.point_drift(kin, link, &st.cop);
                d.contact_velocity = kin.point_velocity(link, &st.cop);
                for i in 0..3 {
                    self.tasks
                        .add_variable(fcol + i, st.force[i], idc.force_weight);
                }
                let l = targets.angular_momentum;
                let lever = skew(&(st.cop - st.com));
                self.rows.fill(0.0);
                for i in 0..3 {
                    for k in 0..3 {
                        self.rows[(i, fcol + k)] = lever[(i, k)];
                    }
                }
                let target = -idc.momentum_gain * l;
                self.tasks
                    .add(&self.rows, target.as_slice(), idc.momentum_weight);
                None
            }
            stance_targets => {
                d.contact = ContactState::Flight;
                d.contact_jacobian.fill(0.0);
                d.contact_drift = Vector3::zeros();
                d.contact_velocity = Vector3::zeros();
                stance_targets.map(|st| FootTarget {
                    position: st.cop + Vector3::new(0.0, 0.0, layout.foot_radius),
                    velocity: Vector3::new(0.0, 0.0, -idc.ground_search_speed),
                    acceleration: Vector3::zeros(),
                    supported: true,
                })
            }
        }
    }

    /// Base roll, pitch and heading on ω̇_B.
    fn attitude_task(&mut self, state: &RobotState, targets: &Targets, idc: &IdConfig) {
        let (tilt, wb) = (targets.tilt, state.base_angular_velocity);
        let alpha = Vector3::new(
            -idc.attitude_kp * tilt.x - idc.attitude_kd * wb.x,
            -idc.attitude_kp * tilt.y - idc.attitude_kd * wb.y,
            -idc.yaw_kp * targets.yaw_error - idc.yaw_kd * wb.z,
        );
        let weight = if targets.running {
            idc.attitude_weight_running
        } else {
            idc.attitude_weight
        };
        for i in 0..3 {
            self.tasks.add_variable(3 + i, alpha[i], weight);
        }
    }

    /// A foot off the ground: J·ν̇ = a_ref + k_p·e + k_d·ė − J̇ν.
    fn foot_task(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        link: usize,
        target: &FootTarget,
        idc: &IdConfig,
    ) {
        let nv = self.qp.layout().velocities();
        let p = kin.pose(link).translation.vector;
        self.dynamics
            .point_jacobian(model, kin, link, &p, &mut self.jacobian);
        let v = kin.point_velocity(link, &p);
        let drift = self.dynamics.point_drift(kin, link, &p);
        let a = target.acceleration
            + idc.swing_kp * (target.position - p)
            + idc.swing_kd * (target.velocity - v)
            - drift;
        self.rows.fill(0.0);
        self.rows
            .view_mut((0, 0), (3, nv))
            .copy_from(&self.jacobian);
        self.tasks.add(&self.rows, a.as_slice(), idc.swing_weight);
    }

    /// The joints toward the standing posture, weakly.
    fn posture_task(&mut self, state: &RobotState, idc: &IdConfig) {
        for k in 0..self.qp.layout().joints {
            let target =
                idc.posture_kp * (self.posture[k] - state.q[k]) - idc.posture_kd * state.qd[k];
            self.tasks
                .add_variable(BASE_DOFS + k, target, idc.posture_weight);
        }
    }

    /// This tick's dynamics, ν and foot-force estimate, once per tick.
    fn measure(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        layout: &BipedLayout,
    ) {
        self.dynamics.update(model, kin, state);
        let nu = &mut self.nu;
        nu.fixed_rows_mut::<3>(0)
            .copy_from(&state.base_linear_velocity);
        nu.fixed_rows_mut::<3>(3)
            .copy_from(&state.base_angular_velocity);
        for (k, v) in state.qd.iter().enumerate() {
            nu[BASE_DOFS + k] = *v;
        }
        self.estimate_foot_forces(model, kin, layout);
        self.measured = true;
    }

    /// The ground force on each foot from the last tick's acceleration and torques, with
    /// `dynamics` and `nu` already updated for this tick: the external generalized force
    /// M·ν̇ + h − Sᵀτ on each leg's joints is J_legᵀf for that leg's foot point, a 3 × 3 solve.
    /// `None` on the first tick, which has no last one.
    fn estimate_foot_forces(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        layout: &BipedLayout,
    ) -> Option<[Vector3<f64>; 2]> {
        let had_last = self.has_last;
        // ν̇ over the time since the last tick (the control period when that is not a
        // plausible one), into `external`, then M·ν̇ + h − Sᵀτ.
        let elapsed = self.time - self.last_time;
        let dt = if elapsed > 0.0 && elapsed < 10.0 * self.period {
            elapsed
        } else {
            self.period
        };
        self.last_time = self.time;
        self.external.copy_from(&self.nu);
        self.external -= &self.last_nu;
        self.external /= dt;
        self.last_nu.copy_from(&self.nu);
        self.has_last = true;
        if !had_last {
            self.foot_forces = None;
            return None;
        }
        self.acceleration.copy_from(&self.external);
        self.external
            .gemv(1.0, self.dynamics.mass_matrix(), &self.acceleration, 0.0);
        self.external += self.dynamics.bias();
        for (k, t) in self.last_torques.iter().enumerate() {
            self.external[BASE_DOFS + k] -= t;
        }
        let mut forces = [Vector3::zeros(); 2];
        for foot in [Foot::Left, Foot::Right] {
            let leg = layout.leg(foot);
            let p = kin.pose(leg.foot_link).translation.vector
                - Vector3::new(0.0, 0.0, layout.foot_radius);
            self.dynamics
                .point_jacobian(model, kin, leg.foot_link, &p, &mut self.jacobian);
            let mut jt = Matrix3::zeros();
            let mut rhs = Vector3::zeros();
            for (r, &dof) in leg.dofs.iter().enumerate() {
                for i in 0..3 {
                    jt[(r, i)] = self.jacobian[(i, BASE_DOFS + dof)];
                }
                rhs[r] = self.external[BASE_DOFS + dof];
            }
            // A singular leg (a straight knee) says nothing about its foot: the last estimate
            // stands.
            let k = foot_index(foot);
            forces[k] = match jt.lu().solve(&rhs) {
                Some(f) if f.iter().all(|v| v.is_finite()) => f,
                _ => self.foot_forces.map_or_else(Vector3::zeros, |last| last[k]),
            };
        }
        self.foot_forces = Some(forces);
        Some(forces)
    }
}

/// A force on a point fixed to a link, world frame.
#[derive(Debug, Clone, Copy)]
struct PointForce {
    link: usize,
    point: Vector3<f64>,
    force: Vector3<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Swing {
    /// Foot-frame position where the swing began.
    start: Vector3<f64>,
    /// Step time at which it began [s].
    start_time: f64,
}

/// Enforces the virtual constraint on the robot; holds the swing state between ticks.
pub struct WholeBodyController {
    config: WbcConfig,
    layout: BipedLayout,
    cols: Vec<Vector3<f64>>,
    swing: Option<Swing>,
    /// Offset of the lifted foot from the base in flight.
    hold: Option<Vector3<f64>>,
    /// Height and vertical-speed deviation from the nominal touchdown at the last touchdown.
    landing: (f64, f64),
    /// The heading the base keeps: its yaw at the first tick [rad].
    heading: Option<f64>,
    /// The inverse-dynamics workspace (built with the `inverse-dynamics` method).
    id: Option<Box<IdWorkspace>>,
}

/// The minimum-jerk profile 10σ³ − 15σ⁴ + 6σ⁵ and its first two derivatives in σ.
fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) * (1.0 - s),
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )
}

/// The lift 64σ³(1−σ)³ and its first two derivatives in σ.
fn lift(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let u = s * (1.0 - s);
    let w = 1.0 - 2.0 * s;
    (64.0 * u * u * u, 192.0 * u * u * w, 384.0 * u * (w * w - u))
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
    ) -> Result<Self, IdError> {
        config.validate()?;
        let n = model.dof_count();
        if posture.len() != n || actuation.torque_limits.len() != n {
            return Err(IdError::Config(format!(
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
            return Err(IdError::Config(format!(
                "the control period must be positive ({} s) and the armature non-negative ({} kg·m²)",
                actuation.period, actuation.armature
            )));
        }
        let id = match config.method {
            WbcMethod::JacobianTranspose => None,
            WbcMethod::InverseDynamics => {
                let idc = &config.inverse_dynamics;
                let ql = IdLayout {
                    joints: model.dof_count(),
                    relaxed: false,
                };
                let position = (0..model.dof_count())
                    .map(|d| match model.dof_joint(d).kind {
                        crate::robot::JointKind::Revolute { range, .. } => range,
                        crate::robot::JointKind::Fixed => [f64::NEG_INFINITY, f64::INFINITY],
                    })
                    .collect();
                Some(Box::new(IdWorkspace {
                    dynamics: Dynamics::new(model, actuation.armature, config.gravity),
                    qp: InverseDynamicsQp::new(ql)?,
                    relaxed: InverseDynamicsQp::new(IdLayout {
                        relaxed: true,
                        ..ql
                    })?,
                    data: IdDynamics::new(ql),
                    limits: IdLimits {
                        torque: actuation.torque_limits.to_vec(),
                        position,
                        horizon: idc.joint_limit_horizon,
                        friction: config.friction,
                        normal_min: idc.normal_min,
                        normal_max: idc.normal_max,
                        contact_damping: idc.contact_damping,
                    },
                    tasks: IdTasks::new(ql),
                    rows: DMatrix::zeros(3, ql.variables()),
                    jacobian: DMatrix::zeros(3, ql.velocities()),
                    nu: DVector::zeros(ql.velocities()),
                    posture: JointVector::from_slice(posture),
                    period: actuation.period,
                    last_nu: DVector::zeros(ql.velocities()),
                    has_last: false,
                    external: DVector::zeros(ql.velocities()),
                    acceleration: DVector::zeros(ql.velocities()),
                    last_torques: JointVector::zeros(model.dof_count()),
                    foot_forces: None,
                    measured: false,
                    time: 0.0,
                    last_time: 0.0,
                }))
            }
        };
        Ok(Self {
            config,
            layout,
            cols: vec![Vector3::zeros(); model.dof_count()],
            swing: None,
            hold: None,
            landing: (0.0, 0.0),
            heading: None,
            id,
        })
    }

    /// Keeps every torque within `limits` [N·m] from the next tick (per joint); limits that
    /// are not positive, or not one per joint, are refused and the old ones kept.
    pub fn set_torque_limits(&mut self, limits: &[f64]) -> Result<(), IdError> {
        check_torque_limits(limits)?;
        if let Some(id) = self.id.as_mut() {
            if limits.len() != id.limits.torque.len() {
                return Err(IdError::Config(format!(
                    "{} torque limits for {} joints",
                    limits.len(),
                    id.limits.torque.len()
                )));
            }
            id.limits.torque.copy_from_slice(limits);
        }
        Ok(())
    }

    /// Gains in force.
    pub fn config(&self) -> &WbcConfig {
        &self.config
    }

    /// The biped layout.
    pub fn layout(&self) -> &BipedLayout {
        &self.layout
    }

    /// The contact point of a foot: its sphere's lowest point [m].
    pub fn foot_contact(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        self.foot_frame(kin, foot) - Vector3::new(0.0, 0.0, self.layout.foot_radius)
    }

    fn foot_frame(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        kin.pose(self.layout.leg(foot).foot_link).translation.vector
    }

    /// Adds Jᵀ·force to the torques of the leg of `foot`.
    fn add_leg_force(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        foot: Foot,
        at: PointForce,
        torques: &mut [f64],
    ) {
        kin.point_jacobian(model, at.link, &at.point, &mut self.cols);
        for &d in &self.layout.leg(foot).dofs {
            torques[d] += self.cols[d].dot(&at.force);
        }
    }

    /// Cancels the weight of the links of the leg of `foot`.
    fn add_leg_gravity(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        foot: Foot,
        torques: &mut [f64],
    ) {
        let Self {
            layout,
            cols,
            config,
            ..
        } = self;
        let leg = layout.leg(foot);
        for &l in &leg.links {
            let m = model.links()[l].mass;
            if m > 0.0 {
                let c = kin.link_com(model, l);
                kin.point_jacobian(model, l, &c, cols);
                let force = Vector3::new(0.0, 0.0, m * config.gravity);
                for &d in &leg.dofs {
                    torques[d] += cols[d].dot(&force);
                }
            }
        }
    }

    /// Foot-frame impedance toward `target`.
    fn track_foot(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        foot: Foot,
        target: FootTarget,
        torques: &mut [f64],
    ) {
        let link = self.layout.leg(foot).foot_link;
        let p = self.foot_frame(kin, foot);
        let v = kin.point_velocity(link, &p);
        let force = self.config.swing_kp * (target.position - p)
            + self.config.swing_kd * (target.velocity - v);
        let at = PointForce {
            link,
            point: p,
            force,
        };
        self.add_leg_force(model, kin, foot, at, torques);
        if target.supported {
            self.add_leg_gravity(model, kin, foot, torques);
        }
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
        if let Some(id) = self.id.as_mut() {
            id.time = measured.time;
        }
        let targets = self.targets(model, kin, state, measured, step);
        let mut output = match self.config.method {
            WbcMethod::JacobianTranspose => self.transpose_torques(model, kin, state, &targets),
            WbcMethod::InverseDynamics => {
                match self.inverse_dynamics_torques(model, kin, state, &targets, false) {
                    Ok(out) => out,
                    Err(error) => {
                        // The contact gives way first: the relaxed problem lets the contact
                        // point accelerate at a price. Should that fail too, the
                        // Jacobian-transpose mapping of the same references stands in, within
                        // the limits. Either way the output says why.
                        let mut out = self
                            .inverse_dynamics_torques(model, kin, state, &targets, true)
                            .unwrap_or_else(|_| {
                                let mut out = self.transpose_torques(model, kin, state, &targets);
                                if let Some(id) = &self.id {
                                    for (t, l) in out.torques.iter_mut().zip(&id.limits.torque) {
                                        *t = t.clamp(-l, *l);
                                    }
                                }
                                out
                            });
                        out.fallback = Some(error);
                        out
                    }
                }
            }
        };
        output.swing_reference = targets.swing.position;
        // A stance foot found off the ground is not asked for the force.
        output.constraint_force = targets
            .stance
            .map(|st| st.force)
            .filter(|_| output.stance_force.is_some());
        if let Some(id) = self.id.as_mut() {
            id.last_torques = output.torques;
            output.foot_forces = id.foot_forces;
            id.measured = false;
        }
        output
    }

    /// What this tick asks of the robot: the stance force, the attitude errors and the feet.
    fn targets(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        measured: &Measurement,
        step: &StepperOutput,
    ) -> Targets {
        let c = self.config;
        let stance = step.stance_foot;
        let swing = stance.other();
        let n = &step.nominal;
        let (com, com_vel) = (measured.com.com, measured.com.com_vel);
        let step_time = match step.phase {
            Phase::Stance => step.phase_time,
            Phase::Flight => step.plan.stance_time + step.phase_time,
        };
        if step.event == Some(StepEvent::Touchdown) || self.swing.is_none() {
            self.swing = Some(Swing {
                start: self.foot_frame(kin, swing),
                start_time: 0.0,
            });
            self.hold = None;
            // How far the touchdown is from the nominal one, vertically: the height reference
            // starts there and joins (13) critically damped, so that a landing from a flight
            // into a walking step is absorbed instead of asked back at once.
            let td = n.touchdown_state();
            let z = com.z - self.foot_contact(kin, stance).z;
            self.landing = (z - td.com.z, com_vel.z - td.com_vel.z);
        }

        // Roll and pitch of the base relative to its heading, and the heading error.
        let r = state.world_T_base.rotation.to_rotation_matrix();
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let tilt = heading * (heading.inverse() * r).scaled_axis();
        let yaw_ref = *self.heading.get_or_insert(yaw);
        let yaw_error = (yaw - yaw_ref + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;

        let (stance_targets, hold) = match step.phase {
            Phase::Stance => {
                let cop = self.foot_contact(kin, stance);
                let d = com - cop;
                let mut reference = n.stance_state_at(step.phase_time);
                let (dz, dv) = self.landing;
                let (t, l) = (step.phase_time, c.landing_rate);
                let decay = (-l * t).exp();
                reference.com.z += (dz + (dv + l * dz) * t) * decay;
                reference.com_vel.z += (dv - l * (dv + l * dz) * t) * decay;
                let gains = HeightGains {
                    kp: c.height_kp,
                    kd: c.height_kd,
                };
                let relative = CentroidalState::new(d, com_vel);
                let force = model.total_mass()
                    * constraint_acceleration(n.omega, &relative, &reference, gains);
                let targets = StanceTargets {
                    since_touchdown: step.phase_time,
                    resting: false,
                    cop,
                    com,
                    com_vel,
                    force,
                    running: n.mode.has_flight(),
                };
                (Some(targets), None)
            }
            Phase::Flight if !n.mode.has_flight() => {
                // Sneaking's ballistic phase: the foot that carried the stance stays a contact,
                // asked for no force (the QP's minimum normal force), while the CoM rises and
                // falls under gravity.
                let targets = StanceTargets {
                    since_touchdown: step_time,
                    resting: true,
                    cop: self.foot_contact(kin, stance),
                    com,
                    com_vel,
                    force: Vector3::zeros(),
                    running: false,
                };
                (Some(targets), None)
            }
            Phase::Flight => {
                // The leg that took off holds its foot under the base, a little raised.
                let base = state.world_T_base.translation.vector;
                let lifted = self.foot_frame(kin, stance) - base;
                let hold = *self.hold.get_or_insert(lifted);
                let (s, ds, dds) = min_jerk(step.phase_time / 0.05);
                let lift = Vector3::new(0.0, 0.0, c.flight_lift);
                // In free fall the legs weigh nothing relative to the base.
                let target = FootTarget {
                    position: base + hold + lift * s,
                    velocity: state.base_linear_velocity + lift * ds / 0.05,
                    acceleration: Vector3::new(0.0, 0.0, -c.gravity) + lift * dds / 0.0025,
                    supported: false,
                };
                (None, Some(target))
            }
        };

        // The swing foot: from where it lifted to the adapted footstep at the adapted time.
        let sw = self.swing.unwrap_or(Swing {
            start: self.foot_frame(kin, swing),
            start_time: 0.0,
        });
        let duration = (step.plan.step_time - sw.start_time).max(1e-3);
        let sigma = (step_time - sw.start_time) / duration;
        let goal = step.plan.next_foot
            + Vector3::new(0.0, 0.0, self.layout.foot_radius - c.touchdown_depth);
        let (s, ds, dds) = min_jerk(sigma);
        let (h, dh, ddh) = lift(sigma);
        let up = Vector3::new(0.0, 0.0, c.swing_height);
        let swing_target = FootTarget {
            position: sw.start + (goal - sw.start) * s + up * h,
            velocity: ((goal - sw.start) * ds + up * dh) / duration,
            acceleration: if (0.0..1.0).contains(&sigma) {
                ((goal - sw.start) * dds + up * ddh) / (duration * duration)
            } else {
                Vector3::zeros()
            },
            supported: step.phase == Phase::Stance,
        };
        Targets {
            angular_momentum: measured.angular_momentum,
            running: n.mode.has_flight(),
            stance_foot: stance,
            stance: stance_targets,
            hold,
            swing: swing_target,
            tilt,
            yaw_error,
        }
    }

    /// τ = −Jᵀf for the stance leg, impedances for the others.
    fn transpose_torques(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        targets: &Targets,
    ) -> WbcOutput {
        let c = self.config;
        let mut torques = JointVector::zeros(model.dof_count());
        let stance = targets.stance_foot;
        let mut stance_force = None;
        if let Some(st) = &targets.stance {
            let gains = if st.running {
                &c.attitude_running
            } else {
                &c.attitude
            };
            let average = if gains.momentum_kd != 0.0 {
                let (momentum, locked) = kin.centroidal_momentum_about(model, &st.com, &st.com_vel);
                locked.lu().solve(&momentum).unwrap_or_else(Vector3::zeros)
            } else {
                Vector3::zeros()
            };
            let (tilt, wb) = (targets.tilt, &state.base_angular_velocity);
            let moment = Vector3::new(
                -gains.kp * tilt.x - gains.kd * wb.x - gains.momentum_kd * average.x,
                -gains.kp * tilt.y - gains.kd * wb.y - gains.momentum_kd * average.y,
                -gains.yaw_kp * targets.yaw_error - gains.yaw_kd * wb.z,
            );
            let s = skew(&(st.cop - st.com));
            let lhs = Matrix3::identity() + c.moment_weight * s.transpose() * s;
            let rhs = st.force + c.moment_weight * s.transpose() * moment;
            let mut f = lhs.lu().solve(&rhs).unwrap_or(st.force);
            f.z = f.z.max(0.0);
            let tangential = f.xy().norm();
            if tangential > c.friction * f.z && tangential > 0.0 {
                let scale = c.friction * f.z / tangential;
                f.x *= scale;
                f.y *= scale;
            }
            let at = PointForce {
                link: self.layout.leg(stance).foot_link,
                point: st.cop,
                force: -f,
            };
            self.add_leg_force(model, kin, stance, at, &mut torques);
            stance_force = Some(f);
        }
        if let Some(hold) = targets.hold {
            self.track_foot(model, kin, stance, hold, &mut torques);
        }
        self.track_foot(model, kin, stance.other(), targets.swing, &mut torques);
        WbcOutput {
            torques,
            stance_force,
            swing_reference: targets.swing.position,
            constraint_force: None,
            foot_forces: None,
            inverse_dynamics: None,
            fallback: None,
        }
    }

    /// The inverse-dynamics QP on the same references; with `relaxed`, the relaxed QP on the
    /// data and tasks this tick already assembled.
    fn inverse_dynamics_torques(
        &mut self,
        model: &RobotModel,
        kin: &Kinematics,
        state: &RobotState,
        targets: &Targets,
        relaxed: bool,
    ) -> Result<WbcOutput, IdError> {
        let idc = self.config.inverse_dynamics;
        let layout = &self.layout;
        let Some(id) = self.id.as_mut() else {
            return Err(IdError::Setup(
                "the inverse-dynamics workspace was not built".into(),
            ));
        };
        if !relaxed {
            if !id.measured {
                id.measure(model, kin, state, layout);
            }
            let d = &mut id.data;
            d.mass.copy_from(id.dynamics.mass_matrix());
            d.bias.copy_from(id.dynamics.bias());
            d.q.copy_from_slice(&state.q);
            d.qd.copy_from_slice(&state.qd);
            id.tasks.clear(idc.regularisation);
            let stance_hold = id.contact_tasks(model, kin, layout, targets, &idc);
            id.attitude_task(state, targets, &idc);
            let stance = targets.stance_foot;
            let feet = [
                (stance.other(), Some(targets.swing)),
                (stance, targets.hold.or(stance_hold)),
            ];
            for (foot, target) in feet {
                if let Some(target) = target {
                    id.foot_task(model, kin, layout.leg(foot).foot_link, &target, &idc);
                }
            }
            id.posture_task(state, &idc);
        }
        let qp = if relaxed { &mut id.relaxed } else { &mut id.qp };
        let solution = qp.solve(&id.data, &id.limits, &id.tasks)?;
        let planned = id.data.contact == ContactState::Stance;
        Ok(WbcOutput {
            torques: solution.torques,
            stance_force: targets
                .stance
                .as_ref()
                .filter(|_| planned)
                .map(|_| solution.force),
            swing_reference: targets.swing.position,
            constraint_force: None,
            foot_forces: None,
            inverse_dynamics: Some(solution),
            fallback: None,
        })
    }
}
