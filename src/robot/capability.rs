//! What the robot can do in a gait, derived from its URDF, its torque limit and the nominal step:
//! the point-mass model of the paper knows none of it.
//!
//! For each nominal step the robot is placed along the step, with the base upright:
//!
//! ```text
//! c(t)      nominal CoM: stance closed form (10)–(13), then ballistic flight (14)
//! u_st      the stance foot's CoP, the origin of the step
//! u_sw(t)   the swing foot: from the previous footstep −Δu_{k−1} to the next Δu_k, on the
//!           controller's path (minimum jerk, lift 64σ³(1−σ)³), σ = t/T, T = Ts + Tf
//! q(t)      inverse kinematics, the base where it puts the CoM on c(t)
//! q̇, q̈      finite differences of q(t)
//! τ(t)      = M(q)ν̇ + h(q, ν) − J_stᵀ f,  ν̇ = (c̈, 0, q̈),  f = m ω² (c − u_st) in stance
//! ```
//!
//! RNEA gives τ with the base's motion prescribed, so the legs' own weight and inertia are in
//! it. Three limits follow:
//! - **reach**: both feet placed, within the leg's hip-to-foot range (the knee's range);
//! - **stance torque**: the stance leg's |τ_j| ≤ (1 − margin)·τ_max, the landing included;
//! - **swing**: the swing leg's |τ_j| ≤ (1 − margin)·τ_max. When it is not, the travel the leg
//!   manages in the same time is found by shrinking the path.
//!
//! The margin is the torque kept for feedback: the whole-body controller corrects the CoM
//! height, the attitude and the swing on top of the nominal motion.

mod online;

pub use online::{OnlineBounds, Shin, StepLimits};

use super::{BASE_DOFS, BipedLayout, Dynamics, JointKind, Kinematics, RobotModel, RobotState};
use crate::centroidal::{flight_state, gravity_vector};
use crate::gait::swing::{descent, lift_shape, min_jerk};
use crate::gait::{Foot, Gait, NominalStep};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

/// How the capability model judges a gait.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CapabilityConfig {
    /// Fraction of each joint's torque limit kept for feedback (default: 0.03: Bolt's running
    /// preset needs 96 % of 2.7 N·m nominally, and runs).
    pub torque_margin: f64,
    /// Samples along one step (default: 40).
    pub samples: usize,
    /// Whether the stepper refuses a gait beyond the robot's limits (default: true); false
    /// runs it anyway, to see what the robot does.
    pub enforce: bool,
    /// Which of the robot's limits the stepper's QP takes as bounds every tick (default: all).
    pub bounds: OnlineBounds,
    /// The smallest vertical force a nominal stance may ask for [N] (default: 2.0), or the
    /// controller's contact threshold where that is higher. Above the controller's 1 N: the
    /// realised force dips below the nominal, and the switches whose nominal dips to 1–2 N
    /// fall (docs/measurements.md, "An unloaded stance foot on the ground").
    pub min_stance_force: f64,
}

impl CapabilityConfig {
    /// Checks the margin in [0, 1), 4–1000 samples and a stance force of at least 0.
    pub fn validate(&self) -> Result<(), crate::config::RangeError> {
        let check = crate::config::Checker::new("capability");
        check.check(
            "torque_margin",
            self.torque_margin,
            "in [0, 1)",
            (0.0..1.0).contains(&self.torque_margin),
        )?;
        check.check(
            "samples",
            self.samples as f64,
            "in 4..=1000",
            (4..=1000).contains(&self.samples),
        )?;
        check.check(
            "min_stance_force",
            self.min_stance_force,
            "at least 0",
            self.min_stance_force >= 0.0,
        )
    }
}

impl Default for CapabilityConfig {
    fn default() -> Self {
        Self {
            torque_margin: 0.03,
            samples: 40,
            enforce: true,
            bounds: OnlineBounds::default(),
            min_stance_force: 2.0,
        }
    }
}

