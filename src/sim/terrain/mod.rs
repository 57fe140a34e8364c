//! The ground's shape: one description that the simulator's colliders, the viewer's meshes, the
//! recording and the controller's foothold map are all built from.
//!
//! - `heightfield`: random uneven ground on a square patch, flat ground around it (`field`);
//! - `stairs`: steps up or down along +x (`stairs`);
//! - `stones`: stepping stones over a pit, listed or generated (`stones`).
//!
//! Every kind is a [`Terrain`]: an optional heightfield patch and a set of axis-aligned boxes.
//! The tops of the boxes marked as footholds make the controller's [`Footholds`] map; the
//! heightfield has none (a foot may land anywhere on it).

mod field;
mod mesh;
mod stairs;
mod stones;

pub use field::{HeightField, HeightfieldConfig};
pub use mesh::TerrainMesh;
pub use stairs::{StairDirection, StairsConfig};
pub use stones::{Stone, StonesConfig};

use crate::config::RangeError;
use crate::footholds::{Foothold, Footholds};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// How far the ground reaches from the origin, every kind's [m].
pub const REACH: f64 = 50.0;

/// The heightfield's sample spacing [m], the same for every engine.
pub const CELL: f64 = 0.02;

/// How deep every box reaches below the lowest surface [m]: thicker than any contact's
/// penetration.
const DEPTH: f64 = 0.5;

/// The shape of the ground (`[sim] terrain`), by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum TerrainConfig {
    /// Random uneven ground.
    Heightfield(HeightfieldConfig),
    /// A staircase along +x.
    Stairs(StairsConfig),
    /// Stepping stones over a pit.
    Stones(StonesConfig),
}

impl Default for TerrainConfig {
    fn default() -> Self {
        Self::Heightfield(HeightfieldConfig::default())
    }
}

impl TerrainConfig {
    /// Checks the kind's values without building it.
    pub fn validate(&self) -> Result<(), TerrainError> {
        match self {
            Self::Heightfield(c) => Ok(c.validate()?),
            Self::Stairs(c) => c.validate(),
            Self::Stones(c) => c.validate(),
        }
    }
}

/// Reads a `[sim] terrain` table; one without `kind` is a heightfield, as before kinds existed.
pub(crate) fn deserialize_terrain<'de, D>(d: D) -> Result<Option<TerrainConfig>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    use serde::de::Error;
    let Some(mut table) = Option::<toml::Table>::deserialize(d)? else {
        return Ok(None);
    };
    if !table.contains_key("kind") {
        table.insert("kind".into(), "heightfield".into());
    }
    toml::Value::Table(table)
        .try_into()
        .map(Some)
        .map_err(|e: toml::de::Error| D::Error::custom(format!("terrain: {}", e.message())))
}

/// Why a terrain could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// A value is out of its range.
    #[error(transparent)]
    Range(#[from] RangeError),
    /// A stone list was given, and it is empty.
    #[error(
        "terrain: the stone list is empty; list at least one stone, or leave `stones` out to generate them"
    )]
    NoStones,
    /// Two stones overlap.
    #[error("terrain: stones {a} and {b} overlap ({detail})")]
    Overlap {
        /// The first stone's index in the list.
        a: usize,
        /// The second stone's.
        b: usize,
        /// Where, in words.
        detail: String,
    },
}

/// An axis-aligned box of the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Centre, world frame [m].
    pub centre: [f64; 3],
    /// Half extents [m].
    pub half: [f64; 3],
    /// Whether its top is a foothold in the controller's map.
    pub foothold: bool,
}

impl Block {
    /// The box whose top face spans `x` × `y` at height `top`, reaching down to `bottom` [m].
    pub fn top(x: [f64; 2], y: [f64; 2], top: f64, bottom: f64, foothold: bool) -> Self {
        Self {
            centre: [
                0.5 * (x[0] + x[1]),
                0.5 * (y[0] + y[1]),
                0.5 * (top + bottom),
            ],
            half: [
                0.5 * (x[1] - x[0]),
                0.5 * (y[1] - y[0]),
                0.5 * (top - bottom),
            ],
            foothold,
        }
    }

