//! A plain scene's run (`scoop run` of a scene without a bucket): the
//! world stepped in output intervals, each interval a row of
//! `timeseries.csv` (time, kinetic energy, every mesh wall's wrench), the
//! progress saved as it goes, and `summary.json` at the end, also when the
//! run stopped part way (its status says how).

pub mod files;
pub mod summary;
pub mod tally;

pub use files::{IntervalExtras, IntervalFiles};
pub use summary::{MeshRecord, RunFiles, RunStatus, RunSummary, WrenchRecord};
pub use tally::{WrenchTally, kinetic};

use crate::engine::World;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::CsvTable;
use crate::runner::SavedProgress;
use crate::scene::LoadedScene;
use crate::setup::Prepared;
use std::path::Path;
use std::time::Instant;

/// Where a run stands after an output interval, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalProgress {
    pub done_steps: u64,
    pub total_steps: u64,
    pub t_s: f64,
    #[doc = "mean kinetic energy per particle, J"]
    pub mean_kinetic_energy_j: f64,
}

/// The columns of a mesh wall's wrench in `timeseries.csv`: the last
/// step's force and torque, their means over the interval, the peak force.
pub fn wrench_columns(name: &str) -> Vec<String> {
    let mut c = Vec::new();
    for prefix in ["", "mean_"] {
        for (q, unit) in [("f", "N"), ("t", "Nm")] {
            for axis in ["x", "y", "z"] {
                c.push(format!("{name}_{prefix}{q}{axis}_{unit}"));
            }
        }
    }
    c.push(format!("{name}_peak_force_N"));
    c
}

/// What a plain run's saved progress holds beside the engine state: the
/// wrench tally and the time series' rows as f64 bit patterns, the output
/// intervals done, the wall time so far.
#[derive(serde::Serialize, serde::Deserialize)]
struct RunProgressFields {
    tally_bits: Vec<u64>,
    row_bits: Vec<Vec<u64>>,
    intervals: u64,
    wall_s: f64,
}

/// What the run has done so far, for the summary.
struct Progress {
    intervals: u64,
    run: WrenchTally,
    kinetic_energy: f64,
    max_speed: f64,
}

