//! Seconds and steps: the one place a time becomes a step count, with the
//! rounding each use needs (a duration is covered, an event falls on the
//! nearest step, an interval is at least one step).

/// A time step, and the conversions between seconds and steps at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// the time step, s
    pub dt: f64,
}

impl Clock {
    pub fn new(dt: f64) -> Self {
        Self { dt }
    }

    /// The steps a run of `duration_s` takes: enough to cover it (rounded up).
    pub fn steps_to_cover(&self, duration_s: f64) -> f64 {
        (duration_s / self.dt).ceil()
    }

    /// The step nearest to time `t_s` from the start (an event's step).
    pub fn step_nearest(&self, t_s: f64) -> u64 {
        (t_s / self.dt).round() as u64
    }

    /// The steps of a repeating interval of `interval_s`: the nearest count,
    /// at least one.
    pub fn interval_steps(&self, interval_s: f64) -> u64 {
        self.step_nearest(interval_s).max(1)
    }

    /// The time after `steps` steps, s.
    pub fn time_at(&self, steps: u64) -> f64 {
        steps as f64 * self.dt
    }

    /// How many steps `span_s` is, not rounded (for a check against a limit).
    pub fn steps_in(&self, span_s: f64) -> f64 {
        span_s / self.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_are_covered_events_rounded_intervals_at_least_a_step() {
        // a step of a quarter second, exact in binary
        let c = Clock::new(0.25);
        assert_eq!(c.steps_to_cover(1.0), 4.0);
        assert_eq!(
            c.steps_to_cover(1.01),
            5.0,
            "a part step more is a step more"
        );
        assert_eq!(c.step_nearest(1.1), 4);
        assert_eq!(c.step_nearest(1.2), 5);
        assert_eq!(c.interval_steps(0.01), 1, "an interval is at least a step");
        assert_eq!(c.interval_steps(0.6), 2);
        assert_eq!(c.time_at(6), 1.5);
        assert_eq!(c.steps_in(0.75), 3.0);
    }
}
