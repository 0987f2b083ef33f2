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

mod profile;
mod report;
pub mod swept;
#[cfg(test)]
mod tests;

use glam::{DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use profile::Profile;
pub use report::{KeyframeRecord, OptimisedRecord, PhaseSpan, TrajectoryReport};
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

/// The pile's front: a straight slope at the angle of repose from the toe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileGeometry {
    /// x where the pile's slope meets the floor (m).
    pub toe_x_m: f64,
    /// Floor height (m).
    pub floor_z_m: f64,
    /// Angle of repose beta (degrees).
    pub repose_deg: f64,
    /// Crest height above the floor (m).
    pub crest_height_m: f64,
}

impl Default for PileGeometry {
    fn default() -> Self {
        Self {
            toe_x_m: 0.0,
            floor_z_m: 0.0,
            repose_deg: PAPER_REPOSE_DEG,
            crest_height_m: 0.22,
        }
    }
}

impl PileGeometry {
    /// beta in radians.
    pub fn beta_rad(&self) -> f64 {
        self.repose_deg.to_radians()
    }
    /// x of the slope surface at height `z` (valid between floor and crest).
    pub fn surface_x(&self, z: f64) -> f64 {
        self.toe_x_m + (z - self.floor_z_m) / self.beta_rad().tan()
    }
    /// Height of the crest (m, world).
    pub fn crest_z(&self) -> f64 {
        self.floor_z_m + self.crest_height_m
    }
    fn validate(&self) -> Result<(), TrajectoryError> {
        finite("pile.toe_x_m", self.toe_x_m)?;
        finite("pile.floor_z_m", self.floor_z_m)?;
        positive("pile.crest_height_m", self.crest_height_m)?;
        positive("pile.repose_deg", self.repose_deg)?;
        if self.repose_deg >= 90.0 {
            return Err(TrajectoryError::Invalid {
                name: "pile.repose_deg",
                value: self.repose_deg,
                reason: "must be below 90 degrees".into(),
            });
        }
        Ok(())
    }
}

/// Drive speeds. Defaults follow the paper's assumption 4 (forward, tilt
/// and lift speeds equal): `tilt_rad_s = forward_m_s / bottom_length` so
/// that, tilting about the heel, the lip moves at the forward speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Speeds {
    /// Forward (insertion / advance) speed of the lip (m/s).
    pub forward_m_s: f64,
    /// Tilt rate (rad/s).
    pub tilt_rad_s: f64,
    /// Lift speed of the lip (m/s).
    pub lift_m_s: f64,
    /// Velocity ramp time at the start and end of every segment (s), >= 0.
    pub ramp_s: f64,
}

impl Default for Speeds {
    fn default() -> Self {
        Self::equal(0.1, PAPER_BOTTOM_LENGTH_M, 0.05)
    }
}

impl Speeds {
    /// All three speeds equal in lip terms (paper assumption 4).
    pub fn equal(speed_m_s: f64, bottom_length_m: f64, ramp_s: f64) -> Self {
        Self {
            forward_m_s: speed_m_s,
            tilt_rad_s: speed_m_s / bottom_length_m,
            lift_m_s: speed_m_s,
            ramp_s,
        }
    }
    fn validate(&self) -> Result<(), TrajectoryError> {
        positive("speeds.forward_m_s", self.forward_m_s)?;
        positive("speeds.tilt_rad_s", self.tilt_rad_s)?;
        positive("speeds.lift_m_s", self.lift_m_s)?;
        if !(self.ramp_s.is_finite() && self.ramp_s >= 0.0) {
            return Err(TrajectoryError::Invalid {
                name: "speeds.ramp_s",
                value: self.ramp_s,
                reason: "must be finite and >= 0".into(),
            });
        }
        Ok(())
    }
}

fn d_tilt() -> f64 {
    45.0
}
fn d_lift() -> f64 {
    0.15
}
fn d_step_tilt() -> f64 {
    15.0
}
fn d_steps() -> u32 {
    3
}
fn d_advance() -> f64 {
    0.15
}
fn d_coord_lift() -> f64 {
    0.1
}
fn d_l() -> f64 {
    0.06
}
fn d_v0() -> f64 {
    PAPER_CAPACITY_M3
}
fn d_dw() -> f64 {
    PAPER_WIDTH_M
}
fn d_hmax() -> f64 {
    PAPER_H_MAX_M
}
fn d_heel() -> PhasePivot {
    PhasePivot::Heel
}
fn is_heel(p: &PhasePivot) -> bool {
    *p == PhasePivot::Heel
}
fn is_lip(p: &PhasePivot) -> bool {
    *p == PhasePivot::Lip
}
fn d_hinge() -> PhasePivot {
    PhasePivot::Hinge
}
fn is_hinge(p: &PhasePivot) -> bool {
    *p == PhasePivot::Hinge
}

