//! How gaitlab draws things, in one place for the viewer and the recorder: the colour of every
//! marker and the length of force arrows.

/// Marker colours, linear RGBA in [0, 1] (the viewer shades in linear space; the recorder
/// converts with [`srgb8`]).
pub mod colors {
    /// Centre of mass: amber.
    pub(crate) const COM: [f32; 4] = [1.0, 0.78, 0.05, 1.0];
    /// Divergent component of motion: blue.
    pub const DCM: [f32; 4] = [0.05, 0.45, 1.0, 1.0];
    /// Virtual repellent point: red.
    pub const VRP: [f32; 4] = [1.0, 0.1, 0.1, 1.0];
    /// Footsteps taken: grey.
    pub(crate) const PAST_STEP: [f32; 4] = [0.35, 0.35, 0.38, 1.0];
    /// The adapted next footstep: green.
    pub(crate) const PLANNED_STEP: [f32; 4] = [0.1, 0.85, 0.25, 1.0];
    /// A foothold the stepper tried and found feasible: pale yellow.
    pub(crate) const FOOTHOLD_TRIED: [f32; 4] = [0.95, 0.85, 0.35, 1.0];
    /// A foothold the stepper tried where (30) was infeasible: grey.
    pub(crate) const FOOTHOLD_INFEASIBLE: [f32; 4] = [0.45, 0.45, 0.45, 1.0];
    /// Ground and stance forces: orange.
    pub(crate) const FORCE: [f32; 4] = [1.0, 0.45, 0.05, 1.0];
    /// Pushes: magenta.
    pub(crate) const PUSH: [f32; 4] = [0.9, 0.1, 0.9, 1.0];
    /// Thrown balls.
    pub(crate) const BALL: [f32; 4] = [0.85, 0.85, 0.9, 1.0];
}

/// Length of a force arrow per newton [m/N]: Bolt's weight, 12.3 N, is 12 cm.
pub(crate) const FORCE_SCALE: f64 = 0.01;

/// A linear RGBA colour as 8-bit sRGB, as rerun takes it.
pub(crate) fn srgb8(c: [f32; 4]) -> [u8; 4] {
    let encode = |v: f32| {
        let v = v.clamp(0.0, 1.0);
        let s = if v <= 0.003_130_8 {
            12.92 * v
        } else {
            1.055 * v.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    [
        encode(c[0]),
        encode(c[1]),
        encode(c[2]),
        (c[3].clamp(0.0, 1.0) * 255.0).round() as u8,
    ]
}