/// How the controller moves the robot, as far as the capability model needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The swing foot's lift at its apex [m].
    pub swing_height: f64,
    /// The lift's exponent b in running (`[wbc] swing_descent_running`).
    pub swing_descent_running: i32,
    /// Rate λ at which the CoM height reference joins the nominal after a touchdown that lands
    /// at another vertical speed than the step starts with, (δż·t)·e^{−λt} [1/s].
    pub landing_rate: f64,
    /// The CoM-height task's stiffness k_p [1/s²] and damping k_d [1/s].
    pub height_gains: crate::centroidal::HeightGains,
    /// The estimated normal force below which the controller treats the stance foot as off
    /// the ground and reaches down for it [N].
    pub contact_force: f64,
}

/// Why a capability model cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CapabilityError {
    /// Not one torque limit per degree of freedom.
    #[error("{got} torque limits for a robot of {expected} joints")]
    Limits {
        /// Degrees of freedom.
        expected: usize,
        /// Limits given.
        got: usize,
    },
    /// A leg without its hip abduction, hip flexion and knee.
    #[error("a leg needs 3 joints (hip abduction, hip flexion, knee); one has {0}")]
    Leg(usize),
}

/// When in the step a limit binds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moment {
    /// Time into the step [s].
    pub time: f64,
    /// Stance time Ts [s].
    pub stance_time: f64,
    /// Step time T [s].
    pub step_time: f64,
}

impl std::fmt::Display for Moment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self.time / self.stance_time;
        match () {
            _ if self.time > self.stance_time + 1e-9 => {
                write!(f, "{:.3} s into the flight", self.time - self.stance_time)
            }
            _ if s < 0.15 => write!(f, "touchdown"),
            _ if s > 0.85 => write!(f, "take-off"),
            _ => write!(f, "{:.0} % of stance", 100.0 * s),
        }
    }
}

/// A limit of the robot that a gait exceeds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Limit {
    /// The stance would unload: the ground force falls below what the controller takes for a
    /// foot that carries the robot (or the ground would have to pull).
    #[error(
        "the stance would unload: its force falls to {force:.1} N at {at}, below the \
         {carries:.1} N at which the controller trusts the stance foot"
    )]
    Unload {
        /// The smallest vertical stance force [N].
        force: f64,
        /// The controller's contact threshold [N].
        carries: f64,
        /// When.
        at: Moment,
    },
    /// A foot cannot be placed where the step needs it.
    #[error(
        "the {foot} leg would need {need:.3} m from hip to foot at {at}; it reaches {:.3}–{:.3} m",
        range[0], range[1]
    )]
    Reach {
        /// The leg.
        foot: Foot,
        /// Hip-to-foot distance needed [m].
        need: f64,
        /// What the leg reaches [m].
        range: [f64; 2],
        /// When.
        at: Moment,
    },
    /// The stance leg needs more torque than the joint has.
    #[error(
        "{joint} needs {need:.2} N·m at {at} (limit {limit:.2}, of which {:.0} % kept for feedback)",
        100.0 * margin
    )]
    Torque {
        /// The joint's name.
        joint: String,
        /// Peak |τ| [N·m].
        need: f64,
        /// The joint's limit [N·m].
        limit: f64,
        /// Fraction of the limit kept for feedback.
        margin: f64,
        /// When.
        at: Moment,
    },
    /// The swing leg cannot move its foot that far in the swing time.
    #[error(
        "the swing foot must travel {travel:.2} m in {time:.3} s; the leg manages {manages:.2} m \
         ({joint} would need {need:.2} N·m, limit {limit:.2})"
    )]
    Swing {
        /// Distance from lift-off to touchdown [m].
        travel: f64,
        /// Swing time [s].
        time: f64,
        /// The longest travel the leg manages in that time [m].
        manages: f64,
        /// The joint that binds.
        joint: String,
        /// Its peak |τ| [N·m].
        need: f64,
        /// Its limit [N·m].
        limit: f64,
    },
    /// The swing leg cannot even lift its foot and land it again in the swing time.
    #[error(
        "the swing foot cannot lift {lift:.2} m and land in {time:.3} s, even in place \
         ({joint} would need {need:.2} N·m, limit {limit:.2})"
    )]
    Lift {
        /// The swing's lift [m].
        lift: f64,
        /// Swing time [s].
        time: f64,
        /// The joint that binds.
        joint: String,
        /// Its peak |τ| [N·m].
        need: f64,
        /// Its limit [N·m].
        limit: f64,
    },
}

