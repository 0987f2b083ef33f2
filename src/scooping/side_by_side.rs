//! Scoops side by side: K scoops at once in one engine, one world each
//! ([`World::new_batch`]), each kernel dispatched once for all of them. A
//! world whose scoop has ended takes the next scoop at once
//! ([`World::restore_world_particles`]), so scoops of different lengths do
//! not wait for each other. Each world keeps its own clock, sums and list
//! rebuilds, and each scoop forms its steps' times as it does alone, so each
//! scoop's files are those it writes alone (less its wall time and its
//! `side_by_side` record). A sweep (`scoop sweep --batch`) and the
//! optimiser's replicas run their scoops through [`run_side_by_side`].

use super::ScoopProgress;
use super::run::{ScoopSlot, ScoopStart, open_scoop, run_scoop};
use super::spec::LoadedScoop;
use super::summary::{ScoopSummary, SideBySide};
use crate::engine::{ParticleState, World, WorldSetup, WorldShape};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

/// How many worlds side by side when not told: on a CPU adapter 4 (its
/// cores are few: beyond a few worlds a step only grows longer,
/// docs/performance.md); on a GPU as many as keep about 260,000 particles
/// in flight (what one large GPU holds in threads), at most
/// [`crate::engine::MAX_WORLDS`].
pub fn default_worlds(info: &wgpu::AdapterInfo, particles_per_world: u32) -> usize {
    if info.device_type == wgpu::DeviceType::Cpu {
        4
    } else {
        (262_144 / particles_per_world.max(1) as usize).clamp(1, crate::engine::MAX_WORLDS)
    }
}

/// One scoop to run: its scene and its results folder.
#[derive(Clone, Copy)]
pub struct ScoopJob<'a> {
    pub loaded: &'a LoadedScoop,
    pub out: &'a Path,
}

/// What the caller of [`run_side_by_side`] hears of its scoops, by their
/// index in the jobs.
pub trait SideBySideHooks {
    /// Scoop `k` starts (its pile obtained next).
    fn started(&mut self, _k: usize) {}
    /// A pile forming for a scoop: simulated time, mean kinetic energy.
    fn pile_progress(&mut self, _t_s: f64, _mean_kinetic_energy_j: f64) {}
    /// Scoop `k` at one of its events.
    fn progress(&mut self, _k: usize, _p: &ScoopProgress) {}
    /// Scoop `k` ended: its summary (its files written) or why it failed.
    fn ended(
        &mut self,
        k: usize,
        result: Result<ScoopSummary, ScoopError>,
        wall_s: f64,
    ) -> Result<(), ScoopError>;
    /// `Err` to stop now (`what`: where, for the message).
    fn go_on(&mut self, _what: &str) -> Result<(), ScoopError> {
        Ok(())
    }
}

/// A scoop under way in a world.
struct Running<'a> {
    k: usize,
    slot: ScoopSlot<'a>,
    started: Instant,
}

/// The scoops still to run, by their index.
struct Queue {
    todo: VecDeque<usize>,
    /// scoops that did not fit the engine under way: for the next one
    later: Vec<usize>,
}

impl Queue {
    /// The next engine's turn: the scoops set aside first, in order.
    fn next_engine(&mut self) {
        let mut later = std::mem::take(&mut self.later);
        later.sort_unstable();
        for k in later.into_iter().rev() {
            self.todo.push_front(k);
        }
    }
}

/// What the engine loop needs at hand.
struct Ctx<'a, 'h> {
    ctx: &'a GpuContext,
    jobs: &'a [ScoopJob<'a>],
    hooks: &'h mut dyn SideBySideHooks,
}

