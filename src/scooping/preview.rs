//! `scoop preview`: a scoop scene's path drawn on its pile without a run,
//! and the section view the run's snapshots share.

use super::metrics::{self, BucketPose};
use super::path::*;
use super::pile_source::*;
use super::run::*;
use super::spec::LoadedScoop;
use crate::engine::ParticleState;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::section::section_outlines;
use crate::output::snapshot::{Outline, SectionView, SnapshotRenderer, save_png};
use crate::scooping::summary::{PathPreview, PreviewBucket, PreviewPile};
use crate::trajectory::Trajectory;
use glam::{DVec2, DVec3};
use std::path::Path;

/// The outline of what counts as held (struck profile, strike line and heap)
/// at a pose, drawn over the snapshots.
pub(crate) fn held_outline(bucket: &crate::bucket::Bucket, pose: &BucketPose) -> Outline {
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

/// The snapshots' window (x from the domain's ends, z from the floor to a
/// little over the pile and the bucket's highest point on its path) and
/// section view.
pub(crate) fn snapshot_view(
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

/// Most bucket poses a preview draws (about: every n-th keyframe, and the last).
pub(crate) const PREVIEW_POSES: usize = 12;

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
    let (prepared, bucket_speed) = prepare_scoop_world(loaded, &path.trajectory)?;
    let snap = path_preview(ctx, loaded, &path, &prepared)?;
    let trajectory = &path.trajectory;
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
        trajectory.keyframes().len().saturating_sub(1),
        trajectory.duration_s(),
        png_path.display(),
        json_path.display()
    );
    Ok(doc)
}

/// The preview's image: the pile's cross-section at the checkpoint with
/// the bucket at the path's keyframes, the lip's path and the slope it was
/// planned on (`prepared`: the pile scene's walls, checked for the bucket).
pub(crate) fn path_preview(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    path: &ScoopPath,
    prepared: &crate::setup::Prepared,
) -> Result<crate::output::snapshot::Snapshot, ScoopError> {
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
    Ok(snap)
}
