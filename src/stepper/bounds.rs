//! What the QP knows about the take-off state, and the bounds of §IV.
//!
//! Everything here is in the stance frame: origin at the stance foot's CoP, axes rotated by the
//! base yaw, so the stance VRP is r = [0, 0, g/ω²] and u_0 = 0.
//!
//! Prediction of the take-off state (22), (23), written for (30b) as ξ̃_xy = k + Γ·c:
//!
//! ```text
//! stance, t ∈ [0, Ts):  ξ̃ = Γ·e^{−ωt}(ξ_t − r) + r        k = r_xy, c = e^{−ωt}(ξ_t − r)_xy
//!                       ṽ  = ẋ at take-off, from the measured state grown to max{Γ_nom, e^{ωt}}
//! flight, τ = t − Ts:   ṽ  = ẋ_t − τg,  ξ̃ = x_t − ½τ²g + ṽ(1/ω − τ)     k = ξ̃_xy, c = 0
//! ```
//!
//! ṽ is predicted from the measurement at the nominal stance time (now, once that has passed), as
//! the authors do. Predicting it at the last planned Γ instead feeds the plan back into the next
//! tick's QP, and that loop oscillates and diverges (gain ≈ −2.8 per tick when running).
//!
//! Bounds, with e_z = ξ_z − z_vrp and G = Γ·e^{−ωt}:
//!
//! ```text
//! Γ ≥ e^{ωT_min}                                                              (24)
//! Γ ≥ e^{ωt}                                     a stance cannot end in the past
//! Γ ≥ e^{ωt}·√((2·max{z_t, ξ_z} − ξ_z − z_vrp)/e_z)   CoM rising at take-off   (25)
//! Γ ≤ e^{ωT_max}
//! Γ ≤ e^{ωt}/e_z·(z_max − z_vrp + √((z_max − ξ_z)² + 2(z_max − z_t)·e_z))    (28)
//! T_f ∈ [max{τ, t↓(z_max)}, t↓(z_min)]          t↓(z): ballistic descent through z   (29)
//! Δu − T_f·ṽ_xy ∈ [Δu_min, Δu_max]                                            (26), (30c)
//! b ∈ [b_min, b_max]                                                          (30f)
//! ```
//!
//! (25) and (28) hold for the modes whose VRP lies below the CoM (running, sneaking) and need
//! e_z > 0; (29) reads max{t − Ts, …}: the time already spent in flight. The printed (29) writes it
//! with the take-off state x̃_Ts,z = ξ̃_z − ṽ_z/ω.
//!
//! Viability (30f), from the one-step recurrence b_k = Γ·b_{k−1} − (Δu_k − T_f·ṽ_k) with the reach
//! of (26) and Γ ≥ Γ_v = e^{ωT_min}: an offset outside these bounds diverges whatever the steps:
//!
//! ```text
//! b_x ∈ [L_min, L_max]/(Γ_v − 1)
//! β   ∈ [(Γ_v·W_min − W_max), (Γ_v·W_max − W_min)]/(Γ_v² − 1)   β: toward the body's centre
//! ```
//!
//! β is b_y measured from the next foot toward the body's centre, so the bound on b_y is
//! asymmetric and flips with the stance foot (the inner and outer bounds of [24]).

use super::StepperConfig;
use crate::centroidal::{CentroidalState, project_to_takeoff, stance_grow};
use crate::gait::{Mode, NominalStep};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// A closed interval [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// [lo, hi].
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The single value [v, v].
    pub fn pinned(v: f64) -> Self {
        Self { lo: v, hi: v }
    }

    /// True when lo = hi: the variable is fixed.
    pub(crate) fn is_pinned(&self) -> bool {
        self.hi <= self.lo
    }

    /// True when `v` lies in the interval, up to `tol`.
    pub fn contains(&self, v: f64, tol: f64) -> bool {
        v >= self.lo - tol && v <= self.hi + tol
    }

    /// `v` moved into the interval.
    pub fn clamp(&self, v: f64) -> f64 {
        v.max(self.lo).min(self.hi)
    }
}

/// Where the stepper is in the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum PhaseClock {
    /// `t` seconds after touchdown.
    Stance {
        /// Time since touchdown [s].
        t: f64,
    },
    /// `tau` seconds into the ballistic phase, at the end of a stance of growth `gamma` = e^{ωTs}.
    Ballistic {
        /// Time since take-off [s].
        tau: f64,
        /// Γ of the stance that ended.
        gamma: f64,
    },
}

/// The take-off state as the QP sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// k of ξ̃_xy = k + Γ·c [m].
    pub dcm_const: Vector2<f64>,
    /// c of ξ̃_xy = k + Γ·c [m]; zero in flight, where Γ is past.
    pub dcm_per_gamma: Vector2<f64>,
    /// Predicted take-off velocity ṽ [m/s] (22).
    pub takeoff_velocity: Vector3<f64>,
    /// Predicted take-off CoM [m].
    pub takeoff_com: Vector3<f64>,
    /// The flight time at which the ballistic CoM comes down through the touchdown height z0, the
    /// target that steers z (0 when walking) [s].
    pub flight_time_target: f64,
    /// In stance, the measured state, from which the take-off at any Γ follows (34); `None` in
    /// flight.
    pub stance_state: Option<CentroidalState>,
}

