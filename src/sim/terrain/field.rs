//! Random uneven ground: value noise on a coarse lattice, bilinearly interpolated onto the
//! heightfield grid, flat under the start.

use serde::{Deserialize, Serialize};

/// How uneven the ground is (`kind = "heightfield"`, the kind a `[sim.terrain]` without one has).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeightfieldConfig {
    /// Heights lie in [−amplitude, amplitude] [m] (default: 0.015).
    pub amplitude: f64,
    /// Seed of the random heights (default: 1).
    pub seed: u64,
    /// Spacing of the random lattice, the terrain's feature size [m] (default: 0.25).
    pub feature: f64,
    /// Side of the square terrain patch, centred on the origin [m] (default: 12.0).
    pub size: f64,
    /// Radius of the flat patch around the origin where the robot starts [m] (default: 0.3).
    pub flat_radius: f64,
}

impl HeightfieldConfig {
    /// Checks the amplitude, the feature size and the patch's size.
    pub fn validate(&self) -> Result<(), crate::config::RangeError> {
        let check = crate::config::Checker::new("simulation");
        check.check(
            "terrain.amplitude",
            self.amplitude,
            "in [0, 0.2] m",
            (0.0..=0.2).contains(&self.amplitude),
        )?;
        check.check(
            "terrain.feature",
            self.feature,
            "in [0.05, 5] m",
            (0.05..=5.0).contains(&self.feature),
        )?;
        check.check(
            "terrain.size",
            self.size,
            "in [1, 50] m",
            (1.0..=50.0).contains(&self.size),
        )
    }
}

impl Default for HeightfieldConfig {
    fn default() -> Self {
        Self {
            amplitude: 0.015,
            seed: 1,
            feature: 0.25,
            size: 12.0,
            flat_radius: 0.3,
        }
    }
}

/// A height map z = h(x, y) on a regular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    /// Grid spacing [m].
    pub cell: f64,
    /// Number of samples per side.
    pub samples: usize,
    /// Side of the patch [m].
    pub size: f64,
    /// Heights, row-major: `heights[i * samples + j]` at x = −size/2 + j·cell, y = −size/2 + i·cell.
    pub heights: Vec<f64>,
}

/// A uniform draw in [−1, 1) from `seed` and a lattice point.
pub(super) fn hash(seed: u64, i: i64, j: i64) -> f64 {
    let mut z = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

impl HeightField {
    /// Generates the terrain of `config`, sampled every `cell` metres.
    pub fn generate(config: &HeightfieldConfig, cell: f64) -> Self {
        let samples = (config.size / cell).round() as usize + 1;
        let half = config.size / 2.0;
        let mut heights = Vec::with_capacity(samples * samples);
        for i in 0..samples {
            for j in 0..samples {
                let (x, y) = (-half + j as f64 * cell, -half + i as f64 * cell);
                let (u, v) = (x / config.feature, y / config.feature);
                let (i0, j0) = (v.floor() as i64, u.floor() as i64);
                let (fv, fu) = (v - v.floor(), u - u.floor());
                let h = |a, b| hash(config.seed, a, b);
                let noise = h(i0, j0) * (1.0 - fu) * (1.0 - fv)
                    + h(i0, j0 + 1) * fu * (1.0 - fv)
                    + h(i0 + 1, j0) * (1.0 - fu) * fv
                    + h(i0 + 1, j0 + 1) * fu * fv;
                let r = (x * x + y * y).sqrt();
                let blend = ((r - config.flat_radius) / config.feature).clamp(0.0, 1.0);
                heights.push(config.amplitude * noise * blend);
            }
        }
        Self {
            cell,
            samples,
            size: config.size,
            heights,
        }
    }

    /// Half the side of the sampled patch, (samples − 1)·cell/2 [m]: where every engine's
    /// field ends.
    pub fn half_side(&self) -> f64 {
        (self.samples - 1) as f64 * self.cell / 2.0
    }

    /// Height at (x, y), bilinear between samples; `None` outside the patch [m].
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let half = self.half_side();
        let (u, v) = ((x + half) / self.cell, (y + half) / self.cell);
        if u < 0.0 || v < 0.0 || u >= (self.samples - 1) as f64 || v >= (self.samples - 1) as f64 {
            return None;
        }
        let (i, j) = (v.floor() as usize, u.floor() as usize);
        let (fv, fu) = (v - i as f64, u - j as f64);
        let at = |i: usize, j: usize| self.heights[i * self.samples + j];
        Some(
            at(i, j) * (1.0 - fu) * (1.0 - fv)
                + at(i, j + 1) * fu * (1.0 - fv)
                + at(i + 1, j) * (1.0 - fu) * fv
                + at(i + 1, j + 1) * fu * fv,
        )
    }
}
