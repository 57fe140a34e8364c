//! The swing foot's path: from where it lifted to the adapted footstep, arriving at the adapted
//! touchdown time. Horizontal motion on a minimum-jerk profile, vertical lift σ³(1−σ)^b that
//! leaves and lands with zero vertical speed (b = 3 in walking, `swing_descent_running` in
//! running).
//!
//! On a terrain map the foot changes height between footholds, and it must clear the edge
//! between them: stepping up it climbs to the new height in the first half of the swing,
//! stepping down it keeps its height through the first half and descends in the second, both
//! on a minimum-jerk profile under the lift. The apex is then the lift's height above the
//! higher foothold, and the foot crosses an edge between the two already at (up) or still at
//! (down) the higher one's height plus most of the lift.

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
    /// `footholds`: the ground is a map of footholds, so a change of height clears an edge.
    // The path's inputs, each a distinct quantity of this step.
    #[allow(clippy::too_many_arguments)]
    pub fn target(
        &self,
        goal: Vector3<f64>,
        step_time: f64,
        touchdown_time: f64,
        height: f64,
        supported: bool,
        descent: i32,
        footholds: bool,
    ) -> FootTarget {
        let duration = (touchdown_time - self.start_time).max(1e-3);
        let sigma = (step_time - self.start_time) / duration;
        let (s, ds, dds) = min_jerk(sigma);
        let (h, dh, ddh) = lift_shape(sigma, descent);
        let delta = goal - self.start;
        // The vertical blend: at σ's pace on open ground; on a map, in the half of the swing
        // that keeps the foot at the higher foothold's height over the edge.
        let (sv, dsv, ddsv) = match footholds {
            true if delta.z > 0.0 => {
                let (a, b, c) = min_jerk(2.0 * sigma);
                (a, 2.0 * b, 4.0 * c)
            }
            true if delta.z < 0.0 => {
                let (a, b, c) = min_jerk(2.0 * sigma - 1.0);
                (a, 2.0 * b, 4.0 * c)
            }
            _ => (s, ds, dds),
        };
        let blend = |a: f64, v: f64| Vector3::new(delta.x * a, delta.y * a, delta.z * v);
        let up = Vector3::new(0.0, 0.0, height);
        FootTarget {
            position: self.start + blend(s, sv) + up * h,
            velocity: (blend(ds, dsv) + up * dh) / duration,
            acceleration: if (0.0..1.0).contains(&sigma) {
                (blend(dds, ddsv) + up * ddh) / (duration * duration)
            } else {
                Vector3::zeros()
            },
            supported,
        }
    }
}
