//! The stepper: the stance/flight state machine around the QP.
//!
//! - Stance, t seconds after touchdown: Γ is free; the plan's stance time is ln(Γ)/ω. When t
//!   reaches it the robot takes off, or, when walking, the next foot lands at once.
//! - Ballistic, τ seconds after take-off: the measured state is projected back to take-off (22)–(23),
//!   Γ is pinned to the stance that ended, and T_f steers the touchdown height. The foot lands
//!   when τ reaches the planned T_f: touchdown is time-based, as in the authors' code. Sneaking
//!   has the same ballistic phase: its "take-off" unloads the stance foot, which stays on the
//!   ground, and its touchdown is the swing foot's, as in a flight.
//! - At touchdown the stance foot alternates, and a gait set with [`Stepper::set_gait`] (new ω,
//!   Ts, z0 or velocity) takes effect: modes switch by changing ω at touchdown (Appendix A).
//!
//! A QP that fails leaves the robot with the last feasible plan of this step, else the nominal
//! step, and the output says so.

use super::StepperConfig;
use super::bounds::{
    PhaseClock, Prediction, StepBounds, predict_and_bound, predict_and_bound_onto,
};
use super::footholds::{self, FootholdChoice, Placement, TIE};
use super::limits::{LastPlan, SwingFoot, bound_robot};
use super::qp::{QpError, QpSolution, StepQp};
use crate::centroidal::CentroidalState;
use crate::config::RangeError;
use crate::gait::{Foot, Gait, GaitError, GaitParams, NominalStep};
use nalgebra::{Rotation3, Vector2, Vector3};
use serde::Serialize;
use std::time::Instant;

/// Contact phase of the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Phase {
    /// One foot on the ground.
    Stance,
    /// The ballistic phase T_f, without ground force: both feet in the air (running's
    /// flight), or the stance foot resting on the ground unloaded (sneaking, see
    /// [`crate::gait::Mode`]).
    Ballistic,
}

/// A contact event that happened at the start of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StepEvent {
    /// The stance foot left the ground.
    TakeOff,
    /// The swing foot landed and became the stance foot.
    Touchdown,
}

/// What the stepper asks of the robot for the rest of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepPlan {
    /// Next footstep u_T, world frame [m].
    pub next_foot: Vector3<f64>,
    /// Γ = e^{ωTs}.
    pub gamma: f64,
    /// Stance time Ts = ln(Γ)/ω [s].
    pub stance_time: f64,
    /// Time of the ballistic phase T_f [s]: running's flight, sneaking's reversal on the
    /// unloaded stance foot; 0 when walking.
    pub ballistic_time: f64,
    /// Step time T = Ts + T_f [s].
    pub step_time: f64,
    /// DCM offset b at the end of the step, world axes [m].
    pub dcm_offset: Vector2<f64>,
}

/// Why the stepper could not use this tick's QP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepperError {
    /// The QP failed.
    #[error(transparent)]
    Qp(#[from] QpError),
    /// The measured state has NaN or infinite components.
    #[error("the measured CoM state is not finite")]
    NonFiniteState,
    /// The gait parameters are invalid.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The stepper configuration is invalid.
    #[error(transparent)]
    Config(#[from] RangeError),
    /// No foothold near the nominal footstep admits a feasible step.
    #[error("no foothold of the {tried} tried admits a feasible step")]
    NoFoothold {
        /// How many regions were tried.
        tried: usize,
    },
    /// The robot cannot do the gait, or cannot switch to it from the gait in force.
    #[error("beyond the robot: {0}")]
    BeyondRobot(crate::robot::Limit),
    /// The gait's own nominal step breaks the stepper's bounds.
    #[error("the nominal {foot}-stance step breaks {bound}: {detail}")]
    NominalOutsideBounds {
        /// Stance foot of the offending step.
        foot: Foot,
        /// Which bound.
        bound: &'static str,
        /// Values, in words.
        detail: String,
    },
}

/// Which plan the stepper fell back to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FallbackPlan {
    /// The last plan that the QP solved during this step.
    LastFeasible,
    /// The nominal step.
    Nominal,
}

