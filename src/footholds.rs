//! The terrain as the controller sees it: foothold regions, convex polygons with a height, as
//! perception would deliver them on hardware. The stepper keeps each next footstep inside one
//! of them, shrunk by the foot's radius and a margin:
//!
//! ```text
//! nᵢ·u ≤ dᵢ − margin   for every edge i of the chosen polygon (nᵢ its outward unit normal)
//! ```
//!
//! Without a map (flat ground, the random heightfield) a footstep may land anywhere.

use nalgebra::Vector2;

/// Why a foothold map was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FootholdError {
    /// The map has no region.
    #[error("a foothold map needs at least one region")]
    Empty,
    /// A region is not a convex polygon listed counter-clockwise.
    #[error(
        "foothold {index} is not a convex counter-clockwise polygon of at least 3 finite corners"
    )]
    NotConvex {
        /// Its index in the map.
        index: usize,
    },
}

/// One flat foothold region: a convex polygon at a height.
#[derive(Debug, Clone, PartialEq)]
pub struct Foothold {
    /// Corners, counter-clockwise seen from above, world frame [m].
    pub corners: Vec<Vector2<f64>>,
    /// Height of its surface [m].
    pub height: f64,
}

impl Foothold {
    /// The axis-aligned rectangle around `centre` with half extents `half` at `height` [m].
    pub fn rectangle(centre: Vector2<f64>, half: Vector2<f64>, height: f64) -> Self {
        let (c, h) = (centre, half);
        Self {
            corners: vec![
                Vector2::new(c.x - h.x, c.y - h.y),
                Vector2::new(c.x + h.x, c.y - h.y),
                Vector2::new(c.x + h.x, c.y + h.y),
                Vector2::new(c.x - h.x, c.y + h.y),
            ],
            height,
        }
    }

    /// Whether it is a convex polygon of at least 3 finite corners, counter-clockwise, with no
    /// two consecutive corners equal.
    pub fn is_convex(&self) -> bool {
        let c = &self.corners;
        let n = c.len();
        n >= 3
            && self.height.is_finite()
            && c.iter().all(|p| p.iter().all(|v| v.is_finite()))
            && (0..n).all(|i| {
                let (a, b, d) = (c[i], c[(i + 1) % n], c[(i + 2) % n]);
                let (e, f) = (b - a, d - b);
                e.norm() > 1e-9 && e.perp(&f) > -1e-12
            })
    }

    /// Its edges as half-planes n·p ≤ d: n the outward unit normal [1], d [m].
    pub fn half_planes(&self) -> impl Iterator<Item = (Vector2<f64>, f64)> + '_ {
        let n = self.corners.len();
        (0..n).map(move |i| {
            let (a, b) = (self.corners[i], self.corners[(i + 1) % n]);
            let e = (b - a).normalize();
            let normal = Vector2::new(e.y, -e.x);
            (normal, normal.dot(&a))
        })
    }

    /// How far `p` is outside the polygon shrunk by `margin`: the largest n·p − (d − margin)
    /// over its edges, ≤ 0 inside [m].
    pub fn excess(&self, p: &Vector2<f64>, margin: f64) -> f64 {
        self.half_planes()
            .map(|(n, d)| n.dot(p) - (d - margin))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether `p` lies inside the polygon shrunk by `margin` (to `tol`) [m].
    pub fn contains(&self, p: &Vector2<f64>, margin: f64, tol: f64) -> bool {
        self.excess(p, margin) <= tol
    }
}

/// Foothold regions.
#[derive(Debug, Clone, PartialEq)]
pub struct Footholds {
    regions: Vec<Foothold>,
    /// Per region and edge: the ground beyond the edge, as (distance from the edge, how much
    /// higher than the region) at every [`PROFILE_STEP`] out to [`PROFILE_REACH`], where it is
    /// higher [m].
    beyond: Vec<Vec<Vec<(f64, f64)>>>,
}

/// How far beyond an edge the ground is looked at: farther than a leg's shank reaches back
/// from its foot [m].
pub const PROFILE_REACH: f64 = 0.2;

/// The spacing of the looks [m].
pub const PROFILE_STEP: f64 = 0.005;

impl Footholds {
    /// A map of `regions`; refused when empty or when a region is not convex.
    pub fn new(regions: Vec<Foothold>) -> Result<Self, FootholdError> {
        if regions.is_empty() {
            return Err(FootholdError::Empty);
        }
        if let Some(index) = regions.iter().position(|r| !r.is_convex()) {
            return Err(FootholdError::NotConvex { index });
        }
        // The ground along each edge's outward normal from its midpoint: the highest region.
        let looks = (PROFILE_REACH / PROFILE_STEP).round() as usize;
        let beyond = regions
            .iter()
            .map(|r| {
                r.half_planes()
                    .enumerate()
                    .map(|(k, (n, _))| {
                        let (a, b) = (r.corners[k], r.corners[(k + 1) % r.corners.len()]);
                        (0..=looks)
                            .filter_map(|i| {
                                let t = 1e-3 + i as f64 * PROFILE_STEP;
                                let p = 0.5 * (a + b) + n * t;
                                let rise = regions
                                    .iter()
                                    .filter(|o| o.contains(&p, 0.0, 0.0))
                                    .map(|o| o.height - r.height)
                                    .fold(0.0, f64::max);
                                (rise > 0.0).then_some((t, rise))
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Ok(Self { regions, beyond })
    }

    /// The ground beyond edge `edge` of region `region` where it is higher than the region:
    /// (distance from the edge, rise), every [`PROFILE_STEP`] out to [`PROFILE_REACH`] [m].
    pub fn higher_beyond(&self, region: usize, edge: usize) -> &[(f64, f64)] {
        &self.beyond[region][edge]
    }

    /// The regions.
    pub fn regions(&self) -> &[Foothold] {
        &self.regions
    }

    /// The highest region containing `p` shrunk by `margin` (to `tol`), if any.
    pub fn containing(&self, p: &Vector2<f64>, margin: f64, tol: f64) -> Option<usize> {
        self.regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.contains(p, margin, tol))
            .max_by(|(_, a), (_, b)| a.height.total_cmp(&b.height))
            .map(|(i, _)| i)
    }

    /// Fills `out` with the indices of the `count` regions nearest `p` by [`Foothold::excess`]
    /// (those containing it first), nearest first; ties keep the map's order.
    pub fn nearest(&self, p: &Vector2<f64>, count: usize, out: &mut Vec<usize>) {
        out.clear();
        out.extend(0..self.regions.len());
        out.sort_by(|&a, &b| {
            let (ea, eb) = (
                self.regions[a].excess(p, 0.0),
                self.regions[b].excess(p, 0.0),
            );
            ea.max(0.0).total_cmp(&eb.max(0.0)).then(a.cmp(&b))
        });
        out.truncate(count);
    }
}
