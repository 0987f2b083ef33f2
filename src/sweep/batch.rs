//! A sweep's runs side by side (`scoop sweep --batch K`): its scoops run
//! K at a time in one engine ([`crate::scooping::side_by_side`]), each
//! run's files those it writes alone; resume, shards and merge as for
//! [`super::run_sweep`].

use super::run::{RunAction, RunOutcome, RunProgress, RunStart, SweepResult};
use super::run::{Taking, begin_sweep, end_sweep, record_run, run_dir, start_run};
use super::spec::{Shard, Sweep, SweepRun};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::scooping::ScoopProgress;
use crate::scooping::side_by_side::{ScoopJob, SideBySideHooks, run_side_by_side};
use crate::scooping::summary::ScoopSummary;
use std::path::{Path, PathBuf};

/// The sweep's side of its scoops side by side: the progress callbacks,
/// each run's outcome recorded, the shard stopped when its `--jobs`
/// parent has gone.
struct SweepHooks<'a, S, P> {
    out: &'a Path,
    /// the runs that run, by their index among the jobs
    runs: Vec<(usize, &'a SweepRun)>,
    /// what the sweep does with each of its runs (run or run again)
    actions: Vec<RunAction>,
    of: usize,
    outcomes: &'a mut Vec<Option<RunOutcome>>,
    start: &'a super::run::SweepStart<'a>,
    on_run_start: S,
    on_run_progress: P,
}

impl<S: FnMut(&RunStart), P: FnMut(&RunProgress)> SideBySideHooks for SweepHooks<'_, S, P> {
    fn started(&mut self, k: usize) {
        let (position, run) = self.runs[k];
        (self.on_run_start)(&RunStart {
            position: position + 1,
            of: self.of,
            run,
            action: self.actions[position],
        });
    }

    fn pile_progress(&mut self, t_s: f64, mean_kinetic_energy_j: f64) {
        (self.on_run_progress)(&RunProgress::Pile {
            t_s,
            mean_kinetic_energy_j,
        });
    }

    fn progress(&mut self, _k: usize, p: &ScoopProgress) {
        (self.on_run_progress)(&RunProgress::Scoop(p));
    }

    fn ended(
        &mut self,
        k: usize,
        result: Result<ScoopSummary, ScoopError>,
        wall_s: f64,
    ) -> Result<(), ScoopError> {
        let (position, run) = self.runs[k];
        self.outcomes[position] = Some(record_run(self.out, run, result, wall_s)?);
        Ok(())
    }

    fn go_on(&mut self, what: &str) -> Result<(), ScoopError> {
        self.start.check_parent(what)
    }
}

/// Runs the runs of `shard` (all for `None`) of `sweep` into
/// `out/runs/<name>/` as [`super::run_sweep`] does, but `worlds` at a time
/// side by side (`None`: [`crate::scooping::side_by_side::default_worlds`]).
/// Runs whose worlds cannot share an engine with the others (another pile,
/// another bucket mesh, a pile of clumps) run in an engine of their own,
/// later or alone. Each scoop saves its progress as it does alone, so a
/// sweep stopped part way keeps its finished runs and goes on with the
/// scoops it was in the middle of from their last save.
pub fn run_sweep_batched(
    ctx: &GpuContext,
    sweep: &Sweep,
    out: &Path,
    shard: Option<Shard>,
    worlds: Option<usize>,
    mut on_run_start: impl FnMut(&RunStart),
    on_run_progress: impl FnMut(&RunProgress),
) -> Result<SweepResult, ScoopError> {
    // side by side, a shard keeps to its own runs: it plans them up front
    let start = begin_sweep(sweep, out, shard, Taking::Own)?;
    let of = start.runs.len();
    let dirs: Vec<PathBuf> = start.runs.iter().map(|r| run_dir(out, &r.name)).collect();
    let mut outcomes: Vec<Option<RunOutcome>> = vec![None; of];
    let mut to_run = Vec::new();
    let mut actions = vec![RunAction::Run; of];
    for (k, run) in start.runs.iter().enumerate() {
        // a run to run is told when it starts, side by side, not now
        let mut planned = RunAction::Run;
        match start_run(out, run, (k + 1, of), &mut |s| planned = s.action)? {
            Some(skipped) => {
                on_run_start(&RunStart {
                    position: k + 1,
                    of,
                    run,
                    action: planned,
                });
                outcomes[k] = Some(skipped);
            }
            None => {
                actions[k] = planned;
                to_run.push((k, *run));
            }
        }
    }
    let jobs: Vec<ScoopJob> = to_run
        .iter()
        .map(|(k, run)| ScoopJob {
            loaded: &run.loaded,
            out: &dirs[*k],
        })
        .collect();
    let mut hooks = SweepHooks {
        out,
        runs: to_run.clone(),
        actions,
        of,
        outcomes: &mut outcomes,
        start: &start,
        on_run_start,
        on_run_progress,
    };
    run_side_by_side(ctx, &jobs, worlds, &mut hooks)?;
    let outcomes = start
        .runs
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
