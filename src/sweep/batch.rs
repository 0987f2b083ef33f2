//! A sweep's runs side by side (`scoop sweep --batch K`): K scoops at once
//! in one engine, one world each ([`World::new_batch`]), each kernel
//! dispatched once for all of them. A world whose scoop has ended takes the
//! next run at once ([`World::restore_world_particles`]), so scoops of
//! different lengths do not wait for each other. Each world keeps its own
//! clock, sums and list rebuilds, so each run's files are those it writes
//! alone (less its wall time and the `side_by_side` record).

use super::run::{RunOutcome, RunProgress, RunStart, SweepResult, record_run, run_dir, start_run};
use super::run::{begin_sweep, end_sweep};
use super::spec::{Shard, Sweep, SweepRun};
use crate::engine::{ParticleState, World, WorldShape};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::scooping::run::{ScoopSlot, ScoopStart, open_scoop};
use crate::scooping::run_scoop;
use crate::scooping::summary::SideBySide;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How many worlds `scoop sweep --batch` steps side by side when not told:
/// on a CPU adapter 4 (its cores are few: beyond a few worlds a step only
/// grows longer, docs/performance.md); on a GPU as many as keep about
/// 260,000 particles in flight (what one large GPU holds in threads), at
/// most [`crate::engine::MAX_WORLDS`].
pub fn default_worlds(info: &wgpu::AdapterInfo, particles_per_world: u32) -> usize {
    if info.device_type == wgpu::DeviceType::Cpu {
        4
    } else {
        (262_144 / particles_per_world.max(1) as usize).clamp(1, crate::engine::MAX_WORLDS)
    }
}

/// A run under way in a world.
struct Running<'a> {
    k: usize,
    slot: ScoopSlot<'a>,
    started: Instant,
}

/// The runs still to run, in sweep order, by their index.
struct Queue {
    todo: VecDeque<usize>,
    /// runs that did not fit the engine under way: for the next one
    later: Vec<usize>,
}

impl Queue {
    /// The next engine's turn: the runs set aside first, in order.
    fn next_engine(&mut self) {
        let mut later = std::mem::take(&mut self.later);
        later.sort_unstable();
        for k in later.into_iter().rev() {
            self.todo.push_front(k);
        }
    }
}