/// Which bounds had to give way so that the hard bounds stay feasible.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Relaxations {
    /// The upper Γ bounds (T_max, (28)) fell below the lower ones; Γ sits at its lower bound.
    pub gamma: bool,
    /// The T_f range of (29) was empty; T_f sits at its lower end.
    pub flight_time: bool,
    /// (25) could not be formed: the DCM is at or below the VRP in a running stance, the CoM
    /// cannot rise by take-off.
    pub no_rise: bool,
    /// The leg's reach at the predicted touchdown misses the box of (26); (26) alone holds.
    pub reach: bool,
    /// The swing needs longer than the stance can last; Γ keeps its other upper bounds.
    pub swing_time: bool,
    /// What the swing foot can still reach misses what (26) and (29) allow; the footstep box
    /// sits at the nearest end of theirs.
    pub footstep: bool,
}

/// What the swing foot reaches by touchdown, linear in Γ about the plan's Γ_0 (a longer
/// stance leaves the foot longer to get there), stance frame:
/// lo_i + k_lo,i·(Γ − Γ_0) ≤ u_T,i ≤ hi_i + k_hi,i·(Γ − Γ_0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootstepBox {
    /// The box at Γ_0, x then y [m].
    pub at: [Interval; 2],
    /// dlo/dΓ and dhi/dΓ per axis; zero in flight, where Γ is past [m].
    pub per_gamma: [[f64; 2]; 2],
    /// Γ_0.
    pub gamma: f64,
}

impl FootstepBox {
    /// The box at `gamma`.
    pub fn at_gamma(&self, gamma: f64) -> [Interval; 2] {
        let d = gamma - self.gamma;
        [0, 1].map(|i| {
            Interval::new(
                self.at[i].lo + self.per_gamma[i][0] * d,
                self.at[i].hi + self.per_gamma[i][1] * d,
            )
        })
    }
}

/// Most edges of a foothold polygon the QP takes.
pub const MAX_FOOTHOLD_EDGES: usize = 6;

/// A foothold polygon, shrunk by the foot's inset, as half-planes nₓ·uₓ + n_y·u_y ≤ d on the
/// footstep, stance frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootholdRows {
    /// (nₓ, n_y, d [m]) per edge; the first `count` are in force.
    pub rows: [[f64; 3]; MAX_FOOTHOLD_EDGES],
    /// How many edges.
    pub count: usize,
}

