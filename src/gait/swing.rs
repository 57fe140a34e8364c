//! The swing foot's path in time, shared by the controller that tracks it and the capability
//! model that judges whether the leg can: horizontal motion on a minimum-jerk profile, vertical
//! lift 64σ³(1−σ)³ that leaves and lands with zero vertical speed, both of σ ∈ [0, 1], the
//! fraction of the swing done.

/// The minimum-jerk profile 10σ³ − 15σ⁴ + 6σ⁵ and its first two derivatives in σ.
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) * (1.0 - s),
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )
}

/// The lift 64σ³(1−σ)³ and its first two derivatives in σ.
pub fn lift(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let u = s * (1.0 - s);
    let w = 1.0 - 2.0 * s;
    (64.0 * u * u * u, 192.0 * u * u * w, 384.0 * u * (w * w - u))
}
