//! Scoop scenes: a bucket, a trajectory and the pile they scoop.
//!
//! A scoop scene names a pile scene (the material, walls and how the pile is
//! formed) and the pile checkpoint to start from; it adds the bucket, its
//! trajectory and drive speeds, where the bucket starts, how long the load
//! settles after the lift, and the outputs. `docs/scoop.md` documents every
//! field. Errors name the file and the JSON path, like scene errors.

use crate::bucket::{Bucket, BucketSpec};
use crate::scene::{FileKind, LoadedScene, SceneError, load_scene};
use crate::trajectory::{PileGeometry, Speeds, TrajectorySpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The pile a scoop starts from.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PileRef {
    /// The pile scene (relative to this scene's folder).
    pub scene: String,
    /// The pile checkpoint (relative to this scene's folder). Formed from
    /// `scene` and saved here first when the file does not exist.
    pub checkpoint: String,
}

/// A bucket from an STL file instead of the parametric mesh.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BucketStl {
    /// STL file, ASCII or binary (relative to this scene's folder).
    pub path: String,
    /// Scale from STL units to metres (1e-3 for millimetres).
    #[serde(default = "one")]
    pub scale: f64,
    /// The lip (cutting-edge centre) in STL coordinates after scaling, m.
    pub lip_m: [f64; 3],
    /// The hinge in STL coordinates after scaling, m.
    pub hinge_m: [f64; 3],
}

fn one() -> f64 {
    1.0
}

/// Where the bucket starts: bottom parallel to the floor, the lip `gap_m`
/// in front of the pile's toe and `height_m` above the floor.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct StartSpec {
    pub gap_m: f64,
    pub height_m: f64,
}

impl Default for StartSpec {
    fn default() -> Self {
        Self {
            gap_m: 0.02,
            height_m: 0.002,
        }
    }
}

/// The cross-section the snapshots show.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SectionSpec {
    /// Plane y, m (default: the bucket's mid-width, the pile's section plane).
    pub y_m: Option<f64>,
    /// Slab half-thickness, m (default: the pile scene's).
    pub half_thickness_m: Option<f64>,
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

fn d_material() -> String {
    "steel".into()
}
fn d_hold() -> f64 {
    0.4
}
fn d_interval() -> f64 {
    0.01
}
fn d_speed_max() -> f64 {
    0.3
}
fn d_animation() -> Option<AnimationSpec> {
    Some(AnimationSpec::default())
}

/// The animated cross-section (`scoop.gif`): its rate and size.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AnimationSpec {
    /// Frames a simulated second (taken at whole output intervals, so the
    /// rate is the nearest the time series allows); the GIF plays at the
    /// simulated time's pace.
    pub fps: f64,
    /// The frames' width, px (the height follows the snapshots' window).
    pub width_px: u32,
}

impl Default for AnimationSpec {
    fn default() -> Self {
        Self {
            fps: 25.0,
            width_px: 640,
        }
    }
}

/// The narrowest and widest animation frames, px: the overlays need about
/// 160 px, and 1920 px frames would make a GIF of hundreds of megabytes.
pub const ANIMATION_WIDTH_PX: std::ops::RangeInclusive<u32> = 160..=1920;
/// The fastest frame rate: a GIF's delays are hundredths of a second.
pub const ANIMATION_MAX_FPS: f64 = 100.0;