/// The bucket point a `keyframes` phase moves on a straight line while the
/// bucket turns about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhasePivot {
    /// The lip (cutting edge): insertions, slope runs, lifts.
    #[default]
    Lip,
    /// The heel (the tilt pivot the other methods use: the bucket rocks on
    /// it), for tilts of a bucket resting on the floor.
    Heel,
    /// The bucket's hinge (the pin it turns on at the end of the boom,
    /// `bucket.hinge_m`): the loader curls the bucket about it.
    Hinge,
}

impl PhasePivot {
    /// "lip", "heel", "hinge".
    pub fn name(self) -> &'static str {
        match self {
            Self::Lip => "lip",
            Self::Heel => "heel",
            Self::Hinge => "hinge",
        }
    }
}

/// The bucket-frame points a trajectory turns the bucket about (the lip is
/// the origin): the heel a bucket rocks on, and the hinge it is curled
/// about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BucketPivots {
    /// The heel's pivot: for a heel arc its centre `(-bottom_length,
    /// heel_radius)`, which keeps the arc at the lip's height while the
    /// bucket tilts on it (about the tangent point the arc would dip up to
    /// `heel_radius (1 - cos tilt)` below it).
    pub heel: DVec2,
    /// The hinge pin `(hinge_m[0], hinge_m[1])`.
    pub hinge: DVec2,
}

impl BucketPivots {
    /// For a bucket known only by its bottom length: the heel's tangent
    /// point, and the hinge where the default bucket has it for its bottom
    /// (0.125 m behind and 0.035 m above the lip for a 0.09 m bottom), scaled.
    pub fn of_bottom(bottom_length_m: f64) -> Self {
        Self {
            heel: DVec2::new(-bottom_length_m, 0.0),
            hinge: DVec2::new(-0.125, 0.035) * (bottom_length_m / 0.09),
        }
    }

    /// The bucket-frame point of `pivot`.
    pub fn point(&self, pivot: PhasePivot) -> DVec2 {
        match pivot {
            PhasePivot::Lip => DVec2::ZERO,
            PhasePivot::Heel => self.heel,
            PhasePivot::Hinge => self.hinge,
        }
    }
}

/// One phase of a `keyframes` trajectory: the pivot moves by (`dx_m`,
/// `dz_m`) on a straight line while the bucket angle changes by
/// `turn_deg` (positive tilts back, lip up), both with the ramped profile
/// of every phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// The phase's name in the summary, the snapshots and the logs
    /// (default `phase1`, `phase2`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default)]
    pub dx_m: f64,
    #[serde(default)]
    pub dz_m: f64,
    #[serde(default)]
    pub turn_deg: f64,
    #[serde(default)]
    pub pivot: PhasePivot,
    /// The pivot's cruise speed (default: `speeds.lift_m_s` for a move
    /// straight up or down, `speeds.forward_m_s` otherwise); a turn runs at
    /// `speeds.tilt_rad_s`, and a phase that moves and turns takes the
    /// longer of the two times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// The phase's whole time, ramps included, instead of a speed (a path
    /// timed as it was recorded): the move and the turn then take exactly
    /// this long.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Instead of a straight move, the pivot (the hinge, which the boom
    /// carries) swings on the boom's arc about its pin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boom: Option<BoomSpec>,
}

/// A boom's swing: the loader's arm turns about its pin and carries the
/// bucket's hinge on an arc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoomSpec {
    /// The boom's pin from the pivot at the phase's start (m, x into the
    /// pile, z up): behind and above the hinge on a loader.
    pub pin_m: [f64; 2],
    /// The boom's turn (deg, counter-clockwise: positive raises a pivot in
    /// front of the pin).
    pub turn_deg: f64,
}

/// Phase names the run gives meanings of its own (snapshots, `phase_at`).
const RESERVED_PHASE_NAMES: [&str; 5] = ["start", "approach", "end", "hold", "settled"];