/// A tick on which the QP's answer was not used.
#[derive(Debug, Clone, PartialEq)]
pub struct Fallback {
    /// What went wrong.
    pub reason: StepperError,
    /// What the stepper used instead.
    pub plan: FallbackPlan,
}

/// The measurement the stepper reads each tick, as on hardware.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepperInput {
    /// Measured CoM position and velocity, world frame.
    pub state: CentroidalState,
    /// Base yaw [rad]: the stance frame's x axis is the heading.
    pub yaw: f64,
    /// Where the swing foot is, world frame; at touchdown it becomes the stance foot. `None`
    /// lands it exactly on the plan (the template model).
    pub swing_foot: Option<Vector3<f64>>,
    /// How fast the swing foot moves, world frame [m/s]; with `swing_foot`, the robot's swing
    /// bounds use it. `None`: the template model, which swings no leg.
    pub swing_velocity: Option<Vector3<f64>>,
    /// Where the stance foot is, world frame, from the leg's kinematics. During stance it
    /// replaces the touchdown position: a foot that lands a little early or late settles on the
    /// ground, and the CoP follows it. `None` keeps the touchdown position.
    pub stance_foot: Option<Vector3<f64>>,
    /// True when the swing foot is estimated to be on the ground (from the leg's kinematics).
    /// In flight it lands the robot at once: a flight that comes down early must not keep the
    /// landing leg swinging into the ground.
    pub swing_contact: bool,
}

/// Everything the stepper decided this tick.
#[derive(Debug, Clone, PartialEq)]
pub struct StepperOutput {
    /// Phase during this tick.
    pub phase: Phase,
    /// Time since touchdown (stance) or take-off (flight) at this tick [s].
    pub phase_time: f64,
    /// Stance foot.
    pub stance_foot: Foot,
    /// The stance foot's CoP, world frame [m].
    pub stance_position: Vector3<f64>,
    /// The stance VRP (9), world frame; `None` in flight [m].
    pub vrp: Option<Vector3<f64>>,
    /// The measured DCM, world frame [m].
    pub dcm: Vector3<f64>,
    /// The plan in force.
    pub plan: StepPlan,
    /// The nominal step of the gait in force.
    pub nominal: NominalStep,
    /// The QP's bounds this tick (stance frame).
    pub bounds: StepBounds,
    /// The QP's answer, when it had one.
    pub qp: Option<QpSolution>,
    /// Wall-clock time of bounds and QP this tick [s].
    pub solve_time: f64,
    /// Contact event at the start of this tick.
    pub event: Option<StepEvent>,
    /// Set when the QP's answer was not used.
    pub fallback: Option<Fallback>,
    /// The foothold chosen, with a terrain map.
    pub footholds: Option<FootholdChoice>,
}

/// The step-adaptation controller of §IV.
pub struct Stepper {
    config: StepperConfig,
    gait: Gait,
    pending: Option<Gait>,
    nominal: NominalStep,
    stance_foot: Foot,
    stance_position: Vector3<f64>,
    phase: Phase,
    phase_time: f64,
    /// Γ of the stance that ended, pinned in flight.
    takeoff_gamma: f64,
    plan: StepPlan,
    plan_valid_this_step: bool,
    qp: StepQp,
    /// What the robot can do; `None` for the point-mass template, which knows only the paper's
    /// bounds.
    capability: Option<std::sync::Arc<crate::robot::Capability>>,
    /// The terrain's foothold regions; `None`: a foot may land anywhere.
    map: Option<crate::footholds::Footholds>,
    /// The map's choice in force for this step.
    choice: FootholdChoice,
    /// Scratch for the candidate regions.
    candidates: Vec<usize>,
    /// One QP per candidate region, keyed by the region it solved last: each warm-starts from
    /// its own region's last answer.
    region_qps: Vec<(Option<usize>, StepQp)>,
}

fn rotation(yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
}