/// Runs the runs of `shard` (all for `None`) of `sweep` into
/// `out/runs/<name>/` as [`super::run_sweep`] does, but `worlds` at a time
/// side by side (`None`: [`default_worlds`]). Runs whose worlds cannot
/// share an engine with the others (another pile, another bucket mesh, a
/// pile of clumps) run in an engine of their own, later or alone. Nothing
/// is saved part way: a sweep stopped part way runs the scoops it was in
/// the middle of again from their start (the finished ones are kept).
pub fn run_sweep_batched(
    ctx: &GpuContext,
    sweep: &Sweep,
    out: &Path,
    shard: Option<Shard>,
    worlds: Option<usize>,
    mut on_run_start: impl FnMut(&RunStart),
    on_run_progress: impl FnMut(&RunProgress),
) -> Result<SweepResult, ScoopError> {
    let on_run_progress = std::cell::RefCell::new(on_run_progress);
    let start = begin_sweep(sweep, out, shard)?;
    let runs = &start.runs;
    let of = runs.len();
    let dirs: Vec<PathBuf> = runs.iter().map(|r| run_dir(out, &r.name)).collect();
    let mut outcomes: Vec<Option<RunOutcome>> = vec![None; of];
    let mut queue = Queue {
        todo: VecDeque::new(),
        later: Vec::new(),
    };
    for (k, run) in runs.iter().enumerate() {
        match start_run(out, run, (k + 1, of), &mut |_| {})? {
            Some(skipped) => {
                on_run_start(&RunStart {
                    position: k + 1,
                    of,
                    run,
                    action: super::run::RunAction::Skip,
                });
                outcomes[k] = Some(skipped);
            }
            None => queue.todo.push_back(k),
        }
    }
    let on_pile = |t: f64, ke: f64| {
        (on_run_progress.borrow_mut())(&RunProgress::Pile {
            t_s: t,
            mean_kinetic_energy_j: ke,
        })
    };
    // opens run k: Ok(None) when it failed before its first step (recorded)
    let mut open = |k: usize,
                    outcomes: &mut Vec<Option<RunOutcome>>|
     -> Result<Option<(ScoopStart<'_>, crate::engine::WorldSetup)>, ScoopError> {
        let run: &SweepRun = runs[k];
        on_run_start(&RunStart {
            position: k + 1,
            of,
            run,
            action: super::run::RunAction::Run,
        });
        let t0 = Instant::now();
        match open_scoop(ctx, &run.loaded, &dirs[k], on_pile) {
            Ok(opened) => Ok(Some(opened)),
            Err(e) => {
                outcomes[k] = Some(record_run(out, run, Err(e), t0.elapsed().as_secs_f64())?);
                Ok(None)
            }
        }
    };
    while !queue.todo.is_empty() {
        start.check_parent("between engines")?;
        // the first runs of one shape for a new engine
        let mut shape: Option<WorldShape> = None;
        let mut firsts: Vec<(usize, ScoopStart, crate::engine::WorldSetup)> = Vec::new();
        let mut target = worlds.unwrap_or(crate::engine::MAX_WORLDS);
        while firsts.len() < target {
            let Some(k) = queue.todo.pop_front() else {
                break;
            };
            let Some((scoop, setup)) = open(k, &mut outcomes)? else {
                continue;
            };
            let own = WorldShape::of(&setup);
            if let Some(why) = own.refused_side_by_side() {
                if firsts.is_empty() {
                    log::info!("run {}: its world has {why}: it runs alone", runs[k].name);
                    drop(scoop);
                    let t0 = Instant::now();
                    let result = run_scoop(ctx, &runs[k].loaded, &dirs[k], on_pile, |p| {
                        (on_run_progress.borrow_mut())(&RunProgress::Scoop(p))
                    });
                    outcomes[k] = Some(record_run(
                        out,
                        runs[k],
                        result,
                        t0.elapsed().as_secs_f64(),
                    )?);
                } else {
                    queue.later.push(k);
                }
                continue;
            }
            match &shape {
                None => {
                    if worlds.is_none() {
                        target = default_worlds(&ctx.info, setup.particles.len() as u32);
                        log::info!(
                            "{target} worlds side by side on {} ({} particles a world; --batch K to choose)",
                            ctx.info.name,
                            setup.particles.len()
                        );
                    }
                    shape = Some(own);
                }
                Some(first) => {
                    if let Some(what) = first.differs(&own) {
                        log::info!(
                            "run {}: its world differs in its {what} from those under way: it waits for an engine of its own",
                            runs[k].name
                        );
                        queue.later.push(k);
                        continue;
                    }
                }
            }
            firsts.push((k, scoop, setup));
        }
        let Some(shape) = shape else {
            queue.next_engine();
            continue;
        };
        let n_worlds = firsts.len();
        let (starts, setups): (Vec<_>, Vec<_>) = firsts
            .into_iter()
            .map(|(k, s, setup)| ((k, s), setup))
            .unzip();
        let mut world = match World::new_batch(ctx, setups) {
            Ok(w) => w,
            Err(e) => {
                let message = format!("{n_worlds} worlds side by side: {e}");
                for (k, _) in starts {
                    outcomes[k] = Some(record_run(
                        out,
                        runs[k],
                        Err(ScoopError::Invalid(message.clone())),
                        0.0,
                    )?);
                }
                queue.next_engine();
                continue;
            }
        };
        log::info!(
            "{n_worlds} worlds side by side, {} particles each",
            world.particles_per_world()
        );
        let mut running: Vec<Option<Running>> = Vec::with_capacity(n_worlds);
        for (w, (k, scoop)) in starts.into_iter().enumerate() {
            running.push(place(
                ctx,
                &mut world,
                w,
                k,
                scoop,
                None,
                out,
                runs,
                &mut outcomes,
            )?);
        }
        let n = world.particles_per_world() as usize;
        loop {
            start.check_parent("part way (the scoops under way start again next time)")?;
            // scoops done: their files, then the next run in their world
            for (w, cell) in running.iter_mut().enumerate() {
                let finished = cell
                    .as_ref()
                    .is_some_and(|r| r.slot.next_event().is_none());
                if finished {
                    let r = cell.take().expect("a finished run");
                    let result = r.slot.finish(
                        ctx,
                        &world,
                        Some(SideBySide {
                            worlds: n_worlds as u32,
                            world: w as u32,
                        }),
                    );
                    outcomes[r.k] = Some(record_run(
                        out,
                        runs[r.k],
                        result,
                        r.started.elapsed().as_secs_f64(),
                    )?);
                }
                if cell.is_none() {
                    *cell = refill(
                        ctx,
                        &mut world,
                        w,
                        &shape,
                        &mut queue,
                        &mut open,
                        out,
                        runs,
                        &mut outcomes,
                    )?;
                }
            }
            // the steps to the next event of any world
            let Some(steps) = running
                .iter()
                .flatten()
                .filter_map(|r| r.slot.next_event().map(|e| e - r.slot.done()))
                .min()
            else {
                break;
            };
            if steps > 0 {
                let advanced = crate::runner::advance_in_pieces(&mut world, steps, |adv| {
                    for r in running.iter_mut().flatten() {
                        let mesh = r.slot.bucket_mesh();
                        r.slot.absorb(adv, mesh);
                    }
                });
                if let Err(e) = advanced {
                    // the engine itself cannot go on: every scoop in it fails
                    let message = e.to_string();
                    for r in running.iter_mut().filter_map(Option::take) {
                        r.slot.write_time_series()?;
                        outcomes[r.k] = Some(record_run(
                            out,
                            runs[r.k],
                            Err(ScoopError::Invalid(message.clone())),
                            r.started.elapsed().as_secs_f64(),
                        )?);
                    }
                    break;
                }
                // a world that diverged stopped alone: its scoop fails
                for (w, cell) in running.iter_mut().enumerate() {
                    if let Some(d) = world.world_failure(w).cloned()
                        && let Some(r) = cell.take()
                    {
                        r.slot.write_time_series()?;
                        let e = ScoopError::Engine(dem::EngineError::Diverged(Box::new(d)));
                        outcomes[r.k] = Some(record_run(
                            out,
                            runs[r.k],
                            Err(e),
                            r.started.elapsed().as_secs_f64(),
                        )?);
                    }
                }
            }
            let due: Vec<usize> = (0..n_worlds)
                .filter(|&w| {
                    running[w]
                        .as_ref()
                        .is_some_and(|r| r.slot.next_event() == Some(r.slot.done()))
                })
                .collect();
            if due.is_empty() {
                continue;
            }
            let particles = world.read_particles()?;
            for w in due {
                let r = running[w].as_mut().expect("a run due");
                let own = own_particles(&particles, w, n);
                if let Err(e) = r.slot.at_event(ctx, &world, &own) {
                    let r = running[w].take().expect("a run due");
                    r.slot.write_time_series()?;
                    outcomes[r.k] = Some(record_run(
                        out,
                        runs[r.k],
                        Err(e),
                        r.started.elapsed().as_secs_f64(),
                    )?);
                    continue;
                }
                (on_run_progress.borrow_mut())(&RunProgress::Scoop(&r.slot.progress()));
            }
        }
        queue.next_engine();
    }
    let outcomes = runs
        .iter()
        .zip(outcomes)
        .map(|(run, o)| {
            (
                run.name.clone(),
                o.unwrap_or_else(|| RunOutcome::Failed("not run".into())),
            )
        })
        .collect();
    end_sweep(sweep, out, shard, outcomes, start.started)
}

