//! The pieces a trajectory is made of (straight moves, tilts about a
//! pivot, a boom's arc) and the builder that lays them end to end.

use super::*;

/// One segment: the bucket-frame point `pivot_b` moves from `pivot0` to
/// `pivot1` (world) while the angle goes from `angle0` to `angle1`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Segment {
    pub(super) name: String,
    pub(super) t0: f64,
    pub(super) profile: Profile,
    pub(super) pivot_b: DVec2,
    pub(super) pivot0: DVec2,
    pub(super) pivot1: DVec2,
    pub(super) angle0: f64,
    pub(super) angle1: f64,
    /// The pivot on a boom's arc instead of a line.
    pub(super) arc: Option<BoomArc>,
    /// The turn's own progress when it runs at its own rate beside the
    /// move ([`CombinedMotion::OwnRates`]); None: it follows `profile`.
    pub(super) turn_profile: Option<Profile>,
}

/// A boom's arc: the pivot turns by `sweep` (rad, counter-clockwise) about
/// the boom's pin `pin` (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BoomArc {
    pub(super) pin: DVec2,
    pub(super) sweep: f64,
}

/// Rotation by `theta` counter-clockwise in the x-z plane.
pub(super) fn rot(theta: f64, p: DVec2) -> DVec2 {
    let (s, c) = theta.sin_cos();
    DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// d/dtheta of `rot(theta, p)`.
pub(super) fn drot(theta: f64, p: DVec2) -> DVec2 {
    let (s, c) = theta.sin_cos();
    DVec2::new(-s * p.x - c * p.y, c * p.x - s * p.y)
}

impl Segment {
    pub(super) fn t1(&self) -> f64 {
        let turn = self.turn_profile.map_or(0.0, |p| p.duration());
        self.t0 + self.profile.duration().max(turn)
    }
    pub(super) fn state(&self, t: f64) -> (DVec2, f64, DVec2, f64) {
        if let Some(turn) = self.turn_profile {
            return self.state_own_rates(t, turn);
        }
        let tl = t - self.t0;
        let s = self.profile.s(tl);
        let sd = self.profile.ds_dt(tl);
        let da = self.angle1 - self.angle0;
        let angle = self.angle0 + s * da;
        // (the straight move's expressions as they always were, so that its
        // paths stay the same to the last bit)
        let (lip, lip_v) = match self.arc {
            None => {
                let dp = self.pivot1 - self.pivot0;
                (
                    self.pivot0 + s * dp - rot(angle, self.pivot_b),
                    sd * (dp - da * drot(angle, self.pivot_b)),
                )
            }
            Some(BoomArc { pin, sweep }) => {
                let r0 = self.pivot0 - pin;
                (
                    pin + rot(s * sweep, r0) - rot(angle, self.pivot_b),
                    sd * (sweep * drot(s * sweep, r0) - da * drot(angle, self.pivot_b)),
                )
            }
        };
        (lip, angle, lip_v, sd * da)
    }

    /// The state when the move follows `profile` and the turn `turn`, each
    /// from the segment's start.
    fn state_own_rates(&self, t: f64, turn: Profile) -> (DVec2, f64, DVec2, f64) {
        let tl = t - self.t0;
        let (s, sd) = (self.profile.s(tl), self.profile.ds_dt(tl));
        let (u, ud) = (turn.s(tl), turn.ds_dt(tl));
        let da = self.angle1 - self.angle0;
        let angle = self.angle0 + u * da;
        let (pivot, pivot_v) = match self.arc {
            None => {
                let dp = self.pivot1 - self.pivot0;
                (self.pivot0 + s * dp, sd * dp)
            }
            Some(BoomArc { pin, sweep }) => {
                let r0 = self.pivot0 - pin;
                (pin + rot(s * sweep, r0), sd * sweep * drot(s * sweep, r0))
            }
        };
        (
            pivot - rot(angle, self.pivot_b),
            angle,
            pivot_v - ud * da * drot(angle, self.pivot_b),
            ud * da,
        )
    }
}

pub(super) struct Builder<'a> {
    pub(super) speeds: &'a Speeds,
    pub(super) lip: DVec2,
    pub(super) angle: f64,
    pub(super) t: f64,
    pub(super) segments: Vec<Segment>,
    pub(super) keyframes: Vec<Keyframe>,
}

