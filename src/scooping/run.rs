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
use crate::output::section::section_outlines;
use crate::output::snapshot::{SnapshotRenderer, save_png};
use crate::pile::formation;
use crate::runner::SavedProgress;
use crate::scooping::summary::{BucketRecord, PaperRow, ScoopPile, ScoopSummary};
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

/// A scoop made ready for the world it runs in: its folder, its pile and
/// path, and where its bucket is among the world's meshes. The world's
/// setup (the pile scene's walls, the checkpoint's particles and clumps,
/// the bucket on its trajectory) comes with it from [`open_scoop`].
pub(crate) struct ScoopStart<'a> {
    loaded: &'a LoadedScoop,
    out: &'a Path,
    folder: ScoopFolder<'a>,
    pub(crate) path: ScoopPath,
    /// the bucket among the meshes of one world
    bucket_mesh: usize,
    gravity: glam::DVec3,
    clock: crate::engine::Clock,
    /// world time at the trajectory's start (the pile's age)
    t0: f64,
    started: Instant,
}

/// Everything of a scoop that comes before its first step: the folder
/// checked, the pile obtained (formed first if there is none), the path
/// planned and checked, the preview written; the scoop and the setup of its
/// world. A refusal here removes the folder again if this call made it.
pub(crate) fn open_scoop<'a>(
    ctx: &GpuContext,
    loaded: &'a LoadedScoop,
    out: &'a Path,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<(ScoopStart<'a>, crate::engine::WorldSetup), ScoopError> {
    let started = Instant::now();
    let folder = ScoopFolder::open(out)?;
    let mut path = obtain_pile(ctx, loaded, true, on_pile_check)
        .and_then(|(formed, ckpt)| plan_path(loaded, formed, ckpt))
        .map_err(|e| folder.refused(e))?;
    let (mut prepared, _) =
        prepare_scoop_world(loaded, &path.trajectory).map_err(|e| folder.refused(e))?;
    path.ckpt.state.go_on_at_time_step(prepared.dt);
    std::fs::create_dir_all(out.join("snapshots")).map_err(io(&out.join("snapshots")))?;
    save_png(
        &path_preview(ctx, loaded, &path, &prepared)?,
        &out.join("preview.png"),
    )?;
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
    Ok((
        ScoopStart {
            loaded,
            out,
            folder,
            path,
            bucket_mesh,
            gravity,
            clock,
            t0,
            started,
        },
        prepared.setup,
    ))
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
    let (start, setup) = open_scoop(ctx, loaded, out, on_pile_check)?;
    let mut world = World::new(ctx, setup)?;
    // a scoop stopped part way goes on from its saved progress
    let saved = SavedProgress::new(scoop_partial_path(out), SCOOP_PARTIAL, &loaded.source_hash)?;
    let pile_id = pile_identity(&loaded.checkpoint).unwrap_or_default();
    let resumed = resume_or_start(&mut world, 0, &start.path, &saved, &pile_id)?;
    let mut slot = start.begin(ctx, &world, 0, resumed, (saved, pile_id))?;
    while let Some(step) = slot.next_event() {
        let mesh = slot.bucket_mesh;
        let advanced =
            crate::runner::advance_in_pieces(&mut world, step.saturating_sub(slot.done()), |adv| {
                slot.absorb(adv, mesh)
            });
        if let Err(e) = advanced {
            slot.write_time_series()?;
            return Err(e);
        }
        let particles = world.read_particles()?;
        slot.at_event(ctx, &world, &particles)?;
        on_progress(&slot.progress());
        slot.save_if_due(&world)?;
    }
    slot.finish(ctx, &world, None)
}

/// A scoop under way in world `world` of an engine (alone: world 0): its
/// schedule, its accumulators and time series so far, its camera, and its
/// saved progress. The engine is stepped by whoever holds it
/// ([`run_scoop`], or a sweep's worlds side by side); the scoop takes each
/// step's wrench on its bucket ([`ScoopSlot::absorb`]) and does what is due
/// at each of its events ([`ScoopSlot::at_event`]).
pub(crate) struct ScoopSlot<'a> {
    loaded: &'a LoadedScoop,
    out: &'a Path,
    folder: ScoopFolder<'a>,
    path: ScoopPath,
    /// the world among the engine's worlds side by side
    world: usize,
    /// the bucket among the engine's meshes
    bucket_mesh: usize,
    gravity: glam::DVec3,
    clock: crate::engine::Clock,
    t0: f64,
    started: Instant,
    events: BTreeMap<u64, Event>,
    total_steps: u64,
    animation: Option<(Animation, u32)>,
    camera: SectionCamera<'a>,
    frame: BucketFrame,
    working: WorkingTime,
    phases: Vec<(String, f64)>,
    bulk_density: (f64, bool),
    capacity: f64,
    d: Driven,
    /// the world's step at the last event (where a scoop alone begins its
    /// next advance)
    piece_start: u64,
    vtk: Option<crate::output::vtk_xml::VtkSeries>,
    /// the saved progress and the pile's identity
    saved: (SavedProgress, String),
}