impl FootholdRows {
    /// How far `u` lies outside, the largest n·u − d, ≤ 0 inside [m].
    pub fn excess(&self, u: &Vector2<f64>) -> f64 {
        self.rows[..self.count]
            .iter()
            .map(|[nx, ny, d]| nx * u.x + ny * u.y - d)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The bounds of one QP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepBounds {
    /// Γ = e^{ωTs} (24), (25), (28); pinned in flight.
    pub gamma: Interval,
    /// T_f (29); pinned at 0 when walking.
    pub flight_time: Interval,
    /// Δu_x − T_f·ṽ_x (26) [m].
    pub step_x: Interval,
    /// Δu_y − T_f·ṽ_y (26) [m].
    pub step_y: Interval,
    /// b_x, soft (30f) [m].
    pub dcm_offset_x: Interval,
    /// b_y, soft (30f) [m].
    pub dcm_offset_y: Interval,
    /// The footstep u_T itself, where the robot's swing foot limits it; `None` when nothing
    /// but (26) does.
    pub footstep: Option<FootstepBox>,
    /// The foothold the footstep must lie in, with a terrain map; `None` without one.
    pub foothold: Option<FootholdRows>,
    /// Bounds that had to give way.
    pub relaxed: Relaxations,
}

/// The time at which a ballistic CoM at height `z` rising at `vz` comes down through `level`,
/// or `None` if its apex stays below `level`.
fn descent_through(z: f64, vz: f64, g: f64, level: f64) -> Option<f64> {
    let disc = vz * vz + 2.0 * g * (z - level);
    (disc >= 0.0).then(|| (vz + disc.sqrt()) / g)
}

/// The flight that T_f steers toward: the descent through the touchdown height `level`, or the
/// apex's time where the apex stays below it [s].
pub(super) fn flight_to(z: f64, vz: f64, g: f64, level: f64) -> f64 {
    descent_through(z, vz, g, level).unwrap_or((vz / g).max(0.0))
}

/// Prediction and bounds for one tick, on flat ground. `state` is the measured CoM in the
/// stance frame.
pub fn predict_and_bound(
    nominal: &NominalStep,
    config: &StepperConfig,
    clock: PhaseClock,
    state: &CentroidalState,
) -> (Prediction, StepBounds) {
    predict_and_bound_onto(nominal, config, clock, state, 0.0)
}

/// Prediction and bounds for one tick, for a footstep `rise` Δz above the stance foot's contact point
/// [m]: a flight comes down through each height of (29) and the target z0 Δz higher, where the
/// next foot's ground is. `state` is the measured CoM in the stance frame.
// Over 80 lines by design: the prediction (22)–(23) and the bounds (24)–(30f) in the paper's
// order, each a few lines on the same prediction, read against §IV in one pass.
pub fn predict_and_bound_onto(
    nominal: &NominalStep,
    config: &StepperConfig,
    clock: PhaseClock,
    state: &CentroidalState,
    rise: f64,
) -> (Prediction, StepBounds) {
    let omega = nominal.omega;
    let g = nominal.gravity;
    let vrp = nominal.vrp();
    let mut relaxed = Relaxations::default();
    let flight = nominal.mode.is_ballistic();
    let (prediction, gamma, tau) = match clock {
        PhaseClock::Stance { t } => {
            let decay = (-omega * t).exp();
            let e = state.dcm(omega) - vrp;
            let takeoff = stance_grow(state, &vrp, omega, (nominal.gamma * decay).max(1.0));
            let now = (omega * t).exp();
            let mut lo = (omega * config.min_stance_time).exp().max(now);
            let mut hi = (omega * config.max_stance_time).exp();
            if matches!(nominal.mode, Mode::Running | Mode::Sneaking) {
                let (z, xi_z, z_vrp) = (state.com.z, e.z + vrp.z, vrp.z);
                if e.z > 0.0 {
                    let ratio = (2.0 * z.max(xi_z) - xi_z - z_vrp) / e.z;
                    lo = lo.max(now * ratio.max(1.0).sqrt());
                    let zmax = config.max_com_height;
                    let disc = (zmax - xi_z).powi(2) + 2.0 * (zmax - z) * e.z;
                    if disc >= 0.0 {
                        hi = hi.min(now / e.z * (zmax - z_vrp + disc.sqrt()));
                    }
                } else {
                    relaxed.no_rise = true;
                }
            }
            let gamma = if hi > lo {
                Interval::new(lo, hi)
            } else {
                relaxed.gamma = true;
                Interval::pinned(lo)
            };
            let p = Prediction {
                dcm_const: vrp.xy(),
                dcm_per_gamma: decay * e.xy(),
                takeoff_velocity: takeoff.com_vel,
                takeoff_com: takeoff.com,
                flight_time_target: 0.0,
                stance_state: Some(*state),
            };
            (p, gamma, 0.0)
        }
        PhaseClock::Ballistic { tau, gamma } => {
            let takeoff = project_to_takeoff(state, g, tau);
            let p = Prediction {
                dcm_const: takeoff.dcm(omega).xy(),
                dcm_per_gamma: Vector2::zeros(),
                takeoff_velocity: takeoff.com_vel,
                takeoff_com: takeoff.com,
                flight_time_target: 0.0,
                stance_state: None,
            };
            (p, Interval::pinned(gamma), tau)
        }
    };
    let mut prediction = prediction;
    let flight_time = if flight {
        let (z, vz) = (prediction.takeoff_com.z, prediction.takeoff_velocity.z);
        let apex = (vz / g).max(0.0);
        let lo = descent_through(z, vz, g, config.max_com_height + rise)
            .unwrap_or(0.0)
            .max(tau);
        let hi = descent_through(z, vz, g, config.min_com_height + rise).unwrap_or(apex);
        let target = flight_to(z, vz, g, nominal.com_height + rise);
        if hi > lo {
            prediction.flight_time_target = target.clamp(lo, hi);
            Interval::new(lo, hi)
        } else {
            relaxed.flight_time = true;
            prediction.flight_time_target = lo;
            Interval::pinned(lo)
        }
    } else {
        Interval::pinned(0.0)
    };

    let next = nominal.stance_foot.other();
    let [l_min, l_max] = config.step_length;
    let [w_min, w_max] = config.step_width;
    let side = next.lateral_sign();
    let step_y = if side > 0.0 {
        Interval::new(w_min, w_max)
    } else {
        Interval::new(-w_max, -w_min)
    };
    let gv = (omega * config.min_stance_time).exp();
    let beta = Interval::new(
        (gv * w_min - w_max) / (gv * gv - 1.0),
        (gv * w_max - w_min) / (gv * gv - 1.0),
    );
    // b_y = −side·β: for a next foot on the left, toward the centre is −y.
    let dcm_offset_y = if side > 0.0 {
        Interval::new(-beta.hi, -beta.lo)
    } else {
        beta
    };
    let bounds = StepBounds {
        gamma,
        flight_time,
        step_x: Interval::new(l_min, l_max),
        step_y,
        dcm_offset_x: Interval::new(l_min / (gv - 1.0), l_max / (gv - 1.0)),
        dcm_offset_y,
        footstep: None,
        foothold: None,
        relaxed,
    };
    (prediction, bounds)
}
