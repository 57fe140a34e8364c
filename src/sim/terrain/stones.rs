//! Stepping stones over a pit: the stones listed, or a start platform, a row of generated
//! stones along +x and an end platform. Every stone's top is a foothold; the pit's floor is
//! not.

use super::field::hash;
use super::{Block, DEPTH, REACH, Terrain, TerrainError};
use crate::config::Checker;
use serde::{Deserialize, Serialize};

/// One stone: a box standing on the pit's floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stone {
    /// Centre of its top, (x, y) [m].
    pub centre: [f64; 2],
    /// Its size along x and y, each in (0, 10] [m].
    pub size: [f64; 2],
    /// Height of its top [m], above the pit's floor.
    pub height: f64,
}

/// Stepping stones (`kind = "stones"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StonesConfig {
    /// The stones; leave it out to generate them (default: generated). A list must hold a stone
    /// under the robot's start, and may not be empty.
    pub stones: Option<Vec<Stone>>,
    /// A generated stone's size along x and y [m] (default: [0.12, 0.4]).
    pub size: [f64; 2],
    /// The gaps between generated stones along x, drawn uniformly in [min, max] [m] (default:
    /// [0.04, 0.08]).
    pub gap: [f64; 2],
    /// Generated stones' heights are drawn uniformly in ±jitter [m] (default: 0.01).
    pub jitter: f64,
    /// Number of generated stones, in [1, 200] (default: 10).
    pub count: usize,
    /// Seed of the generated gaps and heights (default: 1).
    pub seed: u64,
    /// Where the generated start platform ends along x [m]; it spans x from −0.5 m and y ±0.3 m
    /// at height 0 (default: 0.15).
    pub start: f64,
    /// Depth of the pit's floor below height 0, in [0.1, 2] [m] (default: 0.3).
    pub pit: f64,
}

impl Default for StonesConfig {
    fn default() -> Self {
        Self {
            stones: None,
            size: [0.12, 0.4],
            gap: [0.04, 0.08],
            jitter: 0.01,
            count: 10,
            seed: 1,
            start: 0.15,
            pit: 0.3,
        }
    }
}

/// Length of the generated end platform [m]: 30 s of walking at 0.3 m/s (`--duration 30`)
/// ends on it.
const END_PLATFORM: f64 = 8.0;

