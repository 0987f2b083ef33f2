//! Bucket trajectories in the x-z plane (paper Sections 3 and 4.1).
//!
//! Conventions (see `docs/trajectories.md`):
//! * world: `x` is the direction the loader drives into the pile, `z` is up;
//!   2-D vectors are `DVec2 { x, y: z }`;
//! * the bucket frame has its origin at the lip (cutting edge) and, at angle
//!   0, the world's axes: the bottom runs from the lip back to the heel at
//!   `(-bottom_length, 0)`;
//! * the bucket angle `theta` is counter-clockwise in the x-z plane drawn
//!   with x to the right and z up: positive `theta` raises the lip relative
//!   to the heel (tilted back / curled up). In 3-D (right-handed x, y, z)
//!   that is a rotation by `-theta` about `+y` ([`Trajectory::rotation`]);
//! * a point `p` of the bucket frame is at `lip + R(theta) p` in the world.
//!
//! A trajectory is a list of segments between keyframes. In each segment a
//! pivot point of the bucket (the lip, or the heel for pure tilts) moves on
//! a straight line while the angle changes linearly, both driven by the
//! same cosine-ramped trapezoidal progress profile ([`profile`]), so the
//! velocity is zero at every keyframe and never jumps.

mod keyframes;
mod profile;
mod report;
mod segment;
mod spec;
pub mod swept;
#[cfg(test)]
mod tests;

use glam::{DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use keyframes::*;
use profile::Profile;
pub use report::{KeyframeRecord, OptimisedRecord, PhaseSpan, TrajectoryReport};
use segment::*;
pub use spec::*;
pub use swept::{OptimisedGeometry, optimised_geometry};

/// The paper's bucket: horizontal bottom length (m).
pub const PAPER_BOTTOM_LENGTH_M: f64 = 0.09;
/// The paper's bucket capacity V0 (m^3).
pub const PAPER_CAPACITY_M3: f64 = 5.38e-4;
/// The paper's bucket inner width d_w (m).
pub const PAPER_WIDTH_M: f64 = 0.103;
/// The paper's maximum lift height H_max (m).
pub const PAPER_H_MAX_M: f64 = 0.2;
/// The paper's angle of repose beta (degrees).
pub const PAPER_REPOSE_DEG: f64 = 36.9;

/// Tolerance (m) for "on the surface" / "on the floor" checks.
const GEOM_EPS_M: f64 = 1e-9;

/// Why a trajectory was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("`{name}` must be positive and finite, got {value}")]
    NonPositive { name: &'static str, value: f64 },
    #[error("`{name}` = {value} is invalid: {reason}")]
    Invalid {
        name: &'static str,
        value: f64,
        reason: String,
    },
    #[error(
        "start lip ({x:.4}, {z:.4}) m is inside the pile: the pile surface at z = {z:.4} m is at x = {surface_x:.4} m"
    )]
    StartInsidePile { x: f64, z: f64, surface_x: f64 },
    #[error("start lip z = {z:.4} m is below the floor z = {floor_z:.4} m")]
    StartBelowFloor { z: f64, floor_z: f64 },
    #[error(
        "start lip z = {z:.4} m is above the pile's crest z = {crest_z:.4} m: there is no slope to insert into"
    )]
    StartAboveCrest { z: f64, crest_z: f64 },
    #[error(
        "optimised trajectory exceeds H_max: l = {l_m:.4} m gives L = {big_l_m:.4} m, h = {h_m:.4} m, h + L sin(beta) = {top_m:.4} m > H_max = {h_max_m:.4} m; admissible l: {}",
        admissible(*l_min_m, *l_max_m)
    )]
    ExceedsHmax {
        l_m: f64,
        big_l_m: f64,
        h_m: f64,
        top_m: f64,
        h_max_m: f64,
        l_min_m: Option<f64>,
        l_max_m: f64,
    },
    #[error(
        "`l_m` = {l_m:.4} m is too deep: the lift triangle alone holds more than the capacity (L would be <= 0); l must be < {l_max_m:.4} m"
    )]
    InsertionTooDeep { l_m: f64, l_max_m: f64 },
    #[error(
        "unreachable keyframe: phase `{phase}` takes the lip to z = {z:.4} m, above the pile's crest z = {crest_z:.4} m, where the slope the trajectory follows ends"
    )]
    BeyondCrest { phase: String, z: f64, crest_z: f64 },
    #[error(
        "unreachable keyframe: in phase `{phase}` at t = {t_s:.3} s the bucket's {point} is at z = {z:.4} m, below the floor z = {floor_z:.4} m"
    )]
    BelowFloor {
        phase: String,
        point: &'static str,
        t_s: f64,
        z: f64,
        floor_z: f64,
    },
    #[error(
        "`ramp_s` = {ramp_s} s is longer than phase `{phase}` allows: its cruise time is {cruise_s:.4} s (ramp must be <= cruise time)"
    )]
    RampTooLong {
        phase: String,
        ramp_s: f64,
        cruise_s: f64,
    },
    /// The `phases` list of a `keyframes` trajectory as a whole.
    #[error("`phases`: {reason}")]
    Phases { reason: String },
    /// One phase of a `keyframes` trajectory (`index` from 0, as in the
    /// scene's JSON path); `field` is the value at fault, if one is.
    #[error("phase {index} of the keyframes: {reason}")]
    Phase {
        index: usize,
        field: Option<&'static str>,
        reason: String,
    },
}

