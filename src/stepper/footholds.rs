//! The next footstep on a terrain map: which foothold, chosen exactly by enumeration.
//!
//! With a map, (30) is solved once for each of the few regions nearest the nominal footstep,
//! with that region's edges as rows of the QP, and the cheapest feasible answer is taken: a
//! small mixed-integer problem (one binary per region) solved by enumerating its integer part.
//! A tie (costs within [`TIE`]) goes to the region chosen at the last tick, then to the region
//! nearer the nominal footstep, then to the one listed first in the map. With `switch_cost` > 0, the region chosen at the last tick of a step
//! is kept while it stays feasible and within `switch_cost` of the cheapest (off by default:
//! it changes none of the terrain scenarios, docs/measurements.md). The region is shrunk by the foot's radius and a margin, so that the
//! whole foot sphere lands on it.
//!
//! The ablation `placement = "snap"` solves (30) without the map and moves its footstep to the
//! nearest point of the nearest region afterwards, as a footstep planner run after the stepper
//! would.

use super::bounds::{FootholdRows, MAX_FOOTHOLD_EDGES};
use crate::config::{Checker, RangeError};
use crate::footholds::{Foothold, Footholds};
use crate::robot::StepLimits;
use nalgebra::{Rotation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Most regions tried per tick.
pub const MAX_CANDIDATES: usize = 6;

/// Costs closer than this are a tie [1].
pub const TIE: f64 = 1e-9;

/// How a footstep is kept on the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// The region is a constraint of (30), chosen by enumeration (default).
    #[default]
    Qp,
    /// Ablation: (30) without the map, its footstep moved onto the nearest region afterwards.
    Snap,
}

/// How the stepper uses a terrain map (`[stepper.footholds]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FootholdConfig {
    /// Regions tried per tick, the nearest to the nominal footstep, in [1, 6] (default: 4).
    pub candidates: usize,
    /// Inset from a region's edges beyond the foot's radius [m], in [0, 0.05] (default: 0.005).
    pub margin: f64,
    /// How the footstep is kept on the map (default: qp).
    pub placement: Placement,
    /// How much cheaper (30a) another region must be for the step to switch to it from the
    /// region chosen at the last tick, in [0, 10] (default: 0, off).
    pub switch_cost: f64,
}

impl Default for FootholdConfig {
    fn default() -> Self {
        Self {
            candidates: 4,
            margin: 0.005,
            placement: Placement::Qp,
            switch_cost: 0.0,
        }
    }
}

impl FootholdConfig {
    /// Checks the candidate count and the margin.
    pub fn validate(&self) -> Result<(), RangeError> {
        let check = Checker::new("stepper");
        check.check(
            "footholds.candidates",
            self.candidates as f64,
            "in [1, 6]",
            (1..=MAX_CANDIDATES).contains(&self.candidates),
        )?;
        check.check(
            "footholds.margin",
            self.margin,
            "in [0, 0.05] m",
            (0.0..=0.05).contains(&self.margin),
        )?;
        check.check(
            "footholds.switch_cost",
            self.switch_cost,
            "in [0, 10]",
            (0.0..=10.0).contains(&self.switch_cost),
        )
    }
}

/// What the stepper made of the map this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootholdChoice {
    /// The regions tried (map indices), nearest the nominal footstep first, each with the
    /// QP's cost, `None` where (30) was infeasible in it; the first `count` are in use.
    pub candidates: [(usize, Option<f64>); MAX_CANDIDATES],
    /// How many were tried.
    pub count: usize,
    /// The region of the footstep in force.
    pub chosen: Option<usize>,
    /// The chosen region's height above the stance foot's contact point, Δz [m].
    pub rise: f64,
    /// Whether any region's QP left its warm active set for clarabel's interior point this tick.
    pub interior_point: bool,
}

impl FootholdChoice {
    /// The regions tried, with their costs.
    pub fn tried(&self) -> &[(usize, Option<f64>)] {
        &self.candidates[..self.count]
    }
}

