//! What a finished sweep says, in a few lines: the figures that the issues judge a sweep by,
//! printed when the sweep (or its merge) is complete and written beside it as `summary.txt`.
//!
//! - A push envelope: the smallest Δv and its cell, the median and mean over the cells, and
//!   how many cells have holes (a smaller impulse that is not recovered) or reach past the
//!   range tried.
//! - A gait map: the cells by outcome; the refusals by the paper's bounds and by each of the
//!   robot's limits; of the cells run, how many hold their speed within [`SPEED_TOLERANCE`]
//!   and, where the nominal gait flies, their flight within [`FLIGHT_TOLERANCE`] of it.

use super::gait::{GaitCell, Outcome};
use super::push::PushCell;
use super::{Merged, Record, SweepSpec};
use crate::robot::LimitKind;
use std::fmt::Write;

/// The relative speed error within which a gait-map cell holds its command.
pub const SPEED_TOLERANCE: f64 = 0.1;
/// The absolute speed error within which a cell commanded to stay in place holds it [m/s].
pub const IN_PLACE_TOLERANCE: f64 = 0.01;
/// The relative flight error within which a cell flies as planned.
pub const FLIGHT_TOLERANCE: f64 = 0.2;

/// A push envelope's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct PushSummary {
    /// Cells.
    pub cells: usize,
    /// The smallest Δv [m/s] and its cell's direction [°], phase and part.
    pub minimum: (f64, f64, f64, String),
    /// The median Δv over the cells [m/s].
    pub median: f64,
    /// The mean Δv over the cells [m/s].
    pub mean: f64,
    /// Cells with a smaller impulse that is not recovered.
    pub with_holes: usize,
    /// The smallest impulse not recovered in any cell [N·s].
    pub lowest_hole: Option<f64>,
    /// Cells that recovered the largest impulse tried.
    pub beyond_range: usize,
}

impl PushSummary {
    /// The figures of `cells`; `None` for no cells.
    pub fn of(cells: &[Record<PushCell>]) -> Option<Self> {
        let worst = cells
            .iter()
            .map(|r| &r.cell)
            .min_by(|a, b| a.max_dv.total_cmp(&b.max_dv))?;
        let mut dv: Vec<f64> = cells.iter().map(|r| r.cell.max_dv).collect();
        dv.sort_by(f64::total_cmp);
        let n = dv.len();
        let median = if n % 2 == 1 {
            dv[n / 2]
        } else {
            0.5 * (dv[n / 2 - 1] + dv[n / 2])
        };
        let holes = cells.iter().filter(|r| !r.cell.holes.is_empty());
        Some(Self {
            cells: n,
            minimum: (
                worst.max_dv,
                worst.direction_deg,
                worst.phase,
                worst.part.to_string(),
            ),
            median,
            mean: dv.iter().sum::<f64>() / n as f64,
            with_holes: holes.clone().count(),
            lowest_hole: holes
                .flat_map(|r| r.cell.holes.iter().copied())
                .min_by(f64::total_cmp),
            beyond_range: cells.iter().filter(|r| r.cell.beyond_range).count(),
        })
    }
}

impl std::fmt::Display for PushSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (dv, direction, phase, part) = &self.minimum;
        writeln!(
            f,
            "push envelope   minimum Δv {dv:.2} m/s ({direction:.0}°, phase {phase:.3}, {part}), \
             median {:.2}, mean {:.3} over {} cells",
            self.median, self.mean, self.cells
        )?;
        write!(f, "                {} cells with holes", self.with_holes)?;
        if let Some(h) = self.lowest_hole {
            write!(f, " (the smallest unrecovered impulse {h:.2} N·s)")?;
        }
        if self.beyond_range > 0 {
            write!(
                f,
                "; {} recovered the largest impulse tried (the envelope is beyond the range)",
                self.beyond_range
            )?;
        }
        Ok(())
    }
}

