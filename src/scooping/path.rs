//! Where a scoop goes, found before any step: the pile measured from its
//! checkpoint, the trajectory built on it, checked against the domain, the
//! run's length and the bucket's speed, and what the path ploughs.

use super::TrajectoryMotion;
use super::accumulate::*;
use super::metrics::{self, BucketPose};
use super::pile_source::*;
use super::plough::{PLOUGH_WARN_M2, PathGeometry, PileSection, Plough, plough};
use super::spec::LoadedScoop;
use crate::engine::{MeshMotion, ParticleState};
use crate::error::ScoopError;
use crate::pile::{checkpoint, repose};
use crate::scooping::summary::Formation;
use crate::trajectory::{BucketPivots, PileGeometry, Trajectory, TrajectoryError};
use glam::{DVec2, DVec3};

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
pub(crate) fn trajectory_error_path(loaded: &LoadedScoop, e: &TrajectoryError) -> String {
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
pub(crate) fn trajectory_error(
    loaded: &LoadedScoop,
    e: &TrajectoryError,
) -> crate::scene::SceneError {
    crate::scene::SceneError::invalid(trajectory_error_path(loaded, e), e.to_string())
        .with_origin(&loaded.origin)
}

/// The scene's trajectory on a pile of `geometry`, the lip starting
/// `start.gap_m` in front of the toe at `start.height_m`.
pub(crate) fn trajectory_on(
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
pub(crate) const EARLY_DOMAIN_MARGIN_M: f64 = 0.05;

/// The pile the scene foresees before any is formed: `pile_geometry`, or
/// the pile scene's cut (toe, angle, crest on the domain's floor); none for
/// a pile the run must measure (poured, or released from a gate).
pub(crate) fn foreseen_pile(loaded: &LoadedScoop) -> Option<PileGeometry> {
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
pub(crate) fn check_domain_before_the_pile(
    loaded: &LoadedScoop,
) -> Result<(), crate::scene::SceneError> {
    let Some(geometry) = foreseen_pile(loaded) else {
        return Ok(());
    };
    let Ok(trajectory) = trajectory_on(loaded, &geometry) else {
        return Ok(());
    };
    let scene = &loaded.pile.scene;
    let (pile_y, _) = loaded.pile.scene.section_plane();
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

/// Most ParaView frames one scoop may ask for with `vtk_every_s` (a frame
/// of the default pile is about 0.3 MB).
const MAX_VTK_FRAMES: f64 = 5_000.0;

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
pub(crate) fn check_run_length(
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
    let clock = crate::engine::Clock::new(dt);
    let max_steps = crate::setup::MAX_STEPS as f64;
    let path_s = trajectory.duration_s();
    if !clock.steps_in(path_s).is_finite() || clock.steps_in(path_s) > max_steps {
        return Err(invalid(
            "$.start.gap_m",
            format!(
                "the bucket's path takes {path_s:.3e} s, {:.3e} steps of the pile's {dt:.3e} s, more than the \
                 {max_steps:.0e} one run may take: start.gap_m ({:e} m) or a speed of $.speeds is off by orders \
                 of magnitude",
                clock.steps_in(path_s),
                s.start.gap_m
            ),
        ));
    }
    if !clock.steps_in(s.hold_s).is_finite() || clock.steps_in(s.hold_s) > max_steps {
        return Err(invalid(
            "$.hold_s",
            format!(
                "a hold of {:e} s is {:.3e} steps of the pile's {dt:.3e} s, more than the {max_steps:.0e} one run \
                 may take; a hold of 0.2-1 s lets the ore in the bucket settle",
                s.hold_s,
                clock.steps_in(s.hold_s)
            ),
        ));
    }
    if let Some(every) = s.vtk_every_s {
        let count = (path_s + s.hold_s) / every;
        if !count.is_finite() || count > MAX_VTK_FRAMES {
            return Err(invalid(
                "$.vtk_every_s",
                format!(
                    "a ParaView frame every {every:e} s of a {:.3} s scoop is {count:.3e} frames, more than the \
                     {MAX_VTK_FRAMES:.0} a scoop may write; raise vtk_every_s (0.02 s gives {:.0})",
                    path_s + s.hold_s,
                    (path_s + s.hold_s) / 0.02
                ),
            ));
        }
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
pub(crate) const START_BACKOFF_M: f64 = 0.002;

/// The bucket's start (lip x, z): `start.gap_m` in front of the toe, moved
/// back (in 2 mm steps) past stray particles that touch or lie in the bucket
/// there, such as runout on the floor in front of the toe: a bucket cannot
/// start inside a particle (the overlap would fire it off). Refused when
/// more than 1% of the particles touch it at the given gap (the bucket
/// would start inside the pile) or when no start clear of the particles
/// keeps the bucket in the domain.
pub(crate) fn clear_start(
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

/// Where a scoop goes on its pile, found before any step: the pile (formed
/// first if its checkpoint is missing), the section plane, the pile's
/// geometry, the start, and the trajectory, checked against the domain.
pub(crate) struct ScoopPath {
    pub(crate) formed: Formation,
    pub(crate) ckpt: checkpoint::PileCheckpoint,
    pub(crate) pile_particles: Vec<ParticleState>,
    /// the bucket's mid-plane and the snapshots' section plane (m)
    pub(crate) y0: f64,
    /// the snapshots' slab half-thickness (m)
    pub(crate) half: f64,
    pub(crate) floor_z: f64,
    pub(crate) pile_geometry: PileGeometry,
    /// whether `pile_geometry` was measured from the checkpoint
    pub(crate) measured: bool,
    pub(crate) start: DVec2,
    pub(crate) speeds: crate::trajectory::Speeds,
    pub(crate) trajectory: Trajectory,
    /// the uncut pile the bucket's plates drive through along the path
    pub(crate) plough: Plough,
}

/// The bucket on its trajectory in the section plane, for the plough check.
pub(crate) struct BucketOnPath<'a> {
    pub(crate) bucket: &'a crate::bucket::Bucket,
    pub(crate) trajectory: &'a Trajectory,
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
pub(crate) const PLOUGH_CELL_M: f64 = 5e-4;

/// The plough check of `trajectory` on the pile's cross-section before the
/// run: the tops of the spheres within the bucket's width about its
/// mid-plane `y0`, in bins of half the largest radius.
pub(crate) fn plough_check(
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
pub(crate) fn path_plough(
    loaded: &LoadedScoop,
    section: &PileSection,
    trajectory: &Trajectory,
) -> Plough {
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
pub(crate) fn plan_path(
    loaded: &LoadedScoop,
    formed: Formation,
    ckpt: checkpoint::PileCheckpoint,
) -> Result<ScoopPath, ScoopError> {
    let s = &loaded.scoop;
    let pile_scene = &loaded.pile.scene;
    let bucket = &loaded.bucket;
    let pile_particles = ckpt.state.particles()?;

    // the section plane and the bucket's mid-plane
    let (pile_y, pile_half) = loaded.pile.scene.section_plane();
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

/// The pile scene prepared for the scoop along `trajectory`: at the scoop's
/// time step (the pile's times `time_step_factor`), checked for the
/// bucket's impacts (a refusal here is still before any step). Returns the
/// bucket's top speed too.
pub(crate) fn prepare_scoop_world(
    loaded: &LoadedScoop,
    trajectory: &Trajectory,
) -> Result<(crate::setup::Prepared, f64), ScoopError> {
    // a time-step check steps the scoop finer than the pile was formed
    let mut prepared = crate::setup::prepare_at(&loaded.pile, loaded.scoop.time_step_factor)?;
    let bucket_speed = check_bucket_impacts(loaded, &mut prepared, trajectory)?;
    Ok((prepared, bucket_speed))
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
    let (_, bucket_top_speed_m_s) = prepare_scoop_world(loaded, &path.trajectory)?;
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

/// How far a bucket vertex may poke out of the domain (the heel arc dips a
/// hair below the lip's height as the bucket tilts about the heel).
pub(crate) const DOMAIN_TOLERANCE_M: f64 = 1e-3;

/// The first sampled moment at which a bucket vertex lies more than
/// `margin` outside `scene`'s domain, and that vertex.
pub(crate) fn first_exit(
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
pub(crate) fn check_in_domain(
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
    pub(crate) fn the_pile_front_is_measured_from_the_particles() {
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
    pub(crate) fn the_default_paths_plough_what_their_pivots_make_them() {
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
        // every shipped scoop of the default pile builds its path on it
        // (a path that dips the heel below the floor is refused)
        let mut built = 0;
        for entry in std::fs::read_dir(&root).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let value: serde_json::Value = match serde_json::from_str(&text) {
                Ok(v) => v,
                Err(_) => continue,
            };
            if value.get("trajectory").is_none() || value["pile"]["scene"] != "pile.json" {
                continue;
            }
            let loaded = crate::scooping::load_scoop_scene(&path).unwrap();
            if let Err(e) = trajectory_on(&loaded, &geometry) {
                panic!("{}: {e}", path.display());
            }
            built += 1;
        }
        assert!(built >= 7, "{built} scoop scenes of the default pile");
    }
}
