//! Progress profile of one segment: a cosine-ramped trapezoid.
//!
//! Progress `s` runs from 0 to 1 over the segment's duration `T = T_c + r`,
//! where `T_c` is the cruise time (the time the segment would take at its
//! full speed) and `r` the ramp time. The rate `s'` rises from 0 to `1/T_c`
//! as `(1 - cos(pi t / r)) / 2` over the first `r` seconds, stays at `1/T_c`,
//! and falls back to 0 symmetrically over the last `r` seconds. Each ramp
//! covers exactly half of what full speed would cover in `r`, so the segment
//! still ends exactly at its keyframe. Needs `T_c >= r` (the two ramps must
//! not overlap). With `r = 0` the profile is a plain constant rate.

use std::f64::consts::PI;

/// A cosine-ramped trapezoidal progress profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Profile {
    /// Cruise time `T_c` (s), > 0.
    pub cruise_s: f64,
    /// Ramp time `r` (s), `0 <= r <= T_c`.
    pub ramp_s: f64,
}

impl Profile {
    /// Total duration `T_c + r`.
    pub fn duration(&self) -> f64 {
        self.cruise_s + self.ramp_s
    }

    /// Progress in `[0, 1]` at local time `t` (clamped to the segment).
    pub fn s(&self, t: f64) -> f64 {
        let total = self.duration();
        let t = t.clamp(0.0, total);
        let c = 1.0 / self.cruise_s;
        let r = self.ramp_s;
        if r <= 0.0 {
            return (c * t).clamp(0.0, 1.0);
        }
        let ramp_up = |t: f64| c * (t / 2.0 - r / (2.0 * PI) * (PI * t / r).sin());
        let s = if t < r {
            ramp_up(t)
        } else if t <= total - r {
            c * (r / 2.0 + (t - r))
        } else {
            1.0 - ramp_up(total - t)
        };
        s.clamp(0.0, 1.0)
    }

    /// Rate `ds/dt` at local time `t` (0 outside the segment).
    pub fn ds_dt(&self, t: f64) -> f64 {
        let total = self.duration();
        if !(0.0..=total).contains(&t) {
            return 0.0;
        }
        let c = 1.0 / self.cruise_s;
        let r = self.ramp_s;
        if r <= 0.0 {
            return c;
        }
        let ramp = |t: f64| c * 0.5 * (1.0 - (PI * t / r).cos());
        if t < r {
            ramp(t)
        } else if t <= total - r {
            c
        } else {
            ramp(total - t)
        }
    }
}
