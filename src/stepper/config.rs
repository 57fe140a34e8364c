//! Stepper configuration: bounds of (24)–(30f) and the weights of the cost (30a).

use crate::config::{Checker, RangeError};
use serde::{Deserialize, Serialize};

/// Weights of the QP cost (30a). The stance-time weight is given per second² and converted to the
/// Γ = e^{ωTs} the QP optimises with dΓ/dTs = ωΓ at the nominal, so that it means the same in
/// every mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    /// α1 on ‖u_T − u_0 − Δu_nom‖² [1/m²] (default: 1.0).
    pub step: f64,
    /// α2 on the stance-time deviation, (Ts − Ts_nom)² ≈ (Γ − Γ_nom)²/(ωΓ_nom)², when walking
    /// [1/s²] (default: 1.0).
    pub stance_time: f64,
    /// α2 in the ballistic modes, running and sneaking [1/s²] (default: 100.0): there a shorter
    /// stance takes off slower (docs/measurements.md).
    pub stance_time_flight: f64,
    /// α3 on (Tf − Tf_target)² [1/s²] (default: 100.0): T_f steers the touchdown height.
    pub flight_time: f64,
    /// α4 on ‖b − b_nom‖² [1/m²] (default: 1000.0).
    pub dcm_offset: f64,
    /// Quadratic weight on the slacks that soften the viability bounds (30f) [1/m²]
    /// (default: 1e4; docs/measurements.md).
    pub slack: f64,
    /// Linear weight on the same slacks [1/m], which makes the soft bounds exact penalties
    /// (default: 100.0).
    pub slack_linear: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            step: 1.0,
            stance_time: 1.0,
            stance_time_flight: 100.0,
            flight_time: 100.0,
            dcm_offset: 1000.0,
            slack: 1e4,
            slack_linear: 1e2,
        }
    }
}

/// Everything the stepper needs besides the gait. Defaults fit Bolt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepperConfig {
    /// Control period dt [s] (default: 0.001). Not a scenario key: a scenario's runner takes
    /// it from `[sim] dt`, its one source.
    #[serde(skip)]
    pub dt: f64,
    /// Shortest stance T_min the swing leg needs (24) [s] (default: 0.08, the shortest walking
    /// swing that reaches the paper's recovery steps: docs/measurements.md).
    pub min_stance_time: f64,
    /// Longest stance [s] (default: 0.65).
    pub max_stance_time: f64,
    /// Reach along x (26): Δu_x − T_f·ṽ_x ∈ [min, max] [m] (default: [-0.2, 0.2]).
    pub step_length: [f64; 2],
    /// Reach across (26): the step width toward the next foot's side, ±(Δu_y − T_f·ṽ_y), in
    /// [min, max] [m]; the minimum keeps the feet apart (default: [0.05, 0.3]).
    pub step_width: [f64; 2],
    /// Lowest CoM height above the stance foot (27), (29) [m] (default: 0.2; the authors' 0.1
    /// lets a running touchdown land Bolt's CoM 0.1 m above the foot).
    pub min_com_height: f64,
    /// Highest CoM height above the stance foot (27), (28), (29) [m] (default: 0.4).
    pub max_com_height: f64,
    /// Cost weights (30a).
    pub weights: Weights,
    /// How a terrain map's footholds are used.
    pub footholds: super::footholds::FootholdConfig,
}

impl Default for StepperConfig {
    fn default() -> Self {
        Self {
            dt: 0.001,
            min_stance_time: 0.08,
            max_stance_time: 0.65,
            step_length: [-0.2, 0.2],
            step_width: [0.05, 0.3],
            min_com_height: 0.2,
            max_com_height: 0.4,
            weights: Weights::default(),
            footholds: Default::default(),
        }
    }
}

/// The paper's shortest stance T_min (24) [s], of the authors' demos
/// (`../shared/reference/algorithm-notes.md`): a point mass swings no leg.
pub const PAPER_MIN_STANCE_TIME: f64 = 0.05;

impl StepperConfig {
    /// The same bounds for the point-mass template: the shortest stance goes back to the
    /// paper's, since the 0.08 s default is the robot's swing leg, which a point mass has not.
    pub fn for_template(self) -> Self {
        Self {
            min_stance_time: PAPER_MIN_STANCE_TIME,
            ..self
        }
    }

    /// Checks every field; the stepper refuses a configuration that fails.
    pub fn validate(&self) -> Result<(), RangeError> {
        let check = |name, value, range, ok| Checker::new("stepper").check(name, value, range, ok);
        check(
            "dt",
            self.dt,
            "in (0, 0.05] s",
            self.dt > 0.0 && self.dt <= 0.05,
        )?;
        check(
            "min_stance_time",
            self.min_stance_time,
            "in [dt, max_stance_time)",
            self.min_stance_time >= self.dt && self.min_stance_time < self.max_stance_time,
        )?;
        check(
            "max_stance_time",
            self.max_stance_time,
            "at most 5 s",
            self.max_stance_time <= 5.0,
        )?;
        let [lo, hi] = self.step_length;
        check("step_length[0]", lo, "negative", lo < 0.0)?;
        check("step_length[1]", hi, "positive", hi > 0.0)?;
        let [lo, hi] = self.step_width;
        check("step_width[0]", lo, "below step_width[1]", lo < hi)?;
        check("step_width[1]", hi, "positive", hi > 0.0)?;
        check(
            "min_com_height",
            self.min_com_height,
            "in (0, max_com_height)",
            self.min_com_height > 0.0 && self.min_com_height < self.max_com_height,
        )?;
        check("max_com_height", self.max_com_height, "finite", true)?;
        let w = &self.weights;
        for (name, value) in [
            ("weights.step", w.step),
            ("weights.stance_time", w.stance_time),
            ("weights.stance_time_flight", w.stance_time_flight),
            ("weights.flight_time", w.flight_time),
            ("weights.dcm_offset", w.dcm_offset),
            ("weights.slack", w.slack),
        ] {
            check(name, value, "positive", value > 0.0)?;
        }
        check(
            "weights.slack_linear",
            w.slack_linear,
            "non-negative",
            w.slack_linear >= 0.0,
        )?;
        self.footholds.validate()
    }
}
