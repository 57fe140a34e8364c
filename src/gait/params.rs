//! Gait parameters: raw input, validation, presets.

use super::{Foot, Mode, NominalStep};
use crate::config::{Checker, RangeError};
use serde::{Deserialize, Serialize};

/// Relative band |ω/ω0 − 1| within which an unlabelled gait counts as LIPM walking.
pub const LIPM_TOLERANCE: f64 = 1e-4;

/// The user's description of a gait, as read from a file or the command line. Validate it into a
/// [`Gait`] before use. Defaults are the paper's running ([`GaitParams::paper_running`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitParams {
    /// Desired mean forward velocity v_x [m/s] (default: 0.0).
    pub vx: f64,
    /// Desired mean lateral velocity v_y [m/s], positive to the left (default: 0.0).
    pub vy: f64,
    /// Frequency ω of the virtual constraint f = m·ω²·(x − r_cop) [rad/s] (default: 10.18).
    pub omega: f64,
    /// Nominal stance duration Ts [s] (default: 0.1).
    pub stance_time: f64,
    /// CoM height above the stance foot at touchdown z0 [m] (default: 0.3).
    pub com_height: f64,
    /// Pelvis width l_p, the nominal lateral distance between footsteps [m] (default: 0.1235).
    pub pelvis_width: f64,
    /// Gravity g [m/s²] (default: 9.81).
    pub gravity: f64,
    /// The mode asked for; `None` infers it from ω against ω0 (lipm-walking within
    /// [`LIPM_TOLERANCE`], walking below, running above). Sneaking must be asked for
    /// (default: none).
    pub mode: Option<Mode>,
}

impl Default for GaitParams {
    fn default() -> Self {
        Self::paper_running()
    }
}

impl GaitParams {
    /// Bolt running in place, as in the authors' demos: ω 10.18, Ts 0.1, z0 0.3 (Tf ≈ 0.2 s).
    /// Its stance needs about twice Bolt's 2.7 N·m (docs/measurements.md, "paper-running").
    pub fn paper_running() -> Self {
        Self {
            vx: 0.0,
            vy: 0.0,
            omega: 10.18,
            stance_time: 0.1,
            com_height: 0.3,
            pelvis_width: 0.1235,
            gravity: 9.81,
            mode: None,
        }
    }

    /// Bolt running in place within its 2.7 N·m: ω 7.75, Ts 0.14, z0 0.36 (Tf ≈ 0.15 s); a
    /// higher CoM straightens the knee (the search: docs/measurements.md, "running").
    pub fn hardware_running() -> Self {
        Self {
            omega: 7.75,
            stance_time: 0.14,
            com_height: 0.36,
            ..Self::paper_running()
        }
    }

    /// Bolt's LIPM walking in place: ω = ω0 = √(g/z0), Ts 0.2, z0 0.3.
    pub fn bolt_lipm_walking() -> Self {
        let base = Self::paper_running();
        Self {
            omega: (base.gravity / base.com_height).sqrt(),
            stance_time: 0.2,
            mode: Some(Mode::LipmWalking),
            ..base
        }
    }

    /// The same gait at another desired velocity.
    pub fn with_velocity(self, vx: f64, vy: f64) -> Self {
        Self { vx, vy, ..self }
    }
}

/// An invalid gait parameter, named with its legal range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A parameter is out of its legal range or not finite.
    #[error(transparent)]
    OutOfRange(#[from] RangeError),
    /// The mode asked for does not fit ω.
    #[error("mode {mode} needs ω {needs} ω0 = √(g/z0) = {omega0:.6} rad/s, but ω = {omega} rad/s")]
    ModeMismatch {
        /// The mode asked for.
        mode: Mode,
        /// The relation to ω0 the mode needs, in words.
        needs: &'static str,
        /// ω given [rad/s].
        omega: f64,
        /// ω0 of the given z0 and g [rad/s].
        omega0: f64,
    },
}

/// A validated gait: every parameter finite and in range, the mode consistent with ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gait {
    params: GaitParams,
    mode: Mode,
}

/// A gait parameter's range check.
fn check(
    name: &'static str,
    value: f64,
    range: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), GaitError> {
    Ok(Checker::new("gait").check(name, value, range, ok(value))?)
}

impl TryFrom<GaitParams> for Gait {
    type Error = GaitError;

    fn try_from(p: GaitParams) -> Result<Self, GaitError> {
        check("vx", p.vx, "a finite number of m/s", |_| true)?;
        check("vy", p.vy, "a finite number of m/s", |_| true)?;
        check("omega", p.omega, "in (0, 100] rad/s", |v| {
            v > 0.0 && v <= 100.0
        })?;
        check("stance_time", p.stance_time, "in (0, 5] s", |v| {
            v > 0.0 && v <= 5.0
        })?;
        check("com_height", p.com_height, "in (0, 10] m", |v| {
            v > 0.0 && v <= 10.0
        })?;
        check("pelvis_width", p.pelvis_width, "in [0, 2] m", |v| {
            (0.0..=2.0).contains(&v)
        })?;
        check("gravity", p.gravity, "in (0, 100] m/s²", |v| {
            v > 0.0 && v <= 100.0
        })?;
        let omega0 = (p.gravity / p.com_height).sqrt();
        let ratio = p.omega / omega0 - 1.0;
        let near_lipm = ratio.abs() <= LIPM_TOLERANCE;
        let mismatch = |mode, needs| GaitError::ModeMismatch {
            mode,
            needs,
            omega: p.omega,
            omega0,
        };
        let mode = match p.mode {
            None if near_lipm => Mode::LipmWalking,
            None if ratio < 0.0 => Mode::Walking,
            None => Mode::Running,
            Some(Mode::LipmWalking) if near_lipm => Mode::LipmWalking,
            Some(Mode::LipmWalking) => return Err(mismatch(Mode::LipmWalking, "=")),
            Some(Mode::Walking) if ratio < 0.0 && !near_lipm => Mode::Walking,
            Some(Mode::Walking) => return Err(mismatch(Mode::Walking, "<")),
            Some(m @ (Mode::Sneaking | Mode::Running)) if ratio > 0.0 && !near_lipm => m,
            Some(m @ (Mode::Sneaking | Mode::Running)) => return Err(mismatch(m, ">")),
        };
        Ok(Self { params: p, mode })
    }
}

impl Gait {
    /// The parameters this gait was validated from.
    pub fn params(&self) -> &GaitParams {
        &self.params
    }

    /// The mode of motion.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Frequency ω [rad/s].
    pub fn omega(&self) -> f64 {
        self.params.omega
    }

    /// Natural frequency ω0 = √(g/z0) [rad/s].
    pub fn omega0(&self) -> f64 {
        (self.params.gravity / self.params.com_height).sqrt()
    }

    /// Gravity g [m/s²].
    pub fn gravity(&self) -> f64 {
        self.params.gravity
    }

    /// VRP height above the CoP, g/ω² [m] (9).
    pub fn vrp_height(&self) -> f64 {
        self.params.gravity / (self.params.omega * self.params.omega)
    }

    /// The nominal periodic step with `stance` as the stance foot.
    pub fn nominal(&self, stance: Foot) -> NominalStep {
        NominalStep::new(self, stance)
    }
}