/// A scoop scene.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScoopScene {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub pile: PileRef,
    /// The parametric bucket (`{}` is the paper's); with `bucket_stl` its
    /// profile still gives the struck capacity and the in-bucket test.
    #[serde(default)]
    pub bucket: BucketSpec,
    #[serde(default)]
    pub bucket_stl: Option<BucketStl>,
    /// Material of the bucket (a material of the pile scene).
    #[serde(default = "d_material")]
    pub bucket_material: String,
    /// The method and its parameters (`docs/trajectories.md`).
    pub trajectory: TrajectorySpec,
    /// Drive speeds (default: 0.1 m/s forward, lift, and tilt at 0.1 m/s of
    /// the lip about the heel; 0.05 s ramps).
    #[serde(default)]
    pub speeds: Option<Speeds>,
    #[serde(default)]
    pub start: StartSpec,
    /// The pile's front as the trajectory sees it (default: measured from
    /// the checkpoint's surface profile).
    #[serde(default)]
    pub pile_geometry: Option<PileGeometry>,
    /// Bulk density of the pile for V_w = held mass / bulk density, kg/m3
    /// (default: measured inside the checkpoint's pile).
    #[serde(default)]
    pub bulk_density_kg_m3: Option<f64>,
    /// Time the bucket stays still after the trajectory, for the load to
    /// settle before V_w is counted, s.
    #[serde(default = "d_hold")]
    pub hold_s: f64,
    /// Time-series interval, s.
    #[serde(default = "d_interval")]
    pub output_interval_s: f64,
    /// The scoop steps at the pile scene's time step times this (0 < f <=
    /// 1): a time-step check from one and the same pile (0.5 halves the
    /// step). Left out of the scene's record at 1, so that scenes without
    /// it keep their hashes.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub time_step_factor: f64,
    /// Extra snapshots every this many seconds (phase changes always get one).
    #[serde(default)]
    pub snapshot_every_s: Option<f64>,
    /// A ParaView series (`scoop.pvd`, `vtk/*.vtp`) every this many
    /// seconds, at the time series' steps (absent: none; `scoop run
    /// --vtk` sets it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vtk_every_s: Option<f64>,
    /// Top of the snapshots' speed colour scale, m/s.
    #[serde(default = "d_speed_max")]
    pub snapshot_speed_max_m_s: f64,
    #[serde(default)]
    pub section: SectionSpec,
    /// The animated cross-section, `scoop.gif` (default: 25 frames a
    /// simulated second, 640 px wide; `null`, or `scoop run
    /// --no-animation`: none).
    #[serde(default = "d_animation")]
    pub animation: Option<AnimationSpec>,
}

/// A parsed and checked scoop scene with its pile scene.
#[derive(Debug, Clone)]
pub struct LoadedScoop {
    pub scoop: ScoopScene,
    pub pile: LoadedScene,
    pub checkpoint: PathBuf,
    pub bucket: Bucket,
    pub origin: String,
    pub source_hash: String,
}

/// Whether a JSON document is a scoop scene (it has a `trajectory`).
pub fn is_scoop_scene(json: &serde_json::Value) -> bool {
    crate::scene::FileKind::of(json) == Some(crate::scene::FileKind::Scoop)
}

fn invalid(origin: &str, path: &str, message: impl Into<String>) -> SceneError {
    SceneError::invalid(path, message).with_origin(origin)
}

fn positive(origin: &str, path: &str, x: f64) -> Result<(), SceneError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            origin,
            path,
            format!("must be a positive number, got {x}"),
        ))
    }
}

/// Read, parse and check a scoop scene and the pile scene it names.
pub fn load_scoop_scene(path: &Path) -> Result<LoadedScoop, SceneError> {
    let origin = path.display().to_string();
    let json = std::fs::read_to_string(path).map_err(|e| {
        SceneError::io(
            "$",
            format!(
                "cannot read scene file '{}': {e}; check the path",
                path.display()
            ),
            e,
        )
        .with_origin(&origin)
    })?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parse_scoop_scene(&json, &origin, &base)
}

/// Parse and check scoop-scene JSON; relative paths resolve against `base`.
pub fn parse_scoop_scene(json: &str, origin: &str, base: &Path) -> Result<LoadedScoop, SceneError> {
    let scoop = deserialize_scoop(json, origin)?;
    check_own_fields(&scoop, origin)?;
    let pile_path = base.join(&scoop.pile.scene);
    let pile = load_scene(&pile_path).map_err(|e| {
        invalid(
            origin,
            "$.pile.scene",
            format!(
                "the pile scene '{}' cannot be used: {e}",
                pile_path.display()
            ),
        )
    })?;
    check_against_pile(&scoop, &pile, origin)?;
    let bucket = build_bucket(&scoop, origin, base)?;
    let checkpoint = base.join(&scoop.pile.checkpoint);
    let loaded = LoadedScoop {
        scoop,
        pile,
        checkpoint,
        bucket,
        origin: origin.to_string(),
        source_hash: crate::scene::fnv1a64_hex(json.as_bytes()),
    };
    super::path::check_trajectory(&loaded)?;
    Ok(loaded)
}