impl<'a> ScoopStart<'a> {
    /// The scoop under way in world `w` of `world`, whose particles the
    /// caller has set (from the pile, or `resumed`).
    pub(crate) fn begin(
        self,
        ctx: &GpuContext,
        world: &World,
        w: usize,
        resumed: Option<ScoopPartial>,
        saved: (SavedProgress, String),
    ) -> Result<ScoopSlot<'a>, ScoopError> {
        let ScoopStart {
            loaded,
            out,
            folder,
            path,
            bucket_mesh,
            gravity,
            clock,
            t0,
            started,
        } = self;
        let bucket = &loaded.bucket;
        let trajectory = &path.trajectory;
        let duration = trajectory.duration_s();
        let phases = trajectory.phase_times();
        let bulk_density = bulk_density(loaded, &path.pile_particles)?;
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
            clock,
            animation.as_ref().map(|(a, _)| a.clock()),
        );
        let (window, view) = snapshot_view(
            loaded,
            &path.pile_particles,
            trajectory,
            path.y0,
            path.half,
            path.floor_z,
        );
        let camera = SectionCamera::new(ctx, out, window, view, path.y0)?;
        let capacity = bucket.struck_capacity_m3();
        let frame = BucketFrame::of(bucket);
        let working = WorkingTime::of(&phases, duration);
        let d = Driven::start(resumed)?;
        let vtk = match loaded.scoop.vtk_every_s {
            Some(every) => Some(crate::output::vtk_xml::VtkSeries::open(
                out,
                every,
                loaded.scoop.output_interval_s,
                (d.done > 0).then(|| clock.time_at(d.done)),
            )?),
            None => None,
        };
        Ok(ScoopSlot {
            loaded,
            out,
            folder,
            path,
            world: w,
            bucket_mesh: w * world.meshes_per_world() + bucket_mesh,
            gravity,
            clock,
            t0,
            started,
            events,
            total_steps,
            animation,
            camera,
            frame,
            working,
            phases,
            bulk_density,
            capacity,
            d,
            piece_start: world.world_steps(w),
            vtk,
            saved,
        })
    }
}

impl<'a> ScoopSlot<'a> {
    /// The step (of its own world's clock, counted from the scoop's start)
    /// of the scoop's next event; None once all are done.
    pub(crate) fn next_event(&self) -> Option<u64> {
        self.events
            .range(self.d.first_event..)
            .next()
            .map(|(k, _)| *k)
    }

    /// Steps done since the scoop's start.
    pub(crate) fn done(&self) -> u64 {
        self.d.done
    }

    /// The steps between its outputs (its events but the snapshots at
    /// phase changes, the animation's frames and the end fall on them).
    pub(crate) fn output_every(&self) -> u64 {
        self.clock
            .interval_steps(self.loaded.scoop.output_interval_s)
    }

    /// The bucket among the engine's meshes.
    pub(crate) fn bucket_mesh(&self) -> usize {
        self.bucket_mesh
    }

    /// Take an advance's steps: each step's wrench on the bucket added to
    /// the accumulators at its own trajectory time.
    pub(crate) fn absorb(&mut self, adv: &crate::engine::Advance, mesh: usize) {
        let first = adv.world_start_steps[self.world];
        let trajectory = &self.path.trajectory;
        let clock = self.clock;
        for (k, w) in adv.wrenches[mesh].iter().enumerate() {
            // A step's time as a scoop alone forms it: the start of its
            // advance (from the last event, in pieces of MAX_ADVANCE_STEPS)
            // plus the steps since, so that the bits do not depend on how
            // worlds side by side split their advances.
            let step = first + k as u64;
            let since = step - self.piece_start;
            let origin = self.piece_start
                + since / crate::engine::MAX_ADVANCE_STEPS * crate::engine::MAX_ADVANCE_STEPS;
            let tau = clock.time_at(origin) + clock.time_at(step - origin) - self.t0;
            let r = rates(trajectory, tau, self.frame.hinge, self.frame.com);
            self.d.acc.add_step(
                w,
                &r,
                self.frame.mass,
                self.gravity,
                self.clock.dt,
                tau,
                &self.working,
            );
        }
        self.d.done += adv.steps;
    }

