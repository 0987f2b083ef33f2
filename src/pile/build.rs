//! `scoop pile`: form the pile of a scene, measure it, and save it.

use super::checkpoint;
use super::formation::{Autosave, Formation, SettleCriterion, bulk_density, settle};
use super::repose;
use super::summary::{CutSummary, FillRecord, PileSummary, PourSummary};
use crate::engine::World;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::section::wall_outlines;
use crate::output::snapshot::{Overlays, SectionView, Snapshot, SnapshotRenderer, save_png};
use crate::scene::LoadedScene;

/// Width of the pile snapshots, px.
pub const SNAPSHOT_WIDTH_PX: u32 = 1200;
/// Top of the speed colour scale of pile snapshots, m/s (a settled pile is all blue).
pub const SNAPSHOT_SPEED_MAX: f64 = 0.1;
use std::path::{Path, PathBuf};

/// The cut pile settles for at least this long before it may count as
/// settled (it starts from rest, without contact history).
pub const RELAX_MIN_S: f64 = 0.2;

/// What `scoop pile` measured and wrote.
pub struct PileReport {
    /// the world as it was saved (to continue it, or to compare with a restart)
    pub world: World,
    pub formation: Formation,
    pub angle_profile_deg: Option<f64>,
    /// the paper's image method (mean of the opening and closing fits)
    pub angle_image_deg: Option<f64>,
    pub bulk_density_kg_m3: Option<f64>,
    pub checkpoint: PathBuf,
    pub summary: PileSummary,
}

/// The progress file of a formation under way: `<checkpoint>.partial`
/// beside the checkpoint, removed once the pile is saved.
pub fn partial_path(loaded: &LoadedScene, out: &Path) -> PathBuf {
    out.join(format!("{}.partial", loaded.scene.pile.checkpoint))
}

/// What a formation's saved progress holds beside the engine state.
#[derive(serde::Serialize, serde::Deserialize)]
struct FormationProgress {
    /// "fill", or "relax" after the cut
    phase: String,
    fill: Option<FillRecord>,
    time_s: f64,
}

/// A formation stopped part way: the world's state, which phase it was in
/// ("fill", or "relax" after the cut), and what the fill left for the
/// summary.
struct Partial {
    state: crate::engine::EngineState,
    phase: String,
    /// none in the fill phase
    fill: Option<FillRecord>,
}

fn save_partial(
    path: &Path,
    world: &World,
    loaded: &LoadedScene,
    phase: &str,
    fill: Option<&FillRecord>,
) -> Result<(), ScoopError> {
    crate::runner::save_progress(
        path,
        &world.save_state()?,
        "pile_partial",
        &loaded.source_hash,
        &FormationProgress {
            phase: phase.to_string(),
            fill: fill.cloned(),
            time_s: world.time(),
        },
        &format!("at t = {:.4} s ({phase})", world.time()),
    )
}

/// The partial formation at `path`, if there is one of this scene.
fn load_partial(path: &Path, loaded: &LoadedScene) -> Option<Partial> {
    crate::runner::load_progress(
        path,
        "pile_partial",
        &loaded.source_hash,
        |state, fields: FormationProgress| {
            Ok(Partial {
                state,
                phase: fields.phase,
                fill: fields.fill,
            })
        },
    )
}

/// The paper's image method on a side view of the pile: the middle half of
/// the channel's width (away from the side walls) projected at full radius,
/// with no overlays or walls, in `window`. Returns the fit and the image with
/// the fitted lines drawn, or None (logged) when no slope can be fitted.
pub fn repose_image(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    particles: &[crate::engine::ParticleState],
    window: [f64; 4],
    time_s: f64,
) -> Result<Option<(repose::ReposeImage, Snapshot)>, ScoopError> {
    let s = &loaded.scene;
    let (y0, half) = loaded.scene.section_plane();
    let mut side = SectionView::new(y0, half, window, SNAPSHOT_WIDTH_PX, SNAPSHOT_SPEED_MAX);
    side.full_discs = true;
    side.half_thickness = half.max(0.25 * (s.domain.max_m[1] - s.domain.min_m[1]));
    let mut renderer = SnapshotRenderer::new(ctx)?;
    renderer.overlays = Overlays {
        colour_bar: false,
        time_stamp: false,
        scale_bar: false,
    };
    let bare = renderer.render(ctx, particles, &side, &[], time_s)?;
    Ok(
        match repose::repose_from_image(&bare.image, &repose::ReposeParams::default()) {
            Ok(fit) => {
                let drawn = Snapshot {
                    image: repose::draw_fits(&bare.image, &fit),
                    metres_per_px: bare.metres_per_px,
                };
                Some((fit, drawn))
            }
            Err(e) => {
                log::warn!("angle of repose from the pile image: {e}");
                None
            }
        },
    )
}