/// Which of [`Limit`]'s kinds a limit is, as a sweep's files name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitKind {
    /// [`Limit::Unload`].
    Unload,
    /// [`Limit::Reach`].
    Reach,
    /// [`Limit::Torque`].
    Torque,
    /// [`Limit::Swing`].
    Swing,
    /// [`Limit::Lift`].
    Lift,
}

impl LimitKind {
    /// Every kind, in the order a summary lists them.
    pub const ALL: [LimitKind; 5] = [
        LimitKind::Unload,
        LimitKind::Torque,
        LimitKind::Reach,
        LimitKind::Swing,
        LimitKind::Lift,
    ];

    /// Its name, as the cells' files write it.
    pub fn name(self) -> &'static str {
        match self {
            LimitKind::Unload => "unload",
            LimitKind::Reach => "reach",
            LimitKind::Torque => "torque",
            LimitKind::Swing => "swing",
            LimitKind::Lift => "lift",
        }
    }
}

impl Limit {
    /// Its kind.
    pub fn kind(&self) -> LimitKind {
        match self {
            Limit::Unload { .. } => LimitKind::Unload,
            Limit::Reach { .. } => LimitKind::Reach,
            Limit::Torque { .. } => LimitKind::Torque,
            Limit::Swing { .. } => LimitKind::Swing,
            Limit::Lift { .. } => LimitKind::Lift,
        }
    }
}

/// The peak demands of an accepted gait.
#[derive(Debug, Clone, PartialEq)]
pub struct Demands {
    /// Peak |τ| of the stance leg, its joint and when [N·m].
    pub stance: (String, f64, Moment),
    /// Peak |τ| of the swing leg and its joint [N·m].
    pub swing: (String, f64),
    /// Shortest and longest hip-to-foot distance used [m].
    pub reach: [f64; 2],
}

/// The CoM's deviation from the nominal height after a landing, per sample: x, ẋ and the height
/// task's extra force per unit mass; and the take-off the flight starts from.
struct Landing {
    deviation: Vec<(f64, f64, f64)>,
    takeoff: crate::centroidal::CentroidalState,
    gravity: Vector3<f64>,
}

impl Landing {
    /// The CoM's position, velocity and acceleration at `t`, sample `i`, of step `n`: the
    /// stance closed form with the landing's deviation, under the constraint with the height
    /// task, f/m = (ω²z + extra)/z·(c − u_st); then the ballistic flight.
    fn body(
        &self,
        n: &NominalStep,
        t: f64,
        i: usize,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        if t <= n.stance_time + 1e-12 {
            let (e, ed, extra) = self.deviation[i];
            let nominal = n.stance_state_at(t);
            let c = nominal.com + Vector3::new(0.0, 0.0, e);
            let w2 = n.omega * n.omega;
            let scale = if c.z > crate::centroidal::MIN_LEVER_HEIGHT {
                w2 + extra / c.z
            } else {
                w2
            };
            (
                c,
                nominal.com_vel + Vector3::new(0.0, 0.0, ed),
                scale * c + self.gravity,
            )
        } else {
            let s = flight_state(&self.takeoff, n.gravity, t - n.stance_time);
            (s.com, s.com_vel, self.gravity)
        }
    }
}

/// The distance from a leg's hip-flexion joint to its foot's centre, in `kin` [m]: with the
/// knee alone it sets, the leg's reach.
fn hip_to_foot(model: &RobotModel, layout: &BipedLayout, kin: &Kinematics, foot: Foot) -> f64 {
    let leg = layout.leg(foot);
    let hfe = model.dof_joint(leg.dofs[1]).child;
    (kin.pose(leg.foot_link).translation.vector - kin.pose(hfe).translation.vector).norm()
}

/// Index of a foot in per-leg arrays: left, then right.
fn side(foot: Foot) -> usize {
    match foot {
        Foot::Left => 0,
        Foot::Right => 1,
    }
}

/// `value` above `bound`, or not a number: every check fails closed on NaN.
fn exceeds(value: f64, bound: f64) -> bool {
    !value.is_finite() || value > bound
}

