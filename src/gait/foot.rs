//! Which foot is the stance foot.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A foot of the biped. During a step the *stance* foot is the one on the ground (or, in flight,
/// the one that left it last); the other one swings to the next footstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Foot {
    /// The left foot (y > 0 side).
    Left,
    /// The right foot (y < 0 side).
    Right,
}

impl Foot {
    /// The other foot.
    pub fn other(self) -> Foot {
        match self {
            Foot::Left => Foot::Right,
            Foot::Right => Foot::Left,
        }
    }

    /// +1 for the left foot, −1 for the right: the side of the body the foot is on along y.
    /// This is the paper's (−1)^n, with n = 1 for right stance and n = 2 for left stance (18).
    pub(crate) fn lateral_sign(self) -> f64 {
        match self {
            Foot::Left => 1.0,
            Foot::Right => -1.0,
        }
    }

    /// Lower-case name, as used in the CLI and in files.
    pub fn name(self) -> &'static str {
        match self {
            Foot::Left => "left",
            Foot::Right => "right",
        }
    }
}

impl fmt::Display for Foot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Foot {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "left" => Ok(Foot::Left),
            "right" => Ok(Foot::Right),
            other => Err(format!(
                "unknown foot `{other}`: expected `left` or `right`"
            )),
        }
    }
}
