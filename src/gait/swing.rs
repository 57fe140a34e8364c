//! The swing foot's path in time, shared by the controller that tracks it and the capability
//! model that judges whether the leg can: horizontal motion on a minimum-jerk profile, vertical
//! lift σ³(1−σ)^b that leaves and lands with zero vertical speed (b = 3, 64σ³(1−σ)³, in the
//! walking modes), both of σ ∈ [0, 1], the fraction of the swing done.

/// The minimum-jerk profile 10σ³ − 15σ⁴ + 6σ⁵ and its first two derivatives in σ.
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) * (1.0 - s),
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )
}

/// The lift σ³(1−σ)^b / max and its first two derivatives in σ: 0 at lift-off and touchdown
/// with zero vertical speed, 1 at its apex σ* = 3/(3+b).
pub fn lift_shape(s: f64, b: i32) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let (a, bf) = (3.0, b as f64);
    let apex = a / (a + bf);
    let peak = apex.powi(3) * (1.0 - apex).powi(b);
    let r = 1.0 - s;
    // f = σ^a r^b, f' = σ^(a−1) r^(b−1) (a − (a+b)σ), f'' by the product rule.
    let g = a - (a + bf) * s;
    let f = s.powi(3) * r.powi(b);
    let df = s.powi(2) * r.powi(b - 1) * g;
    let ddf = (2.0 * s * r.powi(b - 1) - (bf - 1.0) * s.powi(2) * r.powi(b - 2)) * g
        - (a + bf) * s.powi(2) * r.powi(b - 1);
    (f / peak, df / peak, ddf / peak)
}

/// The exponent of the lift's descent in the walking modes: 64σ³(1−σ)³.
pub const LIFT_DESCENT: i32 = 3;

/// The lift's exponent b for a step: [`LIFT_DESCENT`] in the walking modes, `running` (the
/// controller's `swing_descent_running`) in a mode with flight.
pub fn descent(has_flight: bool, running: i32) -> i32 {
    if has_flight { running } else { LIFT_DESCENT }
}
