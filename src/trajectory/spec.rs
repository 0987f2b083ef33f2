//! What a trajectory is built from: the pile's geometry, the speeds, the
//! pivots a tilt may turn about, and the five methods' and the keyframes'
//! specifications as a scoop scene gives them.

use super::*;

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
    pub(super) fn validate(&self) -> Result<(), TrajectoryError> {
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
    /// How a phase that both moves and turns the bucket times the two.
    pub combined: CombinedMotion,
}

/// The timing of a phase that moves the bucket and turns it at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CombinedMotion {
    /// Both stretched to end together: the shorter motion runs slower, at
    /// the rate that makes it last as long as the longer one (the paths of
    /// the convergence study and the former variants).
    EndTogether,
    /// Each motion at its own speed, the two starting together, the
    /// shorter ending first: the paper's assumption 4, "the velocities of
    /// forward, bucket-flipping and bucket lifting are controlled to be the
    /// same". The default. A turn tied to the distance moved
    /// (coordinated's advance) keeps the move's rate under either.
    #[default]
    OwnRates,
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
            combined: CombinedMotion::default(),
        }
    }
    pub(super) fn validate(&self) -> Result<(), TrajectoryError> {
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

pub(super) fn d_tilt() -> f64 {
    45.0
}
pub(super) fn d_lift() -> f64 {
    0.15
}
pub(super) fn d_step_tilt() -> f64 {
    15.0
}
pub(super) fn d_steps() -> u32 {
    3
}
pub(super) fn d_advance() -> f64 {
    0.15
}
pub(super) fn d_coord_lift() -> f64 {
    0.1
}
pub(super) fn d_l() -> f64 {
    0.06
}
pub(super) fn d_v0() -> f64 {
    PAPER_CAPACITY_M3
}
pub(super) fn d_dw() -> f64 {
    PAPER_WIDTH_M
}
pub(super) fn d_hmax() -> f64 {
    PAPER_H_MAX_M
}
pub(super) fn d_heel() -> PhasePivot {
    PhasePivot::Heel
}
pub(super) fn is_heel(p: &PhasePivot) -> bool {
    *p == PhasePivot::Heel
}
pub(super) fn is_lip(p: &PhasePivot) -> bool {
    *p == PhasePivot::Lip
}
pub(super) fn d_hinge() -> PhasePivot {
    PhasePivot::Hinge
}
pub(super) fn is_hinge(p: &PhasePivot) -> bool {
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
    /// How this phase times a move and a turn made at once, in place of
    /// `speeds.combined` (`"end_together"` for a turn tied to the distance
    /// moved, as coordinated's advance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub combined: Option<CombinedMotion>,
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
pub(super) const RESERVED_PHASE_NAMES: [&str; 5] = ["start", "approach", "end", "hold", "settled"];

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
