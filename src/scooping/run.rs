//! `scoop run` of a scoop scene: the pile from its checkpoint (formed first
//! if there is none), the bucket driven along its trajectory, the wrench on
//! it read back every step, and the metrics, time series, plots and
//! snapshots written as the run goes.

use super::metrics::{self, BucketPose, BucketRates, Load};
use super::plough::{PLOUGH_WARN_M2, PathGeometry, PileSection, Plough, plough};
use super::spec::LoadedScoop;
use super::{TrajectoryMotion, bucket_wall};
use crate::engine::{MeshMotion, Particle, ParticleState, World};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::CsvTable;
use crate::output::plot::{PALETTE, Plot, Series};
use crate::output::section::{section_outlines, wall_outlines};
use crate::output::snapshot::{Outline, SectionView, SnapshotRenderer, save_png};
use crate::pile::{checkpoint, formation, repose};
use crate::scooping::summary::{
    BucketRecord, Formation, PaperRow, PathPreview, PreviewBucket, PreviewPile, ScoopPile,
    ScoopSummary,
};
use crate::trajectory::{BucketPivots, PileGeometry, Trajectory, TrajectoryError};
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Width of the scoop snapshots, px.
pub const SNAPSHOT_WIDTH_PX: u32 = 1200;

/// Rows between rewrites of `timeseries.csv` during the run.
const CSV_EVERY_ROWS: usize = 10;

/// The paper's Table 3 (EDEM): V_w (m3), zeta, t_w (s), f_max (N), zeta_bar (1/s).
pub fn paper_table3(method: &str) -> Option<[f64; 5]> {
    match method {
        "one_step" => Some([1.93e-4, 0.3593, 2.5, 18.82, 0.1437]),
        "step_by_step" => Some([2.88e-4, 0.5353, 5.6, 795.9, 0.0956]),
        "excavation" => Some([9.40e-5, 0.1747, 2.5, 12.72, 0.0699]),
        "coordinated" => Some([2.82e-4, 0.5242, 3.1, 31.5, 0.1723]),
        _ => None,
    }
}

/// The columns of `timeseries.csv`, in order (`docs/scoop.md`).
pub const COLUMNS: &[&str] = &[
    "t_s",
    "lip_x_m",
    "lip_z_m",
    "bucket_angle_deg",
    "fx_N",
    "fy_N",
    "fz_N",
    "torque_x_hinge_Nm",
    "torque_y_hinge_Nm",
    "torque_z_hinge_Nm",
    "resistance_N",
    "resistance_peak_N",
    "power_W",
    "energy_J",
    "energy_particles_J",
    "energy_weight_J",
    "in_bucket_m3",
    "in_bucket_solid_m3",
    "in_bucket_particles",
];

/// Progress of a scoop, for a progress bar.
pub struct ScoopProgress<'a> {
    pub done_steps: u64,
    pub total_steps: u64,
    /// time since the scoop started, s
    pub t_s: f64,
    pub phase: &'a str,
}

/// The pile's front measured from its particles: the surface profile in the
/// section slab, its straight slope fitted between 20% and 80% of the
/// height; the toe where that line meets the floor.
pub fn measure_pile(
    particles: &[ParticleState],
    y0: f64,
    half: f64,
    floor_z: f64,
    bin: f64,
) -> Result<PileGeometry, ScoopError> {
    let spheres: Vec<(f64, f64, f64, f64)> = particles
        .iter()
        .map(|p| (p.position.x, p.position.y, p.position.z, p.radius))
        .collect();
    let profile = repose::surface_profile(&spheres, y0, half, bin);
    let fit = repose::repose_from_profile(&profile, (0.2, 0.8)).map_err(|e| {
        ScoopError::Invalid(format!(
            "cannot measure the pile's slope from the checkpoint ({e}); give `pile_geometry` in the scoop scene"
        ))
    })?;
    if fit.slope <= 0.0 {
        return Err(ScoopError::Invalid(format!(
            "the pile's slope falls towards +x ({:.1} deg): the bucket drives in +x into a slope that rises; \
             give `pile_geometry` or form the pile the other way round",
            fit.angle_deg
        )));
    }
    let crest = profile.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    Ok(PileGeometry {
        toe_x_m: (floor_z - fit.intercept) / fit.slope,
        floor_z_m: floor_z,
        repose_deg: fit.angle_deg,
        crest_height_m: crest - floor_z,
    })
}

/// The points the bucket turns about: the centre of its heel arc (the
/// bucket rocks on its heel without the arc dipping under the lip's
/// height) and its hinge.
pub fn bucket_pivots(bucket: &crate::bucket::Bucket) -> BucketPivots {
    BucketPivots {
        heel: DVec2::new(-bucket.spec.bottom_length_m, bucket.spec.heel_radius_m),
        hinge: DVec2::new(bucket.hinge.x, bucket.hinge.z),
    }
}

/// The JSON path in the scoop scene of the value a trajectory error is
/// about: the speeds, the pile geometry (the scene's, or the one measured
/// from the checkpoint), the start, or the trajectory's own parameters.
fn trajectory_error_path(loaded: &LoadedScoop, e: &TrajectoryError) -> String {
    let name = match e {
        TrajectoryError::NonPositive { name, .. } | TrajectoryError::Invalid { name, .. } => *name,
        TrajectoryError::Phases { .. } => return "$.trajectory.phases".into(),
        TrajectoryError::Phase { index, field, .. } => {
            return match field {
                Some(field) => format!("$.trajectory.phases[{index}].{field}"),
                None => format!("$.trajectory.phases[{index}]"),
            };
        }
        TrajectoryError::StartInsidePile { .. }
        | TrajectoryError::StartBelowFloor { .. }
        | TrajectoryError::StartAboveCrest { .. } => return "$.start".into(),
        _ => return "$.trajectory".into(),
    };
    if let Some(field) = name.strip_prefix("pile.") {
        if loaded.scoop.pile_geometry.is_some() {
            format!("$.pile_geometry.{field}")
        } else {
            format!("$.pile (its geometry as measured from the checkpoint: {field})")
        }
    } else if let Some(field) = name.strip_prefix("speeds.") {
        format!("$.speeds.{field}")
    } else if name.starts_with("start_lip") {
        "$.start".into()
    } else if name.starts_with("heel.") || name.starts_with("hinge.") || name == "bottom_length_m" {
        "$.bucket".into()
    } else {
        format!("$.trajectory.{name}")
    }
}

/// The error of a trajectory the scene asks for, at its JSON path.
fn trajectory_error(loaded: &LoadedScoop, e: &TrajectoryError) -> crate::scene::SceneError {
    crate::scene::SceneError::invalid(trajectory_error_path(loaded, e), e.to_string())
        .with_origin(&loaded.origin)
}

/// The scene's trajectory on a pile of `geometry`, the lip starting
/// `start.gap_m` in front of the toe at `start.height_m`.
fn trajectory_on(
    loaded: &LoadedScoop,
    geometry: &PileGeometry,
) -> Result<Trajectory, TrajectoryError> {
    let s = &loaded.scoop;
    let start = DVec2::new(
        geometry.toe_x_m - s.start.gap_m,
        geometry.floor_z_m + s.start.height_m,
    );
    Trajectory::build_with_pivots(
        &s.trajectory,
        geometry,
        &loaded.speeds(),
        start,
        loaded.bucket.spec.bottom_length_m,
        bucket_pivots(&loaded.bucket),
    )
}

/// The trajectory's own values (angles, lengths, speeds) checked when the
/// scene is loaded, so that `scoop check` and a sweep refuse what a run
/// would, before anything runs: the path is built on the scene's
/// `pile_geometry` from the toe less `start.gap_m`. Where the geometry is
/// measured from the checkpoint only at run time, the paper's pile stands in
/// and only errors of the values themselves count (not those of where the
/// pile lies, which the run decides).
pub(crate) fn check_trajectory(loaded: &LoadedScoop) -> Result<(), crate::scene::SceneError> {
    let geometry = loaded.scoop.pile_geometry.unwrap_or_default();
    match trajectory_on(loaded, &geometry) {
        Ok(trajectory) => {
            check_run_length(loaded, &trajectory)?;
            check_domain_before_the_pile(loaded)
        }
        Err(
            e @ (TrajectoryError::NonPositive { .. }
            | TrajectoryError::Invalid { .. }
            | TrajectoryError::Phases { .. }
            | TrajectoryError::Phase { .. }),
        ) => Err(trajectory_error(loaded, &e)),
        Err(e) if loaded.scoop.pile_geometry.is_some() => Err(trajectory_error(loaded, &e)),
        Err(_) => Ok(()),
    }
}