impl StonesConfig {
    /// Checks the generator's ranges, or the list: not empty, every stone sized and above the
    /// pit's floor, no two overlapping.
    pub fn validate(&self) -> Result<(), TerrainError> {
        let check = Checker::new("simulation");
        check.check(
            "terrain.pit",
            self.pit,
            "in [0.1, 2] m",
            (0.1..=2.0).contains(&self.pit),
        )?;
        let Some(list) = &self.stones else {
            let [lo, hi] = self.gap;
            check.check(
                "terrain.gap[0]",
                lo,
                "in [0, 1] m",
                (0.0..=1.0).contains(&lo),
            )?;
            check.check(
                "terrain.gap[1]",
                hi,
                "in [gap[0], 1] m",
                lo <= hi && hi <= 1.0,
            )?;
            for s in self.size {
                check.check("terrain.size", s, "in (0, 10] m", s > 0.0 && s <= 10.0)?;
            }
            check.check(
                "terrain.jitter",
                self.jitter,
                "in [0, 0.1] m, and less than the pit's depth",
                (0.0..=0.1).contains(&self.jitter) && self.jitter < self.pit,
            )?;
            check.check(
                "terrain.count",
                self.count as f64,
                "in [1, 200]",
                (1..=200).contains(&self.count),
            )?;
            check.check(
                "terrain.start",
                self.start,
                "in [0, 5] m",
                (0.0..=5.0).contains(&self.start),
            )?;
            let longest = self.start + self.count as f64 * (self.size[0] + hi) + END_PLATFORM;
            return Ok(check.check(
                "terrain: the generated row's length",
                longest,
                "within 40 m of the origin",
                longest <= REACH - 10.0,
            )?);
        };
        if list.is_empty() {
            return Err(TerrainError::NoStones);
        }
        for s in list {
            for v in s.centre {
                check.check(
                    "terrain.stones.centre",
                    v,
                    "within 40 m of the origin",
                    v.abs() <= REACH - 10.0,
                )?;
            }
            for v in s.size {
                check.check(
                    "terrain.stones.size",
                    v,
                    "in (0, 10] m",
                    v > 0.0 && v <= 10.0,
                )?;
            }
            check.check(
                "terrain.stones.height",
                s.height,
                "above the pit's floor (−pit) and at most 1 m",
                s.height > -self.pit && s.height <= 1.0,
            )?;
        }
        for (a, sa) in list.iter().enumerate() {
            for (b, sb) in list.iter().enumerate().skip(a + 1) {
                let apart = |k: usize| {
                    (sa.centre[k] - sb.centre[k]).abs() >= 0.5 * (sa.size[k] + sb.size[k]) - 1e-9
                };
                if !apart(0) && !apart(1) {
                    return Err(TerrainError::Overlap {
                        a,
                        b,
                        detail: format!(
                            "centres ({:.3}, {:.3}) and ({:.3}, {:.3}) m, sizes {:.3}×{:.3} and {:.3}×{:.3} m",
                            sa.centre[0],
                            sa.centre[1],
                            sb.centre[0],
                            sb.centre[1],
                            sa.size[0],
                            sa.size[1],
                            sb.size[0],
                            sb.size[1]
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The stones: the list, or the generated row with its platforms.
    pub fn stones(&self) -> Vec<Stone> {
        if let Some(list) = &self.stones {
            return list.clone();
        }
        let platform = |x0: f64, x1: f64| Stone {
            centre: [0.5 * (x0 + x1), 0.0],
            size: [x1 - x0, 0.6],
            height: 0.0,
        };
        let mut out = vec![platform(-0.5, self.start)];
        let mut x = self.start;
        let [lo, hi] = self.gap;
        for i in 0..self.count as i64 {
            let u = 0.5 * (hash(self.seed, i, 0) + 1.0);
            x += lo + (hi - lo) * u;
            out.push(Stone {
                centre: [x + 0.5 * self.size[0], 0.0],
                size: self.size,
                height: self.jitter * hash(self.seed, i, 1),
            });
            x += self.size[0];
        }
        let u = 0.5 * (hash(self.seed, self.count as i64, 0) + 1.0);
        x += lo + (hi - lo) * u;
        out.push(platform(x, x + END_PLATFORM));
        out
    }

    pub(super) fn build(&self) -> Result<Terrain, TerrainError> {
        self.validate()?;
        let stones = self.stones();
        let floor = -self.pit;
        let bottom = floor - DEPTH;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut blocks = Vec::with_capacity(stones.len() + 1);
        for s in &stones {
            let x = [s.centre[0] - 0.5 * s.size[0], s.centre[0] + 0.5 * s.size[0]];
            let y = [s.centre[1] - 0.5 * s.size[1], s.centre[1] + 0.5 * s.size[1]];
            for k in 0..2 {
                let r = [x, y][k];
                lo[k] = lo[k].min(r[0]);
                hi[k] = hi[k].max(r[1]);
            }
            blocks.push(Block::top(x, y, s.height, bottom, true));
        }
        // The pit's floor reaches 2 m beyond the stones, no further: see module `stairs` on
        // rapier and wide boxes.
        let floor = Block::top(
            [lo[0] - 2.0, hi[0] + 2.0],
            [lo[1] - 2.0, hi[1] + 2.0],
            floor,
            bottom,
            false,
        );
        blocks.insert(0, floor);
        Ok(Terrain {
            field: None,
            blocks,
            shown: [[lo[0] - 0.3, hi[0] + 0.3], [lo[1] - 0.3, hi[1] + 0.3]],
        })
    }
}