impl<'a> Builder<'a> {
    pub(super) fn new(speeds: &'a Speeds, lip: DVec2) -> Self {
        Self {
            speeds,
            lip,
            angle: 0.0,
            t: 0.0,
            segments: Vec::new(),
            keyframes: vec![Keyframe {
                t_s: 0.0,
                lip,
                angle_rad: 0.0,
                phase: "start".into(),
            }],
        }
    }

    /// Move `pivot_b` by `dpivot` at `speed` while turning by `dangle`.
    pub(super) fn push(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        speed: f64,
    ) -> Result<(), TrajectoryError> {
        let combined = self.speeds.combined;
        self.push_as(name, pivot_b, dpivot, dangle, speed, combined)
    }

    /// Move `pivot_b` by `dpivot` at `speed` while turning by `dangle` at
    /// the rate the move sets, under either [`CombinedMotion`]: for a turn
    /// whose angle is tied to the distance moved (coordinated's advance,
    /// the lip on the slope line curling to the slope's angle: at the
    /// tilt's own rate the curl would run ahead of the advance and swing
    /// the heel below the floor, docs/trajectories.md).
    pub(super) fn push_tied(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        speed: f64,
    ) -> Result<(), TrajectoryError> {
        self.push_as(
            name,
            pivot_b,
            dpivot,
            dangle,
            speed,
            CombinedMotion::EndTogether,
        )
    }

    /// [`Builder::push`] with the phase's own [`CombinedMotion`] in place
    /// of the scene's (a keyframes phase's `combined`).
    pub(super) fn push_as(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        speed: f64,
        combined: CombinedMotion,
    ) -> Result<(), TrajectoryError> {
        let (move_s, turn_s) = (
            dpivot.length() / speed,
            dangle.abs() / self.speeds.tilt_rad_s,
        );
        self.push_rated(
            name,
            pivot_b,
            dpivot,
            dangle,
            (move_s, turn_s, combined),
            None,
        )
    }