/// World `w`'s particles of worlds side by side, by their ids alone.
fn own_particles(all: &[ParticleState], w: usize, n: usize) -> Vec<ParticleState> {
    all[w * n..(w + 1) * n]
        .iter()
        .map(|p| ParticleState {
            id: p.id - (w * n) as u32,
            ..*p
        })
        .collect()
}

/// Run `k` placed in world `w`: its pile's particles into the world and,
/// for a world that held another run (`setup`), its meshes' motions.
#[allow(clippy::too_many_arguments)]
fn place<'a>(
    ctx: &GpuContext,
    world: &mut World,
    w: usize,
    k: usize,
    scoop: ScoopStart<'a>,
    setup: Option<crate::engine::WorldSetup>,
    out: &Path,
    runs: &[&SweepRun],
    outcomes: &mut [Option<RunOutcome>],
) -> Result<Option<Running<'a>>, ScoopError> {
    let started = Instant::now();
    let placed = (|| {
        world.restore_world_particles(w, &scoop.path.ckpt.state)?;
        if let Some(setup) = setup {
            world.set_runaway_speed(w, setup.runaway_speed);
            let m = world.meshes_per_world();
            for (j, mesh) in setup.meshes.into_iter().enumerate() {
                world.set_motion(w * m + j, mesh.motion);
            }
        }
        scoop.begin(ctx, world, w, None, None)
    })();
    match placed {
        Ok(slot) => {
            log::info!("run {} in world {w}", runs[k].name);
            Ok(Some(Running { k, slot, started }))
        }
        Err(e) => {
            outcomes[k] = Some(record_run(out, runs[k], Err(e), 0.0)?);
            Ok(None)
        }
    }
}

/// The next run that fits world `w`'s engine, placed there; None when no
/// run is left for this engine.
#[allow(clippy::too_many_arguments)]
fn refill<'a, F>(
    ctx: &GpuContext,
    world: &mut World,
    w: usize,
    shape: &WorldShape,
    queue: &mut Queue,
    open: &mut F,
    out: &Path,
    runs: &[&'a SweepRun],
    outcomes: &mut Vec<Option<RunOutcome>>,
) -> Result<Option<Running<'a>>, ScoopError>
where
    F: FnMut(
        usize,
        &mut Vec<Option<RunOutcome>>,
    ) -> Result<Option<(ScoopStart<'a>, crate::engine::WorldSetup)>, ScoopError>,
{
    while let Some(k) = queue.todo.pop_front() {
        let Some((scoop, setup)) = open(k, outcomes)? else {
            continue;
        };
        if let Some(what) = shape.differs(&WorldShape::of(&setup)) {
            log::info!(
                "run {}: its world differs in its {what} from those under way: it waits for an engine of its own",
                runs[k].name
            );
            queue.later.push(k);
            continue;
        }
        if let Some(r) = place(ctx, world, w, k, scoop, Some(setup), out, runs, outcomes)? {
            return Ok(Some(r));
        }
    }
    Ok(None)
}
