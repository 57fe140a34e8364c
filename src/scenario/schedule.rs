//! A scenario's events, handed out on time: the one schedule that every loop over a scenario
//! uses (headless runs, the viewer, the push sweep's template runs).

use super::{EventSpec, Scenario};

/// A scenario's events in time order, handed out when their time comes.
pub struct EventSchedule {
    events: Vec<EventSpec>,
    next: usize,
}

impl EventSchedule {
    /// The events of `scenario`, from its start.
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            events: scenario.events(),
            next: 0,
        }
    }

    /// The next event due at `now` (within half a control period `dt`), once each.
    pub fn next_due(&mut self, now: f64, dt: f64) -> Option<&EventSpec> {
        let event = self.events.get(self.next)?;
        if event.time() > now + 0.5 * dt {
            return None;
        }
        self.next += 1;
        Some(event)
    }
}
