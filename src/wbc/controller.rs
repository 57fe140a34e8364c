//! The whole-body controller: joint torques from the stepper's decisions and the measured state.

use super::layout::BipedLayout;
use crate::gait::Foot;
use crate::robot::{JointVector, Kinematics, RobotModel, RobotState};
use crate::stepper::{Phase, StepEvent, StepperOutput};
use nalgebra::{Matrix3, Rotation3, Vector3};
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
        }
    }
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
}

/// Where a foot should be, and whether its leg carries its own weight (not in free fall).
#[derive(Debug, Clone, Copy)]
struct FootTarget {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    supported: bool,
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
}

fn min_jerk(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) * (1.0 - s),
    )
}

fn lift(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let u = s * (1.0 - s);
    (64.0 * u * u * u, 192.0 * u * u * (1.0 - 2.0 * s))
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl WholeBodyController {
    /// A controller for the biped `layout`.
    pub fn new(config: WbcConfig, layout: BipedLayout, model: &RobotModel) -> Self {
        Self {
            config,
            layout,
            cols: vec![Vector3::zeros(); model.dof_count()],
            swing: None,
            hold: None,
            landing: (0.0, 0.0),
            heading: None,
        }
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
        step: &StepperOutput,
    ) -> WbcOutput {
        let c = self.config;
        let mut torques = JointVector::zeros(model.dof_count());
        let stance = step.stance_foot;
        let swing = stance.other();
        let n = &step.nominal;
        let com = kin.com(model);
        let com_vel = kin.com_velocity(model);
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

        let mut stance_force = None;
        match step.phase {
            Phase::Stance => {
                let cop = self.foot_contact(kin, stance);
                let d = com - cop;
                let mut reference = n.stance_state_at(step.phase_time);
                let (dz, dv) = self.landing;
                let (t, l) = (step.phase_time, c.landing_rate);
                let decay = (-l * t).exp();
                reference.com.z += (dz + (dv + l * dz) * t) * decay;
                reference.com_vel.z += (dv - l * (dv + l * dz) * t) * decay;
                let m = model.total_mass();
                let fz = m
                    * (n.omega * n.omega * d.z
                        + c.height_kp * (reference.com.z - d.z)
                        + c.height_kd * (reference.com_vel.z - com_vel.z));
                let f_vc = if d.z > 0.02 {
                    fz / d.z * d
                } else {
                    Vector3::new(0.0, 0.0, fz)
                };
                // Roll and pitch of the base relative to its heading.
                let r = state.world_T_base.rotation.to_rotation_matrix();
                let yaw = r[(1, 0)].atan2(r[(0, 0)]);
                let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
                let tilt = heading * (heading.inverse() * r).scaled_axis();
                let gains = if n.mode.has_flight() {
                    &c.attitude_running
                } else {
                    &c.attitude
                };
                let average = if gains.momentum_kd != 0.0 {
                    let (momentum, locked) = kin.centroidal_momentum_about(model, &com, &com_vel);
                    locked.lu().solve(&momentum).unwrap_or_else(Vector3::zeros)
                } else {
                    Vector3::zeros()
                };
                let wb = &state.base_angular_velocity;
                let yaw_ref = *self.heading.get_or_insert(yaw);
                let yaw_error = (yaw - yaw_ref + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                let moment = Vector3::new(
                    -gains.kp * tilt.x - gains.kd * wb.x - gains.momentum_kd * average.x,
                    -gains.kp * tilt.y - gains.kd * wb.y - gains.momentum_kd * average.y,
                    -gains.yaw_kp * yaw_error - gains.yaw_kd * wb.z,
                );
                let s = skew(&(cop - com));
                let lhs = Matrix3::identity() + c.moment_weight * s.transpose() * s;
                let rhs = f_vc + c.moment_weight * s.transpose() * moment;
                let mut f = lhs.lu().solve(&rhs).unwrap_or(f_vc);
                f.z = f.z.max(0.0);
                let tangential = f.xy().norm();
                if tangential > c.friction * f.z && tangential > 0.0 {
                    let scale = c.friction * f.z / tangential;
                    f.x *= scale;
                    f.y *= scale;
                }
                let at = PointForce {
                    link: self.layout.leg(stance).foot_link,
                    point: cop,
                    force: -f,
                };
                self.add_leg_force(model, kin, stance, at, &mut torques);
                stance_force = Some(f);
            }
            Phase::Flight => {
                // The leg that took off holds its foot under the base, a little raised.
                let base = state.world_T_base.translation.vector;
                let lifted = self.foot_frame(kin, stance) - base;
                let hold = *self.hold.get_or_insert(lifted);
                let (s, ds) = min_jerk(step.phase_time / 0.05);
                let target = base + hold + Vector3::new(0.0, 0.0, c.flight_lift * s);
                let target_vel =
                    state.base_linear_velocity + Vector3::new(0.0, 0.0, c.flight_lift * ds / 0.05);
                // In free fall the legs weigh nothing relative to the base.
                let target = FootTarget {
                    position: target,
                    velocity: target_vel,
                    supported: false,
                };
                self.track_foot(model, kin, stance, target, &mut torques);
            }
        }

        // The swing foot: from where it lifted to the adapted footstep at the adapted time.
        let sw = self.swing.unwrap_or(Swing {
            start: self.foot_frame(kin, swing),
            start_time: 0.0,
        });
        let duration = (step.plan.step_time - sw.start_time).max(1e-3);
        let sigma = (step_time - sw.start_time) / duration;
        let goal = step.plan.next_foot
            + Vector3::new(0.0, 0.0, self.layout.foot_radius - c.touchdown_depth);
        let (s, ds) = min_jerk(sigma);
        let (h, dh) = lift(sigma);
        let reference =
            sw.start + (goal - sw.start) * s + Vector3::new(0.0, 0.0, c.swing_height * h);
        let reference_vel =
            ((goal - sw.start) * ds + Vector3::new(0.0, 0.0, c.swing_height * dh)) / duration;
        let target = FootTarget {
            position: reference,
            velocity: reference_vel,
            supported: step.phase == Phase::Stance,
        };
        self.track_foot(model, kin, swing, target, &mut torques);

        WbcOutput {
            torques,
            stance_force,
            swing_reference: reference,
        }
    }
}