    /// Height of its top face [m].
    pub fn top_height(&self) -> f64 {
        self.centre[2] + self.half[2]
    }

    /// Whether (x, y) lies over its top face (edges included).
    pub fn covers(&self, x: f64, y: f64) -> bool {
        (x - self.centre[0]).abs() <= self.half[0] && (y - self.centre[1]).abs() <= self.half[1]
    }

    /// Its top face as a foothold.
    pub fn foothold_region(&self) -> Foothold {
        Foothold::rectangle(
            Vector2::new(self.centre[0], self.centre[1]),
            Vector2::new(self.half[0], self.half[1]),
            self.top_height(),
        )
    }
}

/// The ground: a heightfield patch and boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// The random heightfield patch, if the kind has one.
    pub field: Option<HeightField>,
    /// The boxes: stair steps, stones, a pit's floor, the flat ground around a patch.
    pub blocks: Vec<Block>,
    /// The region worth showing, (x range, y range) [m]: where the kind's features are. The
    /// boxes reach [`REACH`] from the origin, which would frame a camera on them.
    pub shown: [[f64; 2]; 2],
}

impl Terrain {
    /// Builds the terrain of `config`, or says what is wrong with it; the heightfield is sampled
    /// every `cell` metres.
    pub fn build(config: &TerrainConfig, cell: f64) -> Result<Self, TerrainError> {
        match config {
            TerrainConfig::Heightfield(c) => {
                c.validate()?;
                let field = HeightField::generate(c, cell);
                let half = field.half_side();
                let blocks = surround(half).to_vec();
                Ok(Self {
                    field: Some(field),
                    blocks,
                    shown: [[-half, half], [-half, half]],
                })
            }
            TerrainConfig::Stairs(c) => c.build(),
            TerrainConfig::Stones(c) => c.build(),
        }
    }

    /// The terrain of a simulation's `[sim] terrain`, sampled every [`CELL`] as every engine
    /// samples it; `None` for flat ground.
    pub fn for_sim(config: Option<&TerrainConfig>) -> Result<Option<Self>, TerrainError> {
        config.map(|t| Self::build(t, CELL)).transpose()
    }

    /// The ground's height at (x, y): the heightfield on its patch, else the highest box top
    /// over the point, else 0 [m].
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        if let Some(h) = self.field.as_ref().and_then(|f| f.height_at(x, y)) {
            return h;
        }
        self.blocks
            .iter()
            .filter(|b| b.covers(x, y))
            .map(Block::top_height)
            .reduce(f64::max)
            .unwrap_or(0.0)
    }

    /// The lowest surface [m].
    pub fn lowest(&self) -> f64 {
        let field = self.field.iter().flat_map(|f| f.heights.iter().copied());
        let blocks = self.blocks.iter().map(Block::top_height);
        field.chain(blocks).fold(f64::INFINITY, f64::min).min(0.0)
    }

    /// The controller's map: the tops of the boxes marked as footholds; `None` when a foot may
    /// land anywhere (the heightfield).
    pub fn footholds(&self) -> Option<Footholds> {
        let regions: Vec<Foothold> = self
            .blocks
            .iter()
            .filter(|b| b.foothold)
            .map(Block::foothold_region)
            .collect();
        Footholds::new(regions).ok()
    }
}

/// The flat ground around a heightfield patch of half side `half`: four boxes, top at z = 0,
/// reaching [`REACH`] from the origin.
fn surround(half: f64) -> [Block; 4] {
    let (r, d) = (REACH, -1.0);
    [
        Block::top([half, r], [-r, r], 0.0, d, false),
        Block::top([-r, -half], [-r, r], 0.0, d, false),
        Block::top([-half, half], [half, r], 0.0, d, false),
        Block::top([-half, half], [-r, -half], 0.0, d, false),
    ]
}