/// Refuses a gait whose own nominal steps break the bounds of `config`.
pub fn check_nominal(gait: &Gait, config: &StepperConfig) -> Result<(), StepperError> {
    for foot in [Foot::Right, Foot::Left] {
        let n = gait.nominal(foot);
        let fail = |bound, detail: String| StepperError::NominalOutsideBounds {
            foot,
            bound,
            detail,
        };
        let (_, b) = predict_and_bound(
            &n,
            config,
            PhaseClock::Stance { t: 0.0 },
            &n.touchdown_state(),
        );
        let tol = 1e-9;
        if !b.gamma.contains(n.gamma, tol) {
            let detail = format!(
                "Ts = {:.4} s outside [{:.4}, {:.4}] s",
                n.stance_time,
                b.gamma.lo.ln() / n.omega,
                b.gamma.hi.ln() / n.omega
            );
            return Err(fail("the stance-time bounds (24), (25), (28)", detail));
        }
        if n.mode.is_ballistic() && !b.flight_time.contains(n.ballistic_time, tol) {
            let detail = format!(
                "Tf = {:.4} s outside [{:.4}, {:.4}] s",
                n.ballistic_time, b.flight_time.lo, b.flight_time.hi
            );
            return Err(fail("the flight-time bounds (29)", detail));
        }
        let reach = n.step - n.ballistic_time * n.takeoff_velocity.xy();
        if !b.step_x.contains(reach.x, tol) || !b.step_y.contains(reach.y, tol) {
            let detail = format!(
                "Δu − Tf·ṽ = ({:.4}, {:.4}) m outside x [{:.4}, {:.4}], y [{:.4}, {:.4}]",
                reach.x, reach.y, b.step_x.lo, b.step_x.hi, b.step_y.lo, b.step_y.hi
            );
            return Err(fail("the reach bounds (26)", detail));
        }
        let off = n.dcm_offset;
        if !b.dcm_offset_x.contains(off.x, tol) || !b.dcm_offset_y.contains(off.y, tol) {
            let detail = format!("b = ({:.4}, {:.4}) m", off.x, off.y);
            return Err(fail("the viability bounds (30f)", detail));
        }
    }
    Ok(())
}

impl Stepper {
    /// A stepper at the touchdown of `stance_foot` on `stance_position` (world frame).
    pub fn new(
        config: StepperConfig,
        params: GaitParams,
        stance_foot: Foot,
        stance_position: Vector3<f64>,
    ) -> Result<Self, StepperError> {
        config.validate()?;
        let gait = Gait::try_from(params)?;
        check_nominal(&gait, &config)?;
        let nominal = gait.nominal(stance_foot);
        let (prediction, bounds) = predict_and_bound(
            &nominal,
            &config,
            PhaseClock::Stance { t: 0.0 },
            &nominal.touchdown_state(),
        );
        let qp = StepQp::new(&config.weights, &nominal, &prediction, &bounds)?;
        let plan = Self::nominal_plan(&nominal, &stance_position, 0.0);
        Ok(Self {
            config,
            gait,
            pending: None,
            nominal,
            stance_foot,
            stance_position,
            phase: Phase::Stance,
            phase_time: 0.0,
            takeoff_gamma: nominal.gamma,
            plan,
            plan_valid_this_step: false,
            qp,
            capability: None,
            map: None,
            choice: FootholdChoice::default(),
            candidates: Vec::with_capacity(footholds::MAX_CANDIDATES),
            region_qps: Vec::new(),
        })
    }

    /// Gives the stepper the terrain's foothold map (`None`: a foot may land anywhere).
    pub fn set_footholds(&mut self, map: Option<crate::footholds::Footholds>) {
        // Ranking the candidates sorts every region's index: no allocation per tick.
        let regions = map.as_ref().map_or(0, |m| m.regions().len());
        self.candidates.reserve(regions);
        if map.is_some() && self.region_qps.is_empty() {
            let n = &self.nominal;
            let (prediction, bounds) = predict_and_bound(
                n,
                &self.config,
                PhaseClock::Stance { t: 0.0 },
                &n.touchdown_state(),
            );
            for _ in 0..footholds::MAX_CANDIDATES {
                // The same problem built the stepper's own QP, so it cannot fail here.
                if let Ok(qp) = StepQp::new(&self.config.weights, n, &prediction, &bounds) {
                    self.region_qps.push((None, qp));
                }
            }
        }
        self.map = map;
        self.choice = FootholdChoice::default();
    }