/// The JSON as a [`ScoopScene`]: a scoop scene's document (not another kind
/// of Scoop file), its fields by the format, and nothing after it.
fn deserialize_scoop(json: &str, origin: &str) -> Result<ScoopScene, SceneError> {
    crate::scene::check_json_document(json, origin, FileKind::Scoop)?;
    let mut de = serde_json::Deserializer::from_str(json);
    let scoop: ScoopScene = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        if let Some(wrong) = crate::scene::wrong_kind_error(json, origin, FileKind::Scoop) {
            return wrong;
        }
        let path = crate::scene::json_path(e.path());
        let inner = e.into_inner();
        let message = crate::scene::parse_message(&inner, FileKind::Scoop, json, &path);
        SceneError::parse(path, message).with_origin(origin)
    })?;
    de.end().map_err(|e| {
        let message = crate::scene::parse_message(&e, FileKind::Scoop, json, "$");
        SceneError::parse("$", message).with_origin(origin)
    })?;
    Ok(scoop)
}

/// The fields that need nothing but the scoop scene: its name; the hold
/// time, the output interval, the top of the snapshots' speed scale, the
/// bulk density and the snapshot interval (positive); and where the bucket
/// starts (the lip in front of the toe, above the floor). Checked before
/// the pile scene is loaded, which takes longer and has errors of its own.
fn check_own_fields(scoop: &ScoopScene, origin: &str) -> Result<(), SceneError> {
    if scoop.name.trim().is_empty() {
        return Err(invalid(origin, "$.name", "give the scene a name"));
    }
    positive(origin, "$.hold_s", scoop.hold_s)?;
    positive(origin, "$.output_interval_s", scoop.output_interval_s)?;
    let f = scoop.time_step_factor;
    if !(f.is_finite() && f > 0.0 && f <= 1.0) {
        return Err(invalid(
            origin,
            "$.time_step_factor",
            format!(
                "{f}: give a factor above 0 and at most 1 (0.5 halves the pile's time step for                  the scoop; a larger step than the pile's is not a check of it)"
            ),
        ));
    }
    positive(
        origin,
        "$.snapshot_speed_max_m_s",
        scoop.snapshot_speed_max_m_s,
    )?;
    if let Some(d) = scoop.bulk_density_kg_m3 {
        positive(origin, "$.bulk_density_kg_m3", d)?;
    }
    if let Some(e) = scoop.snapshot_every_s {
        positive(origin, "$.snapshot_every_s", e)?;
    }
    if let Some(e) = scoop.vtk_every_s {
        positive(origin, "$.vtk_every_s", e)?;
    }
    if let Some(a) = &scoop.animation {
        positive(origin, "$.animation.fps", a.fps)?;
        if a.fps > ANIMATION_MAX_FPS {
            return Err(invalid(
                origin,
                "$.animation.fps",
                format!(
                    "{} frames a second is more than a GIF plays ({ANIMATION_MAX_FPS}); 25 is the default",
                    a.fps
                ),
            ));
        }
        if !ANIMATION_WIDTH_PX.contains(&a.width_px) {
            return Err(invalid(
                origin,
                "$.animation.width_px",
                format!(
                    "{} px: give {} to {} px (640 is the default), or \"animation\": null for none",
                    a.width_px,
                    ANIMATION_WIDTH_PX.start(),
                    ANIMATION_WIDTH_PX.end()
                ),
            ));
        }
    }
    if !(scoop.start.gap_m.is_finite() && scoop.start.gap_m >= 0.0) {
        return Err(invalid(
            origin,
            "$.start.gap_m",
            "must be >= 0 (the lip starts in front of the toe)",
        ));
    }
    if !(scoop.start.height_m.is_finite() && scoop.start.height_m >= 0.0) {
        return Err(invalid(
            origin,
            "$.start.height_m",
            "must be >= 0 (above the floor)",
        ));
    }
    Ok(())
}

