//! The swing foot's path: from where it lifted to the adapted footstep, arriving at the adapted
//! touchdown time. Horizontal motion on a minimum-jerk profile, vertical lift σ³(1−σ)^b that
//! leaves and lands with zero vertical speed (b = 3 in walking, `swing_descent_running` in
//! running).

use super::targets::FootTarget;
use crate::gait::swing::{lift_shape, min_jerk};
use nalgebra::Vector3;

/// Where a swing began.
#[derive(Debug, Clone, Copy)]
pub(super) struct Swing {
    /// Foot-frame position where the swing began.
    pub start: Vector3<f64>,
    /// Step time at which it began [s].
    pub start_time: f64,
}

impl Swing {
    /// The foot's reference at `step_time` on the way to `goal` (foot frame), landing at
    /// `touchdown_time` after lifting by `height` at the apex. `supported`: whether the leg
    /// carries its own weight (the robot stands on the other foot). `descent`: the lift's b.
    pub fn target(
        &self,
        goal: Vector3<f64>,
        step_time: f64,
        touchdown_time: f64,
        height: f64,
        supported: bool,
        descent: i32,
    ) -> FootTarget {
        let duration = (touchdown_time - self.start_time).max(1e-3);
        let sigma = (step_time - self.start_time) / duration;
        let (s, ds, dds) = min_jerk(sigma);
        let (h, dh, ddh) = lift_shape(sigma, descent);
        let up = Vector3::new(0.0, 0.0, height);
        FootTarget {
            position: self.start + (goal - self.start) * s + up * h,
            velocity: ((goal - self.start) * ds + up * dh) / duration,
            acceleration: if (0.0..1.0).contains(&sigma) {
                ((goal - self.start) * dds + up * ddh) / (duration * duration)
            } else {
                Vector3::zeros()
            },
            supported,
        }
    }
}