/// Joint velocities and accelerations by finite differences along the step, `h` apart, within
/// the stance and within the ballistic phase apart: the motion is not smooth across take-off
/// (a running stance leg stops being placed there).
fn differentiate(placed: &mut [Placed], h: f64) {
    let stance = placed.iter().take_while(|p| p.force.is_some()).count();
    let (a, b) = placed.split_at_mut(stance);
    differentiate_phase(a, h);
    differentiate_phase(b, h);
}

/// [`differentiate`] over one phase.
fn differentiate_phase(placed: &mut [Placed], h: f64) {
    if placed.len() < 3 {
        for p in placed.iter_mut() {
            p.state.qd.iter_mut().for_each(|v| *v = 0.0);
            p.qdd.iter_mut().for_each(|v| *v = 0.0);
        }
        return;
    }
    let qs: Vec<Vec<f64>> = placed.iter().map(|p| p.state.q.to_vec()).collect();
    let last = qs.len() - 1;
    for (i, p) in placed.iter_mut().enumerate() {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(last));
        let m = i.clamp(1, last - 1);
        let span = (b - a) as f64 * h;
        for (k, (qd, qdd)) in p.state.qd.iter_mut().zip(p.qdd.iter_mut()).enumerate() {
            *qd = (qs[b][k] - qs[a][k]) / span;
            *qdd = (qs[m + 1][k] - 2.0 * qs[m][k] + qs[m - 1][k]) / (h * h);
        }
    }
}

/// The robot's capability: built once per robot and torque limit, asked per gait.
#[derive(Debug, Clone, PartialEq)]
pub struct Capability {
    model: RobotModel,
    layout: BipedLayout,
    standing: RobotState,
    /// Limit of each degree of freedom [N·m].
    limits: Vec<f64>,
    armature: f64,
    motion: Motion,
    config: CapabilityConfig,
    /// Hip-to-foot distance range of each leg [m], left then right.
    reach: [[f64; 2]; 2],
    /// The numbers behind the stepper's online bounds.
    step_limits: StepLimits,
}

/// One sample of the step: the robot's configuration and the motion it follows.
#[derive(Debug, Clone)]
struct Placed {
    time: f64,
    state: RobotState,
    /// Joint accelerations [rad/s²].
    qdd: Vec<f64>,
    /// The CoM's acceleration, which the base follows [m/s²].
    com_acc: Vector3<f64>,
    /// The ground force on the stance foot, in stance [N].
    force: Option<Vector3<f64>>,
    /// Hip-to-foot distance of each leg, left then right [m].
    legs: [f64; 2],
}

impl Capability {
    /// The capability of `model` with `layout`, standing as in `standing`, with the torque limit
    /// `limits` of each degree of freedom [N·m] and rotor inertia `armature` [kg·m²], moved
    /// as `motion` says.
    pub fn new(
        model: &RobotModel,
        layout: &BipedLayout,
        standing: &RobotState,
        limits: &[f64],
        armature: f64,
        motion: Motion,
        config: CapabilityConfig,
    ) -> Result<Self, CapabilityError> {
        if limits.len() != model.dof_count() || standing.q.len() != model.dof_count() {
            return Err(CapabilityError::Limits {
                expected: model.dof_count(),
                got: limits.len(),
            });
        }
        for foot in [Foot::Left, Foot::Right] {
            let n = layout.leg(foot).dofs.len();
            if n != 3 {
                return Err(CapabilityError::Leg(n));
            }
        }
        let mut kin = Kinematics::new(model);
        let reach = [Foot::Left, Foot::Right].map(|foot| {
            let leg = layout.leg(foot);
            let knee = leg.dofs[2];
            let JointKind::Revolute { range, .. } = model.dof_joint(knee).kind else {
                unreachable!("a degree of freedom belongs to a revolute joint")
            };
            let mut state = standing.clone();
            let mut span = [f64::INFINITY, 0.0f64];
            for i in 0..=400 {
                state.q[knee] = range[0] + (range[1] - range[0]) * i as f64 / 400.0;
                kin.update(model, &state);
                let d = hip_to_foot(model, layout, &kin, foot);
                span = [span[0].min(d), span[1].max(d)];
            }
            span
        });
        let mut capability = Self {
            model: model.clone(),
            layout: layout.clone(),
            standing: standing.clone(),
            limits: limits.to_vec(),
            armature,
            motion,
            config,
            reach,
            step_limits: StepLimits {
                reach: 0.0,
                hip: [Vector3::zeros(); 2],
                foot_radius: layout.foot_radius,
                swing_acceleration: [0.0; 3],
                bounds: config.bounds,
                shin: [None; 3],
            },
        };
        capability.step_limits = capability.compute_step_limits();
        Ok(capability)
    }