/// The cut pile's relaxation in `world` (from the cut, or continued from a
/// save): `fill` holds what the fill left for the summary (its pour and
/// cut records and `fill_time_s`), saved with the progress.
fn relax_after_cut(
    world: &mut World,
    loaded: &LoadedScene,
    criterion: &SettleCriterion,
    fill: &FillRecord,
    partial: &Path,
    every: std::time::Duration,
    on_check: &mut impl FnMut(f64, f64),
) -> Result<Formation, ScoopError> {
    let cut = loaded
        .scene
        .pile
        .cut
        .as_ref()
        .ok_or_else(|| ScoopError::Invalid("a relaxation without a cut".into()))?;
    let fill_time = fill.fill_time_s;
    let relax = SettleCriterion {
        after_s: RELAX_MIN_S.min(cut.relax_max_s),
        max_time_s: cut.relax_max_s,
        ..*criterion
    };
    let mut save = |w: &World| save_partial(partial, w, loaded, "relax", Some(fill));
    let mut autosave = Autosave {
        every,
        save: &mut save,
    };
    let relaxed = settle(
        world,
        &relax,
        |t, ke| on_check(fill_time + t, ke),
        Some(&mut autosave),
    )?;
    Ok(Formation {
        // the fill only has to come to rest enough to be cut (its own state
        // is reported as cut.fill_settled); the pile is what relaxes
        settled: relaxed.settled,
        time_s: fill_time + relaxed.time_s,
        ..relaxed
    })
}

/// `scoop pile`: form the pile into `out`, its checkpoint too
/// ([`checkpoint_in`]); see [`form_pile_to`].
pub fn form_pile(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    out: &Path,
    on_check: impl FnMut(f64, f64),
) -> Result<PileReport, ScoopError> {
    form_pile_to(ctx, loaded, out, &checkpoint_in(loaded, out), on_check)
}

/// [`form_pile`] of a scene its caller has prepared already (`scoop pile`
/// reads the step count from it for its progress bar): the scene is
/// prepared once.
pub fn form_prepared_pile(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    prepared: crate::setup::Prepared,
    out: &Path,
    on_check: impl FnMut(f64, f64),
) -> Result<PileReport, ScoopError> {
    let checkpoint = checkpoint_in(loaded, out);
    let partial = partial_path(loaded, out);
    check_formation_outputs(loaded, out, &checkpoint, &partial)?;
    form(ctx, loaded, prepared, out, &checkpoint, on_check)
}

/// Before a formation (minutes of work): the files it writes once the
/// pile has settled can be written, and none is the scene itself or a file
/// Scoop did not write; their folders are made.
fn check_formation_outputs(
    loaded: &LoadedScene,
    out: &Path,
    checkpoint: &Path,
    partial: &Path,
) -> Result<(), ScoopError> {
    let outputs = [
        checkpoint,
        &out.join("pile.json"),
        &out.join("pile.png"),
        &out.join("repose.png"),
        &out.join("pile_particles.vtk"),
        &out.join("pile_walls.vtk"),
        partial,
    ];
    crate::output::ownership::refuse_inputs(
        &outputs,
        &[("pile scene", Path::new(&loaded.origin))],
    )?;
    crate::output::ownership::check_free(&outputs)?;
    for dir in [out, checkpoint.parent().unwrap_or(Path::new("."))] {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|source| ScoopError::Io {
                path: dir.display().to_string(),
                source,
            })?;
        }
    }
    crate::output::check_writable(&outputs)?;
    Ok(())
}

