//! What the step QP (30) takes from the robot every tick: a few numbers, computed once per
//! robot and torque limit, from which the stepper forms bounds that depend on the state.
//!
//! ```text
//! reach      ‖u_T + r·e_z − p_hip(touchdown)‖ ≤ R       R: the leg's longest hip-to-foot distance
//! swing      the foot as a double integrator, |p̈_i| ≤ A_i per horizontal axis, from (p, v) now
//!            to rest at u_T in T_r:   |u_T,i − p_i − v_i·T_r/2| ≤ A_i·T_r²/4 − v_i²/(4A_i)
//! landing    the same vertically, |z̈| ≤ A_z: from height h rising at ż to rest on the ground in
//!            T_z = (ż + 2√(A_z·h + ż²/2))/A_z   (h above the switching curve −ż|ż|/(2A_z));
//!            a walking stance (Γ) and a running flight (T_f) last until then
//! ```
//!
//! A_i is the acceleration the swing leg's joints give the foot along axis i at the torque limit
//! less its margin, after holding the leg's own weight: A_i = min_j ((1 − margin)·τ_max,j −
//! |g_j|)/|(M_leg J⁻¹ e_i)_j|, at
//! mid-swing (the foot lifted by the swing height from standing, the base at rest). The
//! bang-bang profile bounds every path: no swing reaches beyond it.

use super::super::{BASE_DOFS, Dynamics, Kinematics};
use super::{Capability, side};
use crate::gait::Foot;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which of the robot's bounds the stepper's QP takes every tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnlineBounds {
    /// The footstep within the leg's reach from the hip at the predicted touchdown
    /// (default: true).
    pub reach: bool,
    /// With `reach`, the leg's reach, not (26)'s widest step, bounds a step away from the
    /// stance foot (default: true; the template keeps (26)).
    pub reach_width: bool,
    /// In stance, the footstep within what the swing foot reaches by touchdown, which a longer
    /// stance extends (default: false: the walking stance then waits for a foot that chases a
    /// diverging DCM, and falls; docs/measurements.md).
    pub swing_time: bool,
    /// In flight, the footstep within what the swing foot can still reach before touchdown
    /// (default: true).
    pub flight_step: bool,
    /// In a running flight, the flight long enough for the landing foot to come down from
    /// where it is (default: true).
    pub flight_landing: bool,
    /// In a walking stance, the stance long enough for the swing foot to come down from where
    /// it is (default: true).
    pub landing: bool,
    /// With `landing`, the stance also long enough for the swing foot to reach the plan's
    /// footstep (default: true).
    pub landing_reach: bool,
    /// In a running stance, the stance long enough for its take-off to carry a flight that
    /// leaves the swing foot that time too (default: false: with `reach_width` it no longer
    /// widens run-in-place's envelope; docs/measurements.md).
    pub takeoff: bool,
}

impl Default for OnlineBounds {
    fn default() -> Self {
        Self {
            reach: true,
            reach_width: true,
            swing_time: false,
            flight_step: true,
            flight_landing: true,
            landing: true,
            landing_reach: true,
            takeoff: false,
        }
    }
}

/// The robot's numbers behind the stepper's online bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// The longest hip-to-foot distance of the shorter leg, R [m].
    pub reach: f64,
    /// Each leg's hip-flexion joint relative to the CoM, standing, heading axes, left then
    /// right [m].
    pub hip: [Vector3<f64>; 2],
    /// The foot sphere's radius r [m].
    pub foot_radius: f64,
    /// A_x, A_y, A_z: the swing foot's acceleration at the torque limit along each axis
    /// [m/s²].
    pub swing_acceleration: [f64; 3],
    /// Which bounds are on.
    pub bounds: OnlineBounds,
    /// The shank above the foot with the foot 8 cm behind, under and 8 cm ahead of where it
    /// stands (the base as standing): what an edge behind the foot must clear, from touchdown
    /// to take-off.
    pub shin: [Option<Shin>; 3],
}

/// The shank's collision cylinder in the leg's sagittal plane, standing: relative to the foot's
/// contact point, heading axes (x forward, z up) [m].
///
/// An edge `rise` Δ above the contact point, at a horizontal distance d on the side the shank
/// leans to, clears the cylinder (radius r, lower end B, unit axis u) when it lies at least r
/// below its axis; the axis is z(x) = B_z + (x − B_x)·u_z/u_x there, and a vertical gap δ is a
/// distance δ·|u_x| from it:
///
/// ```text
/// d ≥ (Δ + r/|u_x| − B_z + B_x·u_z/u_x)·|u_x|/u_z
/// ```
///
/// That is exact where the edge meets the cylinder's side, and enough where it lies below the
/// cylinder's lower end (there the foot sphere's own inset governs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shin {
    /// The axis's lower end B, (x, z) [m].
    pub bottom: [f64; 2],
    /// The unit axis u from the lower end up, (x, z).
    pub axis: [f64; 2],
    /// The cylinder's radius r [m].
    pub radius: f64,
}