    /// The terrain's foothold map it was given.
    pub fn footholds(&self) -> Option<&crate::footholds::Footholds> {
        self.map.as_ref()
    }

    /// Sets the cost weights of every QP for the step in force.
    fn set_weights(&mut self) {
        let (w, n) = (&self.config.weights, &self.nominal);
        self.qp.set_weights(w, n);
        for (_, qp) in &mut self.region_qps {
            qp.set_weights(w, n);
        }
    }

    /// The same stepper, given what the robot can do: from now on it refuses changes to gaits
    /// beyond the robot (when the capability enforces). The gait it starts in is the
    /// scenario's (a reset at a lowered torque limit still starts).
    pub fn with_capability(mut self, capability: std::sync::Arc<crate::robot::Capability>) -> Self {
        self.capability = Some(capability);
        self
    }

    /// Replaces what the robot can do (a new torque limit); the gait in force is kept.
    pub fn set_capability(&mut self, capability: std::sync::Arc<crate::robot::Capability>) {
        self.capability = Some(capability);
    }

    /// What the robot can do, when the stepper was given it.
    pub fn capability(&self) -> Option<&crate::robot::Capability> {
        self.capability.as_deref()
    }

    fn nominal_plan(n: &NominalStep, stance: &Vector3<f64>, yaw: f64) -> StepPlan {
        let r = rotation(yaw);
        StepPlan {
            next_foot: stance + r * Vector3::new(n.step.x, n.step.y, 0.0),
            gamma: n.gamma,
            stance_time: n.stance_time,
            ballistic_time: n.ballistic_time,
            step_time: n.step_time,
            dcm_offset: (r * n.dcm_offset).xy(),
        }
    }

    /// Sets the gait for the next touchdown. Refused, with the reason, when the parameters are
    /// invalid, their nominal step breaks the stepper's bounds, or the robot cannot walk or
    /// run it, or switch to it from the gait in force; the running gait is kept.
    pub fn set_gait(&mut self, params: GaitParams) -> Result<(), StepperError> {
        let gait = Gait::try_from(params)?;
        check_nominal(&gait, &self.config)?;
        if let Some(c) = self.capability.as_deref().filter(|c| c.config().enforce)
            && params != *self.gait.params()
        {
            c.judge_change(&self.gait, &gait)
                .map_err(StepperError::BeyondRobot)?;
        }
        self.pending = Some(gait);
        Ok(())
    }

    /// Replaces the configuration, effective from the next tick. Refused when invalid or when the
    /// gait in force (or the pending one) breaks the new bounds.
    pub fn set_config(&mut self, config: StepperConfig) -> Result<(), StepperError> {
        config.validate()?;
        check_nominal(&self.gait, &config)?;
        if let Some(p) = &self.pending {
            check_nominal(p, &config)?;
        }
        self.config = config;
        self.set_weights();
        Ok(())
    }

    /// The configuration in force.
    pub fn config(&self) -> &StepperConfig {
        &self.config
    }

    /// The gait in force during this step.
    pub fn gait(&self) -> &Gait {
        &self.gait
    }

    /// The gait that takes effect at the next touchdown, if one was set.
    pub fn pending_gait(&self) -> Option<&Gait> {
        self.pending.as_ref()
    }

    /// The nominal step of the gait in force.
    pub fn nominal(&self) -> &NominalStep {
        &self.nominal
    }

    /// Stance foot.
    pub fn stance_foot(&self) -> Foot {
        self.stance_foot
    }

    /// Stance foot's CoP, world frame.
    pub fn stance_position(&self) -> Vector3<f64> {
        self.stance_position
    }

