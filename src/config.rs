//! One range check for every configuration (gait, stepper, simulation, whole-body control,
//! velocity trim): a value outside its legal range is refused with its section, its name as in
//! the scenario file, its value and the range in words. Nothing is clamped silently.

/// A configuration value outside its legal range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{section} parameter `{name}` = {value} is invalid: it must be {range}")]
pub struct RangeError {
    /// The configuration it belongs to: "gait", "stepper", "simulation", "wbc", "trim",
    /// "capability", "scenario", "expect", or an event's kind ("ball event").
    pub section: &'static str,
    /// The parameter's name as in the scenario file, e.g. `inverse_dynamics.normal_min`.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// The legal range, in words.
    pub range: &'static str,
}

/// The checks of one section.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Checker {
    section: &'static str,
}

impl Checker {
    /// Checks for `section`.
    pub const fn new(section: &'static str) -> Self {
        Self { section }
    }

    /// Ok when `value` is finite and `ok`; else the error that names it and `range`.
    pub fn check(
        self,
        name: &'static str,
        value: f64,
        range: &'static str,
        ok: bool,
    ) -> Result<(), RangeError> {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(RangeError {
                section: self.section,
                name,
                value,
                range,
            })
        }
    }
}
