//! This tick's references, before they become torques: the stance force the virtual constraint
//! asks for, the base attitude errors, and where each foot should be.

use super::config::WbcConfig;
use super::controller::Measurement;
use super::swing::Swing;
use crate::centroidal::{CentroidalState, HeightGains, constraint_acceleration};
use crate::gait::Foot;
use crate::gait::swing::min_jerk;
use crate::robot::BipedLayout;
use crate::robot::{Kinematics, RobotModel, RobotState};
use crate::stepper::{Phase, StepEvent, StepperOutput};
use nalgebra::{Rotation3, Vector3};

/// Where a foot should be, and whether its leg carries its own weight (not in free fall).
#[derive(Debug, Clone, Copy)]
pub(super) struct FootTarget {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub supported: bool,
}

/// What the stance phase asks for.
#[derive(Debug, Clone, Copy)]
pub(super) struct StanceTargets {
    /// Time since the touchdown [s].
    pub since_touchdown: f64,
    /// A foot resting on the ground unloaded (sneaking's ballistic phase): a contact whatever
    /// the load estimate reads.
    pub resting: bool,
    /// The stance foot's contact point [m].
    pub cop: Vector3<f64>,
    /// The measured CoM and its velocity.
    pub com: Vector3<f64>,
    pub com_vel: Vector3<f64>,
    /// The virtual-constraint force with the height task [N].
    pub force: Vector3<f64>,
    /// Whether the gait has flights (the running attitude gains).
    pub running: bool,
}

/// This tick's references, before they become torques.
#[derive(Debug, Clone, Copy)]
pub(super) struct Targets {
    pub stance_foot: Foot,
    pub stance: Option<StanceTargets>,
    /// In flight: the foot of the leg that took off.
    pub hold: Option<FootTarget>,
    pub swing: FootTarget,
    /// Base roll and pitch relative to the heading, as a rotation vector [rad].
    pub tilt: Vector3<f64>,
    /// Base yaw minus the starting heading [rad].
    pub yaw_error: f64,
    /// Whether the gait in force has flights.
    pub running: bool,
    /// The measured centroidal angular momentum [kg·m²/s].
    pub angular_momentum: Vector3<f64>,
}

/// What the references remember between ticks: the swing in progress, the lifted foot's
/// offset in flight, the last touchdown's deviation and the heading.
#[derive(Debug, Clone, Default)]
pub(super) struct References {
    swing: Option<Swing>,
    /// Offset of the lifted foot from the base in flight.
    hold: Option<Vector3<f64>>,
    /// Height and vertical-speed deviation from the nominal touchdown at the last touchdown.
    landing: (f64, f64),
    /// The heading the base keeps: its yaw at the first tick [rad].
    heading: Option<f64>,
}

/// Everything a tick's references are computed from.
pub(super) struct TickInputs<'a> {
    pub config: &'a WbcConfig,
    pub layout: &'a BipedLayout,
    pub model: &'a RobotModel,
    pub kin: &'a Kinematics,
    pub state: &'a RobotState,
    pub measured: &'a Measurement,
    pub step: &'a StepperOutput,
    /// The flat ground's height where the swing foot lands on it, off a map [m].
    pub ground: Option<f64>,
}

impl References {
    /// What this tick asks of the robot: the stance force, the attitude errors and the feet.
    pub fn targets(&mut self, i: &TickInputs) -> Targets {
        let (c, step) = (i.config, i.step);
        let stance = step.stance_foot;
        let n = &step.nominal;
        let step_time = match step.phase {
            Phase::Stance => step.phase_time,
            Phase::Ballistic => step.plan.stance_time + step.phase_time,
        };
        if step.event == Some(StepEvent::Touchdown) || self.swing.is_none() {
            self.start_step(i);
        }
        let (tilt, yaw_error) = self.attitude(i.state);
        let (stance_targets, hold) = match step.phase {
            Phase::Stance => (Some(self.stance(i)), None),
            Phase::Ballistic if !n.mode.has_flight() => {
                // Sneaking's ballistic phase: the foot that carried the stance stays a contact,
                // asked for no force (the QP's minimum normal force), while the CoM rises and
                // falls under gravity.
                let targets = StanceTargets {
                    since_touchdown: step_time,
                    resting: true,
                    cop: i.layout.foot_contact(i.kin, stance),
                    com: i.measured.com.com,
                    com_vel: i.measured.com.com_vel,
                    force: Vector3::zeros(),
                    running: false,
                };
                (Some(targets), None)
            }
            Phase::Ballistic => (None, Some(self.flight_hold(i))),
        };
        // The swing foot: from where it lifted to the adapted footstep at the adapted time.
        let sw = self.swing.unwrap_or(Swing {
            start: i.layout.foot_frame(i.kin, stance.other()),
            start_time: 0.0,
        });
        // On a known flat ground the foot aims at the surface, as on a map's foothold, not at
        // the loaded stance foot's contact, which sits in the simulator's soft ground.
        let mut goal = step.plan.next_foot;
        if let (Some(z), None) = (i.ground, &step.footholds) {
            goal.z = z;
        }
        goal.z += i.layout.foot_radius - c.touchdown_depth;
        let swing = sw.target(
            goal,
            step_time,
            step.plan.step_time,
            c.swing_height,
            step.phase == Phase::Stance,
            crate::gait::swing::descent(n.mode.has_flight(), c.swing_descent_running),
            step.footholds.is_some(),
        );
        Targets {
            angular_momentum: i.measured.angular_momentum,
            running: n.mode.has_flight(),
            stance_foot: stance,
            stance: stance_targets,
            hold,
            swing,
            tilt,
            yaw_error,
        }
    }

