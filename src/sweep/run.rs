//! Running a sweep: its runs one after another, resumable.

use super::merge::{merge, scene_hash_of};
use super::record::RunError;
use super::spec::{Shard, Sweep, SweepRun};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::scooping::ensure_checkpoint;
use crate::scooping::summary::ScoopSummary;
use crate::scooping::{ScoopProgress, run_scoop};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the sweep does with a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunAction {
    /// Its summary is there with its scene's hash: nothing to do.
    Skip,
    /// Not run before (or it failed, or was cut off, or its summary is
    /// damaged): run it.
    Run,
    /// Its summary is there for another scene (the sweep changed): run again.
    Rerun,
}

/// Handed to `on_run_start` before each run of the shard.
pub struct RunStart<'a> {
    /// 1-based position among the runs of this shard.
    pub position: usize,
    /// How many runs the shard has.
    pub of: usize,
    pub run: &'a SweepRun,
    pub action: RunAction,
}

/// Handed to `on_run_progress` while a run runs.
pub enum RunProgress<'a> {
    /// Forming the pile (the checkpoint was missing): simulated time and
    /// mean kinetic energy per particle.
    Pile {
        t_s: f64,
        mean_kinetic_energy_j: f64,
    },
    /// The scoop.
    Scoop(&'a ScoopProgress<'a>),
}

/// How one run of the shard ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// Ran now; its summary.
    Done(Box<ScoopSummary>),
    /// Done before (same scene hash); its summary from disk.
    Skipped(Box<ScoopSummary>),
    /// Failed with this message (also in `runs/<name>/error.json`).
    Failed(String),
}

/// The end of a sweep (or shard).
pub struct SweepResult {
    /// The shard that ran (None: all runs).
    pub shard: Option<Shard>,
    /// (run name, outcome) for the runs of the shard, in sweep order.
    pub outcomes: Vec<(String, RunOutcome)>,
    /// `sweep.json` as written, for an unsharded sweep (a shard merges
    /// nothing: `scoop merge` does, once all shards are done).
    pub merged: Option<super::record::SweepDocument>,
}

impl SweepResult {
    /// How many runs ran now (not skipped, not failed).
    pub fn ran(&self) -> usize {
        self.count(|o| matches!(o, RunOutcome::Done(_)))
    }
    pub fn skipped(&self) -> usize {
        self.count(|o| matches!(o, RunOutcome::Skipped(_)))
    }
    pub fn failed(&self) -> usize {
        self.count(|o| matches!(o, RunOutcome::Failed(_)))
    }
    fn count(&self, f: impl Fn(&RunOutcome) -> bool) -> usize {
        self.outcomes.iter().filter(|(_, o)| f(o)).count()
    }

    /// `Err` naming the failed runs and their messages if any run failed.
    pub fn error(&self) -> Option<ScoopError> {
        let failed: Vec<String> = self
            .outcomes
            .iter()
            .filter_map(|(name, o)| match o {
                RunOutcome::Failed(m) => Some(format!("{name}: {m}")),
                _ => None,
            })
            .collect();
        if failed.is_empty() {
            return None;
        }
        Some(ScoopError::Invalid(format!(
            "{} of {} runs failed (see runs/<name>/error.json; rerunning the sweep retries them): {}",
            failed.len(),
            self.outcomes.len(),
            failed.join("; ")
        )))
    }