/// A gait map's figures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitSummary {
    /// Cells.
    pub cells: usize,
    /// Cells per outcome, in [`Outcome::ALL`]'s order.
    pub outcomes: [usize; 5],
    /// Refused by the paper's bounds (the gait or the stepper).
    pub refused_by_paper: usize,
    /// Refused by the robot's limits.
    pub refused_by_robot: usize,
    /// Those per kind of limit, in [`LimitKind::ALL`]'s order (a file from before the kinds
    /// were written counts in the total only).
    pub by_limit: [usize; 5],
    /// Cells run on the robot.
    pub run: usize,
    /// Of those, the ones that did not fall.
    pub stood: usize,
    /// Of those, the ones within [`SPEED_TOLERANCE`] of the command.
    pub at_speed: usize,
    /// Cells run whose nominal gait flies.
    pub flying: usize,
    /// Of those, the ones that did not fall and flew within [`FLIGHT_TOLERANCE`] of the
    /// nominal flight, from the simulator's contacts.
    pub flights_as_planned: usize,
}

impl GaitSummary {
    /// The figures of `cells`.
    pub fn of(cells: &[Record<GaitCell>]) -> Self {
        let mut s = Self {
            cells: cells.len(),
            ..Self::default()
        };
        for c in cells.iter().map(|r| &r.cell) {
            if let Some(k) = Outcome::ALL.iter().position(|&o| o == c.outcome) {
                s.outcomes[k] += 1;
            }
            if c.outcome == Outcome::Refused {
                if c.robot.is_none() {
                    s.refused_by_paper += 1;
                } else {
                    s.refused_by_robot += 1;
                    let kind = c
                        .robot_limit
                        .and_then(|l| LimitKind::ALL.iter().position(|&k| k == l));
                    if let Some(k) = kind {
                        s.by_limit[k] += 1;
                    }
                }
            }
            let Some(run) = &c.run else { continue };
            s.run += 1;
            let command = c.vx.hypot(c.vy);
            if !run.fell {
                s.stood += 1;
                let tolerance = (SPEED_TOLERANCE * command).max(IN_PLACE_TOLERANCE);
                if run.speed_error <= tolerance {
                    s.at_speed += 1;
                }
            }
            let nominal = c.nominal.as_ref().map_or(0.0, |n| n.ballistic_time);
            if nominal > 0.0 {
                s.flying += 1;
                if !run.fell && (run.flight_time - nominal).abs() <= FLIGHT_TOLERANCE * nominal {
                    s.flights_as_planned += 1;
                }
            }
        }
        s
    }
}

impl std::fmt::Display for GaitSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let outcomes: Vec<String> = Outcome::ALL
            .iter()
            .zip(self.outcomes)
            .filter(|(_, n)| *n > 0)
            .map(|(o, n)| format!("{n} {o}"))
            .collect();
        writeln!(
            f,
            "gait map        {} cells: {}",
            self.cells,
            outcomes.join(", ")
        )?;
        let mut kinds = String::new();
        for (kind, n) in LimitKind::ALL.iter().zip(self.by_limit) {
            if n > 0 {
                let sep = if kinds.is_empty() { "" } else { ", " };
                let _ = write!(kinds, "{sep}{n} {}", kind.name());
            }
        }
        write!(
            f,
            "refused         {} by the paper's bounds, {} by the robot's limits",
            self.refused_by_paper, self.refused_by_robot
        )?;
        if !kinds.is_empty() {
            write!(f, " ({kinds})")?;
        }
        if self.run > 0 {
            write!(
                f,
                "\nrun             {} of {} stood, {} within {:.0} % of the command \
                 ({IN_PLACE_TOLERANCE} m/s in place)",
                self.stood,
                self.run,
                self.at_speed,
                100.0 * SPEED_TOLERANCE
            )?;
            if self.flying > 0 {
                write!(
                    f,
                    "; {} of {} flying gaits flew within {:.0} % of the nominal flight",
                    self.flights_as_planned,
                    self.flying,
                    100.0 * FLIGHT_TOLERANCE
                )?;
            }
        }
        Ok(())
    }
}

/// The summary of a merged sweep, a few lines of text.
pub fn summary(merged: &Merged) -> anyhow::Result<String> {
    Ok(match &merged.spec {
        SweepSpec::Push(_) => match PushSummary::of(&merged.push_cells()?) {
            Some(s) => s.to_string(),
            None => "push envelope   no cells".into(),
        },
        SweepSpec::Gait(_) => GaitSummary::of(&merged.gait_cells()?).to_string(),
    })
}