/// What a cut keeps of a fill: its particles, its clumps, and the record.
type KeptByCut = (
    Vec<crate::engine::Particle>,
    Vec<crate::engine::ClumpSetup>,
    CutSummary,
);

/// The cut of a fill: the particles (and clumps, whole, by their centre of
/// mass) under the cut's slope and crest, at rest, and the record of the
/// cut; a cut that keeps nothing is refused naming the bound to move.
fn cut_the_fill(
    loaded: &LoadedScene,
    world: &World,
    formation: &Formation,
    cut: &crate::scene::CutSpec,
    clumps: Vec<crate::engine::ClumpSetup>,
) -> Result<KeptByCut, ScoopError> {
    let s = &loaded.scene;
    let floor = s.domain.min_m[2];
    let tan = cut.angle_deg.to_radians().tan();
    let crest = cut.crest_height_m.unwrap_or(f64::INFINITY);
    let under = |p: glam::DVec3| {
        let z = p.z - floor;
        z <= (p.x - cut.toe_x_m) * tan && z <= crest
    };
    // A clump is kept or removed whole, by its centre of mass.
    let clump_states = world.read_clumps()?;
    let mut member_of = vec![None; formation.particles.len()];
    for (c, clump) in clumps.iter().enumerate() {
        for k in 0..clump.offsets_body.len() {
            member_of[clump.first as usize + k] = Some(c);
        }
    }
    let keep = |p: &crate::engine::ParticleState| match member_of[p.id as usize] {
        Some(c) => under(clump_states[c].position),
        None => under(p.position),
    };
    let mut kept: Vec<crate::engine::Particle> = Vec::new();
    let mut kept_clumps: Vec<crate::engine::ClumpSetup> = Vec::new();
    for p in formation.particles.iter().filter(|p| keep(p)) {
        if let Some(c) = member_of[p.id as usize]
            && clumps[c].first == p.id
        {
            let mut clump = clumps[c].clone();
            clump.first = kept.len() as u32;
            clump.state = crate::clump::RigidState {
                velocity: glam::DVec3::ZERO,
                angular_velocity_body: glam::DVec3::ZERO,
                ..clump_states[c]
            };
            kept_clumps.push(clump);
        }
        kept.push(crate::engine::Particle {
            position: p.position,
            velocity: glam::DVec3::ZERO,
            angular_velocity: glam::DVec3::ZERO,
            radius: p.radius,
            material: p.material,
        });
    }
    if kept.is_empty() {
        // which of the two bounds left nothing under it
        let lowest = formation
            .particles
            .iter()
            .map(|p| p.position.z - floor)
            .fold(f64::INFINITY, f64::min);
        let reach = formation
            .particles
            .iter()
            .map(|p| p.position.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let (path, why) = if crest < lowest {
            (
                "$.pile.cut.crest_height_m",
                format!(
                    "the crest, {crest} m above the floor, is below the centres of the lowest particles \
                     ({lowest:.4} m): raise crest_height_m"
                ),
            )
        } else {
            (
                "$.pile.cut.toe_x_m",
                format!(
                    "no particle lies under the {} deg slope from the toe at x = {} m (the fill reaches \
                     x = {reach:.4} m): move the toe to smaller x, lower the angle, or fill more",
                    cut.angle_deg, cut.toe_x_m
                ),
            )
        };
        return Err(crate::scene::SceneError::invalid(
            path,
            format!("the cut removes every particle: {why}"),
        )
        .with_origin(&loaded.origin)
        .into());
    }
    let fill_time = formation.time_s;
    let fill_steps = world.steps_done();
    log::info!(
        "cut at {} deg from x = {} m: {} of {} particles kept after filling for {fill_time:.3} s",
        cut.angle_deg,
        cut.toe_x_m,
        kept.len(),
        formation.particles.len()
    );
    let summary = CutSummary {
        filled_particles: formation.particles.len(),
        kept_particles: kept.len(),
        fill_settled: formation.settled,
        fill_time_s: fill_time,
        fill_steps,
        toe_x_m: cut.toe_x_m,
        angle_deg: cut.angle_deg,
        crest_height_m: cut.crest_height_m,
    };
    Ok((kept, kept_clumps, summary))
}

/// What a formed pile measures, and where: the section plane and slab, the
/// angle of repose from the surface profile and from the image (the
/// paper's method), the bulk density and the box it was measured in.
struct PileMeasures {
    y0: f64,
    half: f64,
    angle_profile: Option<f64>,
    angle_image: Option<f64>,
    density: Option<(f64, glam::DVec3, glam::DVec3)>,
}

/// The formed pile measured, and drawn: pile.png (speed colours, walls,
/// time and scale), repose.png (the image method on the bare section) and
/// the VTK of its particles and walls.
fn measure_and_draw(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    world: &World,
    formation: &Formation,
    out: &Path,
) -> Result<PileMeasures, ScoopError> {
    let s = &loaded.scene;
    let (y0, half) = loaded.scene.section_plane();
    let spheres: Vec<(f64, f64, f64, f64)> = formation
        .particles
        .iter()
        .map(|p| (p.position.x, p.position.y, p.position.z, p.radius))
        .collect();
    // bins of one radius: fine enough for a slope a few particles high
    let profile = repose::surface_profile(&spheres, y0, half, s.max_radius());
    let angle_profile = match repose::repose_from_profile(&profile, (0.2, 0.8)) {
        Ok(fit) => Some(fit.angle_deg),
        Err(e) => {
            log::warn!("angle of repose from the surface profile: {e}");
            None
        }
    };
    let density = bulk_density(&formation.particles);

    // The cross-section: pile.png (speed colours, walls, time and scale),
    // and the paper's image method on the bare section (no overlays, no walls).
    let top = formation
        .particles
        .iter()
        .map(|p| p.position.z + p.radius)
        .fold(s.domain.min_m[2], f64::max);
    let window = [
        s.domain.min_m[0],
        s.domain.max_m[0],
        s.domain.min_m[2],
        (top + 0.35 * (top - s.domain.min_m[2])).min(s.domain.max_m[2]),
    ];
    let view = SectionView::new(y0, half, window, SNAPSHOT_WIDTH_PX, SNAPSHOT_SPEED_MAX);
    let mut renderer = SnapshotRenderer::new(ctx)?;
    let outlines = wall_outlines(world, y0, window);
    let snapshot = renderer.render(
        ctx,
        &formation.particles,
        &view,
        &outlines,
        formation.time_s,
    )?;
    save_png(&snapshot, &out.join("pile.png"))?;
    crate::output::vtk::write_world_vtk(out, "pile", &formation.particles, world)?;
    let image = repose_image(ctx, loaded, &formation.particles, window, formation.time_s)?;
    if let Some((_, drawn)) = &image {
        save_png(drawn, &out.join("repose.png"))?;
    }
    let angle_image = image.map(|(fit, _)| fit.angle_deg);
    Ok(PileMeasures {
        y0,
        half,
        angle_profile,
        angle_image,
        density,
    })
}

/// Form the pile, write `checkpoint` and DIR/pile.json, pile.png,
/// repose.png. `scoop pile` writes the checkpoint into DIR too
/// ([`checkpoint_in`]); a scoop into its own path. `on_check(t, ke)`
/// reports progress at each settling check. Every `SCOOP_AUTOSAVE_S` of wall
/// time (default [`crate::runner::AUTOSAVE_S`]) the formation's progress is saved to
/// [`partial_path`]; a formation of the same scene into the same folder
/// continues from it, bit for bit as if it had not stopped.
pub fn form_pile_to(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    out: &Path,
    checkpoint: &Path,
    on_check: impl FnMut(f64, f64),
) -> Result<PileReport, ScoopError> {
    let partial = partial_path(loaded, out);
    check_formation_outputs(loaded, out, checkpoint, &partial)?;
    let prepared = crate::setup::prepare(loaded)?;
    form(ctx, loaded, prepared, out, checkpoint, on_check)
}

/// The formation of a prepared pile scene whose outputs were checked.
fn form(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    prepared: crate::setup::Prepared,
    out: &Path,
    checkpoint: &Path,
    mut on_check: impl FnMut(f64, f64),
) -> Result<PileReport, ScoopError> {
    let started = std::time::Instant::now();
    let s = &loaded.scene;
    let partial = partial_path(loaded, out);
    let dt = prepared.dt;
    let criterion = SettleCriterion {
        kinetic_energy_j: s.pile.settle_kinetic_energy_j,
        after_s: s.pile.settle_after_s,
        max_time_s: s.time.duration_s,
        check_steps: prepared.clock().interval_steps(s.pile.check_interval_s),
    };
    // A long formation saves its progress as it goes, and continues from it.
    let resumed = load_partial(&partial, loaded);
    if let Some(p) = &resumed {
        log::info!(
            "continuing the formation saved in {} ({}, t = {:.4} s)",
            partial.display(),
            p.phase,
            p.state.step as f64 * p.state.dt
        );
    }
    let run = FormationRun {
        ctx,
        loaded,
        criterion,
        every: crate::runner::autosave_every()?,
        partial,
    };
    let mut pile = match resumed {
        Some(Partial {
            state,
            phase,
            fill: Some(fill),
        }) if phase == "relax" && s.pile.cut.is_some() => {
            resume_relaxation(&run, prepared, &state, &fill, &mut on_check)?
        }
        resumed => fill_the_box(&run, prepared, resumed, &mut on_check)?,
    };
    if let (Some(cut), true) = (&s.pile.cut, pile.cut.is_none()) {
        cut_and_relax(&run, cut, &mut pile, &mut on_check)?;
    }
    checkpoint::save(checkpoint, &pile.world, loaded)?;
    crate::runner::remove_progress(&run.partial);

    let measures = measure_and_draw(ctx, loaded, &pile.world, &pile.formation, out)?;
    let summary = pile_summary(&run, &pile, &measures, dt, checkpoint, started);
    crate::output::write_json_atomic(&out.join("pile.json"), &summary.to_json()?)?;
    Ok(PileReport {
        world: pile.world,
        formation: pile.formation,
        angle_profile_deg: measures.angle_profile,
        angle_image_deg: measures.angle_image,
        bulk_density_kg_m3: measures.density.map(|d| d.0),
        checkpoint: checkpoint.to_path_buf(),
        summary,
    })
}

/// What every stage of one formation settles with: the GPU and the scene,
/// the settling criterion, and the progress file saved every `every` of
/// wall time, so a stopped formation continues bit for bit.
struct FormationRun<'a> {
    ctx: &'a GpuContext,
    loaded: &'a LoadedScene,
    criterion: SettleCriterion,
    partial: PathBuf,
    every: std::time::Duration,
}

