//! A staircase along +x: an approach up to `start`, then `count` steps of `rise` and `tread`,
//! then a landing, all `width` wide. Every step's top is a foothold.
//!
//! The boxes are only as large as the staircase: rapier 0.36 reports a cylinder touching a
//! box's face 2.6 cm above it, at a point tens of metres away on the face, when the box is tens
//! of metres wide (a shank "on the ground" that is not; measured on a 100 m wide step).

use super::{Block, DEPTH, REACH, Terrain, TerrainError};
use crate::config::Checker;
use serde::{Deserialize, Serialize};

/// Which way the steps go along +x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StairDirection {
    /// Each step `rise` higher than the last.
    #[default]
    Up,
    /// Each step `rise` lower than the last.
    Down,
}

/// A staircase (`kind = "stairs"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StairsConfig {
    /// Up or down along +x (default: up).
    pub direction: StairDirection,
    /// Height of each step, in (0, 0.1] [m] (default: 0.03).
    pub rise: f64,
    /// Depth of each step along x, in (0, 5] [m] (default: 0.25).
    pub tread: f64,
    /// Number of steps, in [1, 100]; the last reaches on as a landing (default: 6).
    pub count: usize,
    /// Where the first step's edge is along x [m], in [0, 20] (default: 0.4).
    pub start: f64,
    /// Width of the staircase across y, centred on y = 0, in [0.5, 10] [m] (default: 2.0).
    pub width: f64,
}

/// Length of the approach before the first step and of the landing after the last [m]: the
/// landing takes 30 s of walking at 0.3 m/s (`--duration 30`).
const APPROACH: f64 = 2.0;
const LANDING: f64 = 10.0;

impl Default for StairsConfig {
    fn default() -> Self {
        Self {
            direction: StairDirection::Up,
            rise: 0.03,
            tread: 0.25,
            count: 6,
            start: 0.4,
            width: 2.0,
        }
    }
}

impl StairsConfig {
    /// Checks each value's range.
    pub fn validate(&self) -> Result<(), TerrainError> {
        let check = Checker::new("simulation");
        check.check(
            "terrain.rise",
            self.rise,
            "in (0, 0.1] m",
            self.rise > 0.0 && self.rise <= 0.1,
        )?;
        check.check(
            "terrain.tread",
            self.tread,
            "in (0, 5] m",
            self.tread > 0.0 && self.tread <= 5.0,
        )?;
        check.check(
            "terrain.count",
            self.count as f64,
            "in [1, 100]",
            (1..=100).contains(&self.count),
        )?;
        check.check(
            "terrain.start",
            self.start,
            "in [0, 20] m",
            (0.0..=20.0).contains(&self.start),
        )?;
        check.check(
            "terrain.width",
            self.width,
            "in [0.5, 10] m",
            (0.5..=10.0).contains(&self.width),
        )?;
        let end = self.start + self.count as f64 * self.tread + LANDING;
        check.check(
            "terrain: the landing's end, start + count·tread + 10 m,",
            end,
            "within 50 m of the origin",
            end <= REACH,
        )?;
        Ok(())
    }

    /// Height of step `i` (0 the first) [m].
    fn height(&self, i: usize) -> f64 {
        let sign = match self.direction {
            StairDirection::Up => 1.0,
            StairDirection::Down => -1.0,
        };
        sign * (i + 1) as f64 * self.rise
    }

    pub(super) fn build(&self) -> Result<Terrain, TerrainError> {
        self.validate()?;
        let n = self.count;
        let lowest = (0..n).map(|i| self.height(i)).fold(0.0, f64::min);
        let bottom = lowest - DEPTH;
        let y = [-0.5 * self.width, 0.5 * self.width];
        let mut blocks = Vec::with_capacity(n + 2);
        blocks.push(Block::top([-APPROACH, self.start], y, 0.0, bottom, true));
        for i in 0..n {
            let x0 = self.start + i as f64 * self.tread;
            blocks.push(Block::top(
                [x0, x0 + self.tread],
                y,
                self.height(i),
                bottom,
                true,
            ));
        }
        let end = self.start + n as f64 * self.tread;
        let top = self.height(n - 1);
        blocks.push(Block::top([end, end + LANDING], y, top, bottom, true));
        Ok(Terrain {
            field: None,
            blocks,
            shown: [[-0.5, end + 1.0], [-0.5, 0.5]],
        })
    }
}
