//! The robot's own bounds on (30), formed every tick from the state and [`StepLimits`]: the
//! point-mass model of §IV knows none of them.
//!
//! In the stance frame, with s = Δu − T_f·ṽ (the variable of (26)), the CoM at touchdown at
//! x̃_xy + T_f·ṽ_xy (x̃ the predicted take-off CoM), p_hip = the hip's offset from the CoM:
//!
//! ```text
//! reach         |s_i − x̃_i − p_hip,i| ≤ ρ_i,   ρ² = R² − (z_td + p_hip,z − r)²  (the leg's circle at
//!               the touchdown height; ρ_i its chord at the plan's offset along the other axis);
//!               outward it replaces (26)'s widest step, a number the leg need not share
//! swing time    Γ ≥ e^{ω(t + T_sw − T_f)}      T_sw: the swing foot's shortest time to the plan's
//!               footstep, from where it is and how fast it moves                 (in stance)
//! landing       Γ ≥ min{e^{ω(t + T)}, Γ_0}     T = max{T_x, T_y, T_z}: the swing foot's shortest
//!               time to the plan's footstep and down to its ground, at rest  (walking stance)
//! take-off      ln(G)/ω + T_f(G) ≥ T           G = Γ·e^{−ωt}, T_f(G) the descent to z0 of the
//!               take-off at G                                          (running stance)
//! flight step   u_T,i ∈ p_i + v_i·T_r/2 ± (A_i·T_r²/4 − v_i²/(4A_i)),  T_r = T_f − τ   (in flight)
//! ```
//!
//! The T_f terms of the reach cancel: the foot and the hip both move with the flight. z_td is
//! the CoM's height above the landing foot: the predicted take-off height less the footstep's
//! rise Δz when walking, and the gait's touchdown height z0 in the ballistic modes (T_f steers
//! the CoM there, Δz higher). T_sw and T_r take the last tick's plan: the
//! footstep and the flight time are this tick's unknowns. A bound that cannot hold together
//! with the paper's gives way to them and says so in [`super::Relaxations`].

use super::bounds::{FootstepBox, Interval, PhaseClock, Prediction, StepBounds, flight_to};
use crate::centroidal::stance_grow;
use crate::gait::{Mode, NominalStep};
use crate::robot::StepLimits;
use nalgebra::Vector2;

/// The swing foot's contact point and its velocity, stance frame [m], [m/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SwingFoot {
    /// Position of the contact point relative to the stance CoP [m].
    pub position: Vector2<f64>,
    /// Horizontal velocity [m/s].
    pub velocity: Vector2<f64>,
    /// Height of the contact point above the footstep's ground [m].
    pub height: f64,
    /// Vertical velocity [m/s].
    pub climb: f64,
}

/// The plan of the last tick, stance frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LastPlan {
    /// Footstep relative to the stance CoP [m].
    pub step: Vector2<f64>,
    /// Γ.
    pub gamma: f64,
    /// Stance time Ts [s].
    pub stance_time: f64,
    /// Flight time T_f [s].
    pub ballistic_time: f64,
}