    /// The same robot with other torque limits [N·m], one per degree of freedom.
    pub fn with_limits(&self, limits: &[f64]) -> Result<Self, CapabilityError> {
        if limits.len() != self.limits.len() {
            return Err(CapabilityError::Limits {
                expected: self.limits.len(),
                got: limits.len(),
            });
        }
        let mut capability = Self {
            limits: limits.to_vec(),
            ..self.clone()
        };
        capability.step_limits = capability.compute_step_limits();
        Ok(capability)
    }

    /// The hip-to-foot distance range of a leg [m].
    pub fn reach(&self, foot: Foot) -> [f64; 2] {
        self.reach[side(foot)]
    }

    /// How it judges.
    pub fn config(&self) -> &CapabilityConfig {
        &self.config
    }

    /// The largest torque limit of any joint [N·m].
    pub fn torque_limit(&self) -> f64 {
        self.limits.iter().copied().fold(0.0, f64::max)
    }

    /// Judges both steps of `gait`: the peak demands, or the first limit it exceeds.
    pub fn judge(&self, gait: &Gait) -> Result<Demands, Limit> {
        self.first_step(gait, gait)
    }

    /// Judges a change of gait from `from` to `to`: `to` itself, every step, and the first step
    /// of `to` after one of `from` (the landing at `from`'s speed, the swing from `from`'s
    /// footstep). That one step is refused only where no torque can help: a stance that
    /// unloads (the controller then reaches for the ground it stands on), a foot out of reach. A torque beyond the limit on one landing is what the
    /// whole-body controller's relaxation absorbs (paper-fig2-hardware's landing from running
    /// into walking needs 2.99 N·m of 2.7, and recovers).
    pub fn judge_change(&self, from: &Gait, to: &Gait) -> Result<Demands, Limit> {
        let demands = self.judge(to)?;
        match self.first_step(from, to) {
            Err(limit @ (Limit::Unload { .. } | Limit::Reach { .. })) => Err(limit),
            _ => Ok(demands),
        }
    }

    /// The first step of `to` after a step of `from`, on either foot.
    fn first_step(&self, from: &Gait, to: &Gait) -> Result<Demands, Limit> {
        let mut worst: Option<Demands> = None;
        for foot in [Foot::Right, Foot::Left] {
            let d = self.judge_step(&to.nominal(foot), &from.nominal(foot.other()), 1.0)?;
            worst = Some(match worst {
                None => d,
                Some(w) => Demands {
                    stance: if d.stance.1 > w.stance.1 {
                        d.stance
                    } else {
                        w.stance
                    },
                    swing: if d.swing.1 > w.swing.1 {
                        d.swing
                    } else {
                        w.swing
                    },
                    reach: [w.reach[0].min(d.reach[0]), w.reach[1].max(d.reach[1])],
                },
            });
        }
        Ok(worst.expect("two steps judged"))
    }