impl<'a> Ctx<'a, '_> {
    /// Scoop `k` opened: None when it failed before its first step (told).
    fn open(&mut self, k: usize) -> Result<Option<(ScoopStart<'a>, WorldSetup)>, ScoopError> {
        self.hooks.started(k);
        let t0 = Instant::now();
        let job = self.jobs[k];
        let hooks = &mut *self.hooks;
        match open_scoop(self.ctx, job.loaded, job.out, |t, ke| {
            hooks.pile_progress(t, ke)
        }) {
            Ok(opened) => Ok(Some(opened)),
            Err(e) => {
                self.hooks.ended(k, Err(e), t0.elapsed().as_secs_f64())?;
                Ok(None)
            }
        }
    }

    /// Scoop `k` run alone (its world cannot be side by side).
    fn alone(&mut self, k: usize) -> Result<(), ScoopError> {
        let t0 = Instant::now();
        let job = self.jobs[k];
        let hooks = std::cell::RefCell::new(&mut *self.hooks);
        let result = run_scoop(
            self.ctx,
            job.loaded,
            job.out,
            |t, ke| hooks.borrow_mut().pile_progress(t, ke),
            |p| hooks.borrow_mut().progress(k, p),
        );
        self.hooks.ended(k, result, t0.elapsed().as_secs_f64())
    }

    /// Scoop `k` placed in world `w`: its pile's particles into the world
    /// and, for a world that held another scoop (`setup`), its runaway
    /// speed and its meshes' motions. None when that failed (told).
    fn place(
        &mut self,
        world: &mut World,
        w: usize,
        k: usize,
        scoop: ScoopStart<'a>,
        setup: Option<WorldSetup>,
    ) -> Result<Option<Running<'a>>, ScoopError> {
        let started = Instant::now();
        let job = self.jobs[k];
        let placed = (|| {
            // a scoop stopped part way (alone or side by side) goes on from
            // its saved progress
            let saved = crate::runner::SavedProgress::new(
                super::progress::scoop_partial_path(job.out),
                super::progress::SCOOP_PARTIAL,
                &job.loaded.source_hash,
            )?;
            let pile_id =
                super::progress::pile_identity(&job.loaded.checkpoint).unwrap_or_default();
            let resumed = super::run::resume_or_start(world, w, &scoop.path, &saved, &pile_id)?;
            if let Some(setup) = setup {
                world.set_runaway_speed(w, setup.runaway_speed);
                let m = world.meshes_per_world();
                for (j, mesh) in setup.meshes.into_iter().enumerate() {
                    world.set_motion(w * m + j, mesh.motion);
                }
            }
            scoop.begin(self.ctx, world, w, resumed, (saved, pile_id))
        })();
        match placed {
            Ok(slot) => {
                log::info!("{} in world {w}", self.jobs[k].out.display());
                Ok(Some(Running { k, slot, started }))
            }
            Err(e) => {
                self.hooks.ended(k, Err(e), 0.0)?;
                Ok(None)
            }
        }
    }

    /// The next scoop that fits world `w`'s engine, placed there; None
    /// when none is left for this engine.
    fn refill(
        &mut self,
        world: &mut World,
        w: usize,
        shape: &WorldShape,
        queue: &mut Queue,
    ) -> Result<Option<Running<'a>>, ScoopError> {
        while let Some(k) = queue.todo.pop_front() {
            let Some((scoop, setup)) = self.open(k)? else {
                continue;
            };
            if let Some(what) = shape.differs(&WorldShape::of(&setup)) {
                log::info!(
                    "{}: its world differs in its {what} from those under way: it waits for an engine of its own",
                    self.jobs[k].out.display()
                );
                queue.later.push(k);
                continue;
            }
            if let Some(r) = self.place(world, w, k, scoop, Some(setup))? {
                return Ok(Some(r));
            }
        }
        Ok(None)
    }

    /// Scoop `r` failed part way: its time series so far, and why.
    fn failed(&mut self, r: Running<'a>, e: ScoopError) -> Result<(), ScoopError> {
        r.slot.write_time_series()?;
        self.hooks
            .ended(r.k, Err(e), r.started.elapsed().as_secs_f64())
    }
}