    fn pose_at(&self, tau: f64) -> BucketPose {
        let trajectory = &self.path.trajectory;
        let duration = trajectory.duration_s();
        BucketPose {
            lip: trajectory.lip3(tau.clamp(0.0, duration), self.path.y0),
            angle_rad: trajectory.angle(tau.clamp(0.0, duration)),
        }
    }

    /// The time series so far to `timeseries.csv`.
    pub(crate) fn write_time_series(&self) -> Result<(), ScoopError> {
        self.d.table.write(&self.folder.csv_path())
    }

    /// What is due at the scoop's next event, its steps done: the load in
    /// the bucket, the time series' row, the VTK, the snapshot and the
    /// animation's frame. `particles`: its world's, by their ids alone.
    pub(crate) fn at_event(
        &mut self,
        ctx: &GpuContext,
        world: &World,
        particles: &[ParticleState],
    ) -> Result<(), ScoopError> {
        let step = self.d.done;
        let ev = self.events.get(&step).cloned().ok_or_else(|| {
            ScoopError::Invalid(format!(
                "internal: the scoop is at step {step}, which is none of its events"
            ))
        })?;
        self.d.first_event = step + 1;
        self.piece_start = world.world_steps(self.world);
        let bucket = &self.loaded.bucket;
        let tau = self.clock.time_at(step);
        let pose = self.pose_at(tau);
        self.d.load_now = metrics::load(bucket, &pose, particles);
        let meshes = world_meshes(world, self.world);
        let mut resistance = None;
        if ev.output {
            let interval = self.d.acc.take_interval();
            resistance = Some(interval.2);
            let row = time_series_row(
                tau,
                &pose,
                interval,
                &self.d.acc,
                &self.d.load_now,
                self.bulk_density.0,
            );
            self.d.table.push(row)?;
            if self.d.table.rows().len().is_multiple_of(CSV_EVERY_ROWS) {
                self.write_time_series()?;
            }
            if let Some(series) = self.vtk.as_mut().filter(|s| s.due(tau)) {
                let held: Vec<bool> = particles
                    .iter()
                    .map(|p| metrics::holds(bucket, &pose, p.position))
                    .collect();
                series.write(tau, particles, &held, &meshes)?;
            }
        }
        if let Some(stem) = &ev.snapshot {
            let name = self.camera.shoot(
                ctx,
                world.planes(),
                &meshes,
                particles,
                held_outline(bucket, &pose),
                tau,
                stem,
            )?;
            self.d.snapshots.push(name);
        }
        if let (Some((anim, width_px)), Some(index)) = (&self.animation, ev.animation_frame) {
            let caption = Caption {
                phase: phase_at(&self.phases, tau).to_string(),
                resistance_n: resistance.unwrap_or(f64::NAN),
                fill: self.d.load_now.bulk_m3(self.bulk_density.0) / self.capacity,
            };
            let snap = self.camera.frame(
                ctx,
                world.planes(),
                &meshes,
                particles,
                held_outline(bucket, &pose),
                tau,
                *width_px,
            )?;
            anim.add(index, &snap, &caption)?;
        }
        Ok(())
    }