/// Most phases one `keyframes` trajectory may have (each is a snapshot and
/// a keyframe in the summary; more is a path sampled, not scripted).
pub const MAX_KEYFRAME_PHASES: usize = 200;

/// Largest bucket angle (deg, either way) a `keyframes` trajectory may
/// reach: beyond it the bucket is upside down.
pub const MAX_KEYFRAME_ANGLE_DEG: f64 = 90.0;

fn admissible(l_min: Option<f64>, l_max: f64) -> String {
    match l_min {
        Some(l_min) if l_min < l_max => format!("{l_min:.4} m <= l < {l_max:.4} m"),
        _ => "none (no insertion depth satisfies both V = V0 and H_max)".to_string(),
    }
}

/// A built trajectory: evaluate the lip, angle and their rates at any time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    method: &'static str,
    segments: Vec<Segment>,
    keyframes: Vec<Keyframe>,
    bottom_length_m: f64,
    pile: PileGeometry,
    speeds: Speeds,
    optimised: Option<OptimisedGeometry>,
}

impl Trajectory {
    /// Build the trajectory of `spec`, starting at `start_lip` with the
    /// bucket's bottom parallel to the floor (angle 0).
    pub fn build(
        spec: &TrajectorySpec,
        pile: &PileGeometry,
        speeds: &Speeds,
        start_lip: DVec2,
        bottom_length_m: f64,
    ) -> Result<Self, TrajectoryError> {
        Self::build_with_pivots(
            spec,
            pile,
            speeds,
            start_lip,
            bottom_length_m,
            BucketPivots::of_bottom(bottom_length_m),
        )
    }