/// Runs `jobs` (in their order) `worlds` at a time side by side (`None`:
/// [`default_worlds`]), telling `hooks` of each. Scoops whose worlds cannot
/// share an engine with the others (another pile, another bucket mesh)
/// run in an engine of their own, later; a pile of clumps runs alone.
/// Each scoop saves its progress as it does alone (its world's state as
/// the world alone would have it), and a scoop whose progress was saved,
/// alone or side by side, goes on from it. `Err` only when the caller's hooks stop it
/// (the scoops that failed are told to `ended`).
pub fn run_side_by_side<'a>(
    ctx: &'a GpuContext,
    jobs: &'a [ScoopJob<'a>],
    worlds: Option<usize>,
    hooks: &mut dyn SideBySideHooks,
) -> Result<(), ScoopError> {
    let mut c = Ctx { ctx, jobs, hooks };
    let mut queue = Queue {
        todo: VecDeque::with_capacity(jobs.len()),
        later: Vec::new(),
    };
    queue.todo.extend(0..jobs.len());
    while !queue.todo.is_empty() {
        c.hooks.go_on("between engines")?;
        // the first scoops of one shape for a new engine
        let mut shape: Option<WorldShape> = None;
        let mut firsts: Vec<(usize, ScoopStart, WorldSetup)> = Vec::new();
        let mut target = worlds.unwrap_or(crate::engine::MAX_WORLDS);
        while firsts.len() < target {
            let Some(k) = queue.todo.pop_front() else {
                break;
            };
            let Some((scoop, setup)) = c.open(k)? else {
                continue;
            };
            let own = WorldShape::of(&setup);
            if let Some(why) = own.refused_side_by_side() {
                if firsts.is_empty() {
                    log::info!(
                        "{}: its world has {why}: it runs alone",
                        jobs[k].out.display()
                    );
                    drop(scoop);
                    c.alone(k)?;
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
                            "{}: its world differs in its {what} from those under way: it waits for an engine of its own",
                            jobs[k].out.display()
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
        run_engine(&mut c, firsts, &shape, &mut queue)?;
        queue.next_engine();
    }
    Ok(())
}

/// One engine's scoops: the first ones side by side, each world refilled
/// from `queue` as its scoop ends, until none is left that fits.
fn run_engine<'a>(
    c: &mut Ctx<'a, '_>,
    firsts: Vec<(usize, ScoopStart<'a>, WorldSetup)>,
    shape: &WorldShape,
    queue: &mut Queue,
) -> Result<(), ScoopError> {
    let ctx = c.ctx;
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
                c.hooks
                    .ended(k, Err(ScoopError::Invalid(message.clone())), 0.0)?;
            }
            return Ok(());
        }
    };
    log::info!(
        "{n_worlds} worlds side by side, {} particles each",
        world.particles_per_world()
    );
    let mut running: Vec<Option<Running>> = Vec::with_capacity(n_worlds);
    for (w, (k, scoop)) in starts.into_iter().enumerate() {
        running.push(c.place(&mut world, w, k, scoop, None)?);
    }
    let n = world.particles_per_world() as usize;
    // A world takes its next scoop at an engine step that is a multiple of
    // the first scoop's output interval, so that the scoops' outputs fall
    // on the same steps: every event is a halt of the whole engine (the
    // wrenches and particles read back), and outputs apart would halt it K
    // times as often. A world waits less than one output interval for it.
    let grid = running
        .iter()
        .flatten()
        .map(|r| r.slot.output_every())
        .next()
        .unwrap_or(1)
        .max(1);
    loop {
        c.hooks
            .go_on("part way (the scoops under way start again next time)")?;
        // scoops done: their files, then the next scoop in their world
        for (w, cell) in running.iter_mut().enumerate() {
            let finished = cell.as_ref().is_some_and(|r| r.slot.next_event().is_none());
            if finished {
                let r = cell.take().expect("a finished scoop");
                let result = r.slot.finish(
                    ctx,
                    &world,
                    Some(SideBySide {
                        worlds: n_worlds as u32,
                        world: w as u32,
                    }),
                );
                c.hooks
                    .ended(r.k, result, r.started.elapsed().as_secs_f64())?;
            }
            if cell.is_none() && world.steps_done().is_multiple_of(grid) {
                *cell = c.refill(&mut world, w, shape, queue)?;
            }
        }
        // the steps to the next event of any world, or to the next step a
        // world waiting for a scoop takes one
        let next_refill = (running.iter().any(Option::is_none) && !queue.todo.is_empty())
            .then(|| grid - world.steps_done() % grid);
        let Some(steps) = running
            .iter()
            .flatten()
            .filter_map(|r| r.slot.next_event().map(|e| e - r.slot.done()))
            .chain(next_refill)
            .min()
        else {
            return Ok(());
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
                    c.failed(r, ScoopError::Invalid(message.clone()))?;
                }
                return Ok(());
            }
            // a world that diverged stopped alone: its scoop fails
            for (w, cell) in running.iter_mut().enumerate() {
                if let Some(d) = world.world_failure(w).cloned()
                    && let Some(r) = cell.take()
                {
                    c.failed(
                        r,
                        ScoopError::Engine(dem::EngineError::Diverged(Box::new(d))),
                    )?;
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
            let r = running[w].as_mut().expect("a scoop due");
            if let Err(e) = r
                .slot
                .at_event(ctx, &world, &own_particles(&particles, w, n))
            {
                let r = running[w].take().expect("a scoop due");
                c.failed(r, e)?;
                continue;
            }
            c.hooks.progress(r.k, &r.slot.progress());
            if let Err(e) = r.slot.save_if_due(&world) {
                let r = running[w].take().expect("a scoop due");
                c.failed(r, e)?;
            }
        }
    }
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