    /// Phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Contact transitions due at this tick, from the plan in force.
    fn advance_phase(&mut self, input: &StepperInput) -> Option<StepEvent> {
        let half = 0.5 * self.config.dt;
        match self.phase {
            Phase::Stance if self.phase_time >= self.plan.stance_time - half => {
                self.takeoff_gamma = (self.nominal.omega * self.phase_time).exp();
                if self.nominal.mode.is_ballistic() && self.plan.ballistic_time > half {
                    self.phase = Phase::Ballistic;
                    self.phase_time = 0.0;
                    self.plan.stance_time = self.phase_time_at_takeoff();
                    Some(StepEvent::TakeOff)
                } else {
                    self.touchdown(input);
                    Some(StepEvent::Touchdown)
                }
            }
            Phase::Ballistic
                if self.phase_time >= self.plan.ballistic_time - half || input.swing_contact =>
            {
                self.touchdown(input);
                Some(StepEvent::Touchdown)
            }
            _ => None,
        }
    }

    fn phase_time_at_takeoff(&self) -> f64 {
        self.takeoff_gamma.ln() / self.nominal.omega
    }

    fn touchdown(&mut self, input: &StepperInput) {
        self.stance_position = input.swing_foot.unwrap_or(self.plan.next_foot);
        self.stance_foot = self.stance_foot.other();
        if let Some(g) = self.pending.take() {
            self.gait = g;
        }
        self.nominal = self.gait.nominal(self.stance_foot);
        self.set_weights();
        self.phase = Phase::Stance;
        self.phase_time = 0.0;
        self.plan = Self::nominal_plan(&self.nominal, &self.stance_position, input.yaw);
        self.plan_valid_this_step = false;
        self.choice = FootholdChoice::default();
    }

    /// One control tick: contact transitions, bounds, the QP, the plan.
    // Over 80 lines by design: the state machine's one tick, in the order the module doc
    // gives it, with the fallback beside the QP it stands in for.
    pub fn tick(&mut self, input: &StepperInput) -> StepperOutput {
        let event = self.advance_phase(input);
        if let (Phase::Stance, Some(p)) = (self.phase, input.stance_foot)
            && event.is_none()
            && p.iter().all(|v| v.is_finite())
        {
            self.stance_position = p;
        }
        let n = self.nominal;
        let omega = n.omega;
        let start = Instant::now();
        let r = rotation(input.yaw);
        let rel = CentroidalState::new(
            r.inverse() * (input.state.com - self.stance_position),
            r.inverse() * input.state.com_vel,
        );
        let clock = match self.phase {
            Phase::Stance => PhaseClock::Stance { t: self.phase_time },
            Phase::Ballistic => PhaseClock::Ballistic {
                tau: self.phase_time,
                gamma: self.takeoff_gamma,
            },
        };
        let result = if !rel.is_finite() {
            Err(StepperError::NonFiniteState)
        } else if self.map.is_some() {
            self.solve_on_map(input, clock, &rel)
        } else {
            let (prediction, bounds) = self.bounds_for(input, clock, &rel, 0.0);
            self.qp
                .solve(&n, &prediction, &bounds)
                .map(|sol| (sol, bounds, 0.0))
                .map_err(StepperError::from)
        };
        let bounds = match &result {
            Ok((_, b, _)) => *b,
            Err(_) => self.bounds_for(input, clock, &rel, 0.0).1,
        };
        let (qp, fallback) = match result {
            Ok((sol, _, rise)) => {
                let stance_time = match self.phase {
                    Phase::Stance => sol.gamma.ln() / omega,
                    Phase::Ballistic => self.phase_time_at_takeoff(),
                };
                self.plan = StepPlan {
                    next_foot: self.stance_position
                        + r * Vector3::new(sol.step.x, sol.step.y, rise),
                    gamma: sol.gamma,
                    stance_time,
                    ballistic_time: sol.flight_time,
                    step_time: stance_time + sol.flight_time,
                    dcm_offset: (r * Vector3::new(sol.dcm_offset.x, sol.dcm_offset.y, 0.0)).xy(),
                };
                self.plan_valid_this_step = true;
                (Some(sol), None)
            }
            Err(reason) => {
                let plan = if self.plan_valid_this_step {
                    FallbackPlan::LastFeasible
                } else {
                    let mut nominal = Self::nominal_plan(&n, &self.stance_position, input.yaw);
                    if self.phase == Phase::Ballistic {
                        nominal.gamma = self.takeoff_gamma;
                        nominal.stance_time = self.phase_time_at_takeoff();
                        nominal.step_time = nominal.stance_time + nominal.ballistic_time;
                    }
                    self.plan = nominal;
                    FallbackPlan::Nominal
                };
                (None, Some(Fallback { reason, plan }))
            }
        };
        let solve_time = start.elapsed().as_secs_f64();
        let out = StepperOutput {
            phase: self.phase,
            phase_time: self.phase_time,
            stance_foot: self.stance_foot,
            stance_position: self.stance_position,
            vrp: (self.phase == Phase::Stance)
                .then(|| self.stance_position + Vector3::new(0.0, 0.0, n.vrp_height)),
            dcm: input.state.dcm(omega),
            plan: self.plan,
            nominal: n,
            bounds,
            qp,
            solve_time,
            event,
            fallback,
            footholds: self.map.is_some().then_some(self.choice),
        };
        self.phase_time += self.config.dt;
        out
    }