    /// `Ok(self)` when every run succeeded, else [`SweepResult::error`].
    pub fn into_result(self) -> Result<Self, ScoopError> {
        match self.error() {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }
}

/// The folder of run `name` in the results folder `out`.
pub(crate) fn run_dir(out: &Path, name: &str) -> PathBuf {
    out.join("runs").join(name)
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
    move |source| ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// What to do with `run` given its folder.
fn plan(run: &SweepRun, dir: &Path) -> (RunAction, Option<ScoopSummary>) {
    let path = dir.join("summary.json");
    if !path.exists() {
        return (RunAction::Run, None);
    }
    match scene_hash_of(&path) {
        Ok(Some(hash)) if hash == run.hash() => {
            match crate::output::read_record::<ScoopSummary>(&path) {
                Ok(summary) => (RunAction::Skip, Some(summary)),
                Err(e) => {
                    log::warn!("run {}: {e}: running it again", run.name);
                    (RunAction::Rerun, None)
                }
            }
        }
        Ok(Some(hash)) => {
            log::warn!(
                "run {}: {} is for another scene (hash {hash}, the sweep's is {}): running it again",
                run.name,
                path.display(),
                run.hash()
            );
            (RunAction::Rerun, None)
        }
        Ok(None) => {
            log::warn!(
                "run {}: {} has no scene_hash (not a file Scoop wrote, or damaged): \
                 treated as not finished, running it again",
                run.name,
                path.display()
            );
            (RunAction::Run, None)
        }
        Err(e) => {
            log::warn!(
                "run {}: cannot read {e}: treated as not finished, running it again",
                run.name
            );
            (RunAction::Run, None)
        }
    }
}

/// Forms every pile checkpoint the runs of `sweep` name that is missing or
/// stale, each once, in sweep order; returns how many were formed. Run it
/// before shards start side by side, so that they do not each form the same
/// pile.
pub fn ensure_piles(
    ctx: &GpuContext,
    sweep: &Sweep,
    mut on_pile_check: impl FnMut(f64, f64),
) -> Result<usize, ScoopError> {
    let mut seen: Vec<&Path> = Vec::new();
    let mut formed = 0;
    for run in &sweep.runs {
        let checkpoint = run.loaded.checkpoint.as_path();
        if seen.contains(&checkpoint) {
            continue;
        }
        seen.push(checkpoint);
        let formation = ensure_checkpoint(ctx, &run.loaded, &mut on_pile_check)?;
        if formation.formed_now {
            formed += 1;
        }
    }
    Ok(formed)
}

/// Set by `scoop sweep --jobs` for the shards it starts: its process id.
pub const JOBS_PARENT_ENV: &str = "SCOOP_SWEEP_PARENT";

/// Where the shards of one `scoop sweep --jobs` claim their runs: a file a
/// run, made by the shard that takes it. `scoop sweep --jobs` empties it
/// before it starts its shards.
pub fn claims_dir(out: &Path) -> PathBuf {
    out.join("jobs").join("claims")
}

/// The start of a sweep (or shard): its runs, its lock held, the process
/// that started it (a shard of `--jobs`), where it claims runs (a shard of
/// `--jobs` that runs one scoop at a time), its clock.
pub(super) struct SweepStart<'a> {
    pub(super) runs: Vec<&'a SweepRun>,
    _lock: super::lock::ShardLock,
    parent: Option<u32>,
    claims: Option<PathBuf>,
    pub(super) started: Instant,
}

/// How a shard of `--jobs` takes its runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Taking {
    /// its own runs only (`--shard i/n`: every i-th run)
    Own,
    /// its own first, then any other shard's run that no shard has
    /// claimed yet, so that no shard idles while runs are left (a shard
    /// whose runs fail at once, or are short, takes over the others')
    OwnThenUnclaimed,
}

pub(super) fn begin_sweep<'a>(
    sweep: &'a Sweep,
    out: &Path,
    shard: Option<Shard>,
    taking: Taking,
) -> Result<SweepStart<'a>, ScoopError> {
    if let Some(s) = shard {
        s.check()?;
    }
    let mut runs = sweep.shard_runs(shard);
    std::fs::create_dir_all(out.join("runs")).map_err(io(&out.join("runs")))?;
    let lock = super::lock::ShardLock::acquire(out, shard)?;
    // A shard started by `scoop sweep --jobs` stops when that process has
    // gone (killed, say), rather than running on beside its replacement.
    let parent: Option<u32> = std::env::var(JOBS_PARENT_ENV)
        .ok()
        .and_then(|p| p.parse().ok());
    // Only the shards of one `--jobs` share a claims folder: `--shard i/n`
    // given by hand (shards on other machines, merged later) keeps to its own.
    let claims = (parent.is_some() && shard.is_some() && taking == Taking::OwnThenUnclaimed)
        .then(|| claims_dir(out));
    if let Some(dir) = &claims {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let own: Vec<usize> = runs.iter().map(|r| r.index).collect();
        runs.extend(sweep.runs.iter().filter(|r| !own.contains(&r.index)));
    }
    log::info!(
        "sweep '{}' ({}): {} of {} runs{}{} into {}",
        sweep.name,
        sweep.origin,
        sweep.shard_runs(shard).len(),
        sweep.runs.len(),
        shard.map_or(String::new(), |s| format!(" (shard {s})")),
        if claims.is_some() {
            ", then any other shard's not yet claimed"
        } else {
            ""
        },
        out.display()
    );
    Ok(SweepStart {
        runs,
        _lock: lock,
        parent,
        claims,
        started: Instant::now(),
    })
}

