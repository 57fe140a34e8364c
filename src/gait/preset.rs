//! Named gaits to start from: the one list that scenarios, the viewer and the CLI share.

use super::{GaitParams, Mode};
use serde::{Deserialize, Serialize};

/// A named gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// LIPM walking, ω = ω0 ([`GaitParams::bolt_lipm_walking`]).
    LipmWalking,
    /// Walking below ω0: ω 5 rad/s.
    Walking,
    /// Sneaking above ω0 without a flight: ω 6.5 rad/s.
    Sneaking,
    /// Running within Bolt's 2.7 N·m ([`GaitParams::hardware_running`]).
    #[default]
    Running,
    /// The paper's running, ω 10.18, Ts 0.1 ([`GaitParams::paper_running`]): it needs about
    /// 5 N·m.
    PaperRunning,
}

impl Preset {
    /// Every preset, in panel order.
    pub const ALL: [Preset; 5] = [
        Preset::LipmWalking,
        Preset::Walking,
        Preset::Sneaking,
        Preset::Running,
        Preset::PaperRunning,
    ];

    /// Its button label.
    pub fn label(self) -> &'static str {
        match self {
            Preset::LipmWalking => "LIPM walking",
            Preset::Walking => "Walking",
            Preset::Sneaking => "Sneaking",
            Preset::Running => "Running",
            Preset::PaperRunning => "Paper running",
        }
    }

    /// Its gait, in place.
    pub fn gait(self) -> GaitParams {
        match self {
            Preset::LipmWalking => GaitParams::bolt_lipm_walking(),
            Preset::Walking => GaitParams {
                omega: 5.0,
                mode: None,
                ..GaitParams::bolt_lipm_walking()
            },
            Preset::Sneaking => GaitParams {
                omega: 6.5,
                mode: Some(Mode::Sneaking),
                ..GaitParams::bolt_lipm_walking()
            },
            Preset::Running => GaitParams::hardware_running(),
            Preset::PaperRunning => GaitParams::paper_running(),
        }
    }

    /// Its gait at the commanded velocity of `current`.
    pub fn params(self, current: &GaitParams) -> GaitParams {
        self.gait().with_velocity(current.vx, current.vy)
    }
}
