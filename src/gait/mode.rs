//! Modes of motion (Appendix A), told apart by ω against the natural frequency ω0 = √(g/z0).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// How the CoM height moves during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// ω = ω0: the VRP sits at CoM height, the height is constant, no flight (LIPM).
    LipmWalking,
    /// ω < ω0: the CoM vaults over the stance foot; no flight, the vertical velocity reverses in a
    /// short double support between steps.
    Walking,
    /// ω > ω0 without flight: the CoM dips then rises, and its vertical velocity reverses between
    /// steps (Appendix A puts a double support there). The reversal turns a rising CoM into a
    /// falling one, which a ground that can only push does by gravity alone: a ballistic phase of
    /// the T_f of (17), on a foot that stays on the ground unloaded. Only when asked for
    /// explicitly.
    Sneaking,
    /// ω > ω0 with the flight time of (17).
    Running,
}

impl Mode {
    /// Every mode, in the order of increasing ω.
    pub const ALL: [Mode; 4] = [
        Mode::Walking,
        Mode::LipmWalking,
        Mode::Sneaking,
        Mode::Running,
    ];

    /// The name used in the CLI, JSON and scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Mode::LipmWalking => "lipm-walking",
            Mode::Walking => "walking",
            Mode::Sneaking => "sneaking",
            Mode::Running => "running",
        }
    }

    /// Its name in prose, as the viewer shows it.
    pub fn label(self) -> &'static str {
        match self {
            Mode::LipmWalking => "LIPM walking",
            Mode::Walking => "walking",
            Mode::Sneaking => "sneaking",
            Mode::Running => "running",
        }
    }

    /// True for the modes with a flight phase: both feet leave the ground.
    pub(crate) fn has_flight(self) -> bool {
        self == Mode::Running
    }

    /// True for the modes whose step ends in a ballistic phase of T_f (17), with no ground force:
    /// running's flight, and sneaking's reversal on an unloaded stance foot.
    pub fn is_ballistic(self) -> bool {
        matches!(self, Mode::Running | Mode::Sneaking)
    }

    /// What the ballistic phase is called in the viewer: "flight", or, in sneaking, "ballistic,
    /// foot down" (walking has none; it reads "flight" with a zero time).
    pub(crate) fn ballistic_label(self) -> &'static str {
        if self == Mode::Sneaking {
            "ballistic, foot down"
        } else {
            "flight"
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!("unknown mode `{s}`: expected lipm-walking, walking, sneaking or running")
            })
    }
}