impl SweepStart<'_> {
    /// Whether this shard takes `run`: always without claims; with them,
    /// when its claim file is new (`create_new`: of two shards at once,
    /// one gets it). A claim stays for the rest of the `--jobs` run, so a
    /// run another shard ran, or failed, is not taken again.
    pub(super) fn take(&self, run: &SweepRun) -> Result<bool, ScoopError> {
        let Some(dir) = &self.claims else {
            return Ok(true);
        };
        let path = dir.join(&run.name);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut file) => {
                use std::io::Write as _;
                writeln!(file, "{}", std::process::id()).map_err(io(&path))?;
                Ok(true)
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
            Err(e) => Err(io(&path)(e)),
        }
    }

    /// `Err` once the `scoop sweep --jobs` process that started this shard
    /// has ended (`what`: what stops, for the message).
    pub(super) fn check_parent(&self, what: &str) -> Result<(), ScoopError> {
        #[cfg(unix)]
        if let Some(p) = self.parent
            && std::os::unix::process::parent_id() != p
        {
            return Err(ScoopError::Stopped(format!(
                "the `scoop sweep --jobs` process that started this shard ({p}) has ended, so this \
                 shard stops {what}; finished runs are kept: run the sweep again to finish it"
            )));
        }
        let _ = what;
        Ok(())
    }
}

/// What the sweep does with `run` (the `position`-th of `of`): a run done
/// before is skipped (`Some` outcome); else its folder is made ready
/// (`None`: run it).
pub(super) fn start_run(
    out: &Path,
    run: &SweepRun,
    (position, of): (usize, usize),
    on_run_start: &mut impl FnMut(&RunStart),
) -> Result<Option<RunOutcome>, ScoopError> {
    let dir = run_dir(out, &run.name);
    let (action, done) = plan(run, &dir);
    on_run_start(&RunStart {
        position,
        of,
        run,
        action,
    });
    if let (RunAction::Skip, Some(summary)) = (action, done) {
        log::info!("run {} ({position}/{of}): done before, skipped", run.name);
        return Ok(Some(RunOutcome::Skipped(Box::new(summary))));
    }
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    crate::output::ownership::remove_ours(&dir.join("error.json"))?;
    log::info!("run {} ({position}/{of}) into {}", run.name, dir.display());
    Ok(None)
}

/// The outcome of a run that ran: its summary, or its failure written to
/// `error.json` in its folder.
pub(super) fn record_run(
    out: &Path,
    run: &SweepRun,
    result: Result<ScoopSummary, ScoopError>,
    wall_s: f64,
) -> Result<RunOutcome, ScoopError> {
    match result {
        Ok(summary) => Ok(RunOutcome::Done(Box::new(summary))),
        Err(e) => {
            let message = e.to_string();
            log::error!("run {} failed: {message}", run.name);
            let record = RunError {
                run: run.name.clone(),
                scene_file: run.loaded.origin.clone(),
                scene_hash: run.hash().to_string(),
                error: message.clone(),
                wall_s,
            };
            crate::output::write_record_atomic(
                &run_dir(out, &run.name).join("error.json"),
                &record,
            )?;
            Ok(RunOutcome::Failed(message))
        }
    }
}

/// The end of a sweep (or shard): an unsharded sweep merged.
pub(super) fn end_sweep(
    sweep: &Sweep,
    out: &Path,
    shard: Option<Shard>,
    outcomes: Vec<(String, RunOutcome)>,
    started: Instant,
) -> Result<SweepResult, ScoopError> {
    let merged = match shard {
        None => Some(merge(sweep, out, &[])?.document),
        Some(_) => None,
    };
    let result = SweepResult {
        shard,
        outcomes,
        merged,
    };
    log::info!(
        "sweep '{}': {} ran, {} skipped, {} failed in {:.0} s",
        sweep.name,
        result.ran(),
        result.skipped(),
        result.failed(),
        started.elapsed().as_secs_f64()
    );
    Ok(result)
}