/// How far past the domain an estimated path may take the bucket before
/// the scene is refused at load time: the pile a run measures lies within
/// centimetres of the one its scene foresees (its toe runs out, its slope
/// relaxes by a degree or two), so only a path that leaves the domain by
/// more than that is surely one the run would refuse.
const EARLY_DOMAIN_MARGIN_M: f64 = 0.05;

/// The pile the scene foresees before any is formed: `pile_geometry`, or
/// the pile scene's cut (toe, angle, crest on the domain's floor); none for
/// a pile the run must measure (poured, or released from a gate).
fn foreseen_pile(loaded: &LoadedScoop) -> Option<PileGeometry> {
    if let Some(g) = loaded.scoop.pile_geometry {
        return Some(g);
    }
    let scene = &loaded.pile.scene;
    let cut = scene.pile.cut.as_ref()?;
    Some(PileGeometry {
        toe_x_m: cut.toe_x_m,
        floor_z_m: scene.domain.min_m[2],
        repose_deg: cut.angle_deg,
        crest_height_m: cut.crest_height_m?,
    })
}

/// The bucket kept in the pile's domain on the path over the foreseen pile,
/// at load time, so that a path through a wall is refused before a pile is
/// formed for it (minutes) rather than after; the run checks the path on
/// the pile it measures again, to the millimetre.
fn check_domain_before_the_pile(loaded: &LoadedScoop) -> Result<(), crate::scene::SceneError> {
    let Some(geometry) = foreseen_pile(loaded) else {
        return Ok(());
    };
    let Ok(trajectory) = trajectory_on(loaded, &geometry) else {
        return Ok(());
    };
    let scene = &loaded.pile.scene;
    let (pile_y, _) = crate::pile::build::section(&loaded.pile);
    let y0 = loaded.scoop.section.y_m.unwrap_or(pile_y);
    let Some((tau, v)) = first_exit(
        &loaded.bucket,
        &trajectory,
        y0,
        scene,
        EARLY_DOMAIN_MARGIN_M,
    ) else {
        return Ok(());
    };
    Err(crate::scene::SceneError::invalid(
        "$.trajectory",
        format!(
            "the bucket leaves the pile's domain at t = {tau:.3} s (phase {}) on the pile the scene \
             foresees ({}: toe at x = {} m, {} deg, crest {} m): a bucket corner reaches ({:.3}, {:.3}, \
             {:.3}) m, more than {EARLY_DOMAIN_MARGIN_M} m outside the domain {:?} to {:?} m; shorten \
             the trajectory, start closer to the pile or enlarge the pile scene's domain",
            phase_at(&trajectory.phase_times(), tau),
            if loaded.scoop.pile_geometry.is_some() {
                "its pile_geometry"
            } else {
                "the pile scene's cut"
            },
            geometry.toe_x_m,
            geometry.repose_deg,
            geometry.crest_height_m,
            v.x,
            v.y,
            v.z,
            scene.domain.min_m,
            scene.domain.max_m
        ),
    )
    .with_origin(&loaded.origin))
}

/// Most snapshots one scoop may ask for with `snapshot_every_s`: each is a
/// PNG file; more is an interval slipped by orders of magnitude.
pub const MAX_SNAPSHOTS: f64 = 10_000.0;

/// A scoop the pile's time step can step through and snapshots it can
/// write: the bucket's path and the hold take at most
/// [`crate::setup::MAX_STEPS`] steps (a start 1e300 m from the pile would
/// never arrive), and `snapshot_every_s` asks for at most [`MAX_SNAPSHOTS`].
/// On the trajectory built for the scene: where the pile is measured at run
/// time, the paper's pile stands in, which changes the length by
/// centimetres, not orders of magnitude.
fn check_run_length(
    loaded: &LoadedScoop,
    trajectory: &Trajectory,
) -> Result<(), crate::scene::SceneError> {
    let s = &loaded.scoop;
    let invalid = |path: &str, message: String| {
        crate::scene::SceneError::invalid(path, message).with_origin(&loaded.origin)
    };
    let Some(dt) = loaded.pile.scene.time_step_s() else {
        return Ok(());
    };
    let max_steps = crate::setup::MAX_STEPS as f64;
    let path_s = trajectory.duration_s();
    if !(path_s / dt).is_finite() || path_s / dt > max_steps {
        return Err(invalid(
            "$.start.gap_m",
            format!(
                "the bucket's path takes {path_s:.3e} s, {:.3e} steps of the pile's {dt:.3e} s, more than the \
                 {max_steps:.0e} one run may take: start.gap_m ({:e} m) or a speed of $.speeds is off by orders \
                 of magnitude",
                path_s / dt,
                s.start.gap_m
            ),
        ));
    }
    if !(s.hold_s / dt).is_finite() || s.hold_s / dt > max_steps {
        return Err(invalid(
            "$.hold_s",
            format!(
                "a hold of {:e} s is {:.3e} steps of the pile's {dt:.3e} s, more than the {max_steps:.0e} one run \
                 may take; a hold of 0.2-1 s lets the ore in the bucket settle",
                s.hold_s,
                s.hold_s / dt
            ),
        ));
    }
    if let Some(every) = s.snapshot_every_s {
        let count = (path_s + s.hold_s) / every;
        if !count.is_finite() || count > MAX_SNAPSHOTS {
            return Err(invalid(
                "$.snapshot_every_s",
                format!(
                    "a snapshot every {every:e} s of a {:.3} s scoop is {count:.3e} PNG files, more than the \
                     {MAX_SNAPSHOTS:.0} a scoop may write; raise snapshot_every_s (0.1 s gives {:.0})",
                    path_s + s.hold_s,
                    (path_s + s.hold_s) / 0.1
                ),
            ));
        }
    }
    Ok(())
}