    /// The prediction and the bounds of (30) for this tick, the robot's included, for a
    /// footstep `rise` above the stance foot's contact point [m].
    fn bounds_for(
        &self,
        input: &StepperInput,
        clock: PhaseClock,
        rel: &CentroidalState,
        rise: f64,
    ) -> (Prediction, StepBounds) {
        let n = &self.nominal;
        let (prediction, mut bounds) = predict_and_bound_onto(n, &self.config, clock, rel, rise);
        if let Some(c) = self.capability.as_deref() {
            let r = rotation(input.yaw);
            let swing = match (input.swing_foot, input.swing_velocity) {
                (Some(p), Some(v)) => Some(SwingFoot {
                    position: (r.inverse() * (p - self.stance_position)).xy(),
                    velocity: (r.inverse() * v).xy(),
                    height: p.z - self.stance_position.z - rise,
                    climb: v.z,
                }),
                _ => None,
            };
            let last = LastPlan {
                step: (r.inverse() * (self.plan.next_foot - self.stance_position)).xy(),
                gamma: self.plan.gamma,
                stance_time: self.plan.stance_time,
                ballistic_time: self.plan.ballistic_time,
            };
            let limits = c.step_limits();
            bound_robot(
                &limits,
                n,
                clock,
                &prediction,
                swing.as_ref(),
                &last,
                rise,
                &mut bounds,
            );
        }
        (prediction, bounds)
    }

    /// (30) on the map: solved in each candidate region near the nominal footstep, the cheapest
    /// feasible answer taken (module `footholds`), or, for the `snap` ablation, solved without
    /// the map and moved onto the nearest region. Returns the answer, its bounds and its Δz.
    fn solve_on_map(
        &mut self,
        input: &StepperInput,
        clock: PhaseClock,
        rel: &CentroidalState,
    ) -> Result<(QpSolution, StepBounds, f64), StepperError> {
        // The map is lent out of `self` while the regions' QPs, also in `self`, solve.
        let Some(map) = self.map.take() else {
            return Err(StepperError::NoFoothold { tried: 0 });
        };
        let result = self.solve_in_regions(&map, input, clock, rel);
        self.map = Some(map);
        result
    }