/// Runs the runs of `shard` (all for `None`) of `sweep` into
/// `out/runs/<name>/`, in sweep order, one after another on `ctx`.
///
/// A run whose `summary.json` has its scene hash is skipped; one with
/// another hash is run again. A run that fails leaves `error.json` (its
/// message) and the sweep goes on. An unsharded sweep ends with [`merge`]
/// (`out/sweep.json`, `out/sweep.csv`). The result is `Ok` even when runs
/// failed: see [`SweepResult::error`] / [`SweepResult::into_result`].
/// `Err` means the sweep itself could not go on (bad shard, folder not
/// writable).
pub fn run_sweep(
    ctx: &GpuContext,
    sweep: &Sweep,
    out: &Path,
    shard: Option<Shard>,
    mut on_run_start: impl FnMut(&RunStart),
    on_run_progress: impl FnMut(&RunProgress),
) -> Result<SweepResult, ScoopError> {
    // the pile's and the scoop's callbacks both report through it
    let on_run_progress = std::cell::RefCell::new(on_run_progress);
    let start = begin_sweep(sweep, out, shard, Taking::OwnThenUnclaimed)?;
    let of = start.runs.len();
    let mut outcomes = Vec::with_capacity(of);
    for (k, run) in start.runs.iter().enumerate() {
        start.check_parent(&format!("before run {} ({} of {of})", run.name, k + 1))?;
        if !start.take(run)? {
            log::debug!("run {}: taken by another shard", run.name);
            continue;
        }
        if let Some(skipped) = start_run(out, run, (k + 1, of), &mut on_run_start)? {
            outcomes.push((run.name.clone(), skipped));
            continue;
        }
        let t0 = Instant::now();
        let result = run_scoop(
            ctx,
            &run.loaded,
            &run_dir(out, &run.name),
            |t, ke| {
                (on_run_progress.borrow_mut())(&RunProgress::Pile {
                    t_s: t,
                    mean_kinetic_energy_j: ke,
                })
            },
            |p| (on_run_progress.borrow_mut())(&RunProgress::Scoop(p)),
        );
        let outcome = record_run(out, run, result, t0.elapsed().as_secs_f64())?;
        outcomes.push((run.name.clone(), outcome));
    }
    end_sweep(sweep, out, shard, outcomes, start.started)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first run of the shipped depth sweep (parsing loads its scenes,
    /// no GPU).
    fn a_run() -> SweepRun {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sweeps/depths.json");
        crate::sweep::load_sweep(&path)
            .unwrap()
            .runs
            .into_iter()
            .next()
            .unwrap()
    }

    #[test]
    fn a_damaged_summary_is_run_again_as_not_finished() {
        let run = a_run();
        let dir = std::env::temp_dir().join(format!("scoop_plan_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let summary = dir.join("summary.json");
        assert_eq!(plan(&run, &dir).0, RunAction::Run, "no summary");
        for damaged in [
            "",
            "{\"scene_hash\": \"ab",
            "[1, 2]",
            "{\"status\": \"completed\"}",
        ] {
            std::fs::write(&summary, damaged).unwrap();
            assert_eq!(plan(&run, &dir), (RunAction::Run, None), "{damaged:?}");
        }
        std::fs::write(&summary, r#"{"scene_hash": "another"}"#).unwrap();
        assert_eq!(plan(&run, &dir).0, RunAction::Rerun);
        // a file of this scene but not the summary this version writes: run again
        std::fs::write(&summary, format!(r#"{{"scene_hash": "{}"}}"#, run.hash())).unwrap();
        assert_eq!(plan(&run, &dir), (RunAction::Rerun, None));
        let mut done = crate::scooping::summary::tests::example("optimised");
        done.scene_hash = run.hash().to_string();
        std::fs::write(&summary, serde_json::to_string(&done).unwrap()).unwrap();
        assert_eq!(plan(&run, &dir), (RunAction::Skip, Some(done)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