    /// A new step: the swing starts from where the other foot is, and the landing's deviation
    /// from the nominal touchdown is kept for the height reference.
    fn start_step(&mut self, i: &TickInputs) {
        let stance = i.step.stance_foot;
        self.swing = Some(Swing {
            start: i.layout.foot_frame(i.kin, stance.other()),
            start_time: 0.0,
        });
        self.hold = None;
        // How far the touchdown is from the nominal one, vertically: the height reference
        // starts there and joins (13) critically damped, so that a landing from a flight
        // into a walking step is absorbed instead of asked back at once.
        let rise = i.step.plan.next_foot.z - i.step.stance_position.z;
        let td = i.step.nominal.rising(rise).touchdown_state();
        let com = &i.measured.com;
        let z = com.com.z - i.layout.foot_contact(i.kin, stance).z;
        self.landing = (z - td.com.z, com.com_vel.z - td.com_vel.z);
    }

    /// Roll and pitch of the base relative to its heading, and the heading error [rad].
    fn attitude(&mut self, state: &RobotState) -> (Vector3<f64>, f64) {
        let r = state.world_T_base.rotation.to_rotation_matrix();
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let tilt = heading * (heading.inverse() * r).scaled_axis();
        let yaw_ref = *self.heading.get_or_insert(yaw);
        (tilt, state.heading_from(yaw_ref))
    }

    /// The stance force: the virtual constraint with the height task on the closed-form
    /// reference (13), which joins from the landing's deviation at the rate λ.
    fn stance(&self, i: &TickInputs) -> StanceTargets {
        let (c, step) = (i.config, i.step);
        let n = &step.nominal;
        let (com, com_vel) = (i.measured.com.com, i.measured.com.com_vel);
        let cop = i.layout.foot_contact(i.kin, step.stance_foot);
        let d = com - cop;
        // Onto a higher or lower foothold the stance ends z0 above the next foot.
        let rise = step.plan.next_foot.z - step.stance_position.z;
        let mut reference = n.rising(rise).stance_state_at(step.phase_time);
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
        let force =
            i.model.total_mass() * constraint_acceleration(n.omega, &relative, &reference, gains);
        StanceTargets {
            since_touchdown: step.phase_time,
            resting: false,
            cop,
            com,
            com_vel,
            force,
            running: n.mode.has_flight(),
        }
    }

    /// In flight, the leg that took off holds its foot under the base, a little raised.
    fn flight_hold(&mut self, i: &TickInputs) -> FootTarget {
        let (c, state, step) = (i.config, i.state, i.step);
        let base = state.world_T_base.translation.vector;
        let lifted = i.layout.foot_frame(i.kin, step.stance_foot) - base;
        let hold = *self.hold.get_or_insert(lifted);
        let (s, ds, dds) = min_jerk(step.phase_time / 0.05);
        let lift = Vector3::new(0.0, 0.0, c.flight_lift);
        // In free fall the legs weigh nothing relative to the base.
        FootTarget {
            position: base + hold + lift * s,
            velocity: state.base_linear_velocity + lift * ds / 0.05,
            acceleration: Vector3::new(0.0, 0.0, -c.gravity) + lift * dds / 0.0025,
            supported: false,
        }
    }
}