/// The pile as its formation left it: the world and its last settling
/// check, with the records of the pour and the cut for pile.json (none
/// where the scene has no pour, or no cut, or the cut is still to come).
struct FormedPile {
    world: World,
    formation: Formation,
    pour: Option<PourSummary>,
    cut: Option<CutSummary>,
}

/// A formation saved after its cut: the world of the kept particles,
/// restored from the saved state, relaxes on from there with the fill's
/// records as they were saved.
fn resume_relaxation(
    run: &FormationRun,
    prepared: crate::setup::Prepared,
    state: &crate::engine::EngineState,
    fill: &FillRecord,
    on_check: &mut impl FnMut(f64, f64),
) -> Result<FormedPile, ScoopError> {
    // the relaxing world: the kept particles, from the saved state
    let mut again = prepared;
    again.setup.particles = state
        .particles()?
        .iter()
        .map(|q| crate::engine::Particle {
            position: q.position,
            velocity: q.velocity,
            angular_velocity: q.angular_velocity,
            radius: q.radius,
            material: q.material,
        })
        .collect();
    again.setup.clumps = state.clumps()?;
    again.setup.release_s = Vec::new();
    let mut world = World::new(run.ctx, again.setup)?;
    world.restore_state(state)?;
    let pour = fill.pour.clone();
    let cut = fill.cut.clone();
    let formation = relax_after_cut(
        &mut world,
        run.loaded,
        &run.criterion,
        fill,
        &run.partial,
        run.every,
        on_check,
    )?;
    Ok(FormedPile {
        world,
        formation,
        pour,
        cut,
    })
}