impl Shin {
    /// Which way the shank leans from the foot along the heading: −1 back, +1 forward.
    pub fn lean(&self) -> f64 {
        self.axis[0].signum()
    }

    /// How far from the contact point an edge `rise` above it must be, on the side the shank
    /// leans to, for the shank to clear it [m]; 0 for an edge no higher than the foot.
    pub fn clearance(&self, rise: f64) -> f64 {
        let ([bx, bz], [ux, uz], r) = (self.bottom, self.axis, self.radius);
        if rise <= 0.0 || uz <= 1e-6 || ux.abs() <= 1e-6 {
            return 0.0;
        }
        ((rise + r / ux.abs() - bz + bx * uz / ux) * ux.abs() / uz).max(0.0)
    }
}

impl StepLimits {
    /// How far from the contact point an edge `rise` above it must be, on the side the shank
    /// leans to, for the shank to clear it in every posture of [`Self::shin`] [m].
    pub fn shin_clearance(&self, rise: f64) -> f64 {
        self.shin
            .iter()
            .flatten()
            .map(|s| s.clearance(rise))
            .fold(0.0, f64::max)
    }

    /// Which way the shank leans from the foot along the heading, −1 back or +1 forward;
    /// `None` without a shank.
    pub fn shin_lean(&self) -> Option<f64> {
        self.shin.iter().flatten().next().map(Shin::lean)
    }

    /// The hip of `foot` relative to the CoM [m].
    pub fn hip(&self, foot: Foot) -> Vector3<f64> {
        self.hip[side(foot)]
    }

    /// The range of u_T along axis `i` (0 = x, 1 = y) that a foot at `p` moving at `v` can
    /// reach and stop at in `t` seconds, or `None` when no stop is possible in time (|v| > A·t)
    /// [m].
    pub fn swing_reach(&self, i: usize, p: f64, v: f64, t: f64) -> Option<[f64; 2]> {
        let a = self.swing_acceleration[i];
        let t = t.max(0.0);
        let half = a * t * t / 4.0 - v * v / (4.0 * a.max(1e-9));
        let centre = p + v * t / 2.0;
        (half >= 0.0).then_some([centre - half, centre + half])
    }

    /// The shortest time in which a swing foot `height` above its landing ground, rising at
    /// `climb`, can be on that ground, |z̈| ≤ A_z [s]: at rest when it can stop in time
    /// ([`Self::arrival_time`]), else braking all the way, at T = (−ż − √(ż² − 2A·h))/A; at or
    /// below the ground, 0.
    pub fn landing_time(&self, height: f64, climb: f64) -> f64 {
        let a = self.swing_acceleration[2].max(1e-9);
        let (h, w) = (height, climb);
        if h <= 0.0 {
            0.0
        } else if w >= 0.0 || h >= w * w / (2.0 * a) {
            self.arrival_time(2, h, w)
        } else {
            (-w - (w * w - 2.0 * a * h).sqrt()) / a
        }
    }

    /// The shortest time in which the swing foot, `offset` from a target along axis `i`
    /// (0 = x, 1 = y, 2 = z) and moving at `v`, can be at rest there, |p̈_i| ≤ A_i: the
    /// bang-bang double integrator's time to the origin [s]. On the far side of the switching
    /// curve e = −v|v|/(2A) it first accelerates toward the target, T = (v + 2√(A·e + v²/2))/A;
    /// on the near side it brakes first, T = (−v + 2√(v²/2 − A·e))/A.
    pub fn arrival_time(&self, i: usize, offset: f64, v: f64) -> f64 {
        let a = self.swing_acceleration[i].max(1e-9);
        let e = offset;
        if e + v * v.abs() / (2.0 * a) >= 0.0 {
            (v + 2.0 * (a * e + 0.5 * v * v).max(0.0).sqrt()) / a
        } else {
            (-v + 2.0 * (0.5 * v * v - a * e).max(0.0).sqrt()) / a
        }
    }
}

impl Capability {
    /// The numbers behind the stepper's online bounds.
    pub fn step_limits(&self) -> StepLimits {
        self.step_limits
    }

    /// Computes [`StepLimits`] for the robot and limits of `self`.
    pub(super) fn compute_step_limits(&self) -> StepLimits {
        let model = &self.model;
        let mut kin = Kinematics::new(model);
        kin.update(model, &self.standing);
        let com = kin.com(model);
        let rotation = self.standing.world_T_base.rotation.inverse();
        let hip = [Foot::Left, Foot::Right].map(|foot| {
            let hfe = model.dof_joint(self.layout.leg(foot).dofs[1]).child;
            rotation * (kin.pose(hfe).translation.vector - com)
        });
        let reach = self.reach[0][1].min(self.reach[1][1]);
        StepLimits {
            reach,
            hip,
            foot_radius: self.layout.foot_radius,
            swing_acceleration: self.swing_acceleration(Foot::Left),
            bounds: self.config.bounds,
            shin: [-0.08, 0.0, 0.08].map(|dx| self.shin(Foot::Left, dx)),
        }
    }