/// The fastest any point of the bucket moves along `trajectory`, m/s: its
/// translation and its turn about the lip, at every vertex, sampled finely
/// enough to see each phase's cruise (the ramps only lead up to it).
pub fn bucket_top_speed(bucket: &crate::bucket::Bucket, trajectory: &Trajectory) -> f64 {
    let motion = TrajectoryMotion {
        trajectory: trajectory.clone(),
        t0: 0.0,
        y_mid: 0.0,
    };
    let duration = trajectory.duration_s();
    let samples = (0..1024)
        .map(|i| duration * i as f64 / 1024.0)
        .chain(trajectory.keyframes().iter().map(|k| k.t_s));
    samples
        .map(|t| {
            let pose = motion.pose_at(t);
            bucket
                .vertices
                .iter()
                .map(|&v| {
                    (pose.velocity + pose.angular_velocity.cross(pose.orientation * v)).length()
                })
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Step by which the start moves back from stray particles, m.
const START_BACKOFF_M: f64 = 0.002;

/// The bucket's start (lip x, z): `start.gap_m` in front of the toe, moved
/// back (in 2 mm steps) past stray particles that touch or lie in the bucket
/// there, such as runout on the floor in front of the toe: a bucket cannot
/// start inside a particle (the overlap would fire it off). Refused when
/// more than 1% of the particles touch it at the given gap (the bucket
/// would start inside the pile) or when no start clear of the particles
/// keeps the bucket in the domain.
fn clear_start(
    loaded: &LoadedScoop,
    pile: &PileGeometry,
    particles: &[ParticleState],
    y0: f64,
    domain_min_x: f64,
) -> Result<DVec2, ScoopError> {
    let s = &loaded.scoop;
    let bucket = &loaded.bucket;
    let back = bucket.vertices.iter().map(|v| v.x).fold(0.0, f64::min);
    let z = pile.floor_z_m + s.start.height_m;
    let mut gap = s.start.gap_m;
    let mut first = true;
    loop {
        let x = pile.toe_x_m - gap;
        let pose = BucketPose {
            lip: DVec3::new(x, y0, z),
            angle_rad: 0.0,
        };
        let verts = bucket.vertices_world(pose.lip, 0.0);
        let in_the_way = metrics::particles_in_the_way(bucket, &pose, &verts, particles);
        if in_the_way.is_empty() {
            if !first {
                log::warn!(
                    "stray particles touched the bucket at start.gap_m = {} m: it starts {:.3} m in front of the toe instead",
                    s.start.gap_m,
                    gap
                );
            }
            return Ok(DVec2::new(x, z));
        }
        if first && in_the_way.len() * 100 > particles.len() {
            return Err(ScoopError::Invalid(format!(
                "the bucket starts inside the pile: {} of {} particles touch it or lie in it at the start pose (lip at x = {x:.4} m, z = {z:.4} m); \
                 raise start.gap_m or give pile_geometry",
                in_the_way.len(),
                particles.len(),
            )));
        }
        first = false;
        gap += START_BACKOFF_M;
        if x - START_BACKOFF_M + back < domain_min_x {
            return Err(ScoopError::Invalid(format!(
                "no start clear of the particles: {} particles (ids {:?}) touch the bucket even {gap:.3} m in front of the toe, \
                 where its back reaches the domain's end; give start.gap_m, pile_geometry or a longer domain",
                in_the_way.len(),
                &in_the_way[..in_the_way.len().min(8)]
            )));
        }
    }
}

/// Per-step accumulation of the wrench, power and energy.
struct Accumulator {
    energy_particles: f64,
    energy_weight: f64,
    /// over the current output interval
    steps: u64,
    force: DVec3,
    torque: DVec3,
    resistance: f64,
    resistance_peak: f64,
    power: f64,
    /// over the working time
    f_max: f64,
    f_max_at: f64,
    force_max: f64,
    /// direction of the lip's last motion
    direction: DVec3,
    /// the resistance's means over [`SAMPLE_INTERVAL_S`] windows, over the
    /// working time (the peak a post-processor of saved steps reads)
    sampled: metrics::WindowedPeak,
    /// the resistance integrated along the lip's path (J)
    energy_path: f64,
}

/// The interval of the saved steps EDEM Analyst reads forces from (s): the
/// paper's f_max is read this way, so `f_max_sampled_N` is the peak of the
/// resistance's means over windows this long.
pub const SAMPLE_INTERVAL_S: f64 = 0.01;

impl Default for Accumulator {
    fn default() -> Self {
        Self {
            energy_particles: 0.0,
            energy_weight: 0.0,
            steps: 0,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            resistance: 0.0,
            resistance_peak: f64::MIN,
            power: 0.0,
            f_max: 0.0,
            f_max_at: 0.0,
            force_max: 0.0,
            direction: DVec3::ZERO,
            sampled: metrics::WindowedPeak::new(SAMPLE_INTERVAL_S),
            energy_path: 0.0,
        }
    }
}

impl Accumulator {
    fn take_interval(&mut self) -> (DVec3, DVec3, f64, f64, f64) {
        let n = self.steps.max(1) as f64;
        let out = (
            self.force / n,
            self.torque / n,
            self.resistance / n,
            if self.steps == 0 {
                0.0
            } else {
                self.resistance_peak
            },
            self.power / n,
        );
        self.steps = 0;
        self.force = DVec3::ZERO;
        self.torque = DVec3::ZERO;
        self.resistance = 0.0;
        self.resistance_peak = f64::MIN;
        self.power = 0.0;
        out
    }
}

impl Accumulator {
    /// Every field as f64 bit patterns, for a run's saved progress (JSON's
    /// decimal floats need not parse back to the same bits).
    fn to_bits(&self) -> Vec<u64> {
        let mut v = vec![
            self.energy_particles,
            self.energy_weight,
            self.resistance,
            self.resistance_peak,
            self.power,
            self.f_max,
            self.f_max_at,
            self.force_max,
        ];
        for a in [self.force, self.torque, self.direction] {
            v.extend(a.to_array());
        }
        let mut bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
        bits.push(self.steps);
        bits.push(self.energy_path.to_bits());
        bits.extend(self.sampled.to_bits());
        bits
    }

    fn from_bits(bits: &[u64]) -> Option<Self> {
        if bits.len() != 26 {
            return None;
        }
        let f = |i: usize| f64::from_bits(bits[i]);
        let v = |i: usize| DVec3::new(f(i), f(i + 1), f(i + 2));
        Some(Self {
            energy_particles: f(0),
            energy_weight: f(1),
            resistance: f(2),
            resistance_peak: f(3),
            power: f(4),
            f_max: f(5),
            f_max_at: f(6),
            force_max: f(7),
            force: v(8),
            torque: v(11),
            direction: v(14),
            steps: bits[17],
            energy_path: f(18),
            sampled: metrics::WindowedPeak::from_bits(&bits[19..26])?,
        })
    }
}

/// A scoop stopped part way: the world's state at an output event, and the
/// run's own: steps done, accumulators, the time-series rows and the
/// snapshots written. Saved to `<out>/scoop.partial` every
/// `SCOOP_AUTOSAVE_S` of wall time; a run of the same scene on the same
/// pile checkpoint into the same folder continues from it.
struct ScoopPartial {
    state: crate::engine::EngineState,
    done: u64,
    acc: Accumulator,
    rows: Vec<Vec<f64>>,
    snapshots: Vec<String>,
    wall_s: f64,
}

/// What a scoop's saved progress holds beside the engine state: the pile it
/// runs on (a hash of its checkpoint), the steps done, the accumulators and
/// the time series' rows as f64 bit patterns (JSON's decimal floats need not
/// parse back to the same bits), the snapshots written, the wall time.
#[derive(serde::Serialize, serde::Deserialize)]
struct ScoopProgressFields {
    pile: String,
    done: u64,
    acc_bits: Vec<u64>,
    row_bits: Vec<Vec<u64>>,
    snapshots: Vec<String>,
    wall_s: f64,
}

/// The progress file of a scoop under way.
pub fn scoop_partial_path(out: &Path) -> std::path::PathBuf {
    out.join("scoop.partial")
}

/// What identifies the pile a scoop started from: a hash of its checkpoint's bytes.
fn pile_identity(checkpoint: &Path) -> Option<String> {
    std::fs::read(checkpoint)
        .ok()
        .map(|b| crate::scene::fnv1a64_hex(&b))
}

#[allow(clippy::too_many_arguments)]
fn save_scoop_partial(
    path: &Path,
    world: &World,
    loaded: &LoadedScoop,
    pile: &str,
    done: u64,
    acc: &Accumulator,
    table: &CsvTable,
    snapshots: &[String],
    wall_s: f64,
) -> Result<(), ScoopError> {
    let row_bits: Vec<Vec<u64>> = table
        .rows()
        .iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect();
    checkpoint::save_progress(
        path,
        world,
        "scoop_partial",
        &loaded.source_hash,
        &ScoopProgressFields {
            pile: pile.to_string(),
            done,
            acc_bits: acc.to_bits(),
            row_bits,
            snapshots: snapshots.to_vec(),
            wall_s,
        },
        &format!("after {done} steps"),
    )
}

/// The scoop progress at `path`, if there is one of this scene on this pile.
fn load_scoop_partial(path: &Path, loaded: &LoadedScoop, pile: &str) -> Option<ScoopPartial> {
    checkpoint::load_progress(
        path,
        "scoop_partial",
        &loaded.source_hash,
        |state, fields: ScoopProgressFields| {
            if fields.pile != pile {
                return Err("the progress of a scoop of another pile (formed again since)".into());
            }
            Ok(ScoopPartial {
                state,
                done: fields.done,
                acc: Accumulator::from_bits(&fields.acc_bits).ok_or("no accumulators")?,
                rows: fields
                    .row_bits
                    .iter()
                    .map(|r| r.iter().map(|&b| f64::from_bits(b)).collect())
                    .collect(),
                snapshots: fields.snapshots,
                wall_s: fields.wall_s,
            })
        },
    )
}

/// What happens at one step offset of the schedule.
#[derive(Default, Clone)]
struct Event {
    output: bool,
    /// snapshot file stem, e.g. "02_insert"
    snapshot: Option<String>,
}

fn rates(traj: &Trajectory, tau: f64, hinge: DVec2, com: DVec2) -> BucketRates {
    if !(tau >= 0.0 && tau < traj.duration_s()) {
        return BucketRates::default();
    }
    let v3 = |v: DVec2| DVec3::new(v.x, 0.0, v.y);
    BucketRates {
        hinge_velocity: v3(traj.point_velocity(hinge, tau)),
        com_velocity: v3(traj.point_velocity(com, tau)),
        lip_velocity: v3(traj.lip_velocity(tau)),
        angular_velocity: traj.angular_velocity3(tau),
    }
}

fn phase_at(phases: &[(String, f64)], tau: f64) -> &str {
    let mut name = "start";
    for (p, t0) in phases {
        if p != "end" && tau >= *t0 {
            name = p;
        }
    }
    if let Some((_, end)) = phases.last()
        && tau >= *end
    {
        name = "hold";
    }
    name
}

/// Form the pile if its checkpoint is missing; returns whether it was
/// formed now, and its record if so. A checkpoint that is there but cannot serve this scoop is
/// refused ([`usable_checkpoint`]), never formed over.
pub fn ensure_checkpoint(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<Formation, ScoopError> {
    Ok(obtain_pile(ctx, loaded, true, on_pile_check)?.0)
}

/// The folder where a pile formed for a scoop writes its report, its
/// pictures and its progress: one of its own beside the checkpoint
/// (`<checkpoint stem>_formation/`), so that nothing there (a pile scene
/// copied beside its checkpoint, another pile's files) is written over.
pub fn formation_dir(checkpoint: &Path) -> PathBuf {
    let parent = checkpoint
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = checkpoint
        .file_stem()
        .map_or("pile".into(), |s| s.to_string_lossy().into_owned());
    parent.join(format!("{stem}_formation"))
}

/// The scoop's pile checkpoint, read and checked; `None` where there is no
/// file. A file that is there and cannot serve this scoop (not a
/// checkpoint, damaged, of another pile scene or another physics, a folder)
/// is an error that says what it is and how to form the right one: Scoop
/// never forms a pile over it.
pub fn usable_checkpoint(
    loaded: &LoadedScoop,
) -> Result<Option<checkpoint::PileCheckpoint>, ScoopError> {
    let path = &loaded.checkpoint;
    if path.symlink_metadata().is_err() {
        return Ok(None);
    }
    let form = format!(
        "form it with `scoop pile {} --out DIR` and set pile.checkpoint to DIR/{}, or move {} away and \
         run again to form the pile there",
        loaded.pile.origin,
        loaded.pile.scene.pile.checkpoint,
        path.display()
    );
    if path.is_dir() {
        return Err(ScoopError::StaleCheckpoint(format!(
            "the pile checkpoint {} is a folder, not a checkpoint file: {form}",
            path.display()
        )));
    }
    checkpoint::load(path, Some(&loaded.pile.source_hash))
        .map(Some)
        .map_err(|e| {
            ScoopError::StaleCheckpoint(format!("{e}. Scoop does not form a pile over it: {form}"))
        })
}

/// The pile a scoop starts from: its checkpoint when there is one (refused
/// when unusable), else, with `form`, formed now into the checkpoint's path
/// (its report in [`formation_dir`]); without `form` a missing checkpoint is
/// an error naming the command that forms it. Returns what was formed (as
/// in [`ensure_checkpoint`]) and the checkpoint.
fn obtain_pile(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    form: bool,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<(Formation, checkpoint::PileCheckpoint), ScoopError> {
    if let Some(usable) = usable_checkpoint(loaded)? {
        return Ok((Formation::reused(), usable));
    }
    let dir = formation_dir(&loaded.checkpoint);
    if !form {
        return Err(ScoopError::StaleCheckpoint(format!(
            "no pile checkpoint at {}: form it first (`scoop pile {} --out DIR`, with pile.checkpoint set to \
             DIR/{}; or `scoop run` of this scene, which forms it there), or pass --form-pile",
            loaded.checkpoint.display(),
            loaded.pile.origin,
            loaded.pile.scene.pile.checkpoint
        )));
    }
    log::info!(
        "no pile checkpoint at {}: forming the pile of {} first (its report into {})",
        loaded.checkpoint.display(),
        loaded.pile.origin,
        dir.display()
    );
    let report = crate::pile::build::form_pile_to(
        ctx,
        &loaded.pile,
        &dir,
        &loaded.checkpoint,
        on_pile_check,
    )?;
    if !report.formation.settled {
        log::warn!(
            "the pile did not settle (mean kinetic energy {:.3e} J per particle); the scoop starts from the state reached",
            report.formation.mean_kinetic_energy_j
        );
    }
    let formed = checkpoint::load(&loaded.checkpoint, Some(&loaded.pile.source_hash))?;
    Ok((
        Formation {
            formed_now: true,
            pile: Some(report.summary),
        },
        formed,
    ))
}

fn write_force_png(table: &CsvTable, path: &Path, title: &str) -> Result<(), ScoopError> {
    let col = |name: &str| COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
    let series = |name: &str, scale: f64| -> Vec<(f64, f64)> {
        table
            .rows()
            .iter()
            .map(|r| (r[0], r[col(name)] * scale))
            .collect()
    };
    let plot_err =
        |e: crate::output::plot::PlotError| ScoopError::Invalid(format!("force.png: {e}"));
    let mut top = Plot::new(
        format!("{}: resistance", title.replace('_', " ")),
        "t (s)",
        "resistance (N)",
    );
    top.height_px = 420;
    top.add(Series::new(
        "interval mean",
        series("resistance_N", 1.0),
        PALETTE[0],
    ));
    top.add(Series::new(
        "peak per interval",
        series("resistance_peak_N", 1.0),
        PALETTE[3],
    ));
    let mut bottom = Plot::new("material in the bucket", "t (s)", "volume (cm3)");
    bottom.height_px = 360;
    bottom.add(Series::new(
        "in bucket (bulk)",
        series("in_bucket_m3", 1e6),
        PALETTE[2],
    ));
    bottom.add(Series::new(
        "in bucket (solid)",
        series("in_bucket_solid_m3", 1e6),
        PALETTE[4],
    ));
    let bytes = Plot::stacked_png(&[&top, &bottom]).map_err(plot_err)?;
    crate::output::write_atomic(path, &bytes)
}

/// The outline of what counts as held (struck profile, strike line and heap)
/// at a pose, drawn over the snapshots.
fn held_outline(bucket: &crate::bucket::Bucket, pose: &BucketPose) -> Outline {
    let mut ring: Vec<DVec2> = bucket.profile.points.clone();
    ring.extend(metrics::heap_apex(bucket));
    let points = ring
        .iter()
        .map(|q| {
            let w = crate::bucket::Bucket::to_world(
                DVec3::new(q.x, 0.0, q.y),
                pose.lip,
                pose.angle_rad,
            );
            [w.x, w.z]
        })
        .collect();
    Outline {
        points,
        closed: true,
        rgba: [120, 120, 120, 255],
        width_px: 1.0,
    }
}

/// Where a scoop goes on its pile, found before any step: the pile (formed
/// first if its checkpoint is missing), the section plane, the pile's
/// geometry, the start, and the trajectory, checked against the domain.
struct ScoopPath {
    formed: Formation,
    ckpt: checkpoint::PileCheckpoint,
    pile_particles: Vec<ParticleState>,
    /// the bucket's mid-plane and the snapshots' section plane (m)
    y0: f64,
    /// the snapshots' slab half-thickness (m)
    half: f64,
    floor_z: f64,
    pile_geometry: PileGeometry,
    /// whether `pile_geometry` was measured from the checkpoint
    measured: bool,
    start: DVec2,
    speeds: crate::trajectory::Speeds,
    trajectory: Trajectory,
    /// the uncut pile the bucket's plates drive through along the path
    plough: Plough,
}

/// The bucket on its trajectory in the section plane, for the plough check.
struct BucketOnPath<'a> {
    bucket: &'a crate::bucket::Bucket,
    trajectory: &'a Trajectory,
}

impl PathGeometry for BucketOnPath<'_> {
    fn profile_at(&self, t: f64) -> Vec<DVec2> {
        let (lip, angle) = (self.trajectory.lip3(t, 0.0), self.trajectory.angle(t));
        self.bucket
            .profile
            .points
            .iter()
            .map(|q| {
                let w = crate::bucket::Bucket::to_world(DVec3::new(q.x, 0.0, q.y), lip, angle);
                DVec2::new(w.x, w.z)
            })
            .collect()
    }
    fn lip_at(&self, t: f64) -> DVec2 {
        self.trajectory.lip(t)
    }
}

/// Cells of the plough check's raster (m): 0.5 mm, a hundredth of a cm2
/// each.
const PLOUGH_CELL_M: f64 = 5e-4;

/// The plough check of `trajectory` on the pile's cross-section before the
/// run: the tops of the spheres within the bucket's width about its
/// mid-plane `y0`, in bins of half the largest radius.
fn plough_check(
    loaded: &LoadedScoop,
    pile_particles: &[ParticleState],
    y0: f64,
    floor_z: f64,
    trajectory: &Trajectory,
) -> Plough {
    let spheres: Vec<(f64, f64, f64, f64)> = pile_particles
        .iter()
        .map(|p| (p.position.x, p.position.y, p.position.z, p.radius))
        .collect();
    let surface = repose::surface_profile(
        &spheres,
        y0,
        0.5 * loaded.bucket.spec.inner_width_m,
        0.5 * loaded.pile.scene.max_radius(),
    );
    path_plough(loaded, &PileSection { surface, floor_z }, trajectory)
}

/// The plough check of `trajectory` on the pile's cross-section `section`.
fn path_plough(loaded: &LoadedScoop, section: &PileSection, trajectory: &Trajectory) -> Plough {
    let duration = trajectory.duration_s();
    let top = bucket_top_speed(&loaded.bucket, trajectory);
    // a sample per cell the fastest point moves, at least 400
    let samples = ((duration * top / PLOUGH_CELL_M).ceil() as usize).clamp(400, 200_000);
    let phases: Vec<(String, f64)> = trajectory
        .phase_times()
        .into_iter()
        .filter(|(p, _)| p != "end")
        .collect();
    let path = BucketOnPath {
        bucket: &loaded.bucket,
        trajectory,
    };
    let p = plough(section, &path, &phases, duration, samples, PLOUGH_CELL_M);
    if p.area_m2 > PLOUGH_WARN_M2 {
        log::warn!(
            "the bucket's plates drive through {:.2} cm2 of ore the lip has not cut (most in phase {}): \
             the path ploughs (a heel below the lip's cut); docs/trajectories.md",
            p.area_m2 * 1e4,
            p.worst_phase.as_deref().unwrap_or("?")
        );
    }
    p
}

/// The path of `loaded` on the pile of `ckpt` (`formed`: what
/// [`obtain_pile`] formed), checked against the domain; no simulation.
fn plan_path(
    loaded: &LoadedScoop,
    formed: Formation,
    ckpt: checkpoint::PileCheckpoint,
) -> Result<ScoopPath, ScoopError> {
    let s = &loaded.scoop;
    let pile_scene = &loaded.pile.scene;
    let bucket = &loaded.bucket;
    let pile_particles = ckpt.state.particles()?;

    // the section plane and the bucket's mid-plane
    let (pile_y, pile_half) = crate::pile::build::section(&loaded.pile);
    let y0 = s.section.y_m.unwrap_or(pile_y);
    let half = s.section.half_thickness_m.unwrap_or(pile_half);
    let floor_z = pile_scene.domain.min_m[2];
    let (pile_geometry, measured) = match s.pile_geometry {
        Some(g) => (g, false),
        None => (
            // across the bucket's width: more particles than the section
            // slab, and the front the bucket meets
            measure_pile(
                &pile_particles,
                y0,
                half.max(0.5 * bucket.spec.inner_width_m),
                floor_z,
                0.5 * pile_scene.max_radius(),
            )?,
            true,
        ),
    };
    let start = clear_start(
        loaded,
        &pile_geometry,
        &pile_particles,
        y0,
        pile_scene.domain.min_m[0],
    )?;
    let speeds = loaded.speeds();
    let trajectory = Trajectory::build_with_pivots(
        &s.trajectory,
        &pile_geometry,
        &speeds,
        start,
        bucket.spec.bottom_length_m,
        bucket_pivots(bucket),
    )
    .map_err(|e| trajectory_error(loaded, &e))?;
    let duration = trajectory.duration_s();
    log::info!(
        "{} trajectory on a pile with toe at x = {:.4} m, slope {:.1} deg, crest {:.3} m ({}): {:.3} s, then {:.2} s hold",
        trajectory.method(),
        pile_geometry.toe_x_m,
        pile_geometry.repose_deg,
        pile_geometry.crest_height_m,
        if measured { "measured" } else { "given" },
        duration,
        s.hold_s
    );
    check_in_domain(bucket, &trajectory, y0, pile_scene)?;
    let plough = plough_check(loaded, &pile_particles, y0, floor_z, &trajectory);
    Ok(ScoopPath {
        formed,
        ckpt,
        pile_particles,
        y0,
        half,
        floor_z,
        pile_geometry,
        measured,
        start,
        speeds,
        trajectory,
        plough,
    })
}

/// The snapshots' window (x from the domain's ends, z from the floor to a
/// little over the pile and the bucket's highest point on its path) and
/// section view.
fn snapshot_view(
    loaded: &LoadedScoop,
    pile_particles: &[ParticleState],
    trajectory: &Trajectory,
    y0: f64,
    half: f64,
    floor_z: f64,
) -> ([f64; 4], SectionView) {
    let dom = &loaded.pile.scene.domain;
    let duration = trajectory.duration_s();
    let mut top = pile_particles
        .iter()
        .map(|p| p.position.z + p.radius)
        .fold(floor_z, f64::max);
    for i in 0..=64 {
        let tau = duration * i as f64 / 64.0;
        let lip = trajectory.lip3(tau, y0);
        for v in loaded.bucket.vertices_world(lip, trajectory.angle(tau)) {
            top = top.max(v.z);
        }
    }
    let window = [
        dom.min_m[0],
        dom.max_m[0],
        floor_z,
        (top + 0.05 * (top - floor_z)).min(dom.max_m[2]),
    ];
    let view = SectionView::new(
        y0,
        half,
        window,
        SNAPSHOT_WIDTH_PX,
        loaded.scoop.snapshot_speed_max_m_s,
    );
    (window, view)
}

/// The pile's step was checked for its own impacts (a fall through the
/// domain); the bucket strikes the ore on top of that: the step must resolve
/// impacts at both speeds together. Returns the bucket's top speed.
fn check_bucket_impacts(
    loaded: &LoadedScoop,
    prepared: &mut crate::setup::Prepared,
    trajectory: &Trajectory,
) -> Result<f64, ScoopError> {
    let bucket_speed = bucket_top_speed(&loaded.bucket, trajectory);
    log::debug!("the bucket's fastest point moves at {bucket_speed:.4} m/s");
    prepared
        .recheck_time_step(prepared.impact_speed_m_s + bucket_speed)
        .map_err(|e| {
            crate::scene::SceneError::invalid(
                "$.speeds",
                format!(
                    "the bucket's fastest point moves at {bucket_speed:.3} m/s, and the pile scene's time step \
                     cannot resolve its impacts on the ore: {e}; lower the speeds, or the pile scene's time step"
                ),
            )
            .with_origin(&loaded.origin)
        })?;
    Ok(bucket_speed)
}

/// What `scoop check` learns of a scoop's path on its pile without any
/// simulation.
#[derive(Debug, Clone)]
pub struct PathCheck {
    pub method: String,
    pub phases: usize,
    pub duration_s: f64,
    pub pile_particles: usize,
    pub pile_time_s: f64,
    pub pile_geometry: PileGeometry,
    pub bucket_top_speed_m_s: f64,
    pub plough: Plough,
}

/// Every check of a run that needs no simulation, against the pile of the
/// checkpoint: the checkpoint is this pile scene's, and the path (start,
/// trajectory, domain, floor, the time step against the bucket's speed) is
/// one the run would take. `None` where the checkpoint is missing (a run
/// forms the pile, and the path is checked then).
pub fn check_scoop_path(loaded: &LoadedScoop) -> Result<Option<PathCheck>, ScoopError> {
    let Some(ckpt) = usable_checkpoint(loaded)? else {
        return Ok(None);
    };
    let pile_time_s = ckpt.time_s;
    let path = plan_path(loaded, Formation::reused(), ckpt)?;
    let mut prepared = crate::setup::prepare(&loaded.pile)?;
    let bucket_top_speed_m_s = check_bucket_impacts(loaded, &mut prepared, &path.trajectory)?;
    Ok(Some(PathCheck {
        method: path.trajectory.method().to_string(),
        phases: path.trajectory.keyframes().len().saturating_sub(1),
        duration_s: path.trajectory.duration_s(),
        pile_particles: path.pile_particles.len(),
        pile_time_s,
        pile_geometry: path.pile_geometry,
        bucket_top_speed_m_s,
        plough: path.plough,
    }))
}

/// Most bucket poses a preview draws (about: every n-th keyframe, and the last).
const PREVIEW_POSES: usize = 12;

/// A scoop's path drawn on its pile without running it, to check a path
/// before spending the run on it: `out/preview.png` (the pile's cross-section
/// from its checkpoint, the bucket's outline at every keyframe (at most
/// about [`PREVIEW_POSES`]), light to dark, the lip's path in red and the slope it was planned on in blue) and
/// `out/path.json` (the trajectory's
/// phases and keyframes, the start, the pile's geometry, the bucket's top
/// speed). A missing checkpoint is an error unless `form_pile`, when the
/// pile is formed first as a run would; refuses what a run would refuse
/// before its first step, and then writes nothing.
/// Returns the `path.json` document.
pub fn preview_scoop(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    out: &Path,
    form_pile: bool,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<PathPreview, ScoopError> {
    let png_path = out.join("preview.png");
    let json_path = out.join("path.json");
    crate::output::ownership::check_free(&[&png_path, &json_path])?;
    let (formed, ckpt) = obtain_pile(ctx, loaded, form_pile, on_pile_check)?;
    let path = plan_path(loaded, formed, ckpt)?;
    std::fs::create_dir_all(out).map_err(|source| ScoopError::Io {
        path: out.display().to_string(),
        source,
    })?;
    crate::output::check_writable(&[&png_path, &json_path])?;
    let bucket = &loaded.bucket;
    let trajectory = &path.trajectory;
    let (window, view) = snapshot_view(
        loaded,
        &path.pile_particles,
        trajectory,
        path.y0,
        path.half,
        path.floor_z,
    );
    let mut prepared = crate::setup::prepare(&loaded.pile)?;
    let bucket_speed = check_bucket_impacts(loaded, &mut prepared, trajectory)?;
    // the pile scene's walls where they stand at the checkpoint
    let t_pile = path.ckpt.state.step as f64 * prepared.dt;
    let meshes: Vec<Vec<[DVec3; 3]>> = prepared
        .setup
        .meshes
        .iter()
        .map(|m| m.triangles_at(t_pile))
        .collect();
    let mut outlines = section_outlines(&prepared.setup.planes, &meshes, path.y0, window);
    let keyframes = trajectory.keyframes();
    let last = keyframes.len().saturating_sub(1).max(1) as f64;
    // a path of many phases (a recorded one) shows every n-th pose, and its last
    let every = keyframes.len().div_ceil(PREVIEW_POSES).max(1);
    for (i, kf) in keyframes.iter().enumerate() {
        if i % every != 0 && i + 1 != keyframes.len() {
            continue;
        }
        let mut o = held_outline(
            bucket,
            &BucketPose {
                lip: trajectory.lip3(kf.t_s, path.y0),
                angle_rad: kf.angle_rad,
            },
        );
        let grey = (190.0 - 150.0 * i as f64 / last).round() as u8;
        o.rgba = [grey, grey, grey, 255];
        outlines.push(o);
    }
    // the slope the path was planned on (the pile's geometry: measured
    // from the checkpoint unless the scene gives it)
    let g = &path.pile_geometry;
    outlines.push(Outline {
        points: vec![
            [g.toe_x_m, g.floor_z_m],
            [g.surface_x(g.crest_z()), g.crest_z()],
        ],
        closed: false,
        rgba: [40, 110, 210, 255],
        width_px: 1.0,
    });
    let duration = trajectory.duration_s();
    outlines.push(Outline {
        points: (0..=256)
            .map(|i| trajectory.lip(duration * f64::from(i) / 256.0).to_array())
            .collect(),
        closed: false,
        rgba: [200, 40, 40, 255],
        width_px: 2.0,
    });
    let mut renderer = SnapshotRenderer::new(ctx)?;
    // the pile at rest: no time, no speeds to read
    renderer.overlays.time_stamp = false;
    renderer.overlays.colour_bar = false;
    let snap = renderer.render(ctx, &path.pile_particles, &view, &outlines, 0.0)?;
    save_png(&snap, &png_path)?;
    let s = &loaded.scoop;
    let doc = PathPreview {
        scene: s.name.clone(),
        scene_file: loaded.origin.clone(),
        scene_hash: loaded.source_hash.clone(),
        method: trajectory.method().to_string(),
        trajectory: trajectory.report(),
        start_lip_m: [path.start.x, path.start.y],
        start_gap_m: path.pile_geometry.toe_x_m - path.start.x,
        plough_area_m2: path.plough.area_m2,
        plough: path.plough.clone(),
        speeds: path.speeds,
        hold_s: s.hold_s,
        bucket_top_speed_m_s: bucket_speed,
        bucket: PreviewBucket {
            mid_plane_y_m: path.y0,
        },
        pile: PreviewPile {
            checkpoint: loaded.checkpoint.display().to_string(),
            scene: loaded.pile.origin.clone(),
            particles: path.pile_particles.len(),
            geometry: path.pile_geometry,
            geometry_measured: path.measured,
            formation: path.formed.clone(),
        },
        preview: "preview.png".into(),
    };
    crate::output::write_record_atomic(&json_path, &doc)?;
    log::info!(
        "{} path: {} phases, {:.3} s; wrote {} and {}",
        trajectory.method(),
        keyframes.len().saturating_sub(1),
        duration,
        png_path.display(),
        json_path.display()
    );
    Ok(doc)
}

/// Run the scoop of `loaded`, writing into `out`. Returns the summary.
pub fn run_scoop(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    out: &Path,
    on_pile_check: impl FnMut(f64, f64),
    mut on_progress: impl FnMut(&ScoopProgress),
) -> Result<ScoopSummary, ScoopError> {
    let started = Instant::now();
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ScoopError::Io { path, source }
    };
    // The folder is made (and checked) before the pile is formed, which
    // takes minutes; a refusal before the first step removes it again if
    // this run made it.
    let made_here = !out.exists();
    std::fs::create_dir_all(out).map_err(io(out))?;
    let refused = |e: ScoopError| {
        if made_here {
            let _ = std::fs::remove_dir(out);
        }
        e
    };
    // No result of an earlier run in `out` may pass for this one's: a run
    // stopped part-way leaves no summary (its time series says how far it got).
    let summary_path = out.join("summary.json");
    crate::output::check_writable(&[&summary_path, &out.join("timeseries.csv")])
        .map_err(refused)?;
    crate::output::ownership::remove_ours(&summary_path).map_err(refused)?;
    let s = &loaded.scoop;
    let pile_scene = &loaded.pile.scene;
    let bucket = &loaded.bucket;

    let ScoopPath {
        formed,
        ckpt,
        pile_particles,
        y0,
        half,
        floor_z,
        pile_geometry,
        measured,
        start,
        speeds,
        trajectory,
        plough,
    } = obtain_pile(ctx, loaded, true, on_pile_check)
        .and_then(|(formed, ckpt)| plan_path(loaded, formed, ckpt))
        .map_err(refused)?;
    let duration = trajectory.duration_s();
    let phases = trajectory.phase_times();

    // the world: the pile scene's walls, the checkpoint's particles, the bucket
    let mut prepared = crate::setup::prepare(&loaded.pile).map_err(refused)?;
    check_bucket_impacts(loaded, &mut prepared, &trajectory).map_err(refused)?;
    std::fs::create_dir_all(out.join("snapshots")).map_err(io(&out.join("snapshots")))?;
    prepared.setup.particles = pile_particles
        .iter()
        .map(|p| Particle {
            position: p.position,
            velocity: p.velocity,
            angular_velocity: p.angular_velocity,
            radius: p.radius,
            material: p.material,
        })
        .collect();
    // the checkpoint's clumps, if any, with the pile's particles
    prepared.setup.clumps = ckpt.state.clumps()?;
    prepared.setup.release_s = Vec::new();
    let dt = prepared.dt;
    let material = pile_scene
        .material_index(&s.bucket_material)
        .map(|i| i as u32)
        .ok_or_else(|| ScoopError::Invalid(format!("no material '{}'", s.bucket_material)))?;
    let t0 = ckpt.state.step as f64 * dt;
    prepared.setup.meshes.push(bucket_wall(
        bucket,
        material,
        TrajectoryMotion {
            trajectory: trajectory.clone(),
            t0,
            y_mid: y0,
        },
    ));
    let bucket_mesh = prepared.setup.meshes.len() - 1;
    let gravity = prepared.setup.gravity;
    let mut world = World::new(ctx, prepared.setup)?;
    // a scoop stopped part way goes on from its saved progress
    let partial_path = scoop_partial_path(out);
    let pile_id = pile_identity(&loaded.checkpoint).unwrap_or_default();
    let resumed = load_scoop_partial(&partial_path, loaded, &pile_id);
    match &resumed {
        Some(p) => {
            world.restore_state(&p.state)?;
            log::info!(
                "continuing the scoop saved in {} after {} steps",
                partial_path.display(),
                p.done
            );
        }
        None => world.restore_particles(&ckpt.state)?,
    }

    let pose_at = |tau: f64| BucketPose {
        lip: trajectory.lip3(tau.clamp(0.0, duration), y0),
        angle_rad: trajectory.angle(tau.clamp(0.0, duration)),
    };
    let (bulk_density, bulk_density_measured) = match s.bulk_density_kg_m3 {
        Some(d) => (d, false),
        None => (
            formation::bulk_density(&pile_particles)
                .ok_or_else(|| {
                    ScoopError::Invalid(
                        "the pile is too thin to measure its bulk density (needed for V_w): form a larger pile \
                         or give bulk_density_kg_m3 in the scoop scene"
                            .into(),
                    )
                })?
                .0,
            true,
        ),
    };

    // the schedule: output intervals, phase changes (snapshots), extra snapshots
    let total_s = duration + s.hold_s;
    let total_steps = (total_s / dt).ceil() as u64;
    let to_step = |tau: f64| ((tau / dt).round() as u64).min(total_steps);
    let mut events: BTreeMap<u64, Event> = BTreeMap::new();
    let every = ((s.output_interval_s / dt).round() as u64).max(1);
    let mut k = every;
    while k < total_steps {
        events.entry(k).or_default().output = true;
        k += every;
    }
    events.entry(0).or_default().output = true;
    events.entry(total_steps).or_default().output = true;
    let mut stems: Vec<(u64, String)> = vec![(0, "00_start".into())];
    for (i, kf) in trajectory.keyframes().iter().enumerate().skip(1) {
        stems.push((to_step(kf.t_s), format!("{i:02}_{}", kf.phase)));
    }
    stems.push((total_steps, format!("{:02}_settled", stems.len())));
    if let Some(e) = s.snapshot_every_s {
        let mut tau = e;
        while tau < total_s {
            stems.push((to_step(tau), format!("t{:07.3}", tau)));
            tau += e;
        }
    }
    for (step, stem) in stems {
        let ev = events.entry(step).or_default();
        if ev.snapshot.is_none() {
            ev.snapshot = Some(stem);
        }
    }

    // snapshots
    let (window, view) = snapshot_view(loaded, &pile_particles, &trajectory, y0, half, floor_z);
    let mut renderer = SnapshotRenderer::new(ctx)?;
    let mut snapshots: Vec<String> = Vec::new();
    let mut render = |world: &World,
                      particles: &[ParticleState],
                      tau: f64,
                      stem: &str,
                      snapshots: &mut Vec<String>|
     -> Result<(), ScoopError> {
        let mut outlines = wall_outlines(world, y0, window);
        outlines.push(held_outline(bucket, &pose_at(tau)));
        let snap = renderer.render(ctx, particles, &view, &outlines, tau)?;
        let name = format!("snapshots/{stem}.png");
        save_png(&snap, &out.join(&name))?;
        snapshots.push(name);
        Ok(())
    };

    let hinge = DVec2::new(bucket.hinge.x, bucket.hinge.z);
    let com3 = metrics::mesh_centroid(&bucket.vertices, &bucket.triangles);
    let com = DVec2::new(com3.x, com3.z);
    let mass = bucket.spec.mass_kg;
    let work_start = phases
        .iter()
        .find(|(p, _)| p != "approach")
        .map(|(_, t)| *t)
        .unwrap_or(0.0);
    let t_w = duration - work_start;

    let mut table = CsvTable::new(COLUMNS.iter().map(|c| c.to_string()).collect());
    let mut acc = Accumulator::default();
    let mut load_now = Load::default();
    let csv_path = out.join("timeseries.csv");
    let mut done = 0u64;
    let mut wall_before = 0.0;
    let mut first_event = 0u64;
    if let Some(p) = resumed {
        // its events up to the saved step are done
        first_event = p.done + 1;
        for row in p.rows {
            table.push(row)?;
        }
        acc = p.acc;
        done = p.done;
        snapshots = p.snapshots;
        wall_before = p.wall_s;
    }
    let every_save = crate::pile::build::autosave_every()?;
    let mut last_save = Instant::now();
    let capacity = bucket.struck_capacity_m3();
    for (&step, ev) in events.range(first_event..) {
        // in pieces: `advance` keeps every step's wrench
        while step > done {
            let adv = match world.advance((step - done).min(crate::engine::MAX_ADVANCE_STEPS)) {
                Ok(a) => a,
                Err(e) => {
                    table.write(&csv_path)?;
                    return Err(e.into());
                }
            };
            for (k, w) in adv.wrenches[bucket_mesh].iter().enumerate() {
                let t = adv.t_start + k as f64 * dt;
                let tau = t - t0;
                let r = rates(&trajectory, tau, hinge, com);
                if r.lip_velocity.length() > 1e-9 {
                    acc.direction = r.lip_velocity.normalize();
                }
                let (p_particles, p_weight) = metrics::drive_power(w, &r, mass, gravity);
                let res = metrics::resistance(w.force, acc.direction);
                acc.energy_particles += p_particles * dt;
                acc.energy_weight += p_weight * dt;
                acc.energy_path += res * r.lip_velocity.length() * dt;
                acc.steps += 1;
                acc.force += w.force;
                acc.torque += w.torque;
                acc.resistance += res;
                acc.resistance_peak = acc.resistance_peak.max(res);
                acc.power += p_particles + p_weight;
                if tau >= work_start && tau <= duration {
                    acc.sampled.push(tau - work_start, res);
                    if res > acc.f_max {
                        acc.f_max = res;
                        acc.f_max_at = tau;
                    }
                    acc.force_max = acc.force_max.max(w.force.length());
                }
            }
            done += adv.steps;
        }
        let tau = done as f64 * dt;
        let particles = world.read_particles()?;
        load_now = metrics::load(bucket, &pose_at(tau), &particles);
        if ev.output {
            let (force, torque, res, res_peak, power) = acc.take_interval();
            let pose = pose_at(tau);
            table.push(vec![
                tau,
                pose.lip.x,
                pose.lip.z,
                pose.angle_rad.to_degrees(),
                force.x,
                force.y,
                force.z,
                torque.x,
                torque.y,
                torque.z,
                res,
                res_peak,
                power,
                acc.energy_particles + acc.energy_weight,
                acc.energy_particles,
                acc.energy_weight,
                load_now.bulk_m3(bulk_density),
                load_now.solid_m3,
                load_now.particles as f64,
            ])?;
            if table.rows().len().is_multiple_of(CSV_EVERY_ROWS) {
                table.write(&csv_path)?;
            }
        }
        if let Some(stem) = &ev.snapshot {
            render(&world, &particles, tau, stem, &mut snapshots)?;
        }
        on_progress(&ScoopProgress {
            done_steps: done,
            total_steps,
            t_s: tau,
            phase: phase_at(&phases, tau),
        });
        if done < total_steps && last_save.elapsed() >= every_save {
            // the rows so far go with it, and to the time series
            table.write(&csv_path)?;
            save_scoop_partial(
                &partial_path,
                &world,
                loaded,
                &pile_id,
                done,
                &acc,
                &table,
                &snapshots,
                wall_before + started.elapsed().as_secs_f64(),
            )?;
            last_save = Instant::now();
        }
    }
    table.write(&csv_path)?;
    write_force_png(&table, &out.join("force.png"), trajectory.method())?;

    let v_w = load_now.bulk_m3(bulk_density);
    let v_w_struck = load_now.struck_bulk_m3(bulk_density);
    let sampled = acc.sampled.peak();
    let zeta = v_w / capacity;
    let energy = acc.energy_particles + acc.energy_weight;
    let summary = ScoopSummary {
        scene: s.name.clone(),
        scene_file: loaded.origin.clone(),
        scene_hash: loaded.source_hash.clone(),
        method: trajectory.method().to_string(),
        adapter: ctx.describe(),
        particles: world.n_particles(),
        dt_s: dt,
        steps: done,
        wall_s: wall_before + started.elapsed().as_secs_f64(),
        v_w_m3: v_w,
        v_w_solid_m3: load_now.solid_m3,
        m_w_kg: load_now.mass_kg,
        held_particles: load_now.particles,
        held_in_heap_particles: load_now.heap_particles,
        capacity_m3: capacity,
        bulk_density_kg_m3: bulk_density,
        bulk_density_measured,
        full_bucket_rate: zeta,
        t_w_s: t_w,
        full_bucket_rate_per_s: zeta / t_w,
        f_max_n: acc.f_max,
        f_max_at_s: acc.f_max_at,
        force_max_n: acc.force_max,
        energy_j: energy,
        energy_particles_j: acc.energy_particles,
        energy_weight_j: acc.energy_weight,
        trajectory_s: duration,
        hold_s: s.hold_s,
        pile: ScoopPile {
            checkpoint: loaded.checkpoint.display().to_string(),
            scene: loaded.pile.origin.clone(),
            geometry: pile_geometry,
            geometry_measured: measured,
            formation: formed,
        },
        speeds,
        start_lip_m: [start.x, start.y],
        start_gap_m: pile_geometry.toe_x_m - start.x,
        bucket: BucketRecord {
            mass_kg: mass,
            hinge_m: bucket.hinge.to_array(),
            centre_of_mass_m: com3.to_array(),
            material: s.bucket_material.clone(),
            mid_plane_y_m: y0,
        },
        trajectory: trajectory.report(),
        snapshots,
        paper_table3: paper_table3(trajectory.method()).map(PaperRow::from_table3),
        plough_area_m2: plough.area_m2,
        plough,
        f_max_sampled_n: sampled.map(|s| s.0),
        f_max_sampled_at_s: sampled.map(|s| s.1 + work_start),
        f_max_sample_interval_s: SAMPLE_INTERVAL_S,
        energy_paper_j: acc.energy_path + acc.energy_weight,
        energy_path_j: acc.energy_path,
        v_w_struck_m3: v_w_struck,
        full_bucket_rate_struck: v_w_struck / capacity,
        full_bucket_rate_solid: load_now.solid_m3 / capacity,
    };
    crate::output::write_record_atomic(&summary_path, &summary)?;
    checkpoint::remove_progress(&partial_path);
    log::info!(
        "{}: V_w = {:.3e} m3 (zeta {:.1} %), t_w = {:.2} s, f_max = {:.2} N, energy {:.3} J, {:.0} s wall",
        trajectory.method(),
        v_w,
        100.0 * zeta,
        t_w,
        acc.f_max,
        energy,
        started.elapsed().as_secs_f64()
    );
    Ok(summary)
}

/// How far a bucket vertex may poke out of the domain (the heel arc dips a
/// hair below the lip's height as the bucket tilts about the heel).
const DOMAIN_TOLERANCE_M: f64 = 1e-3;

/// The first sampled moment at which a bucket vertex lies more than
/// `margin` outside `scene`'s domain, and that vertex.
fn first_exit(
    bucket: &crate::bucket::Bucket,
    trajectory: &Trajectory,
    y0: f64,
    scene: &crate::scene::Scene,
    margin: f64,
) -> Option<(f64, DVec3)> {
    let (lo, hi) = (
        DVec3::from_array(scene.domain.min_m) - margin,
        DVec3::from_array(scene.domain.max_m) + margin,
    );
    let duration = trajectory.duration_s();
    (0..=128).find_map(|i| {
        let tau = duration * i as f64 / 128.0;
        let lip = trajectory.lip3(tau, y0);
        bucket
            .vertices_world(lip, trajectory.angle(tau))
            .into_iter()
            .find(|v| v.cmplt(lo).any() || v.cmpgt(hi).any())
            .map(|v| (tau, v))
    })
}

/// Refuse a trajectory that takes the bucket out of the domain.
fn check_in_domain(
    bucket: &crate::bucket::Bucket,
    trajectory: &Trajectory,
    y0: f64,
    scene: &crate::scene::Scene,
) -> Result<(), ScoopError> {
    match first_exit(bucket, trajectory, y0, scene, DOMAIN_TOLERANCE_M) {
        Some((tau, v)) => Err(ScoopError::Invalid(format!(
            "the bucket leaves the pile's domain at t = {tau:.3} s (phase {}): a bucket corner reaches \
             ({:.3}, {:.3}, {:.3}) m, the domain is {:?} to {:?} m; enlarge the pile scene's domain, \
             shorten the trajectory or start closer to the pile",
            phase_at(&trajectory.phase_times(), tau),
            v.x,
            v.y,
            v.z,
            scene.domain.min_m,
            scene.domain.max_m
        ))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spheres packed under a 35 deg slope from a toe at x = 0.1 m, up to a
    /// flat top at 0.1 m: the measured toe and angle are the surface line's.
    #[test]
    fn the_pile_front_is_measured_from_the_particles() {
        let r = 0.002;
        let beta = 35f64.to_radians();
        let mut particles = Vec::new();
        let mut id = 0;
        let mut rng = crate::scene::SplitMix64::new(7);
        for i in 0..200 {
            for k in 0..60 {
                for j in 0..5 {
                    let x = 0.05 + (i as f64 + 0.3 * rng.next_f64()) * 2.0 * r;
                    let z = r + k as f64 * 2.0 * r;
                    let surface = ((x - 0.1) * beta.tan()).min(0.1);
                    if z + r > surface {
                        continue;
                    }
                    particles.push(ParticleState {
                        id,
                        position: DVec3::new(x, 0.04 + j as f64 * 2.0 * r, z),
                        velocity: DVec3::ZERO,
                        angular_velocity: DVec3::ZERO,
                        radius: r,
                        mass: 1e-4,
                        material: 0,
                    });
                    id += 1;
                }
            }
        }
        let g = measure_pile(&particles, 0.044, 0.006, 0.0, r).unwrap();
        eprintln!("{g:?}");
        assert!((g.repose_deg - 35.0).abs() < 1.5, "{g:?}");
        assert!((g.toe_x_m - 0.1).abs() < 0.01, "{g:?}");
        assert!((g.crest_height_m - 0.1).abs() < 2.0 * r, "{g:?}");
        // a slope that falls towards +x is refused
        let mirrored: Vec<ParticleState> = particles
            .iter()
            .map(|p| ParticleState {
                position: DVec3::new(1.0 - p.position.x, p.position.y, p.position.z),
                ..*p
            })
            .collect();
        assert!(measure_pile(&mirrored, 0.044, 0.006, 0.0, r).is_err());
    }

    /// The shipped scoop scenes' paths on the analytic outline of the default
    /// pile (toe, angle of repose and crest as measured on it): the
    /// one-step, excavation, coordinated and optimised paths plough less
    /// than 0.5 cm2; the former coordinated one, curling to 45 deg about the
    /// lip held on the slope line, drives its heel through several cm2 of
    /// uncut ore.
    #[test]
    fn the_default_paths_plough_what_their_pivots_make_them() {
        let geometry = PileGeometry {
            toe_x_m: 0.1928,
            floor_z_m: 0.0,
            repose_deg: 36.2,
            crest_height_m: 0.1336,
        };
        let tan = geometry.repose_deg.to_radians().tan();
        let crest_x = geometry.toe_x_m + geometry.crest_height_m / tan;
        let section = PileSection {
            surface: vec![
                (geometry.toe_x_m, 0.0),
                (crest_x, geometry.crest_height_m),
                (0.5, geometry.crest_height_m),
            ],
            floor_z: 0.0,
        };
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let area = |name: &str| {
            let loaded = crate::scooping::load_scoop_scene(&root.join(name)).unwrap();
            let trajectory = trajectory_on(&loaded, &geometry).unwrap();
            let p = path_plough(&loaded, &section, &trajectory);
            eprintln!("{name}: {:.3} cm2 ({:?})", p.area_m2 * 1e4, p.worst_phase);
            p
        };
        for name in [
            "one_step.json",
            "excavation.json",
            "coordinated.json",
            "optimised.json",
        ] {
            let p = area(name);
            assert!(p.area_m2 < 0.5e-4, "{name}: {p:?}");
        }
        let p = area("variants/coordinated_full_curl.json");
        assert!(p.area_m2 > 5e-4, "{p:?}");
        assert_eq!(p.worst_phase.as_deref(), Some("advance_tilt"));
    }
}