    /// Swing `pivot_b` on a boom's arc about the pin at `pin_rel` from it
    /// (world axes) by `sweep` (rad, counter-clockwise) at `speed` along
    /// the arc while turning by `dangle`, the two timed by `combined`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn swing(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        pin_rel: DVec2,
        sweep: f64,
        dangle: f64,
        speed: f64,
        combined: CombinedMotion,
    ) -> Result<(), TrajectoryError> {
        let arc_length = sweep.abs() * pin_rel.length();
        let (move_s, turn_s) = (arc_length / speed, dangle.abs() / self.speeds.tilt_rad_s);
        let pin = self.lip + rot(self.angle, pivot_b) + pin_rel;
        let arc = BoomArc { pin, sweep };
        let dpivot = (pin + rot(sweep, -pin_rel)) - (pin - pin_rel);
        self.push_rated(
            name,
            pivot_b,
            dpivot,
            dangle,
            (move_s, turn_s, combined),
            Some(arc),
        )
    }

    /// A phase whose move takes `move_s` and whose turn `turn_s` at their
    /// own speeds: both stretched to the longer (`combined` is
    /// [`CombinedMotion::EndTogether`],
    /// and whenever only one of them moves), or each at its own rate from
    /// the phase's start ([`CombinedMotion::OwnRates`]; the shorter one's
    /// cruise is at least the ramp, so that its two ramps do not overlap).
    fn push_rated(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        (move_s, turn_s, combined): (f64, f64, CombinedMotion),
        arc: Option<BoomArc>,
    ) -> Result<(), TrajectoryError> {
        let cruise = move_s.max(turn_s);
        let both = move_s > 0.0 && turn_s > 0.0 && move_s != turn_s;
        if !(both && combined == CombinedMotion::OwnRates) {
            return self.push_segment(name, pivot_b, dpivot, dangle, cruise, arc);
        }
        let ramp = self.speeds.ramp_s;
        if ramp > cruise {
            return Err(TrajectoryError::RampTooLong {
                phase: name.into(),
                ramp_s: ramp,
                cruise_s: cruise,
            });
        }
        self.push_segment(name, pivot_b, dpivot, dangle, move_s.max(ramp), arc)?;
        let seg = self
            .segments
            .last_mut()
            .expect("a phase of positive length was pushed");
        seg.turn_profile = Some(Profile {
            cruise_s: turn_s.max(ramp),
            ramp_s: ramp,
        });
        // the phase ends with the longer motion
        self.t = seg.t1();
        if let Some(k) = self.keyframes.last_mut() {
            k.t_s = self.t;
        }
        Ok(())
    }

    /// The same swing in a given cruise time.
    pub(super) fn swing_timed(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        pin_rel: DVec2,
        sweep: f64,
        dangle: f64,
        cruise: f64,
    ) -> Result<(), TrajectoryError> {
        let pin = self.lip + rot(self.angle, pivot_b) + pin_rel;
        let arc = BoomArc { pin, sweep };
        let end = pin + rot(sweep, -pin_rel);
        let start = pin - pin_rel;
        self.push_segment(name, pivot_b, end - start, dangle, cruise, Some(arc))
    }

    /// The same move in a given cruise time (the phase lasts cruise + ramp).
    pub(super) fn push_timed(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        cruise: f64,
    ) -> Result<(), TrajectoryError> {
        self.push_segment(name, pivot_b, dpivot, dangle, cruise, None)
    }

    /// A phase: `pivot_b` moves by `dpivot` (on a line, or on `arc`) while
    /// the bucket turns by `dangle`, in `cruise` s plus the ramp.
    pub(super) fn push_segment(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        cruise: f64,
        arc: Option<BoomArc>,
    ) -> Result<(), TrajectoryError> {
        if cruise <= 0.0 {
            return Ok(());
        }
        if self.speeds.ramp_s > cruise {
            return Err(TrajectoryError::RampTooLong {
                phase: name.into(),
                ramp_s: self.speeds.ramp_s,
                cruise_s: cruise,
            });
        }
        let pivot0 = self.lip + rot(self.angle, pivot_b);
        let seg = Segment {
            name: name.into(),
            t0: self.t,
            profile: Profile {
                cruise_s: cruise,
                ramp_s: self.speeds.ramp_s,
            },
            pivot_b,
            pivot0,
            pivot1: pivot0 + dpivot,
            angle0: self.angle,
            angle1: self.angle + dangle,
            arc,
            turn_profile: None,
        };
        self.t = seg.t1();
        self.angle = seg.angle1;
        self.lip = seg.pivot1 - rot(seg.angle1, pivot_b);
        self.keyframes.push(Keyframe {
            t_s: self.t,
            lip: self.lip,
            angle_rad: self.angle,
            phase: name.into(),
        });
        self.segments.push(seg);
        Ok(())
    }

    /// Lip moves by `d` at the forward speed (angle fixed unless `dangle`).
    pub(super) fn forward(
        &mut self,
        name: &str,
        d: DVec2,
        dangle: f64,
    ) -> Result<(), TrajectoryError> {
        self.push(name, DVec2::ZERO, d, dangle, self.speeds.forward_m_s)
    }
    /// Lip moves up by `dz` at the lift speed while turning by `dangle`.
    pub(super) fn lift(&mut self, name: &str, dz: f64, dangle: f64) -> Result<(), TrajectoryError> {
        self.lift_about(name, DVec2::ZERO, dz, dangle)
    }
    /// The bucket-frame point `pivot_b` moves up by `dz` at the lift speed
    /// while the bucket turns about it by `dangle`.
    pub(super) fn lift_about(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dz: f64,
        dangle: f64,
    ) -> Result<(), TrajectoryError> {
        self.push(
            name,
            pivot_b,
            DVec2::new(0.0, dz),
            dangle,
            self.speeds.lift_m_s,
        )
    }
    /// Pure tilt about the bucket-frame point `pivot_b`.
    pub(super) fn tilt(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dangle: f64,
    ) -> Result<(), TrajectoryError> {
        self.push(name, pivot_b, DVec2::ZERO, dangle, 1.0)
    }
}

pub(super) fn finite(name: &'static str, v: f64) -> Result<f64, TrajectoryError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(TrajectoryError::Invalid {
            name,
            value: v,
            reason: "must be finite".into(),
        })
    }
}

pub(super) fn positive(name: &'static str, v: f64) -> Result<f64, TrajectoryError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(TrajectoryError::NonPositive { name, value: v })
    }
}

pub(super) fn tilt_angle(name: &'static str, deg: f64) -> Result<f64, TrajectoryError> {
    positive(name, deg)?;
    if deg > 90.0 {
        return Err(TrajectoryError::Invalid {
            name,
            value: deg,
            reason: "tilt must be at most 90 degrees".into(),
        });
    }
    Ok(deg.to_radians())
}