    /// As [`Trajectory::build`], with the bucket's own heel and hinge
    /// (bucket frame) to turn about.
    pub fn build_with_pivots(
        spec: &TrajectorySpec,
        pile: &PileGeometry,
        speeds: &Speeds,
        start_lip: DVec2,
        bottom_length_m: f64,
        pivots: BucketPivots,
    ) -> Result<Self, TrajectoryError> {
        pile.validate()?;
        speeds.validate()?;
        positive("bottom_length_m", bottom_length_m)?;
        finite("start_lip.x", start_lip.x)?;
        finite("start_lip.z", start_lip.y)?;
        if start_lip.y < pile.floor_z_m - GEOM_EPS_M {
            return Err(TrajectoryError::StartBelowFloor {
                z: start_lip.y,
                floor_z: pile.floor_z_m,
            });
        }
        if start_lip.y > pile.crest_z() + GEOM_EPS_M {
            return Err(TrajectoryError::StartAboveCrest {
                z: start_lip.y,
                crest_z: pile.crest_z(),
            });
        }
        let surface_x = pile.surface_x(start_lip.y);
        if start_lip.x > surface_x + GEOM_EPS_M {
            return Err(TrajectoryError::StartInsidePile {
                x: start_lip.x,
                z: start_lip.y,
                surface_x,
            });
        }
        let beta = pile.beta_rad();
        finite("heel.x", pivots.heel.x)?;
        finite("heel.z", pivots.heel.y)?;
        finite("hinge.x", pivots.hinge.x)?;
        finite("hinge.z", pivots.hinge.y)?;
        let at = |p: PhasePivot| pivots.point(p);
        let mut b = Builder::new(speeds, start_lip);
        // Approach: horizontally up to the surface (point A), if not there.
        b.forward("approach", DVec2::new(surface_x - start_lip.x, 0.0), 0.0)?;
        let mut optimised = None;
        match *spec {
            TrajectorySpec::OneStep {
                insert_m,
                tilt_deg,
                lift_m,
                pivot,
            } => {
                let insert = positive("insert_m", insert_m.unwrap_or(bottom_length_m))?;
                let tilt = tilt_angle("tilt_deg", tilt_deg)?;
                let lift = positive("lift_m", lift_m)?;
                b.forward("insert", DVec2::new(insert, 0.0), 0.0)?;
                b.tilt("tilt", at(pivot), tilt)?;
                b.lift("lift", lift, 0.0)?;
            }
            TrajectorySpec::StepByStep {
                step_insert_m,
                step_tilt_deg,
                steps,
                final_tilt_deg,
                lift_m,
                pivot,
                return_pivot,
            } => {
                let insert = positive(
                    "step_insert_m",
                    step_insert_m.unwrap_or(bottom_length_m / 3.0),
                )?;
                let step_tilt = tilt_angle("step_tilt_deg", step_tilt_deg)?;
                positive("steps", steps as f64)?;
                let tilt = tilt_angle("final_tilt_deg", final_tilt_deg)?;
                let lift = positive("lift_m", lift_m)?;
                // "raised by a certain angle and next rotated back to
                // horizontal direction, finally repeat": tilt up about
                // `pivot`, back about `return_pivot` (the lip: every step
                // leaves the bucket higher by the lip's rise; the heel: the
                // bottom comes back down onto the ore that ran under the
                // raised lip, which a rigid prescribed bucket crushes
                // against the floor).
                for i in 1..=steps {
                    b.forward(&format!("step{i}_insert"), DVec2::new(insert, 0.0), 0.0)?;
                    b.tilt(&format!("step{i}_tilt_up"), at(pivot), step_tilt)?;
                    b.tilt(&format!("step{i}_tilt_back"), at(return_pivot), -step_tilt)?;
                }
                b.tilt("tilt", at(pivot), tilt)?;
                b.lift("lift", lift, 0.0)?;
            }
            TrajectorySpec::Excavation {
                insert_m,
                tilt_deg,
                lift_m,
                pivot,
                boom_pin_m,
            } => {
                let insert = positive("insert_m", insert_m.unwrap_or(bottom_length_m / 3.0))?;
                let tilt = tilt_angle("tilt_deg", tilt_deg)?;
                let lift = positive("lift_m", lift_m)?;
                b.forward("insert", DVec2::new(insert, 0.0), 0.0)?;
                match boom_pin_m {
                    None => b.lift_about("lift_tilt", at(pivot), lift, tilt)?,
                    Some(pin) => {
                        let pin_rel = DVec2::from_array(pin);
                        let sweep = boom_sweep_for_lift(pin_rel, lift)?;
                        let speed = b.speeds.lift_m_s;
                        let combined = b.speeds.combined;
                        b.swing(
                            "lift_tilt",
                            at(pivot),
                            pin_rel,
                            sweep,
                            tilt,
                            speed,
                            combined,
                        )?;
                    }
                }
            }
            TrajectorySpec::Coordinated {
                insert_m,
                advance_m,
                tilt_deg,
                lift_m,
                pivot,
                advance_tilt_deg,
            } => {
                let insert = positive("insert_m", insert_m.unwrap_or(bottom_length_m / 3.0))?;
                let advance = positive("advance_m", advance_m)?;
                let tilt = tilt_angle("tilt_deg", tilt_deg)?;
                let lift = positive("lift_m", lift_m)?;
                let advance_tilt = match advance_tilt_deg {
                    None => beta.min(tilt),
                    Some(a) if a.is_finite() && (0.0..=tilt_deg).contains(&a) => a.to_radians(),
                    Some(a) => {
                        return Err(TrajectoryError::Invalid {
                            name: "advance_tilt_deg",
                            value: a,
                            reason: format!(
                                "the curl while advancing must lie in 0..={tilt_deg} (tilt_deg)"
                            ),
                        });
                    }
                };
                b.forward("insert", DVec2::new(insert, 0.0), 0.0)?;
                let dir = DVec2::new(beta.cos(), beta.sin());
                b.push_tied(
                    "advance_tilt",
                    at(pivot),
                    advance * dir,
                    advance_tilt,
                    b.speeds.forward_m_s,
                )?;
                check_crest(&b, pile)?;
                b.lift("lift", lift, tilt - advance_tilt)?;
            }
            TrajectorySpec::Optimised {
                l_m,
                capacity_m3,
                width_m,
                h_max_m,
                tilt_deg,
                pivot,
            } => {
                positive("l_m", l_m)?;
                positive("capacity_m3", capacity_m3)?;
                positive("width_m", width_m)?;
                positive("h_max_m", h_max_m)?;
                let tilt = tilt_angle("tilt_deg", tilt_deg)?;
                let g = optimised_geometry(l_m, beta, capacity_m3, width_m, h_max_m)?;
                b.forward("phase1_insert", DVec2::new(g.l_m, 0.0), 0.0)?;
                let dir = DVec2::new(beta.cos(), beta.sin());
                b.forward("phase2_slope", g.big_l_m * dir, 0.0)?;
                b.lift_about("phase3_tilt_lift", at(pivot), g.h_m, tilt)?;
                check_crest(&b, pile)?;
                optimised = Some(g);
            }
            TrajectorySpec::Keyframes { ref phases } => {
                keyframe_phases(&mut b, phases, &pivots)?;
            }
        }
        let traj = Self {
            method: spec.method(),
            segments: b.segments,
            keyframes: b.keyframes,
            bottom_length_m,
            pile: *pile,
            speeds: *speeds,
            optimised,
        };
        traj.check_floor()?;
        log::debug!(
            "built {} trajectory: {} phases, {:.3} s",
            traj.method,
            traj.segments.len(),
            traj.duration_s()
        );
        Ok(traj)
    }