    /// [`Self::solve_on_map`] on `map`.
    fn solve_in_regions(
        &mut self,
        map: &crate::footholds::Footholds,
        input: &StepperInput,
        clock: PhaseClock,
        rel: &CentroidalState,
    ) -> Result<(QpSolution, StepBounds, f64), StepperError> {
        let n = self.nominal;
        let f = self.config.footholds;
        let r = rotation(input.yaw);
        let limits = self.capability.as_deref().map(|c| c.step_limits());
        let inset = f.margin + limits.as_ref().map_or(0.0, |l| l.foot_radius);
        // The footstep lands on its region's surface, the map's height: Δz is measured from
        // where the stance foot is, its sink into the ground included. (From the stance
        // region's height instead, the step aims the sink below the surface, as on open
        // ground: stairs-down and stones-push then fall on rapier, docs/measurements.md.)
        let base = self.stance_position.z;
        let stance = self.stance_position;
        let world = |step: Vector2<f64>| (stance + r * Vector3::new(step.x, step.y, 0.0)).xy();
        if f.placement == Placement::Snap {
            let (prediction, bounds) = self.bounds_for(input, clock, rel, 0.0);
            let mut sol = self.qp.solve(&n, &prediction, &bounds)?;
            let p = world(sol.step);
            footholds::candidates(map, &p, 1, &mut self.candidates);
            let i = self.candidates[0];
            let region = &map.regions()[i];
            let q = footholds::snap(region, inset, p);
            sol.step = (r.inverse() * Vector3::new(q.x - stance.x, q.y - stance.y, 0.0)).xy();
            let rise = region.height - base;
            self.choice = FootholdChoice {
                candidates: [(i, Some(sol.cost)); footholds::MAX_CANDIDATES],
                count: 1,
                chosen: Some(i),
                rise,
                interior_point: sol.method == super::qp::SolveMethod::InteriorPoint,
            };
            return Ok((sol, bounds, rise));
        }
        let nominal = world(n.step);
        footholds::candidates(map, &nominal, f.candidates, &mut self.candidates);
        // The last tick's region is tried too, even once it is no longer among the nearest.
        let last = self.choice.chosen;
        if let Some(l) = last
            && !self.candidates.contains(&l)
        {
            self.candidates.truncate(footholds::MAX_CANDIDATES - 1);
            self.candidates.push(l);
        }
        let mut choice = FootholdChoice {
            count: self.candidates.len(),
            ..FootholdChoice::default()
        };
        let mut best: Option<(QpSolution, StepBounds, f64)> = None;
        let mut kept: Option<(QpSolution, StepBounds, f64)> = None;
        for (k, &i) in self.candidates.iter().enumerate() {
            let region = &map.regions()[i];
            let rise = region.height - base;
            let (prediction, mut bounds) = self.bounds_for(input, clock, rel, rise);
            bounds.foothold = footholds::rows_in_stance_frame(
                map,
                i,
                inset,
                limits.as_ref().map(|s| (s, f.margin)),
                &stance,
                input.yaw,
            );
            // This region's own QP, else one no candidate of this tick holds.
            let candidates = &self.candidates;
            let slot = self
                .region_qps
                .iter()
                .position(|(r, _)| *r == Some(i))
                .or_else(|| {
                    self.region_qps
                        .iter()
                        .position(|(r, _)| r.is_none_or(|r| !candidates.contains(&r)))
                });
            let held = bounds.foothold.is_some_and(|rows| {
                footholds::may_hold(&bounds, prediction.takeoff_velocity.xy(), &rows)
            });
            let solved = match (slot, held) {
                (Some(k), true) => {
                    let (owner, qp) = &mut self.region_qps[k];
                    *owner = Some(i);
                    qp.solve(&n, &prediction, &bounds).ok()
                }
                _ => None,
            };
            choice.candidates[k] = (i, solved.map(|s| s.cost));
            choice.interior_point |=
                solved.is_some_and(|s| s.method == super::qp::SolveMethod::InteriorPoint);
            let Some(sol) = solved else { continue };
            if last == Some(i) {
                kept = Some((sol, bounds, rise));
            }
            if best
                .as_ref()
                .is_none_or(|(b, _, _)| sol.cost < b.cost - TIE)
            {
                best = Some((sol, bounds, rise));
                choice.chosen = Some(i);
            }
        }
        if let (Some(k), Some(b)) = (&kept, &best)
            && k.0.cost <= b.0.cost + f.switch_cost + TIE
        {
            choice.chosen = last;
            best = kept;
        }
        choice.rise = best.as_ref().map_or(0.0, |b| b.2);
        self.choice = choice;
        best.ok_or(StepperError::NoFoothold {
            tried: choice.count,
        })
    }
}