/// The five methods of the paper and `keyframes`, a path of the user's.
/// Serialised internally tagged: `{"method": "optimised", "l_m": 0.06}`;
/// every field has a default but `keyframes`' `phases`. Lengths in m,
/// angles in deg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// Insert horizontally, stop, flip the bucket about its hinge (or
    /// `pivot`), lift.
    OneStep {
        /// Insertion depth past the surface (default: bottom length).
        #[serde(default)]
        insert_m: Option<f64>,
        #[serde(default = "d_tilt")]
        tilt_deg: f64,
        #[serde(default = "d_lift")]
        lift_m: f64,
        /// The point the tilt turns about (default hinge: the paper's "the
        /// bucket is flipped").
        #[serde(default = "d_hinge", skip_serializing_if = "is_hinge")]
        pivot: PhasePivot,
    },
    /// `steps` times: insert, tilt up about the heel, tilt back to 0 about
    /// the lip (or `return_pivot`); then tilt and lift.
    StepByStep {
        /// Insertion per step (default: bottom length / 3).
        #[serde(default)]
        step_insert_m: Option<f64>,
        #[serde(default = "d_step_tilt")]
        step_tilt_deg: f64,
        #[serde(default = "d_steps")]
        steps: u32,
        #[serde(default = "d_tilt")]
        final_tilt_deg: f64,
        #[serde(default = "d_lift")]
        lift_m: f64,
        /// The point each step tilts up about (default heel), and the
        /// final tilt too.
        #[serde(default = "d_heel", skip_serializing_if = "is_heel")]
        pivot: PhasePivot,
        /// The point each step tilts back about (default lip: the bucket
        /// climbs by the lip's rise each step). `heel` with the heel as
        /// `pivot` brings the bottom back down to the floor, the paper's
        /// "rotated back to horizontal direction" read literally; a rigid
        /// prescribed bucket then crushes the ore that ran under the raised
        /// lip against the floor (docs/trajectories.md).
        #[serde(default, skip_serializing_if = "is_lip")]
        return_pivot: PhasePivot,
    },
    /// Insert about a third of the bottom, then lift and tilt together.
    Excavation {
        /// Insertion depth (default: bottom length / 3).
        #[serde(default)]
        insert_m: Option<f64>,
        #[serde(default = "d_tilt")]
        tilt_deg: f64,
        #[serde(default = "d_lift")]
        lift_m: f64,
        /// The point that rises by `lift_m` while the bucket turns about
        /// it (default hinge: the arm lifts the hinge while the bucket is
        /// curled about it).
        #[serde(default = "d_hinge", skip_serializing_if = "is_hinge")]
        pivot: PhasePivot,
        /// The boom's pin from `pivot` at the end of the insert (m, x into
        /// the pile, z up; behind it, x < 0): given, the pivot rises by
        /// `lift_m` on the boom's arc about the pin ("the arm is swung and
        /// the bucket is flipped") instead of on a vertical line.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        boom_pin_m: Option<[f64; 2]>,
    },
    /// Short insertion, then advance parallel to the slope while tilting,
    /// then lift.
    Coordinated {
        /// Initial horizontal insertion (default: bottom length / 3).
        #[serde(default)]
        insert_m: Option<f64>,
        /// Run along the slope direction while tilting.
        #[serde(default = "d_advance")]
        advance_m: f64,
        #[serde(default = "d_tilt")]
        tilt_deg: f64,
        #[serde(default = "d_coord_lift")]
        lift_m: f64,
        /// The point that runs along the slope while the bucket turns
        /// about it (default lip).
        #[serde(default, skip_serializing_if = "is_lip")]
        pivot: PhasePivot,
        /// The curl made while advancing along the slope (deg, at most
        /// `tilt_deg`); the rest is made in the lift. Default: the slope's
        /// angle, so the bottom ends parallel to the slope with the heel on
        /// the lip's cut (a curl past it about a lip on the slope line
        /// drives the heel below the cut, into uncut ore).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        advance_tilt_deg: Option<f64>,
    },
    /// Paper Section 4.1: insert `l`, run `L` along beta, tilt and lift `h`.
    Optimised {
        #[serde(default = "d_l")]
        l_m: f64,
        #[serde(default = "d_v0")]
        capacity_m3: f64,
        #[serde(default = "d_dw")]
        width_m: f64,
        #[serde(default = "d_hmax")]
        h_max_m: f64,
        /// Bucket angle reached at the end of phase 3.
        #[serde(default = "d_tilt")]
        tilt_deg: f64,
        /// The point that rises by h in phase 3 while the bucket turns
        /// about it (default lip).
        #[serde(default, skip_serializing_if = "is_lip")]
        pivot: PhasePivot,
    },
    /// A path of the user's: after the approach to the surface, the phases
    /// in order, each a straight move of the lip (or heel) with a turn.
    Keyframes { phases: Vec<PhaseSpec> },
}