    /// How far the scoop is, for a progress bar.
    pub(crate) fn progress(&self) -> ScoopProgress<'_> {
        let tau = self.clock.time_at(self.d.done);
        ScoopProgress {
            done_steps: self.d.done,
            total_steps: self.total_steps,
            t_s: tau,
            phase: phase_at(&self.phases, tau),
        }
    }

    /// Save the scoop's progress if it is due (a scoop alone).
    pub(crate) fn save_if_due(&mut self, world: &World) -> Result<(), ScoopError> {
        let done = self.d.done;
        let wall_s = self.d.wall_before + self.started.elapsed().as_secs_f64();
        if done >= self.total_steps {
            return Ok(());
        }
        let (saved, pile_id) = &mut self.saved;
        if !saved.due() {
            return Ok(());
        }
        // the rows so far go with it, and to the time series
        self.d.table.write(&self.folder.csv_path())?;
        // side by side, the world's own state as it would be alone
        let state = if world.worlds() > 1 {
            world.save_world_state(self.world)?
        } else {
            world.save_state()?
        };
        save_scoop_partial(
            saved,
            &state,
            pile_id,
            done,
            &self.d.acc,
            &self.d.table,
            &self.d.snapshots,
            wall_s,
        )
    }

    /// The scoop done: the time series, the force plot, the animation, the
    /// summary and the run's page written; its saved progress removed.
    /// `side_by_side`: where it ran beside others, for its summary.
    pub(crate) fn finish(
        self,
        ctx: &GpuContext,
        world: &World,
        side_by_side: Option<crate::scooping::summary::SideBySide>,
    ) -> Result<ScoopSummary, ScoopError> {
        let out = self.out;
        self.write_time_series()?;
        let trajectory = &self.path.trajectory;
        write_force_png(&self.d.table, &out.join("force.png"), trajectory.method())?;
        // every frame's event is done (those before a resume left their frames on disk)
        let frames = self
            .events
            .values()
            .filter_map(|e| e.animation_frame)
            .max()
            .map_or(0, |last| last + 1);
        let animation = self
            .animation
            .and_then(|(anim, _)| match anim.finish(frames) {
                Ok(record) => Some(record),
                Err(e) => {
                    // the scoop's results matter more than its film
                    log::warn!("no animation: {e}");
                    None
                }
            });
        let mut summary = summarise(
            ctx,
            self.loaded,
            world,
            self.path,
            self.d,
            self.bulk_density,
            &self.frame,
            &self.working,
            self.started,
        );
        summary.animation = animation;
        summary.side_by_side = side_by_side;
        crate::output::write_record_atomic(&self.folder.summary_path(), &summary)?;
        self.saved.0.finish();
        super::page::write_run_page(out, &summary)?;
        log::info!(
            "{}: V_w = {:.3e} m3 (zeta {:.1} %), t_w = {:.2} s, f_max = {:.2} N, energy {:.3} J, {:.0} s wall",
            summary.method,
            summary.v_w_m3,
            100.0 * summary.full_bucket_rate,
            summary.t_w_s,
            summary.f_max_n,
            summary.energy_j,
            summary.wall_s
        );
        Ok(summary)
    }
}

/// World `w`'s meshes' triangles at its own time.
fn world_meshes(world: &World, w: usize) -> Vec<Vec<[glam::DVec3; 3]>> {
    let m = world.meshes_per_world();
    (w * m..(w + 1) * m)
        .map(|k| world.mesh_triangles(k))
        .collect()
}

/// World `w` at the scoop's first step: the progress a stopped scoop of
/// the same scene and pile saved (alone or side by side), or else the
/// pile's settled particles.
pub(crate) fn resume_or_start(
    world: &mut World,
    w: usize,
    path: &ScoopPath,
    saved: &SavedProgress,
    pile_id: &str,
) -> Result<Option<ScoopPartial>, ScoopError> {
    let resumed = load_scoop_partial(saved, pile_id);
    let side_by_side = world.worlds() > 1;
    match &resumed {
        Some(p) if side_by_side => world.restore_world_state(w, &p.state)?,
        None if side_by_side => world.restore_world_particles(w, &path.ckpt.state)?,
        Some(p) => world.restore_state(&p.state)?,
        None => world.restore_particles(&path.ckpt.state)?,
    }
    if let Some(p) = &resumed {
        log::info!(
            "continuing the scoop saved in {} after {} steps",
            saved.path().display(),
            p.done
        );
    }
    Ok(resumed)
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

    /// The section at trajectory time `tau` with the walls (these planes
    /// and meshes) and the bucket's outline, written as
    /// `snapshots/<stem>.png`; its name in the folder.
    #[allow(clippy::too_many_arguments)]
    fn shoot(
        &mut self,
        ctx: &GpuContext,
        planes: &[crate::engine::PlaneWall],
        meshes: &[Vec<[glam::DVec3; 3]>],
        particles: &[ParticleState],
        bucket: crate::output::snapshot::Outline,
        tau: f64,
        stem: &str,
    ) -> Result<String, ScoopError> {
        let mut outlines = section_outlines(planes, meshes, self.y0, self.window);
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
    #[allow(clippy::too_many_arguments)]
    fn frame(
        &mut self,
        ctx: &GpuContext,
        planes: &[crate::engine::PlaneWall],
        meshes: &[Vec<[glam::DVec3; 3]>],
        particles: &[ParticleState],
        bucket: crate::output::snapshot::Outline,
        tau: f64,
        width_px: u32,
    ) -> Result<crate::output::snapshot::Snapshot, ScoopError> {
        let mut outlines = section_outlines(planes, meshes, self.y0, self.window);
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
        particles: world.particles_per_world(),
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
        side_by_side: None,
    }
}

/// The mean diameter of the pile's particles (None for no particles).
fn mean_diameter(particles: &[ParticleState]) -> Option<f64> {
    (!particles.is_empty())
        .then(|| 2.0 * particles.iter().map(|p| p.radius).sum::<f64>() / particles.len() as f64)
}
