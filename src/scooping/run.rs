//! `scoop run` of a scoop scene: the pile from its checkpoint (formed first
//! if there is none), the bucket driven along its trajectory, the wrench on
//! it read back every step, and the metrics, time series, plots and
//! snapshots written as the run goes.

use super::accumulate::*;
use super::metrics::{self, BucketPose, Load};
use super::path::*;
use super::pile_source::*;
use super::preview::*;
use super::progress::*;
use super::spec::LoadedScoop;
use super::{TrajectoryMotion, bucket_wall};
use crate::engine::{Particle, ParticleState, World};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::CsvTable;
use crate::output::animation::{Animation, AnimationClock, Caption};
use crate::output::plot::{PALETTE, Plot, Series};
use crate::output::section::wall_outlines;
use crate::output::snapshot::{SnapshotRenderer, save_png};
use crate::pile::formation;
use crate::runner::SavedProgress;
use crate::scooping::summary::{BucketRecord, PaperRow, ScoopPile, ScoopSummary};
use crate::trajectory::Trajectory;
use glam::DVec2;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Width of the scoop snapshots, px.
pub const SNAPSHOT_WIDTH_PX: u32 = 1200;

/// Rows between rewrites of `timeseries.csv` during the run.
pub(crate) const CSV_EVERY_ROWS: usize = 10;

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