impl TrajectorySpec {
    /// The method's snake_case name.
    pub fn method(&self) -> &'static str {
        match self {
            Self::OneStep { .. } => "one_step",
            Self::StepByStep { .. } => "step_by_step",
            Self::Excavation { .. } => "excavation",
            Self::Coordinated { .. } => "coordinated",
            Self::Optimised { .. } => "optimised",
            Self::Keyframes { .. } => "keyframes",
        }
    }
}

/// A pose at a phase boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframe {
    pub t_s: f64,
    pub lip: DVec2,
    pub angle_rad: f64,
    /// The phase that ends here ("start" for the first keyframe).
    pub phase: String,
}

/// One segment: the bucket-frame point `pivot_b` moves from `pivot0` to
/// `pivot1` (world) while the angle goes from `angle0` to `angle1`.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    name: String,
    t0: f64,
    profile: Profile,
    pivot_b: DVec2,
    pivot0: DVec2,
    pivot1: DVec2,
    angle0: f64,
    angle1: f64,
    /// The pivot on a boom's arc instead of a line.
    arc: Option<BoomArc>,
}

/// A boom's arc: the pivot turns by `sweep` (rad, counter-clockwise) about
/// the boom's pin `pin` (world).
#[derive(Debug, Clone, Copy, PartialEq)]
struct BoomArc {
    pin: DVec2,
    sweep: f64,
}