/// The fields that need the pile scene: the output interval against its
/// time step, the bucket's material among its materials and in contact with
/// every material its particles are made of, and the section inside its
/// domain.
fn check_against_pile(
    scoop: &ScoopScene,
    pile: &LoadedScene,
    origin: &str,
) -> Result<(), SceneError> {
    // an output interval below the time step would write (and sync) the
    // time series every step
    let every = scoop.output_interval_s;
    if let Some(dt) = pile.scene.time_step_s()
        && every < dt
    {
        return Err(invalid(
            origin,
            "$.output_interval_s",
            format!(
                "{every:e} s is below the pile scene's time step ({dt:.4e} s); give at least one \
                 time step (the time series has a row per output interval: 0.01 s is the paper's \
                 sampling)"
            ),
        ));
    }
    if pile.scene.material_index(&scoop.bucket_material).is_none() {
        return Err(invalid(
            origin,
            "$.bucket_material",
            format!(
                "no material '{}' in the pile scene (it has: {})",
                scoop.bucket_material,
                pile.scene
                    .materials
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    // The bucket meets every material the pile holds: each pair needs its
    // contact parameters, or the bucket passes through that material.
    let bucket = pile
        .scene
        .material_index(&scoop.bucket_material)
        .unwrap_or_default();
    for g in &pile.scene.particles {
        let m = g.material();
        if let Some(mi) = pile.scene.material_index(m)
            && pile.scene.interaction(mi, bucket).is_none()
        {
            return Err(invalid(
                origin,
                "$.bucket_material",
                format!(
                    "the pile scene has no interaction for '{m}' (its particles) and '{}' (the \
                     bucket), so the bucket would pass through the pile; add {{\"materials\": [\"{m}\", \
                     \"{}\"], \"restitution\": ..., \"static_friction\": ...}} to the pile scene's \
                     interactions, or choose a bucket_material it has one for",
                    scoop.bucket_material, scoop.bucket_material
                ),
            ));
        }
    }
    if let Some(y) = scoop.section.y_m
        && !(y.is_finite() && y > pile.scene.domain.min_m[1] && y < pile.scene.domain.max_m[1])
    {
        return Err(invalid(
            origin,
            "$.section.y_m",
            format!("y = {y} m lies outside the pile's domain"),
        ));
    }
    if let Some(h) = scoop.section.half_thickness_m {
        positive(origin, "$.section.half_thickness_m", h)?;
    }
    Ok(())
}

/// The bucket: the parametric one, checked even with `bucket_stl` (its
/// profile still gives the struck capacity and the in-bucket test), or the
/// STL's mesh with the parametric profile.
fn build_bucket(scoop: &ScoopScene, origin: &str, base: &Path) -> Result<Bucket, SceneError> {
    let parametric = Bucket::new(scoop.bucket.clone())
        .map_err(|e| invalid(origin, "$.bucket", e.to_string()))?;
    let bucket = match &scoop.bucket_stl {
        None => parametric,
        Some(stl) => {
            positive(origin, "$.bucket_stl.scale", stl.scale)?;
            let file = base.join(&stl.path);
            let bytes = std::fs::read(&file).map_err(|e| {
                SceneError::io(
                    "$.bucket_stl.path",
                    format!("cannot read the bucket STL '{}': {e}", file.display()),
                    e,
                )
                .with_origin(origin)
            })?;
            Bucket::from_stl(
                &bytes,
                stl.scale,
                glam::DVec3::from_array(stl.lip_m),
                glam::DVec3::from_array(stl.hinge_m),
                scoop.bucket.clone(),
            )
            .map_err(|e| match e {
                crate::bucket::BucketError::Stl(m) => invalid(
                    origin,
                    "$.bucket_stl.path",
                    format!("bucket STL '{}': {m}", file.display()),
                ),
                e => invalid(origin, "$.bucket_stl", e.to_string()),
            })?
        }
    };
    Ok(bucket)
}

/// The hash of a scene derived from one whose hash is `base_hash` (a depth
/// variant or a replica across the pile): the base's hash and the derived
/// scene's whole spec, so it changes with the base file and the change.
pub fn derived_hash(base_hash: &str, scoop: &ScoopScene) -> Result<String, crate::ScoopError> {
    let spec = serde_json::to_string(scoop)
        .map_err(|e| crate::ScoopError::Invalid(format!("cannot encode the derived scene: {e}")))?;
    Ok(crate::scene::fnv1a64_hex(
        format!("{base_hash}|{spec}").as_bytes(),
    ))
}

impl LoadedScoop {
    /// Where the bucket's mid-plane (and the snapshots' section) lies
    /// across the channel, m: the scene's `section.y_m`, else the pile's.
    pub fn section_y(&self) -> f64 {
        self.scoop
            .section
            .y_m
            .unwrap_or_else(|| self.pile.scene.section_plane().0)
    }

    /// Moves the bucket's mid-plane (and the snapshots' section) across the
    /// channel by `y_offset` m; the hash is left to the caller
    /// ([`derived_hash`]), who may change more. Offset 0 changes nothing.
    pub fn move_across(&mut self, y_offset: f64) {
        if y_offset != 0.0 {
            self.scoop.section.y_m = Some(self.section_y() + y_offset);
        }
    }

    /// The drive speeds: the scene's, else the paper's equal speeds at
    /// 0.1 m/s for this bucket's bottom length.
    pub fn speeds(&self) -> Speeds {
        self.scoop
            .speeds
            .unwrap_or_else(|| Speeds::equal(0.1, self.bucket.spec.bottom_length_m, 0.05))
    }
}