/// Narrows `bounds` to what the robot can do this tick, for a footstep `rise` Δz above the
/// stance foot's contact point [m].
// The bounds' inputs, each a distinct quantity of this tick.
#[allow(clippy::too_many_arguments)]
pub(crate) fn bound_robot(
    limits: &StepLimits,
    nominal: &NominalStep,
    clock: PhaseClock,
    prediction: &Prediction,
    swing: Option<&SwingFoot>,
    last: &LastPlan,
    rise: f64,
    bounds: &mut StepBounds,
) {
    let on = limits.bounds;
    if on.reach {
        bound_reach(limits, nominal, prediction, last, rise, bounds);
    }
    let Some(swing) = swing else { return };
    let omega = nominal.omega;
    if let PhaseClock::Stance { t } = clock {
        let landing = on.landing && !nominal.mode.is_ballistic();
        let takeoff = on.takeoff && nominal.mode == Mode::Running;
        if landing || takeoff {
            let need = swing_need(limits, swing, last);
            if landing {
                raise_gamma((omega * (t + need)).exp().min(last.gamma), bounds);
            } else {
                bound_takeoff(nominal, t, need, prediction, rise, bounds);
            }
        }
    }
    if let PhaseClock::Ballistic { tau, .. } = clock
        && on.flight_landing
        && nominal.mode.has_flight()
    {
        // Capped at the plan's flight, as walking's floor is at its Γ: the landing foot follows
        // a path timed to the plan, so a floor past the plan would delay what it waits on.
        let need = tau + limits.landing_time(swing.height, swing.climb);
        raise_flight_time(need.min(last.ballistic_time), bounds);
    }
    let (remaining, per_gamma_time) = match clock {
        // T_r = Ts − t + T_f, and dT_r/dΓ = 1/(ωΓ_0) at the plan's Γ_0.
        PhaseClock::Stance { t } if on.swing_time => (
            last.stance_time - t + last.ballistic_time,
            1.0 / (omega * last.gamma),
        ),
        PhaseClock::Ballistic { tau, .. } if on.flight_step => {
            // The landing leg comes down with the CoM: the flight may end sooner than the
            // descent to z0, but not hover past it to move the DCM over a footstep that the
            // foot cannot move to.
            let tf = &mut bounds.flight_time;
            if !tf.is_pinned() {
                tf.hi = tf.hi.min(prediction.flight_time_target.max(tf.lo));
            }
            (prediction.flight_time_target.max(tf.lo) - tau, 0.0)
        }
        _ => return,
    };
    let remaining = remaining.max(0.0);
    let v = prediction.takeoff_velocity.xy();
    let tf = bounds.flight_time;
    let reach = [bounds.step_x, bounds.step_y];
    let mut footstep = FootstepBox {
        at: [Interval::pinned(0.0); 2],
        per_gamma: [[0.0; 2]; 2],
        gamma: last.gamma,
    };
    for i in 0..2 {
        let (p, u, a) = (
            swing.position[i],
            swing.velocity[i],
            limits.swing_acceleration[i],
        );
        let [lo, hi] = limits
            .swing_reach(i, p, u, remaining)
            .unwrap_or([p + u * remaining / 2.0; 2]);
        let widen = (0.5 * (MIN_WIDTH - (hi - lo))).max(0.0);
        let (lo, hi) = (lo - widen, hi + widen);
        // What (26) and (29) allow of u_T = s + T_f·ṽ along this axis.
        let (ta, tb) = (tf.lo * v[i], tf.hi * v[i]);
        let allowed = Interval::new(reach[i].lo + ta.min(tb), reach[i].hi + ta.max(tb));
        let (lo, hi) = (lo.max(allowed.lo), hi.min(allowed.hi));
        footstep.at[i] = if hi - lo >= MIN_WIDTH {
            Interval::new(lo, hi)
        } else {
            bounds.relaxed.footstep = true;
            let at = allowed
                .clamp(0.5 * (lo + hi))
                .min(allowed.hi - 0.5 * MIN_WIDTH)
                .max(allowed.lo + 0.5 * MIN_WIDTH);
            Interval::new(at - 0.5 * MIN_WIDTH, at + 0.5 * MIN_WIDTH)
        };
        // The tangents of the reach set's ends in T_r, d/dT (p + uT/2 ± (aT²/4 − u²/4a)):
        // below the convex upper end and above the concave lower one, so never looser.
        footstep.per_gamma[i] = [
            (u / 2.0 - a * remaining / 2.0) * per_gamma_time,
            (u / 2.0 + a * remaining / 2.0) * per_gamma_time,
        ];
    }
    bounds.footstep = Some(footstep);
}

/// T = max{T_x, T_y, T_z}: the swing foot's shortest time to come down (T_z) and, with
/// `landing_reach`, to reach the last plan's footstep along each axis, at rest [s].
fn swing_need(limits: &StepLimits, swing: &SwingFoot, last: &LastPlan) -> f64 {
    let mut need = limits.landing_time(swing.height, swing.climb);
    if limits.bounds.landing_reach {
        for i in 0..2 {
            let offset = swing.position[i] - last.step[i];
            need = need.max(limits.arrival_time(i, offset, swing.velocity[i]));
        }
    }
    need
}

/// Γ ≥ `lo`, or Γ pinned at its upper end where `lo` lies past it.
fn raise_gamma(lo: f64, bounds: &mut StepBounds) {
    if raise(&mut bounds.gamma, lo) {
        bounds.relaxed.swing_time = true;
    }
}

/// T_f ≥ `lo`: the flight ends no sooner than the landing foot can be on the ground, or, where
/// that lies past the CoM's descent to its lowest height, at that descent.
fn raise_flight_time(lo: f64, bounds: &mut StepBounds) {
    if raise(&mut bounds.flight_time, lo) {
        bounds.relaxed.flight_time = true;
    }
}