/// Rotation by `theta` counter-clockwise in the x-z plane.
fn rot(theta: f64, p: DVec2) -> DVec2 {
    let (s, c) = theta.sin_cos();
    DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// d/dtheta of `rot(theta, p)`.
fn drot(theta: f64, p: DVec2) -> DVec2 {
    let (s, c) = theta.sin_cos();
    DVec2::new(-s * p.x - c * p.y, c * p.x - s * p.y)
}

impl Segment {
    fn t1(&self) -> f64 {
        self.t0 + self.profile.duration()
    }
    fn state(&self, t: f64) -> (DVec2, f64, DVec2, f64) {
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
}

struct Builder<'a> {
    speeds: &'a Speeds,
    lip: DVec2,
    angle: f64,
    t: f64,
    segments: Vec<Segment>,
    keyframes: Vec<Keyframe>,
}

impl<'a> Builder<'a> {
    fn new(speeds: &'a Speeds, lip: DVec2) -> Self {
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
    fn push(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        dpivot: DVec2,
        dangle: f64,
        speed: f64,
    ) -> Result<(), TrajectoryError> {
        let cruise = (dpivot.length() / speed).max(dangle.abs() / self.speeds.tilt_rad_s);
        self.push_timed(name, pivot_b, dpivot, dangle, cruise)
    }

    /// Swing `pivot_b` on a boom's arc about the pin at `pin_rel` from it
    /// (world axes) by `sweep` (rad, counter-clockwise) at `speed` along
    /// the arc while turning by `dangle`.
    fn swing(
        &mut self,
        name: &str,
        pivot_b: DVec2,
        pin_rel: DVec2,
        sweep: f64,
        dangle: f64,
        speed: f64,
    ) -> Result<(), TrajectoryError> {
        let arc_length = sweep.abs() * pin_rel.length();
        let cruise = (arc_length / speed).max(dangle.abs() / self.speeds.tilt_rad_s);
        self.swing_timed(name, pivot_b, pin_rel, sweep, dangle, cruise)
    }

    /// The same swing in a given cruise time.
    fn swing_timed(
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
    fn push_timed(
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
    fn push_segment(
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
    fn forward(&mut self, name: &str, d: DVec2, dangle: f64) -> Result<(), TrajectoryError> {
        self.push(name, DVec2::ZERO, d, dangle, self.speeds.forward_m_s)
    }
    /// Lip moves up by `dz` at the lift speed while turning by `dangle`.
    fn lift(&mut self, name: &str, dz: f64, dangle: f64) -> Result<(), TrajectoryError> {
        self.lift_about(name, DVec2::ZERO, dz, dangle)
    }
    /// The bucket-frame point `pivot_b` moves up by `dz` at the lift speed
    /// while the bucket turns about it by `dangle`.
    fn lift_about(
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
    fn tilt(&mut self, name: &str, pivot_b: DVec2, dangle: f64) -> Result<(), TrajectoryError> {
        self.push(name, pivot_b, DVec2::ZERO, dangle, 1.0)
    }
}

fn finite(name: &'static str, v: f64) -> Result<f64, TrajectoryError> {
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

fn positive(name: &'static str, v: f64) -> Result<f64, TrajectoryError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(TrajectoryError::NonPositive { name, value: v })
    }
}

fn tilt_angle(name: &'static str, deg: f64) -> Result<f64, TrajectoryError> {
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
                        b.swing("lift_tilt", at(pivot), pin_rel, sweep, tilt, speed)?;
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
                b.push(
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

/// The phases of a `keyframes` trajectory, checked one by one (the first
/// fault names its phase and field), pushed in order after the approach.
fn keyframe_phases(
    b: &mut Builder<'_>,
    phases: &[PhaseSpec],
    pivots: &BucketPivots,
) -> Result<(), TrajectoryError> {
    if phases.is_empty() {
        return Err(TrajectoryError::Phases {
            reason: "a keyframes trajectory needs at least one phase".into(),
        });
    }
    if phases.len() > MAX_KEYFRAME_PHASES {
        return Err(TrajectoryError::Phases {
            reason: format!(
                "{} phases, at most {MAX_KEYFRAME_PHASES}: script the moves, do not sample a path",
                phases.len()
            ),
        });
    }
    let mut names: Vec<String> = Vec::with_capacity(phases.len());
    let mut angle_deg = 0.0f64;
    for (index, p) in phases.iter().enumerate() {
        let fault = |field: Option<&'static str>, reason: String| TrajectoryError::Phase {
            index,
            field,
            reason,
        };
        let name = p
            .name
            .clone()
            .unwrap_or_else(|| format!("phase{}", index + 1));
        let name_ok = !name.is_empty()
            && name.len() <= 48
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !name_ok {
            return Err(fault(
                Some("name"),
                format!(
                    "name {name:?} must be 1-48 letters, digits, '_' or '-' (it names snapshot files)"
                ),
            ));
        }
        if RESERVED_PHASE_NAMES.contains(&name.as_str()) {
            return Err(fault(
                Some("name"),
                format!(
                    "name `{name}` is the run's own (reserved: {RESERVED_PHASE_NAMES:?}); choose another"
                ),
            ));
        }
        if names.contains(&name) {
            return Err(fault(
                Some("name"),
                format!("name `{name}` is taken by an earlier phase; phase names must differ"),
            ));
        }
        for (field, v) in [("dx_m", p.dx_m), ("dz_m", p.dz_m), ("turn_deg", p.turn_deg)] {
            if !v.is_finite() {
                return Err(fault(
                    Some(field),
                    format!("`{field}` = {v} must be finite"),
                ));
            }
        }
        if let Some(boom) = &p.boom {
            if p.dx_m != 0.0 || p.dz_m != 0.0 {
                return Err(fault(
                    Some("boom"),
                    format!(
                        "phase `{name}` swings its pivot on the boom's arc: give it no `dx_m` or `dz_m`"
                    ),
                ));
            }
            let pin = DVec2::from_array(boom.pin_m);
            if !(pin.is_finite() && pin.length() > 1e-6) {
                return Err(fault(
                    Some("boom"),
                    format!(
                        "`boom.pin_m` = {:?} must be finite and away from the pivot",
                        boom.pin_m
                    ),
                ));
            }
            if !(boom.turn_deg.is_finite() && boom.turn_deg != 0.0 && boom.turn_deg.abs() <= 180.0)
            {
                return Err(fault(
                    Some("boom"),
                    format!(
                        "`boom.turn_deg` = {} must be finite, not 0, and within +-180",
                        boom.turn_deg
                    ),
                ));
            }
        } else if p.dx_m == 0.0 && p.dz_m == 0.0 && p.turn_deg == 0.0 {
            return Err(fault(
                None,
                format!("phase `{name}` moves nothing: give it `dx_m`, `dz_m` or `turn_deg`"),
            ));
        }
        let speed = match p.speed_m_s {
            Some(v) if v.is_finite() && v > 0.0 => v,
            Some(v) => {
                return Err(fault(
                    Some("speed_m_s"),
                    format!("`speed_m_s` = {v} must be positive and finite"),
                ));
            }
            None if p.boom.is_some() || (p.dx_m == 0.0 && p.dz_m != 0.0) => b.speeds.lift_m_s,
            None => b.speeds.forward_m_s,
        };
        // a given time: the cruise is what the ramp leaves of it, and the
        // ramp may take at most half (as for every phase)
        let cruise = match p.duration_s {
            None => None,
            Some(_) if p.speed_m_s.is_some() => {
                return Err(fault(
                    Some("duration_s"),
                    format!("phase `{name}` gives both `speed_m_s` and `duration_s`; give one"),
                ));
            }
            Some(d) if d.is_finite() && d >= 2.0 * b.speeds.ramp_s && d > 0.0 => {
                Some(d - b.speeds.ramp_s)
            }
            Some(d) => {
                return Err(fault(
                    Some("duration_s"),
                    format!(
                        "`duration_s` = {d} must be finite, positive and at least twice `speeds.ramp_s` ({} s)",
                        b.speeds.ramp_s
                    ),
                ));
            }
        };
        angle_deg += p.turn_deg;
        if angle_deg.abs() > MAX_KEYFRAME_ANGLE_DEG + 1e-9 {
            return Err(fault(
                Some("turn_deg"),
                format!(
                    "phase `{name}` turns the bucket to {angle_deg} deg; the bucket angle must stay within \
                     +-{MAX_KEYFRAME_ANGLE_DEG} deg of level"
                ),
            ));
        }
        let pivot_b = pivots.point(p.pivot);
        let (dpivot, dangle) = (DVec2::new(p.dx_m, p.dz_m), p.turn_deg.to_radians());
        match (p.boom, cruise) {
            (None, Some(cruise)) => b.push_timed(&name, pivot_b, dpivot, dangle, cruise)?,
            (None, None) => b.push(&name, pivot_b, dpivot, dangle, speed)?,
            (Some(boom), cruise) => {
                let (pin, sweep) = (DVec2::from_array(boom.pin_m), boom.turn_deg.to_radians());
                match cruise {
                    Some(cruise) => b.swing_timed(&name, pivot_b, pin, sweep, dangle, cruise)?,
                    None => b.swing(&name, pivot_b, pin, sweep, dangle, speed)?,
                }
            }
        }
        names.push(name);
    }
    Ok(())
}

/// The boom's turn (rad, counter-clockwise) that raises a pivot at
/// `-pin_rel` from the pin by `lift`: with `r0 = -pin_rel` at angle `alpha`,
/// `|r0| sin(phi + alpha) = lift + r0.z`.
fn boom_sweep_for_lift(pin_rel: DVec2, lift: f64) -> Result<f64, TrajectoryError> {
    let r0 = -pin_rel;
    let bad = |reason: String| TrajectoryError::Invalid {
        name: "boom_pin_m",
        value: pin_rel.x,
        reason,
    };
    if !(r0.x.is_finite() && r0.y.is_finite()) {
        return Err(bad("must be finite".into()));
    }
    if r0.x <= 0.0 {
        return Err(bad(
            "the boom's pin must lie behind the hinge (x < 0), where a loader's is".into(),
        ));
    }
    let radius = r0.length();
    let sin = (lift + r0.y) / radius;
    if sin > 1.0 {
        return Err(bad(format!(
            "a boom of {radius:.3} m about this pin cannot raise the hinge by {lift} m (at most {:.3} m)",
            radius - r0.y
        )));
    }
    Ok(sin.asin() - r0.y.atan2(r0.x))
}

fn check_crest(b: &Builder<'_>, pile: &PileGeometry) -> Result<(), TrajectoryError> {
    let crest = pile.crest_z();
    if b.lip.y > crest + GEOM_EPS_M {
        let phase = b
            .keyframes
            .last()
            .map_or("start".into(), |k| k.phase.clone());
        return Err(TrajectoryError::BeyondCrest {
            phase,
            z: b.lip.y,
            crest_z: crest,
        });
    }
    Ok(())
}