/// The progress file of a plain run under way.
pub fn run_partial_path(out: &Path) -> std::path::PathBuf {
    out.join("run.partial")
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
    move |source| ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Runs `loaded` (prepared as `prepared`) on `ctx` into `out`: the time
/// series, the extras, and the summary, which is also written when the run
/// stops part way (then the result is [`ScoopError::RunStopped`], naming
/// what was kept). A run of the same scene into the same folder that was
/// stopped continues from its saved progress.
pub fn run_scene(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    prepared: Prepared,
    out: &Path,
    extras: IntervalExtras,
    mut on_interval: impl FnMut(&IntervalProgress),
) -> Result<RunSummary, ScoopError> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    // the folders of the extras before the world and the time series: a
    // refusal leaves no results behind
    let mut files = IntervalFiles::new(ctx, loaded, out, extras)?;
    let n_particles = prepared.setup.particles.len();
    let (dt, total_steps, output_steps) = (prepared.dt, prepared.steps, prepared.output_steps);
    let t_build = Instant::now();
    let mut world = World::new(ctx, prepared.setup)?;
    let build_s = t_build.elapsed().as_secs_f64();
    let names = world.mesh_names();
    let n_meshes = names.len();

    let mut table = time_series_table(&names);
    let csv_path = out.join("timeseries.csv");
    let summary_path = out.join("summary.json");
    let mut progress = Progress {
        intervals: 0,
        run: WrenchTally::new(n_meshes),
        kinetic_energy: f64::NAN,
        max_speed: f64::NAN,
    };
    // A run stopped part way goes on from the progress it saved.
    let mut saved = SavedProgress::new(run_partial_path(out), "run_partial", &loaded.source_hash)?;
    let wall_before = resume(&saved, &mut world, &mut table, &mut progress)?;
    // No result of an earlier run in DIR may pass for this one's.
    table.write(&csv_path)?;
    crate::output::ownership::remove_ours(&summary_path)?;
    log::info!(
        "running {} ({} particles, {} steps of {:.3e} s, output every {} steps) into {}",
        loaded.scene.name,
        n_particles,
        total_steps,
        dt,
        output_steps,
        out.display()
    );
    let t0 = Instant::now();
    let mut failure: Option<ScoopError> = None;
    while progress.run.steps < total_steps {
        let n = output_steps.min(total_steps - progress.run.steps);
        let interval = match run_interval(&mut world, n, &mut progress) {
            Ok(interval) => interval,
            Err(e) => {
                failure = Some(e);
                break;
            }
        };
        progress.intervals += 1;
        let energy = match record_interval(ctx, &world, &interval, &mut files, &mut progress) {
            Ok(row) => {
                table.push(row)?;
                table.write(&csv_path)?;
                progress.kinetic_energy
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        };
        on_interval(&IntervalProgress {
            done_steps: progress.run.steps,
            total_steps,
            t_s: world.time(),
            mean_kinetic_energy_j: energy,
        });
        if progress.run.steps < total_steps && saved.due() {
            let wall_s = wall_before + t0.elapsed().as_secs_f64();
            save(&mut saved, &world, &table, &progress, wall_s)?;
        }
    }
    let wall_s = wall_before + t0.elapsed().as_secs_f64();
    if failure.is_none() {
        saved.finish();
    }
    let stats = world.stats();
    // time at the end of the last interval that finished
    let done_s = crate::engine::Clock::new(dt).time_at(progress.run.steps);
    let times = RunFigures {
        particles: n_particles,
        dt,
        total_steps,
        output_steps,
        setup_s: build_s,
        wall_s,
    };
    let summary = summarise(ctx, loaded, &world, &progress, failure.as_ref(), times);
    crate::output::write_record_atomic(&summary_path, &summary)?;
    if let Some(e) = failure {
        return Err(ScoopError::RunStopped {
            message: format!(
                "the run stopped in the output interval after t = {:.6} s ({} of {} steps done); the intervals \
                 that finished are in {} and {}",
                done_s,
                progress.run.steps,
                total_steps,
                csv_path.display(),
                summary_path.display()
            ),
            cause: Box::new(e),
        });
    }
    log::info!(
        "done: {} steps in {wall_s:.1} s ({:.3e} particle-steps/s), {} rebuilds, final mean kinetic energy {:.3e} J; wrote {} and {}",
        progress.run.steps,
        summary.particle_steps_per_s,
        stats.rebuilds,
        progress.kinetic_energy,
        csv_path.display(),
        summary_path.display()
    );
    Ok(summary)
}

/// The time series' columns: time, the particles' kinetic energy and
/// top speed, then each mesh's wrench columns ([`wrench_columns`]).
fn time_series_table(mesh_names: &[String]) -> CsvTable {
    let mut header = vec![
        "t_s".to_string(),
        "mean_kinetic_energy_J".to_string(),
        "max_speed_m_s".to_string(),
    ];
    for name in mesh_names {
        header.extend(wrench_columns(name));
    }
    CsvTable::new(header)
}

/// The progress a stopped run of the same scene saved, put back into the
/// world, the time series and the tally; the wall time it had taken (0 when
/// there is none).
fn resume(
    saved: &SavedProgress,
    world: &mut World,
    table: &mut CsvTable,
    progress: &mut Progress,
) -> Result<f64, ScoopError> {
    let n_meshes = progress.run.last.len();
    let resumed = saved.load(|state, fields: RunProgressFields| {
        let run = WrenchTally::from_bits(&fields.tally_bits, n_meshes)
            .ok_or("the wrench tally does not fit this scene's meshes")?;
        Ok((state, run, fields.row_bits, fields.intervals, fields.wall_s))
    });
    let Some((state, run, rows, intervals, wall_s)) = resumed else {
        return Ok(0.0);
    };
    world.restore_state(&state)?;
    for r in rows {
        table.push(r.into_iter().map(f64::from_bits).collect())?;
    }
    log::info!(
        "continuing the run saved in {} after {} steps",
        saved.path().display(),
        run.steps
    );
    progress.run = run;
    progress.intervals = intervals;
    Ok(wall_s)
}

/// `n` steps of one output interval, in pieces: `advance` keeps every
/// step's wrenches, so a long interval would hold them all at once. The
/// interval's own tally; the run's is advanced with it.
fn run_interval(
    world: &mut World,
    n: u64,
    progress: &mut Progress,
) -> Result<WrenchTally, ScoopError> {
    let mut interval = WrenchTally::new(progress.run.last.len());
    crate::runner::advance_in_pieces(world, n, |adv| {
        interval.add(adv);
        progress.run.add(adv);
    })?;
    Ok(interval)
}

/// The end of an output interval: the particles read back, the extras
/// written, and the time-series row (time, kinetic energy, top speed, then
/// each mesh's last and mean wrench and peak force over the interval).
fn record_interval(
    ctx: &GpuContext,
    world: &World,
    interval: &WrenchTally,
    files: &mut IntervalFiles,
    progress: &mut Progress,
) -> Result<Vec<f64>, ScoopError> {
    let particles = world.read_particles()?;
    let (energy, max_speed) = kinetic(&particles);
    files.write(ctx, world, &particles)?;
    progress.kinetic_energy = energy;
    progress.max_speed = max_speed;
    let mut row = vec![world.time(), energy, max_speed];
    for m in 0..interval.last.len() {
        let last = interval.last[m];
        let mean = interval.mean(m);
        for v in [last.force, last.torque, mean.force, mean.torque] {
            row.extend(v.to_array());
        }
        row.push(interval.peak_force[m]);
    }
    Ok(row)
}

/// The run's progress saved: the engine's state, the tally, the time
/// series so far (as bits, so that a resumed run writes the same bytes).
fn save(
    saved: &mut SavedProgress,
    world: &World,
    table: &CsvTable,
    progress: &Progress,
    wall_s: f64,
) -> Result<(), ScoopError> {
    let row_bits = table.row_bits();
    saved.save(
        &world.save_state()?,
        &RunProgressFields {
            tally_bits: progress.run.to_bits(),
            row_bits,
            intervals: progress.intervals,
            wall_s,
        },
        &format!("after {} steps", progress.run.steps),
    )
}

/// The size of a run, the steps planned and its wall times, for its summary.
struct RunFigures {
    particles: usize,
    dt: f64,
    total_steps: u64,
    output_steps: u64,
    setup_s: f64,
    wall_s: f64,
}

/// The run's summary: the scene and adapter, what was done and how fast,
/// the engine's counters and each mesh's wrenches over the run.
fn summarise(
    ctx: &GpuContext,
    loaded: &LoadedScene,
    world: &World,
    progress: &Progress,
    failure: Option<&ScoopError>,
    times: RunFigures,
) -> RunSummary {
    let stats = world.stats();
    let (dt, n_particles) = (times.dt, times.particles);
    let status = match failure {
        None => RunStatus::Completed,
        Some(ScoopError::Engine(crate::dem::EngineError::Diverged(_))) => RunStatus::Diverged,
        Some(_) => RunStatus::Failed,
    };
    let wall_s = times.wall_s;
    RunSummary {
        scene: loaded.scene.name.clone(),
        scene_file: loaded.origin.clone(),
        scene_hash: loaded.source_hash.clone(),
        scoop_version: env!("CARGO_PKG_VERSION").to_string(),
        status,
        error: failure.map(|e| crate::error::chain(e)),
        adapter: ctx.describe(),
        backend: format!("{:?}", ctx.info.backend),
        device_type: format!("{:?}", ctx.info.device_type),
        particles: n_particles,
        dt_s: dt,
        steps: progress.run.steps,
        steps_planned: times.total_steps,
        output_steps: times.output_steps,
        intervals: progress.intervals,
        simulated_s: crate::engine::Clock::new(dt).time_at(progress.run.steps),
        setup_s: times.setup_s,
        wall_s,
        particle_steps_per_s: n_particles as f64 * progress.run.steps as f64 / wall_s.max(1e-12),
        rebuilds: stats.rebuilds,
        max_neighbours_seen: stats.max_neighbours_seen,
        contact_slot_overflow: stats.contact_slot_overflow,
        mesh_share_overflow: stats.mesh_share_overflow,
        wall_slot_overflow: stats.wall_slot_overflow,
        final_mean_kinetic_energy_j: progress.kinetic_energy,
        final_max_speed_m_s: progress.max_speed,
        meshes: world
            .mesh_names()
            .iter()
            .enumerate()
            .map(|(m, name)| MeshRecord {
                name: name.clone(),
                last: WrenchRecord::from(&progress.run.last[m]),
                run_mean: WrenchRecord::from(&progress.run.mean(m)),
                peak_force_n: progress.run.peak_force[m],
            })
            .collect(),
        files: RunFiles {
            timeseries: "timeseries.csv".into(),
        },
    }
}