/// Raises `interval`'s lower end to `lo`, or pins it at its upper end where `lo` lies past it
/// (then returns true); a pinned interval stays as it is.
fn raise(interval: &mut Interval, lo: f64) -> bool {
    if lo <= interval.lo || interval.is_pinned() {
        false
    } else if lo < interval.hi {
        interval.lo = lo;
        false
    } else {
        *interval = Interval::pinned(interval.hi);
        true
    }
}

/// Running: the take-off at Γ must carry a flight that, with the rest of the stance, leaves
/// the swing foot its time T: ln(G)/ω + T_f(G) ≥ T, G = Γ·e^{−ωt}, T_f the ballistic descent
/// to z0 (Δz higher) from the take-off (34) at G, or its apex where that lies below z0 (the
/// flight-step bound's no-hover cap). The left side grows with G while the CoM rises at
/// take-off, so the least G is found by bisection. Unlike walking's, this floor may lengthen
/// the plan: the QP cuts a pushed running stance at its first ticks, while the swing foot is
/// still rising and its floor lies well ahead, so a floor capped at the plan would never bind.
fn bound_takeoff(
    nominal: &NominalStep,
    t: f64,
    need: f64,
    prediction: &Prediction,
    rise: f64,
    bounds: &mut StepBounds,
) {
    let Some(state) = prediction.stance_state else {
        return;
    };
    let (omega, g, vrp) = (nominal.omega, nominal.gravity, nominal.vrp());
    if state.dcm(omega).z <= vrp.z || bounds.gamma.is_pinned() {
        return;
    }
    let level = nominal.com_height + rise;
    let slack = |growth: f64| {
        let takeoff = stance_grow(&state, &vrp, omega, growth);
        let flight = flight_to(takeoff.com.z, takeoff.com_vel.z, g, level);
        growth.ln() / omega + flight - need
    };
    let now = (-omega * t).exp();
    let (mut lo, mut hi) = (bounds.gamma.lo * now, bounds.gamma.hi * now);
    if slack(lo) >= 0.0 {
        return;
    }
    if slack(hi) < 0.0 {
        raise_gamma(bounds.gamma.hi, bounds);
        return;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if slack(mid) >= 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    raise_gamma(hi / now, bounds);
}

/// The narrowest footstep box: two rows a point apart would both be active and make the active
/// set's system singular [m].
const MIN_WIDTH: f64 = 1e-3;

/// The reach at the predicted touchdown height, intersected with (26).
fn bound_reach(
    limits: &StepLimits,
    nominal: &NominalStep,
    prediction: &Prediction,
    last: &LastPlan,
    rise: f64,
    bounds: &mut StepBounds,
) {
    let hip = limits.hip(nominal.stance_foot.other());
    // The CoM above the landing foot: z0 after a flight, the take-off height less the rise when
    // walking.
    let z_td = if nominal.mode.is_ballistic() {
        nominal.com_height
    } else {
        prediction.takeoff_com.z - rise
    };
    let drop = z_td + hip.z - limits.foot_radius;
    let rho2 = limits.reach * limits.reach - drop * drop;
    if rho2 <= 0.0 {
        bounds.relaxed.reach = true;
        return;
    }
    let centre = prediction.takeoff_com.xy() + hip.xy();
    let offset = last.step - last.ballistic_time * prediction.takeoff_velocity.xy() - centre;
    let mut narrowed = [bounds.step_x, bounds.step_y];
    // The side away from the stance foot, where the leg's reach replaces (26)'s outer width.
    let outward = nominal.stance_foot.other().lateral_sign();
    for (i, n) in narrowed.iter_mut().enumerate() {
        // The chord at the plan's offset along the other axis, at least the inscribed square's.
        let across = offset[1 - i].powi(2).min(rho2 / 2.0);
        let half = (rho2 - across).sqrt();
        let (mut lo, mut hi) = (n.lo.max(centre[i] - half), n.hi.min(centre[i] + half));
        if i == 1 && limits.bounds.reach_width {
            if outward > 0.0 {
                hi = centre[i] + half;
            } else {
                lo = centre[i] - half;
            }
        }
        if hi - lo < MIN_WIDTH {
            bounds.relaxed.reach = true;
            return;
        }
        *n = Interval::new(lo, hi);
    }
    [bounds.step_x, bounds.step_y] = narrowed;
}
