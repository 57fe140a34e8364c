//! The whole-body controller's configuration: gains, weights and limits, validated once.

use super::inverse_dynamics::WbcError;
use crate::config::{Checker, RangeError};
use serde::{Deserialize, Serialize};

/// The whole-body controller's range checks.
const WBC: Checker = Checker::new("wbc");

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
    /// yaw 1.0 and 0.1): a yaw moment costs a large stance force in a short stance
    /// (docs/measurements.md).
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
    /// The exponent b of the swing's lift σ³(1−σ)^b in running, in [2, 6]: a smaller b keeps
    /// the foot up longer and lands it later (default: 2, apex at 60 % of the swing; walking
    /// keeps 64σ³(1−σ)³: docs/measurements.md).
    pub swing_descent_running: i32,
    /// How far below the ground the swing foot aims, so that it lands on time [m]
    /// (default: 0.0).
    pub touchdown_depth: f64,
    /// Off a terrain map, the swing foot lands on the flat ground's surface where the runner
    /// knows it (no terrain: z = 0), as it lands on a map's foothold height; otherwise on the
    /// stance foot's contact height, which sits 1–2 mm into the simulator's soft ground under
    /// load, so that the foot meets the ground 10–20 ms early (default: true;
    /// docs/measurements.md).
    pub swing_to_ground: bool,
    /// How far the leg that took off lifts its foot during flight [m] (default: 0.03).
    pub flight_lift: f64,
    /// Rate λ at which the height reference joins (13) after a touchdown that deviates from the
    /// nominal one, (δz + (δż + λδz)t)·e^{−λt} [1/s] (default: 20.0).
    pub landing_rate: f64,
    /// Gravity g [m/s²] (default: 9.81). Not a scenario key: a scenario's runner takes it
    /// from `[sim] gravity`, its one source.
    #[serde(skip)]
    pub gravity: f64,
    /// How the references become joint torques (default: `inverse-dynamics`).
    pub method: WbcMethod,
    /// The inverse-dynamics QP's weights, gains and limits (used by `inverse-dynamics`).
    pub inverse_dynamics: InverseDynamicsConfig,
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
pub struct InverseDynamicsConfig {
    /// Weight of the ground-force task f = f_vc, the virtual constraint itself [1/N²]
    /// (default: 1.0).
    pub force_weight: f64,
    /// Weight of the centroidal angular-momentum task L̇ = (p − x) × f = −k_L·L, the paper's
    /// premise L ≈ 0 [1/(N·m)²] (default: 1.0).
    pub momentum_weight: f64,
    /// Rate k_L at which L is driven to zero [1/s] (default: 5.0).
    pub momentum_gain: f64,
    /// The same task's weight on its vertical row, L̇_z [1/(N·m)²] (default: 1.0). A point
    /// foot turns the robot only with a force off the line to the CoM, a few cm of lever arm
    /// sideways against the 0.3 m that roll and pitch have.
    pub momentum_weight_yaw: f64,
    /// Weight of the base roll, pitch and heading task on ω̇_B in the modes without flight
    /// [s⁴/rad²] (default: 0.0015): 1 rad/s² of the base is about 0.05 N of tilted stance
    /// force (its sweep: docs/measurements.md).
    pub attitude_weight: f64,
    /// The same in running [s⁴/rad²] (default: 0.02): the tilt it asks for moves the CoM
    /// (its sweep: docs/measurements.md).
    pub attitude_weight_running: f64,
    /// Base roll and pitch stiffness [1/s²] (default: 100.0).
    pub attitude_kp: f64,
    /// Base roll and pitch damping [1/s] (default: 20.0).
    pub attitude_kd: f64,
    /// Base heading stiffness [1/s²] (default: 50.0).
    pub yaw_kp: f64,
    /// Base heading damping [1/s] (default: 10.0).
    pub yaw_kd: f64,
    /// Weight of the feet's acceleration tasks off the ground in the modes without flight
    /// [s⁴/m²] (default: 0.1): 1 m/s² of a 0.18 kg leg is about 0.2 N.
    pub swing_weight: f64,
    /// The same in running [s⁴/m²] (default: 5.0): against running's dearer attitude task, at
    /// walking's weight the foot sags below its path in flight and lands early and hard
    /// (docs/measurements.md).
    pub swing_weight_running: f64,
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
    /// Estimated normal force above which the stance foot carries the robot [N] (default: 1.0,
    /// a twelfth of Bolt's weight). Below it the stance foot is treated as off the ground; a foot
    /// that lands lightly under it gets no force and stays light (2 N felled walk-forward under
    /// a 0.3 N·s push: docs/measurements.md, "An unloaded stance foot on the ground").
    pub contact_force: f64,
    /// Speed at which a stance foot that is off the ground reaches down for it [m/s]
    /// (default: 0.3).
    pub ground_search_speed: f64,
    /// Time after a touchdown during which the stance foot is trusted to carry the robot
    /// whatever the estimate says [s] (default: 0.02).
    pub contact_grace: f64,
}