    /// One step with stance foot `n.stance_foot` after `prev`; `scale` shrinks the swing path's
    /// horizontal travel (1: the step as planned).
    fn judge_step(
        &self,
        n: &NominalStep,
        prev: &NominalStep,
        scale: f64,
    ) -> Result<Demands, Limit> {
        let placed = self.place(n, prev, scale)?;
        let torques = self.torques(&placed, n.stance_foot, n.gravity);
        let stance = n.stance_foot;
        let swing = stance.other();
        let limit = |dof: usize| self.limits[dof];
        let keep = 1.0 - self.config.torque_margin;
        let moment = |time| Moment {
            time,
            stance_time: n.stance_time,
            step_time: n.step_time,
        };
        let carries = self.config.min_stance_force.max(self.motion.contact_force);
        let lowest = placed
            .iter()
            .filter_map(|p| p.force.map(|f| (f.z, p.time)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((force, time)) = lowest.filter(|(f, _)| exceeds(-*f, -carries)) {
            return Err(Limit::Unload {
                force,
                carries,
                at: moment(time),
            });
        }
        let (stance_peak, swing_peak) = self.peaks(&placed, &torques, stance);
        let name = |dof: usize| self.model.dof_joint(dof).name.clone();
        if exceeds(stance_peak.1, keep * limit(stance_peak.0)) {
            return Err(Limit::Torque {
                joint: name(stance_peak.0),
                need: stance_peak.1,
                limit: limit(stance_peak.0),
                margin: self.config.torque_margin,
                at: moment(stance_peak.2),
            });
        }
        if exceeds(swing_peak.1, keep * limit(swing_peak.0)) {
            let binds = (name(swing_peak.0), swing_peak.1, limit(swing_peak.0));
            return Err(self.swing_limit(n, prev, scale, binds));
        }
        let mut reach = [f64::INFINITY, 0.0f64];
        for p in &placed {
            for foot in [stance, swing] {
                let d = p.legs[side(foot)];
                let range = self.reach(foot);
                let in_joints = self.layout.leg(foot).dofs.iter().all(|&k| {
                    let JointKind::Revolute {
                        range: [lo, hi], ..
                    } = self.model.dof_joint(k).kind
                    else {
                        unreachable!("a degree of freedom belongs to a revolute joint")
                    };
                    (lo..=hi).contains(&p.state.q[k])
                });
                if exceeds(range[0] - d, 1e-6) || exceeds(d, range[1] + 1e-6) || !in_joints {
                    return Err(Limit::Reach {
                        foot,
                        need: d,
                        range,
                        at: moment(p.time),
                    });
                }
                reach = [reach[0].min(d), reach[1].max(d)];
            }
        }
        Ok(Demands {
            stance: (name(stance_peak.0), stance_peak.1, moment(stance_peak.2)),
            swing: (name(swing_peak.0), swing_peak.1),
            reach,
        })
    }

    /// The swing's refusal, with the travel the leg manages in the same time; `binds`: the
    /// joint, its peak |τ| and its limit. Asked by [`Self::manages`] (`scale` < 1), only that it
    /// fails.
    fn swing_limit(
        &self,
        n: &NominalStep,
        prev: &NominalStep,
        scale: f64,
        (joint, need, limit): (String, f64, f64),
    ) -> Limit {
        let travel = (n.step + prev.step).norm();
        let fraction = if scale < 1.0 {
            Some(0.0)
        } else {
            self.manages(n, prev)
        };
        match fraction {
            Some(fraction) => Limit::Swing {
                travel: travel * scale,
                time: n.step_time,
                manages: fraction * travel,
                joint,
                need,
                limit,
            },
            None => Limit::Lift {
                lift: self.motion.swing_height,
                time: n.step_time,
                joint,
                need,
                limit,
            },
        }
    }

    /// The stance leg's and the swing leg's peak |τ| relative to its limit: (dof, |τ|, time) and
    /// (dof, |τ|).
    fn peaks(
        &self,
        placed: &[Placed],
        torques: &[Vec<f64>],
        stance: Foot,
    ) -> ((usize, f64, f64), (usize, f64)) {
        let limit = |dof: usize| self.limits[dof];
        let mut stance_peak = (0, 0.0, 0.0);
        let mut swing_peak = (0, 0.0);
        for (p, tau) in placed.iter().zip(torques) {
            if p.force.is_some() {
                for &d in &self.layout.leg(stance).dofs {
                    if tau[d].abs() / limit(d) > stance_peak.1 / limit(stance_peak.0).max(1e-9) {
                        stance_peak = (d, tau[d].abs(), p.time);
                    }
                }
            }
            for &d in &self.layout.leg(stance.other()).dofs {
                if tau[d].abs() / limit(d) > swing_peak.1 / limit(swing_peak.0).max(1e-9) {
                    swing_peak = (d, tau[d].abs());
                }
            }
        }
        (stance_peak, swing_peak)
    }

    /// The largest fraction of the step's swing travel that the swing leg manages in the same
    /// time, by bisection; `None` when it cannot even swing in place.
    fn manages(&self, n: &NominalStep, prev: &NominalStep) -> Option<f64> {
        if let Err(Limit::Swing { .. }) = self.judge_step(n, prev, 0.0) {
            return None;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..12 {
            let mid = 0.5 * (lo + hi);
            match self.judge_step(n, prev, mid) {
                Ok(_) => lo = mid,
                Err(_) => hi = mid,
            }
        }
        Some(lo)
    }

    /// The robot along the step: the CoM on the nominal trajectory, the feet placed.
    fn place(&self, n: &NominalStep, prev: &NominalStep, scale: f64) -> Result<Vec<Placed>, Limit> {
        let model = &self.model;
        let r = self.layout.foot_radius;
        let (stance, swing) = (n.stance_foot, n.stance_foot.other());
        let samples = self.config.samples.max(4);
        let h = n.step_time / samples as f64;
        // A shrunk travel keeps the swing's midpoint: at scale 0 the foot lifts and lands in place.
        let (from, to) = (
            Vector3::new(-prev.step.x, -prev.step.y, 0.0),
            Vector3::new(n.step.x, n.step.y, 0.0),
        );
        let mid = 0.5 * (from + to);
        let (start, end) = (mid + (from - mid) * scale, mid + (to - mid) * scale);
        let mut kin = Kinematics::new(model);
        let mut state = self.standing.clone();
        state.world_T_base = Isometry3::identity();
        // The CoM's offset from the base, refined as the legs move.
        kin.update(model, &self.standing);
        let mut offset = kin.com(model) - self.standing.world_T_base.translation.vector;
        let landing = self.landing(n, prev, samples, h);
        let b = descent(n.mode.has_flight(), self.motion.swing_descent_running);
        let mut placed = Vec::with_capacity(samples + 1);
        for i in 0..=samples {
            let t = i as f64 * h;
            let in_stance = t <= n.stance_time + 1e-12;
            let (c, velocity, com_acc) = landing.body(n, t, i);
            let sigma = t / n.step_time;
            let swing_at = start
                + (end - start) * min_jerk(sigma).0
                + Vector3::new(0.0, 0.0, self.motion.swing_height * lift_shape(sigma, b).0);
            let mut targets = vec![(swing, swing_at + Vector3::new(0.0, 0.0, r))];
            // The stance foot stays on its CoP through the stance, and through sneaking's
            // ballistic phase; a running stance leg follows the body in flight.
            let foot_down = in_stance || !n.mode.has_flight();
            if foot_down {
                targets.push((stance, Vector3::new(0.0, 0.0, r)));
            }
            for _ in 0..3 {
                state.world_T_base.translation.vector = c - offset;
                let left = self
                    .layout
                    .place_feet(model, &mut kin, &mut state, &targets, 12);
                offset = kin.com(model) - state.world_T_base.translation.vector;
                if exceeds(left, 1e-4) {
                    return Err(self.out_of_reach(&kin, &targets, n, t));
                }
            }
            state.base_linear_velocity = velocity;
            placed.push(Placed {
                time: t,
                state: state.clone(),
                qdd: vec![0.0; model.dof_count()],
                com_acc,
                force: in_stance.then(|| model.total_mass() * (com_acc - landing.gravity)),
                legs: [Foot::Left, Foot::Right].map(|f| hip_to_foot(model, &self.layout, &kin, f)),
            });
        }
        differentiate(&mut placed, h);
        Ok(placed)
    }

    /// The limit of a foot that inverse kinematics could not place at `t`: the one farthest
    /// from its target.
    fn out_of_reach(
        &self,
        kin: &Kinematics,
        targets: &[(Foot, Vector3<f64>)],
        n: &NominalStep,
        t: f64,
    ) -> Limit {
        let miss = |x: &(Foot, Vector3<f64>)| {
            (kin.pose(self.layout.leg(x.0).foot_link).translation.vector - x.1).norm()
        };
        let (foot, target) = targets
            .iter()
            .copied()
            .max_by(|a, b| miss(a).total_cmp(&miss(b)))
            .expect("a foot placed");
        let hfe = self.model.dof_joint(self.layout.leg(foot).dofs[1]).child;
        Limit::Reach {
            foot,
            need: (target - kin.pose(hfe).translation.vector).norm(),
            range: self.reach(foot),
            at: Moment {
                time: t,
                stance_time: n.stance_time,
                step_time: n.step_time,
            },
        }
    }

    /// The landing of step `n` after `prev`, as the controller's height law makes it.
    fn landing(&self, n: &NominalStep, prev: &NominalStep, samples: usize, h: f64) -> Landing {
        // A walking touchdown lands at the previous step's take-off speed and starts the stance
        // at the opposite one. The controller's height reference joins the nominal from that
        // deviation, r(t) = δż·t·e^{−λt}, and its height task pulls the CoM after it: the
        // deviation x from the nominal height obeys ẍ = ω²x + k_p(r − x) + k_d(ṙ − ẋ), from
        // x = 0, ẋ = δż. Per sample: x, ẋ and the task's extra force per unit mass.
        let landed = prev.takeoff_velocity.z - n.gravity * prev.ballistic_time;
        let dv = landed - n.touchdown_velocity.z;
        let (l, gains, w2) = (
            self.motion.landing_rate,
            self.motion.height_gains,
            n.omega * n.omega,
        );
        let reference = |t: f64| {
            let decay = (-l * t).exp();
            (dv * t * decay, dv * (1.0 - l * t) * decay)
        };
        let step = |x: &mut f64, xd: &mut f64, t: f64, dt: f64| {
            let (r, rd) = reference(t);
            let xdd = w2 * *x + gains.kp * (r - *x) + gains.kd * (rd - *xd);
            *xd += xdd * dt;
            *x += *xd * dt;
        };
        let sub = 20;
        let mut deviation = Vec::with_capacity(samples + 1);
        let (mut x, mut xd) = (0.0, dv);
        for i in 0..=samples {
            let t = i as f64 * h;
            let (r, rd) = reference(t);
            deviation.push((x, xd, gains.kp * (r - x) + gains.kd * (rd - xd)));
            for k in 0..sub {
                step(
                    &mut x,
                    &mut xd,
                    t + k as f64 * h / sub as f64,
                    h / sub as f64,
                );
            }
        }
        // The take-off the flight starts from: the stance's end with its deviation.
        let (mut x, mut xd) = (0.0, dv);
        let fine = (n.stance_time / h * sub as f64).ceil().max(1.0) as usize;
        for k in 0..fine {
            let dt = n.stance_time / fine as f64;
            step(&mut x, &mut xd, k as f64 * dt, dt);
        }
        let mut takeoff = n.stance_state_at(n.stance_time);
        takeoff.com.z += x;
        takeoff.com_vel.z += xd;
        Landing {
            deviation,
            takeoff,
            gravity: gravity_vector(n.gravity),
        }
    }

    /// τ(t) of every sample: RNEA with the base's motion prescribed, minus J_stᵀ f in stance.
    fn torques(&self, placed: &[Placed], stance: Foot, gravity: f64) -> Vec<Vec<f64>> {
        let model = &self.model;
        let mut kin = Kinematics::new(model);
        let mut dynamics = Dynamics::new(model, self.armature, gravity);
        let n = model.dof_count();
        let mut nu_dot = vec![0.0; BASE_DOFS + n];
        let mut out = vec![0.0; BASE_DOFS + n];
        let mut cols = vec![Vector3::zeros(); n];
        let leg = self.layout.leg(stance);
        placed
            .iter()
            .map(|p| {
                kin.update(model, &p.state);
                nu_dot[..3].copy_from_slice(p.com_acc.as_slice());
                nu_dot[BASE_DOFS..].copy_from_slice(&p.qdd);
                dynamics.inverse_dynamics(model, &kin, &p.state, &nu_dot, &mut out);
                let mut tau = out[BASE_DOFS..].to_vec();
                if let Some(f) = p.force {
                    let contact = kin.pose(leg.foot_link).translation.vector
                        - Vector3::new(0.0, 0.0, self.layout.foot_radius);
                    kin.point_jacobian(model, leg.foot_link, &contact, &mut cols);
                    for &d in &leg.dofs {
                        tau[d] -= cols[d].dot(&f);
                    }
                }
                tau
            })
            .collect()
    }
}