/// The fill: the scene's particles poured (or released) into the box and
/// settled, from the saved fill where there is one; the pour's record
/// where particles were released over time.
fn fill_the_box(
    run: &FormationRun,
    prepared: crate::setup::Prepared,
    resumed: Option<Partial>,
    on_check: &mut impl FnMut(f64, f64),
) -> Result<FormedPile, ScoopError> {
    let mut world = World::new(run.ctx, prepared.setup)?;
    if let Some(p) = resumed.filter(|p| p.phase == "fill") {
        world.restore_state(&p.state)?;
    }
    let mut save = |w: &World| save_partial(&run.partial, w, run.loaded, "fill", None);
    let mut autosave = Autosave {
        every: run.every,
        save: &mut save,
    };
    let formation = settle(&mut world, &run.criterion, on_check, Some(&mut autosave))?;
    let pour = (world.last_release_s() > 0.0).then(|| PourSummary {
        released_particles: world.n_released(),
        all_released: world.all_released(),
        last_release_s: world.last_release_s(),
        mass_kg: formation.particles.iter().map(|p| p.mass).sum::<f64>(),
    });
    Ok(FormedPile {
        world,
        formation,
        pour,
        cut: None,
    })
}

/// Fill then cut: keep the particles under the cut slope and the flat top,
/// and let them settle again in a fresh world (the removed particles'
/// contacts go with them; the kept ones start from rest).
fn cut_and_relax(
    run: &FormationRun,
    cut: &crate::scene::CutSpec,
    pile: &mut FormedPile,
    on_check: &mut impl FnMut(f64, f64),
) -> Result<(), ScoopError> {
    let mut again = crate::setup::prepare(run.loaded)?;
    let clumps = std::mem::take(&mut again.setup.clumps);
    let (kept, kept_clumps, summary) =
        cut_the_fill(run.loaded, &pile.world, &pile.formation, cut, clumps)?;
    pile.cut = Some(summary);
    let fill_time = pile.formation.time_s;
    again.setup.particles = kept;
    again.setup.clumps = kept_clumps;
    // the kept particles are all there: nothing is still to be poured
    again.setup.release_s = Vec::new();
    pile.world = World::new(run.ctx, again.setup)?;
    let fill = FillRecord {
        pour: pile.pour.clone(),
        cut: pile.cut.clone(),
        fill_time_s: fill_time,
    };
    pile.formation = relax_after_cut(
        &mut pile.world,
        run.loaded,
        &run.criterion,
        &fill,
        &run.partial,
        run.every,
        on_check,
    )?;
    Ok(())
}