/// Torque limits must be positive (infinite for a joint without one).
pub(super) fn check_torque_limits(limits: &[f64]) -> Result<(), WbcError> {
    match limits.iter().find(|l| l.is_nan() || **l <= 0.0) {
        Some(l) => Err(WbcError::Config(format!(
            "torque limits must be positive, got {l} N·m"
        ))),
        None => Ok(()),
    }
}

impl WbcConfig {
    /// Checks every gain, weight and limit: finite, non-negative where a sign matters,
    /// positive where it divides, f_min ≤ f_max.
    pub fn validate(&self) -> Result<(), RangeError> {
        let check = |name, value, range, ok| WBC.check(name, value, range, ok);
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
            (
                "inverse_dynamics.momentum_weight_yaw",
                i.momentum_weight_yaw,
            ),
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
            (
                "inverse_dynamics.swing_weight_running",
                i.swing_weight_running,
            ),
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
            check(name, v, "finite and ≥ 0", v >= 0.0)?;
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
            check(name, v, "finite and > 0", v > 0.0)?;
        }
        check(
            "inverse_dynamics.normal_min",
            i.normal_min,
            "at most inverse_dynamics.normal_max",
            i.normal_min <= i.normal_max,
        )?;
        check(
            "inverse_dynamics.contact_force",
            i.contact_force,
            "finite",
            true,
        )?;
        check("touchdown_depth", c.touchdown_depth, "finite", true)?;
        check(
            "swing_descent_running",
            f64::from(c.swing_descent_running),
            "an integer in [2, 6]",
            (2..=6).contains(&c.swing_descent_running),
        )?;
        Ok(())
    }
}

impl Default for InverseDynamicsConfig {
    fn default() -> Self {
        Self {
            force_weight: 1.0,
            momentum_weight: 1.0,
            momentum_gain: 5.0,
            momentum_weight_yaw: 1.0,
            attitude_weight: 0.0015,
            attitude_weight_running: 0.02,
            attitude_kp: 100.0,
            attitude_kd: 20.0,
            yaw_kp: 50.0,
            yaw_kd: 10.0,
            swing_weight: 0.1,
            swing_weight_running: 5.0,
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
            contact_force: 1.0,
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
    /// Roll and pitch damping on the robot's average angular velocity I_c⁻¹L [N·m·s/rad]:
    /// whatever L is left at take-off spins the light base through the flight
    /// (docs/measurements.md).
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
            swing_descent_running: 2,
            touchdown_depth: 0.0,
            swing_to_ground: true,
            flight_lift: 0.03,
            landing_rate: 20.0,
            gravity: 9.81,
            method: WbcMethod::InverseDynamics,
            inverse_dynamics: InverseDynamicsConfig::default(),
        }
    }
}