    /// Refuse trajectories whose lip or heel dips below the floor.
    fn check_floor(&self) -> Result<(), TrajectoryError> {
        let floor = self.pile.floor_z_m;
        let heel = DVec2::new(-self.bottom_length_m, 0.0);
        for seg in &self.segments {
            for i in 0..=64 {
                let t = seg.t0 + (seg.t1() - seg.t0) * i as f64 / 64.0;
                let (lip, angle, _, _) = seg.state(t);
                for (point, z) in [("lip", lip.y), ("heel", lip.y + rot(angle, heel).y)] {
                    if z < floor - 1e-7 {
                        return Err(TrajectoryError::BelowFloor {
                            phase: seg.name.clone(),
                            point,
                            t_s: t,
                            z,
                            floor_z: floor,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Method name (snake_case).
    pub fn method(&self) -> &'static str {
        self.method
    }
    /// Keyframes: the start pose and the pose at the end of every phase.
    pub fn keyframes(&self) -> &[Keyframe] {
        &self.keyframes
    }
    /// The optimised method's geometry (l, L, h, ...), if this is one.
    pub fn optimised_geometry(&self) -> Option<&OptimisedGeometry> {
        self.optimised.as_ref()
    }
    /// Total duration (s).
    pub fn duration_s(&self) -> f64 {
        self.segments.last().map_or(0.0, Segment::t1)
    }

    fn state(&self, t: f64) -> (DVec2, f64, DVec2, f64) {
        let Some(first) = self.segments.first() else {
            let k = &self.keyframes[0];
            return (k.lip, k.angle_rad, DVec2::ZERO, 0.0);
        };
        if t <= first.t0 {
            let (lip, a, _, _) = first.state(first.t0);
            return (lip, a, DVec2::ZERO, 0.0);
        }
        let i = self.segments.partition_point(|s| s.t1() < t);
        match self.segments.get(i) {
            Some(seg) => seg.state(t),
            None => {
                let last = self.segments.last().unwrap_or(first);
                let (lip, a, _, _) = last.state(last.t1());
                (lip, a, DVec2::ZERO, 0.0)
            }
        }
    }

    /// Lip position (m) at time `t` (held constant outside `[0, duration]`).
    pub fn lip(&self, t: f64) -> DVec2 {
        self.state(t).0
    }
    /// Bucket angle (rad, counter-clockwise = tilted back) at `t`.
    pub fn angle(&self, t: f64) -> f64 {
        self.state(t).1
    }
    /// Lip velocity (m/s) at `t`.
    pub fn lip_velocity(&self, t: f64) -> DVec2 {
        self.state(t).2
    }
    /// Angular velocity (rad/s, counter-clockwise positive) at `t`.
    pub fn angular_velocity(&self, t: f64) -> f64 {
        self.state(t).3
    }
    /// World position of the bucket-frame point `p` and the bucket angle.
    pub fn pose_about(&self, p: DVec2, t: f64) -> (DVec2, f64) {
        let (lip, a, _, _) = self.state(t);
        (lip + rot(a, p), a)
    }
    /// World velocity of the bucket-frame point `p` at `t`.
    pub fn point_velocity(&self, p: DVec2, t: f64) -> DVec2 {
        let (_, a, v, w) = self.state(t);
        v + w * drot(a, p)
    }
    /// 3-D rotation of the bucket at `t` (x, y, z right-handed, y across
    /// the bucket): `-theta` about `+y`.
    pub fn rotation(&self, t: f64) -> DQuat {
        DQuat::from_rotation_y(-self.angle(t))
    }
    /// 3-D lip position at `t` with the given `y` (the bucket's mid-plane).
    pub fn lip3(&self, t: f64, y: f64) -> DVec3 {
        let l = self.lip(t);
        DVec3::new(l.x, y, l.y)
    }
    /// 3-D angular velocity vector (rad/s) at `t`: `(0, -omega, 0)`.
    pub fn angular_velocity3(&self, t: f64) -> DVec3 {
        DVec3::new(0.0, -self.angular_velocity(t), 0.0)
    }

    /// Phase starts (name, t_s) plus ("end", duration): snapshot times.
    pub fn phase_times(&self) -> Vec<(String, f64)> {
        let mut v: Vec<(String, f64)> = self
            .segments
            .iter()
            .map(|s| (s.name.clone(), s.t0))
            .collect();
        v.push(("end".into(), self.duration_s()));
        v
    }
}