pub(crate) fn write_force_png(
    table: &CsvTable,
    path: &Path,
    title: &str,
) -> Result<(), ScoopError> {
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

/// The folder a scoop writes into. It is made (and checked) before the
/// pile is formed, which takes minutes; a refusal before the first step
/// removes it again if this run made it.
struct ScoopFolder<'a> {
    out: &'a Path,
    made_here: bool,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
    move |source| ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

impl<'a> ScoopFolder<'a> {
    fn open(out: &'a Path) -> Result<Self, ScoopError> {
        let folder = Self {
            out,
            made_here: !out.exists(),
        };
        std::fs::create_dir_all(out).map_err(io(out))?;
        // No result of an earlier run in `out` may pass for this one's: a run
        // stopped part-way leaves no summary (its time series says how far it got).
        let summary = folder.summary_path();
        crate::output::check_writable(&[
            &summary,
            &out.join("timeseries.csv"),
            &out.join("preview.png"),
            &out.join("scoop.gif"),
            &out.join(super::page::RUN_PAGE),
        ])
        .map_err(|e| folder.refused(e))?;
        crate::output::ownership::remove_ours(&summary).map_err(|e| folder.refused(e))?;
        Ok(folder)
    }

    /// `e`, the folder removed first if this run made it.
    fn refused(&self, e: ScoopError) -> ScoopError {
        if self.made_here {
            let _ = std::fs::remove_dir(self.out);
        }
        e
    }

    fn summary_path(&self) -> std::path::PathBuf {
        self.out.join("summary.json")
    }

    fn csv_path(&self) -> std::path::PathBuf {
        self.out.join("timeseries.csv")
    }
}

/// The pile scene prepared for the scoop, checked for the bucket's impacts
/// (a refusal here is still before any step).
fn prepare_world(
    loaded: &LoadedScoop,
    path: &ScoopPath,
) -> Result<crate::setup::Prepared, ScoopError> {
    let mut prepared = crate::setup::prepare(&loaded.pile)?;
    check_bucket_impacts(loaded, &mut prepared, &path.trajectory)?;
    Ok(prepared)
}

/// The world a scoop runs in: the pile scene's walls, the checkpoint's
/// particles and clumps, and the bucket on its trajectory.
struct ScoopWorld {
    world: World,
    bucket_mesh: usize,
    gravity: glam::DVec3,
    clock: crate::engine::Clock,
    /// world time at the trajectory's start (the pile's age)
    t0: f64,
}

fn bucket_world(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    path: &ScoopPath,
    mut prepared: crate::setup::Prepared,
) -> Result<ScoopWorld, ScoopError> {
    let s = &loaded.scoop;
    prepared.setup.particles = path
        .pile_particles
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
    prepared.setup.clumps = path.ckpt.state.clumps()?;
    prepared.setup.release_s = Vec::new();
    let clock = prepared.clock();
    let material = loaded
        .pile
        .scene
        .material_index(&s.bucket_material)
        .map(|i| i as u32)
        .ok_or_else(|| ScoopError::Invalid(format!("no material '{}'", s.bucket_material)))?;
    let t0 = clock.time_at(path.ckpt.state.step);
    prepared.setup.meshes.push(bucket_wall(
        &loaded.bucket,
        material,
        TrajectoryMotion {
            trajectory: path.trajectory.clone(),
            t0,
            y_mid: path.y0,
        },
    ));
    let bucket_mesh = prepared.setup.meshes.len() - 1;
    let gravity = prepared.setup.gravity;
    let world = World::new(ctx, prepared.setup)?;
    Ok(ScoopWorld {
        world,
        bucket_mesh,
        gravity,
        clock,
        t0,
    })
}

/// The bulk density V_w is measured at: the scene's, or the pile's own
/// (then `true`).
fn bulk_density(
    loaded: &LoadedScoop,
    pile_particles: &[ParticleState],
) -> Result<(f64, bool), ScoopError> {
    match loaded.scoop.bulk_density_kg_m3 {
        Some(d) => Ok((d, false)),
        None => Ok((
            formation::bulk_density(pile_particles)
                .ok_or_else(|| {
                    ScoopError::Invalid(
                        "the pile is too thin to measure its bulk density (needed for V_w): form a larger pile \
                         or give bulk_density_kg_m3 in the scoop scene"
                            .into(),
                    )
                })?
                .0,
            true,
        )),
    }
}

/// When a scoop stops stepping to look: every output interval, every phase
/// change and the end (snapshots), and the extra snapshots asked for.
struct Schedule {
    events: BTreeMap<u64, Event>,
    total_steps: u64,
}

impl Schedule {
    /// `animation`: a frame every so many outputs.
    fn of(
        scoop: &super::ScoopScene,
        trajectory: &crate::trajectory::Trajectory,
        clock: crate::engine::Clock,
        animation: Option<AnimationClock>,
    ) -> Self {
        let total_s = trajectory.duration_s() + scoop.hold_s;
        let total_steps = clock.steps_to_cover(total_s) as u64;
        let to_step = |tau: f64| clock.step_nearest(tau).min(total_steps);
        let mut events: BTreeMap<u64, Event> = BTreeMap::new();
        let every = clock.interval_steps(scoop.output_interval_s);
        let mut k = every;
        while k < total_steps {
            events.entry(k).or_default().output = true;
            k += every;
        }
        events.entry(0).or_default().output = true;
        events.entry(total_steps).or_default().output = true;
        if let Some(a) = animation {
            let frame_steps = every * a.outputs_per_frame;
            let mut frame = 0;
            let mut k = 0;
            while k < total_steps {
                events.entry(k).or_default().animation_frame = Some(frame);
                frame += 1;
                k += frame_steps;
            }
            events.entry(total_steps).or_default().animation_frame = Some(frame);
        }
        let mut stems: Vec<(u64, String)> = vec![(0, "00_start".into())];
        for (i, kf) in trajectory.keyframes().iter().enumerate().skip(1) {
            stems.push((to_step(kf.t_s), format!("{i:02}_{}", kf.phase)));
        }
        stems.push((total_steps, format!("{:02}_settled", stems.len())));
        if let Some(e) = scoop.snapshot_every_s {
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
        Self {
            events,
            total_steps,
        }
    }
}

/// The bucket's points the drive power is taken about, in the section plane.
struct BucketFrame {
    hinge: DVec2,
    com: DVec2,
    com3: glam::DVec3,
    mass: f64,
}

impl BucketFrame {
    fn of(bucket: &crate::bucket::Bucket) -> Self {
        let com3 = metrics::mesh_centroid(&bucket.vertices, &bucket.triangles);
        Self {
            hinge: DVec2::new(bucket.hinge.x, bucket.hinge.z),
            com: DVec2::new(com3.x, com3.z),
            com3,
            mass: bucket.spec.mass_kg,
        }
    }
}

/// What a scoop has done so far: the time series, the accumulators, the
/// load at the last event, the steps, the snapshots and the wall time of
/// the runs before a resume.
struct Driven {
    table: CsvTable,
    acc: Accumulator,
    load_now: Load,
    done: u64,
    snapshots: Vec<String>,
    wall_before: f64,
    /// the first event still to come
    first_event: u64,
}

impl Driven {
    fn start(resumed: Option<ScoopPartial>) -> Result<Self, ScoopError> {
        let mut d = Self {
            table: CsvTable::new(COLUMNS.iter().map(|c| c.to_string()).collect()),
            acc: Accumulator::default(),
            load_now: Load::default(),
            done: 0,
            snapshots: Vec::new(),
            wall_before: 0.0,
            first_event: 0,
        };
        if let Some(p) = resumed {
            // its events up to the saved step are done
            d.first_event = p.done + 1;
            for row in p.rows {
                d.table.push(row)?;
            }
            d.acc = p.acc;
            d.done = p.done;
            d.snapshots = p.snapshots;
            d.wall_before = p.wall_s;
        }
        Ok(d)
    }
}

/// A row of `timeseries.csv` (its [`COLUMNS`]).
fn time_series_row(
    tau: f64,
    pose: &BucketPose,
    interval: (glam::DVec3, glam::DVec3, f64, f64, f64),
    acc: &Accumulator,
    load: &Load,
    bulk_density: f64,
) -> Vec<f64> {
    let (force, torque, res, res_peak, power) = interval;
    vec![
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
        load.bulk_m3(bulk_density),
        load.solid_m3,
        load.particles as f64,
    ]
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
    let folder = ScoopFolder::open(out)?;
    let path = obtain_pile(ctx, loaded, true, on_pile_check)
        .and_then(|(formed, ckpt)| plan_path(loaded, formed, ckpt))
        .map_err(|e| folder.refused(e))?;
    let prepared = prepare_world(loaded, &path).map_err(|e| folder.refused(e))?;
    std::fs::create_dir_all(out.join("snapshots")).map_err(io(&out.join("snapshots")))?;
    save_png(
        &path_preview(ctx, loaded, &path, &prepared)?,
        &out.join("preview.png"),
    )?;
    let mut sw = bucket_world(ctx, loaded, &path, prepared)?;
    // a scoop stopped part way goes on from its saved progress
    let mut saved =
        SavedProgress::new(scoop_partial_path(out), SCOOP_PARTIAL, &loaded.source_hash)?;
    let pile_id = pile_identity(&loaded.checkpoint).unwrap_or_default();
    let resumed = resume_or_start(&mut sw.world, &path, &saved, &pile_id)?;
    let bucket = &loaded.bucket;
    let trajectory = &path.trajectory;
    let duration = trajectory.duration_s();
    let phases = trajectory.phase_times();
    let pose_at = |tau: f64| BucketPose {
        lip: trajectory.lip3(tau.clamp(0.0, duration), path.y0),
        angle_rad: trajectory.angle(tau.clamp(0.0, duration)),
    };
    let (bulk_density, bulk_density_measured) = bulk_density(loaded, &path.pile_particles)?;
    let animation = match loaded.scoop.animation {
        Some(spec) => {
            let clock = AnimationClock::new(
                spec.fps,
                loaded.scoop.output_interval_s,
                duration + loaded.scoop.hold_s,
            );
            if (clock.fps() - spec.fps).abs() > 1e-6 * spec.fps {
                log::info!(
                    "animation at {:.2} frames a simulated second (asked {}): a frame every {} output intervals of {} s",
                    clock.fps(),
                    spec.fps,
                    clock.outputs_per_frame,
                    loaded.scoop.output_interval_s
                );
            }
            Some((Animation::open(out, clock)?, spec.width_px))
        }
        None => None,
    };
    let Schedule {
        events,
        total_steps,
    } = Schedule::of(
        &loaded.scoop,
        trajectory,
        sw.clock,
        animation.as_ref().map(|(a, _)| a.clock()),
    );

    // snapshots
    let (window, view) = snapshot_view(
        loaded,
        &path.pile_particles,
        trajectory,
        path.y0,
        path.half,
        path.floor_z,
    );
    let mut camera = SectionCamera::new(ctx, out, window, view, path.y0)?;
    let capacity = bucket.struck_capacity_m3();

    let frame = BucketFrame::of(bucket);
    let working = WorkingTime::of(&phases, duration);
    let csv_path = folder.csv_path();
    let mut d = Driven::start(resumed)?;
    let mut vtk = match loaded.scoop.vtk_every_s {
        Some(every) => Some(crate::output::vtk_xml::VtkSeries::open(
            out,
            every,
            loaded.scoop.output_interval_s,
            (d.done > 0).then(|| sw.clock.time_at(d.done)),
        )?),
        None => None,
    };
    for (&step, ev) in events.range(d.first_event..) {
        if let Err(e) = sw.advance_to(step, &mut d, trajectory, &frame, &working) {
            d.table.write(&csv_path)?;
            return Err(e);
        }
        let tau = sw.clock.time_at(d.done);
        let particles = sw.world.read_particles()?;
        d.load_now = metrics::load(bucket, &pose_at(tau), &particles);
        let mut resistance = None;
        if ev.output {
            let interval = d.acc.take_interval();
            resistance = Some(interval.2);
            let row = time_series_row(
                tau,
                &pose_at(tau),
                interval,
                &d.acc,
                &d.load_now,
                bulk_density,
            );
            d.table.push(row)?;
            if d.table.rows().len().is_multiple_of(CSV_EVERY_ROWS) {
                d.table.write(&csv_path)?;
            }
            if let Some(series) = vtk.as_mut().filter(|s| s.due(tau)) {
                let pose = pose_at(tau);
                let held: Vec<bool> = particles
                    .iter()
                    .map(|p| metrics::holds(bucket, &pose, p.position))
                    .collect();
                let meshes: Vec<_> = (0..sw.world.mesh_names().len())
                    .map(|m| sw.world.mesh_triangles(m))
                    .collect();
                series.write(tau, &particles, &held, &meshes)?;
            }
        }
        if let Some(stem) = &ev.snapshot {
            let name = camera.shoot(
                ctx,
                &sw.world,
                &particles,
                held_outline(bucket, &pose_at(tau)),
                tau,
                stem,
            )?;
            d.snapshots.push(name);
        }
        if let (Some((anim, width_px)), Some(index)) = (&animation, ev.animation_frame) {
            let caption = Caption {
                phase: phase_at(&phases, tau).to_string(),
                resistance_n: resistance.unwrap_or(f64::NAN),
                fill: d.load_now.bulk_m3(bulk_density) / capacity,
            };
            let snap = camera.frame(
                ctx,
                &sw.world,
                &particles,
                held_outline(bucket, &pose_at(tau)),
                tau,
                *width_px,
            )?;
            anim.add(index, &snap, &caption)?;
        }
        on_progress(&ScoopProgress {
            done_steps: d.done,
            total_steps,
            t_s: tau,
            phase: phase_at(&phases, tau),
        });
        if d.done < total_steps && saved.due() {
            // the rows so far go with it, and to the time series
            d.table.write(&csv_path)?;
            save_scoop_partial(
                &mut saved,
                &sw.world,
                &pile_id,
                d.done,
                &d.acc,
                &d.table,
                &d.snapshots,
                d.wall_before + started.elapsed().as_secs_f64(),
            )?;
        }
    }
    d.table.write(&csv_path)?;
    write_force_png(&d.table, &out.join("force.png"), trajectory.method())?;
    // every frame's event is done (those before a resume left their frames on disk)
    let frames = events
        .values()
        .filter_map(|e| e.animation_frame)
        .max()
        .map_or(0, |last| last + 1);
    let animation = animation.and_then(|(anim, _)| match anim.finish(frames) {
        Ok(record) => Some(record),
        Err(e) => {
            // the scoop's results matter more than its film
            log::warn!("no animation: {e}");
            None
        }
    });
    let mut summary = summarise(
        ctx,
        loaded,
        &sw.world,
        path,
        d,
        (bulk_density, bulk_density_measured),
        &frame,
        &working,
        started,
    );
    summary.animation = animation;
    crate::output::write_record_atomic(&folder.summary_path(), &summary)?;
    saved.finish();
    super::page::write_run_page(out, &summary)?;
    log::info!(
        "{}: V_w = {:.3e} m3 (zeta {:.1} %), t_w = {:.2} s, f_max = {:.2} N, energy {:.3} J, {:.0} s wall",
        summary.method,
        summary.v_w_m3,
        100.0 * summary.full_bucket_rate,
        summary.t_w_s,
        summary.f_max_n,
        summary.energy_j,
        started.elapsed().as_secs_f64()
    );
    Ok(summary)
}

/// The world at the scoop's first step: the progress a stopped scoop of
/// the same scene and pile saved, or else the pile's settled particles.
fn resume_or_start(
    world: &mut World,
    path: &ScoopPath,
    saved: &SavedProgress,
    pile_id: &str,
) -> Result<Option<ScoopPartial>, ScoopError> {
    let resumed = load_scoop_partial(saved, pile_id);
    match &resumed {
        Some(p) => {
            world.restore_state(&p.state)?;
            log::info!(
                "continuing the scoop saved in {} after {} steps",
                saved.path().display(),
                p.done
            );
        }
        None => world.restore_particles(&path.ckpt.state)?,
    }
    Ok(resumed)
}

impl ScoopWorld {
    /// Steps the world to `step` in pieces (`advance` keeps every step's
    /// wrench), each step's wrench on the bucket added to the accumulators
    /// at its own trajectory time.
    fn advance_to(
        &mut self,
        step: u64,
        d: &mut Driven,
        trajectory: &Trajectory,
        frame: &BucketFrame,
        working: &WorkingTime,
    ) -> Result<(), ScoopError> {
        let (world, bucket_mesh, clock) = (&mut self.world, self.bucket_mesh, self.clock);
        let (gravity, t0) = (self.gravity, self.t0);
        let acc = &mut d.acc;
        d.done += crate::runner::advance_in_pieces(world, step.saturating_sub(d.done), |adv| {
            for (k, w) in adv.wrenches[bucket_mesh].iter().enumerate() {
                let tau = adv.t_start + clock.time_at(k as u64) - t0;
                let r = rates(trajectory, tau, frame.hinge, frame.com);
                acc.add_step(w, &r, frame.mass, gravity, clock.dt, tau, working);
            }
        })?;
        Ok(())
    }
}

/// The cross-sections of a scoop: the renderer, the window and view, and
/// the folder the PNGs go to.
struct SectionCamera<'a> {
    renderer: SnapshotRenderer,
    out: &'a Path,
    window: [f64; 4],
    view: crate::output::snapshot::SectionView,
    y0: f64,
}

impl<'a> SectionCamera<'a> {
    fn new(
        ctx: &GpuContext,
        out: &'a Path,
        window: [f64; 4],
        view: crate::output::snapshot::SectionView,
        y0: f64,
    ) -> Result<Self, ScoopError> {
        Ok(Self {
            renderer: SnapshotRenderer::new(ctx)?,
            out,
            window,
            view,
            y0,
        })
    }

    /// The section at trajectory time `tau` with the walls and the bucket's
    /// outline, written as `snapshots/<stem>.png`; its name in the folder.
    fn shoot(
        &mut self,
        ctx: &GpuContext,
        world: &World,
        particles: &[ParticleState],
        bucket: crate::output::snapshot::Outline,
        tau: f64,
        stem: &str,
    ) -> Result<String, ScoopError> {
        let mut outlines = wall_outlines(world, self.y0, self.window);
        outlines.push(bucket);
        let snap = self
            .renderer
            .render(ctx, particles, &self.view, &outlines, tau)?;
        let name = format!("snapshots/{stem}.png");
        save_png(&snap, &self.out.join(&name))?;
        Ok(name)
    }

    /// The section at `tau` as [`Self::shoot`] draws it, `width_px` wide,
    /// for the animation.
    fn frame(
        &mut self,
        ctx: &GpuContext,
        world: &World,
        particles: &[ParticleState],
        bucket: crate::output::snapshot::Outline,
        tau: f64,
        width_px: u32,
    ) -> Result<crate::output::snapshot::Snapshot, ScoopError> {
        let mut outlines = wall_outlines(world, self.y0, self.window);
        outlines.push(bucket);
        let mut view = self.view.clone();
        view.width_px = width_px;
        self.renderer.render(ctx, particles, &view, &outlines, tau)
    }
}

/// The summary of a finished scoop: what it measured, on what pile and path.
#[allow(clippy::too_many_arguments)]
fn summarise(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    world: &World,
    path: ScoopPath,
    d: Driven,
    (bulk_density, bulk_density_measured): (f64, bool),
    frame: &BucketFrame,
    working: &WorkingTime,
    started: Instant,
) -> ScoopSummary {
    let s = &loaded.scoop;
    let bucket = &loaded.bucket;
    let diameter = mean_diameter(&path.pile_particles);
    let ScoopPath {
        formed,
        pile_geometry,
        measured,
        start,
        speeds,
        trajectory,
        plough,
        y0,
        ..
    } = path;
    let Driven {
        acc,
        load_now,
        done,
        snapshots,
        wall_before,
        ..
    } = d;
    let capacity = bucket.struck_capacity_m3();
    let v_w = load_now.bulk_m3(bulk_density);
    let v_w_struck = load_now.struck_bulk_m3(bulk_density);
    let sampled = acc.sampled.peak();
    let zeta = v_w / capacity;
    let t_w = working.span_s();
    ScoopSummary {
        scene: s.name.clone(),
        scene_file: loaded.origin.clone(),
        scene_hash: loaded.source_hash.clone(),
        method: trajectory.method().to_string(),
        adapter: ctx.describe(),
        particles: world.n_particles(),
        dt_s: world.dt(),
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
        energy_j: acc.energy_particles + acc.energy_weight,
        energy_particles_j: acc.energy_particles,
        energy_weight_j: acc.energy_weight,
        trajectory_s: trajectory.duration_s(),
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
            mass_kg: frame.mass,
            hinge_m: bucket.hinge.to_array(),
            centre_of_mass_m: frame.com3.to_array(),
            material: s.bucket_material.clone(),
            mid_plane_y_m: y0,
        },
        trajectory: trajectory.report(),
        snapshots,
        paper_table3: paper_table3(trajectory.method()).map(PaperRow::from_table3),
        plough_area_m2: plough.area_m2,
        plough,
        f_max_sampled_n: sampled.map(|s| s.0),
        f_max_sampled_at_s: sampled.map(|s| s.1 + working.start_s),
        f_max_sample_interval_s: SAMPLE_INTERVAL_S,
        energy_paper_j: acc.energy_path + acc.energy_weight,
        energy_path_j: acc.energy_path,
        v_w_struck_m3: v_w_struck,
        full_bucket_rate_struck: v_w_struck / capacity,
        full_bucket_rate_solid: load_now.solid_m3 / capacity,
        particle_diameter_m: diameter,
        bucket_width_m: Some(bucket.spec.inner_width_m),
        animation: None,
    }
}

/// The mean diameter of the pile's particles (None for no particles).
fn mean_diameter(particles: &[ParticleState]) -> Option<f64> {
    (!particles.is_empty())
        .then(|| 2.0 * particles.iter().map(|p| p.radius).sum::<f64>() / particles.len() as f64)
}