/// pile.json's record of a formed pile: what settled and how, both angles
/// of repose and the bulk density as measured, the section they were
/// measured in, and the run's cost (steps, rebuilds, wall time).
fn pile_summary(
    run: &FormationRun,
    pile: &FormedPile,
    measures: &PileMeasures,
    dt: f64,
    checkpoint: &Path,
    started: std::time::Instant,
) -> PileSummary {
    let s = &run.loaded.scene;
    let (world, formation) = (&pile.world, &pile.formation);
    let density = measures.density;
    PileSummary {
        scene: s.name.clone(),
        scene_hash: run.loaded.source_hash.clone(),
        particles: formation.particles.len(),
        settled: formation.settled,
        settle_time_s: formation.time_s,
        mean_kinetic_energy_j: formation.mean_kinetic_energy_j,
        settle_threshold_j: s.pile.settle_kinetic_energy_j,
        angle_of_repose_profile_deg: measures.angle_profile,
        angle_of_repose_image_deg: measures.angle_image,
        bulk_density_kg_m3: density.map(|d| d.0),
        bulk_density_region_m: density.map(|d| [d.1.to_array(), d.2.to_array()]),
        section_y_m: measures.y0,
        section_half_thickness_m: measures.half,
        dt_s: dt,
        steps: world.steps_done(),
        rebuilds: world.stats().rebuilds,
        pour: pile.pour.clone(),
        cut: pile.cut.clone(),
        checkpoint: checkpoint.display().to_string(),
        adapter: run.ctx.describe(),
        wall_s: started.elapsed().as_secs_f64(),
    }
}

/// Where `scoop pile` writes the checkpoint of `loaded`: DIR/<pile.checkpoint>.
pub fn checkpoint_in(loaded: &LoadedScene, out: &Path) -> PathBuf {
    out.join(&loaded.scene.pile.checkpoint)
}