/// The rows of region `index` of `map` shrunk by `inset`, in the stance frame at `stance`
/// (world) turned by `yaw`: n_s = Rᵀn, d_s = d − inset_i − n·stance. An edge on the side the
/// shank leans to (within 45° of it), with higher ground a distance t beyond it, is kept at the
/// shank's clearance of that rise less t, plus `margin`, where that is more than `inset`.
pub(super) fn rows_in_stance_frame(
    map: &Footholds,
    index: usize,
    inset: f64,
    shin: Option<(&StepLimits, f64)>,
    stance: &Vector3<f64>,
    yaw: f64,
) -> Option<FootholdRows> {
    let region = &map.regions()[index];
    if region.corners.len() > MAX_FOOTHOLD_EDGES {
        return None;
    }
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw);
    let mut rows = FootholdRows {
        rows: [[0.0; 3]; MAX_FOOTHOLD_EDGES],
        count: 0,
    };
    let lean = shin
        .and_then(|(s, _)| s.shin_lean())
        .map(|l| (Rotation3::from_axis_angle(&Vector3::z_axis(), yaw) * Vector3::x() * l).xy());
    for (k, (n, d)) in region.half_planes().enumerate() {
        let ns = (r * Vector3::new(n.x, n.y, 0.0)).xy();
        let edge_inset = match (shin, lean) {
            (Some((s, margin)), Some(l)) if n.dot(&l) >= std::f64::consts::FRAC_1_SQRT_2 => map
                .higher_beyond(index, k)
                .iter()
                .map(|&(t, rise)| s.shin_clearance(rise) - t + margin)
                .fold(inset, f64::max),
            _ => inset,
        };
        rows.rows[rows.count] = [ns.x, ns.y, d - edge_inset - n.dot(&stance.xy())];
        rows.count += 1;
    }
    Some(rows)
}

/// Whether the footsteps that the hard bounds of (30) allow, boxed, can meet the region
/// `rows`: a region outside that box cannot hold a feasible step, and is not solved for. The
/// box takes (30c) over the T_f range, and the swing foot's box over the Γ range (it is linear
/// in Γ, so its ends bound it).
pub(super) fn may_hold(
    bounds: &super::StepBounds,
    velocity: Vector2<f64>,
    rows: &FootholdRows,
) -> bool {
    let tf = [bounds.flight_time.lo, bounds.flight_time.hi];
    let reach = [bounds.step_x, bounds.step_y];
    let mut lo = [0.0; 2];
    let mut hi = [0.0; 2];
    for k in 0..2 {
        let ends = tf.map(|t| t * velocity[k]);
        lo[k] = reach[k].lo + ends[0].min(ends[1]);
        hi[k] = reach[k].hi + ends[0].max(ends[1]);
        if let Some(f) = &bounds.footstep {
            let [a, b] = [bounds.gamma.lo, bounds.gamma.hi].map(|g| f.at_gamma(g)[k]);
            lo[k] = lo[k].max(a.lo.min(b.lo));
            hi[k] = hi[k].min(a.hi.max(b.hi));
        }
    }
    // Each edge must admit the box's corner least far along its normal (a necessary test).
    lo[0] <= hi[0]
        && lo[1] <= hi[1]
        && rows.rows[..rows.count].iter().all(|&[nx, ny, d]| {
            let x = if nx > 0.0 { lo[0] } else { hi[0] };
            let y = if ny > 0.0 { lo[1] } else { hi[1] };
            nx * x + ny * y <= d
        })
}

/// The point of `region` shrunk by `inset` nearest `p` (world frame), by alternating
/// projections onto its half-planes; `p` itself when inside.
pub(super) fn snap(region: &Foothold, inset: f64, p: Vector2<f64>) -> Vector2<f64> {
    let mut q = p;
    for _ in 0..64 {
        let mut moved = false;
        for (n, d) in region.half_planes() {
            let over = n.dot(&q) - (d - inset);
            if over > 0.0 {
                q -= n * over;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    q
}

/// The regions to try for a nominal footstep at `nominal` (world), nearest first.
pub(super) fn candidates(
    map: &Footholds,
    nominal: &Vector2<f64>,
    count: usize,
    out: &mut Vec<usize>,
) {
    map.nearest(nominal, count.min(MAX_CANDIDATES), out);
}