    /// The [`Shin`] of `foot`'s leg with its foot `dx` ahead of where it stands, the base as
    /// standing: the cylinder of the link that carries the foot; `None` when that link has none.
    fn shin(&self, foot: Foot, dx: f64) -> Option<Shin> {
        let model = &self.model;
        let foot_link = self.layout.leg(foot).foot_link;
        let mut kin = Kinematics::new(model);
        let mut state = self.standing.clone();
        kin.update(model, &state);
        let heading = self.standing.world_T_base.rotation;
        let moved = kin.pose(foot_link).translation.vector + heading * Vector3::new(dx, 0.0, 0.0);
        self.layout
            .place_feet(model, &mut kin, &mut state, &[(foot, moved)], 30);
        kin.update(model, &state);
        let ankle = model.links()[foot_link].parent_joint?;
        let shank = model.joints()[ankle].parent;
        let rotation = self.standing.world_T_base.rotation.inverse();
        let contact = kin.pose(foot_link).translation.vector
            - Vector3::new(0.0, 0.0, self.layout.foot_radius);
        model.links()[shank].collisions.iter().find_map(|c| {
            let (radius, half) = match c.shape {
                super::super::Shape::Cylinder { radius, length } => (radius, length / 2.0),
                super::super::Shape::Capsule { radius, length } => (radius, length / 2.0),
                _ => return None,
            };
            let pose = kin.pose(shank) * c.origin;
            let ends = [half, -half].map(|z| {
                let p = pose * nalgebra::Point3::new(0.0, 0.0, z);
                rotation * (p.coords - contact)
            });
            let (lo, hi) = if ends[0].z < ends[1].z {
                (ends[0], ends[1])
            } else {
                (ends[1], ends[0])
            };
            let d = nalgebra::Vector2::new(hi.x - lo.x, hi.z - lo.z);
            let u = d.try_normalize(1e-9)?;
            Some(Shin {
                bottom: [lo.x, lo.z],
                axis: [u.x, u.y],
                radius,
            })
        })
    }

    /// A_x, A_y, A_z of [`StepLimits`] for the leg of `foot` at mid-swing; 0 along an axis
    /// the leg cannot move its foot in (a singular leg).
    fn swing_acceleration(&self, foot: Foot) -> [f64; 3] {
        let model = &self.model;
        let leg = self.layout.leg(foot);
        let mut kin = Kinematics::new(model);
        let mut state = self.standing.clone();
        state.qd.iter_mut().for_each(|v| *v = 0.0);
        state.base_linear_velocity = Vector3::zeros();
        state.base_angular_velocity = Vector3::zeros();
        kin.update(model, &state);
        let lifted = kin.pose(leg.foot_link).translation.vector
            + Vector3::new(0.0, 0.0, self.motion.swing_height);
        self.layout
            .place_feet(model, &mut kin, &mut state, &[(foot, lifted)], 30);
        kin.update(model, &state);
        let mut dynamics = Dynamics::new(model, self.armature, 9.81);
        dynamics.update(model, &kin, &state);
        let n = model.dof_count();
        let mut gravity = vec![0.0; BASE_DOFS + n];
        dynamics.inverse_dynamics(model, &kin, &state, &vec![0.0; BASE_DOFS + n], &mut gravity);
        let mut cols = vec![Vector3::zeros(); n];
        let p = kin.pose(leg.foot_link).translation.vector;
        kin.point_jacobian(model, leg.foot_link, &p, &mut cols);
        let d = &leg.dofs;
        let j = Matrix3::from_columns(&[cols[d[0]], cols[d[1]], cols[d[2]]]);
        let m = dynamics.mass_matrix();
        let m_leg = Matrix3::from_fn(|r, c| m[(BASE_DOFS + d[r], BASE_DOFS + d[c])]);
        let Some(j_inv) = j.try_inverse() else {
            return [0.0; 3];
        };
        [Vector3::x(), Vector3::y(), Vector3::z()].map(|axis| {
            let per_unit = m_leg * j_inv * axis;
            (0..3)
                .filter(|&k| per_unit[k].abs() > 1e-12)
                .map(|k| {
                    let keep = (1.0 - self.config.torque_margin) * self.limits[d[k]];
                    let spare = keep - gravity[BASE_DOFS + d[k]].abs();
                    spare.max(0.0) / per_unit[k].abs()
                })
                .fold(f64::INFINITY, f64::min)
        })
    }
}
