//! Sweeps: running their scoops (in this process or in shards), merging them.

use super::*;

pub(crate) fn parse_shard(s: &str) -> Result<scoop::sweep::Shard, String> {
    scoop::sweep::Shard::parse(s).map_err(|e| e.to_string())
}

/// A step bar for one run under the sweep's bar (terminal only).
pub(crate) fn sweep_step_bar(multi: &indicatif::MultiProgress, total: u64) -> Reporter {
    let bar = multi.add(indicatif::ProgressBar::new(total));
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:24}] {pos}/{len} steps, eta {eta}, {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    Reporter::Bar(bar)
}

/// The one-line account of a merged record.
pub(crate) fn sweep_record_line(r: &scoop::sweep::SweepRecord) -> String {
    use scoop::sweep::RunStatus;
    let num = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let value = match &r.varied_path {
        Some(path) if !r.value.is_null() => format!(" ({path} = {})", r.value),
        _ => String::new(),
    };
    match r.status {
        RunStatus::Done => format!(
            "{}{value}: {}, V_w = {:.3e} m3, zeta = {:.1} %, t_w = {:.2} s, f_max = {:.2} N, zeta_bar = {:.2} %/s, energy = {:.3} J, {:.0} s",
            r.name,
            r.method.as_deref().unwrap_or("?"),
            num(r.v_w_m3),
            100.0 * num(r.full_bucket_rate),
            num(r.t_w_s),
            num(r.f_max_n),
            100.0 * num(r.full_bucket_rate_per_s),
            num(r.energy_j),
            num(r.wall_s)
        ),
        RunStatus::Failed => format!(
            "{}{value}: FAILED: {}",
            r.name,
            r.error.as_deref().unwrap_or("?")
        ),
        RunStatus::Missing => format!("{}{value}: missing (not run yet)", r.name),
    }
}

/// A named run's replicas: `mean +- standard error` of the key numbers.
pub(crate) fn sweep_group_line(g: &scoop::sweep::GroupRecord) -> String {
    let pm = |m: scoop::sweep::GroupMean, scale: f64, digits: usize| match (m.mean, m.error) {
        (Some(m), Some(e)) => format!("{:.digits$} +- {:.digits$}", scale * m, scale * e),
        (Some(m), None) => format!("{:.digits$}", scale * m),
        _ => "n/a".into(),
    };
    let [v_w, zeta, t_w, f_max, zeta_bar, energy, ..] = g.measures().map(|(_, m)| m);
    format!(
        "{} ({} of {} replicas done): V_w = {} cm3, zeta = {} %, t_w = {} s, f_max = {} N, zeta_bar = {} %/s, energy = {} J",
        g.name,
        g.done,
        g.replicas,
        pm(v_w, 1e6, 1),
        pm(zeta, 100.0, 1),
        pm(t_w, 1.0, 2),
        pm(f_max, 1.0, 1),
        pm(zeta_bar, 100.0, 2),
        pm(energy, 1.0, 3),
    )
}

pub(crate) fn sweep_command(
    path: &Path,
    out: &Path,
    shard: Option<scoop::sweep::Shard>,
    adapter: Option<AdapterChoice>,
    no_animation: bool,
    batch: Option<Option<usize>>,
) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    run_sweep_command(sweep, path, out, shard, adapter, no_animation, batch)
}

/// A loaded sweep (of a file, or `scoop run --replicas`'s group of `path`)
/// run into `out`: its runs, each run's line, the merged table.
pub(crate) fn run_sweep_command(
    mut sweep: scoop::sweep::Sweep,
    path: &Path,
    out: &Path,
    shard: Option<scoop::sweep::Shard>,
    adapter: Option<AdapterChoice>,
    no_animation: bool,
    batch: Option<Option<usize>>,
) -> Result<()> {
    if no_animation {
        // the scene hashes stay: a run's results do not depend on its film
        for run in &mut sweep.runs {
            run.loaded.scoop.animation = None;
        }
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let n_runs = sweep.shard_runs(shard).len();
    log::info!(
        "sweep '{}' on {}: {n_runs} runs{}, into {}",
        sweep.name,
        ctx.describe(),
        shard.map_or(String::new(), |s| format!(
            " (shard {s} of {} runs)",
            sweep.runs.len()
        )),
        out.display()
    );
    if batch.is_some() && ctx.info.device_type == wgpu::DeviceType::Cpu {
        log::info!(
            "scoops side by side on a CPU adapter: here `--jobs N` without --batch is faster \
             (docs/performance.md, \"A sweep side by side\"); the results are the same"
        );
    }
    let bars = SweepBars::new(n_runs);
    let result = match batch {
        None => scoop::sweep::run_sweep(
            &ctx,
            &sweep,
            out,
            shard,
            |start| bars.start(start),
            |p| bars.progress(p),
        ),
        Some(worlds) => scoop::sweep::run_sweep_batched(
            &ctx,
            &sweep,
            out,
            shard,
            worlds,
            |start| bars.start(start),
            // the scoops side by side end in their own order: one step
            // bar would jump between them, so only the piles' progress
            // and each scoop's end (logged) are shown
            |p| {
                if matches!(p, scoop::sweep::RunProgress::Pile { .. }) {
                    bars.progress(p)
                }
            },
        ),
    };
    bars.finish();
    let result = result?;
    print_outcomes(&sweep, &result, out, path);
    println!(
        "{} ran, {} skipped (done before), {} failed",
        result.ran(),
        result.skipped(),
        result.failed()
    );
    if let Some(e) = result.error() {
        return Err(e.into());
    }
    Ok(())
}

/// `scoop sweep --jobs N`: the piles first (in this process, all threads),
/// then N `scoop sweep --shard k/N` children side by side, then the merge.
/// On a CPU adapter one lavapipe thread per process does more work in all
/// than one process with every thread (docs/performance.md).
pub(crate) fn sweep_jobs_command(
    path: &Path,
    out: &Path,
    jobs: usize,
    adapter: Option<AdapterChoice>,
    no_animation: bool,
    batch: Option<Option<usize>>,
) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    if jobs > sweep.runs.len() {
        log::info!(
            "--jobs {jobs} for {} runs: {} shards",
            sweep.runs.len(),
            sweep.runs.len()
        );
    }
    let jobs = jobs.min(sweep.runs.len()).max(1);
    // Shards of an earlier `--jobs` still running (its parent killed): found
    // before their logs are reopened and their runs started a second time.
    for k in 1..=jobs {
        if let Some((pid, lock)) =
            scoop::sweep::lock::holder(out, Some(scoop::sweep::Shard::new(k, jobs)?))
        {
            anyhow::bail!(
                "runs of this sweep are already running into '{}' (process {pid}, lock {}): wait for \
                 it to end or stop it (kill {pid}), then run this again; finished runs are kept",
                out.display(),
                lock.display()
            );
        }
    }
    {
        let ctx = GpuContext::new(choose_adapter(adapter)?)?;
        let formed = scoop::sweep::ensure_piles(&ctx, &sweep, |t, ke| {
            log::info!("pile: t = {t:.3} s, mean kinetic energy {ke:.3e} J")
        })?;
        log::info!("sweep '{}': {formed} piles formed first", sweep.name);
    }
    let logs = out.join("jobs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating '{}'", logs.display()))?;
    // the shards claim runs afresh: a run claimed by an earlier --jobs that
    // did not finish it is free again
    let claims = scoop::sweep::claims_dir(out);
    match std::fs::remove_dir_all(&claims) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(e).with_context(|| format!("emptying '{}'", claims.display()));
        }
    }
    let exe = own_executable()?;
    let mut children = Vec::with_capacity(jobs);
    for k in 1..=jobs {
        let log_path = logs.join(format!("shard_{k}_of_{jobs}.log"));
        let log_file = std::fs::File::create(&log_path)
            .with_context(|| format!("creating '{}'", log_path.display()))?;
        let mut c = std::process::Command::new(&exe);
        c.arg("sweep")
            .arg(path)
            .arg("--out")
            .arg(out)
            .arg("--shard")
            .arg(format!("{k}/{jobs}"))
            .env(
                scoop::sweep::JOBS_PARENT_ENV,
                std::process::id().to_string(),
            )
            .stdout(log_file.try_clone()?)
            .stderr(log_file);
        if let Some(a) = adapter {
            c.arg("--adapter").arg(a.to_string());
        }
        if no_animation {
            c.arg("--no-animation");
        }
        match batch {
            Some(Some(k)) => {
                c.arg("--batch").arg(k.to_string());
            }
            Some(None) => {
                c.arg("--batch");
            }
            None => {}
        }
        // 0: lavapipe runs each dispatch on its own queue thread, with no
        // hand-off to a worker (about 8 us a dispatch against 13 with one
        // worker: 4% of a scoop of the default pile).
        if std::env::var_os("LP_NUM_THREADS").is_none() {
            c.env("LP_NUM_THREADS", "0");
        }
        let child = c
            .spawn()
            .with_context(|| format!("starting shard {k}/{jobs} ({})", exe.display()))?;
        log::info!(
            "shard {k}/{jobs}: process {}, log {}",
            child.id(),
            log_path.display()
        );
        children.push((k, log_path, child));
    }
    let mut failed = Vec::new();
    for (k, log_path, mut child) in children {
        let status = child.wait()?;
        if !status.success() {
            log::error!(
                "shard {k}/{jobs} ended with {status}: see {}",
                log_path.display()
            );
            failed.push(k);
        }
    }
    // Whatever finished is merged (a failed run leaves its error.json).
    merge_command(path, out, &[])?;
    if !failed.is_empty() {
        anyhow::bail!(
            "shards {failed:?} of {jobs} ended with an error (a failed run, or the shard itself): \
             see their logs in '{}'; \
             run the same command again to finish the sweep (finished runs are kept)",
            logs.display()
        );
    }
    Ok(())
}

pub(crate) fn merge_command(path: &Path, out: &Path, from: &[PathBuf]) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    let report = scoop::sweep::merge(&sweep, out, from)?;
    for r in &report.document.records {
        println!("{}", sweep_record_line(r));
    }
    if sweep.replicas > 1 {
        println!("mean +- standard error of the mean over each run's replicas:");
        for g in &report.document.groups {
            println!("{}", sweep_group_line(g));
        }
    }
    println!(
        "{} runs: {} done, {} failed, {} missing ({} copied in); wrote {} and {}",
        report.document.records.len(),
        report.done,
        report.failed,
        report.missing,
        report.copied,
        out.join("sweep.json").display(),
        out.join("sweep.csv").display()
    );
    Ok(())
}

/// The progress bars of a sweep on a terminal (a log line a run without
/// one): the runs done, and the step bar of the pile or the scoop under way.
struct SweepBars {
    multi: Option<indicatif::MultiProgress>,
    runs_bar: Option<indicatif::ProgressBar>,
    /// (the run's step reporter, the pile's) for the run in progress
    steps: std::cell::RefCell<(Option<Reporter>, Option<Reporter>)>,
    /// the pile's time step and its steps, for the run in progress
    pile_clock: std::cell::Cell<Option<(f64, f64)>>,
}

fn close(slot: &mut Option<Reporter>) {
    if let Some(b) = slot.take() {
        b.finish();
    }
}

impl SweepBars {
    fn new(n_runs: usize) -> Self {
        let multi = std::io::stderr()
            .is_terminal()
            .then(indicatif::MultiProgress::new);
        let runs_bar = multi.as_ref().map(|m| {
            let bar = m.add(indicatif::ProgressBar::new(n_runs as u64));
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:24}] {pos}/{len} runs, {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        Self {
            multi,
            runs_bar,
            steps: std::cell::RefCell::new((None, None)),
            pile_clock: std::cell::Cell::new(None),
        }
    }

    fn start(&self, start: &scoop::sweep::RunStart) {
        use scoop::sweep::RunAction;
        let mut b = self.steps.borrow_mut();
        close(&mut b.0);
        close(&mut b.1);
        let pile = &start.run.loaded.pile.scene;
        let dt = pile.time_step_s().unwrap_or(1.0);
        let total = pile.time.duration_s + pile.pile.cut.as_ref().map_or(0.0, |c| c.relax_max_s);
        self.pile_clock
            .set(Some((dt, scoop::engine::Clock::new(dt).steps_in(total))));
        let what = match start.action {
            RunAction::Skip => "done before, skipped",
            RunAction::Run => "running",
            RunAction::Rerun => "scene changed, running again",
        };
        match &self.runs_bar {
            Some(bar) => {
                bar.set_position(start.position as u64 - 1);
                bar.set_message(format!("{}: {what}", start.run.name));
            }
            None => log::info!(
                "run {}/{}: {} ({what})",
                start.position,
                start.of,
                start.run.name
            ),
        }
    }

    fn progress(&self, p: &scoop::sweep::RunProgress) {
        use scoop::sweep::RunProgress;
        let mut b = self.steps.borrow_mut();
        let new = |total: u64| match &self.multi {
            Some(m) => sweep_step_bar(m, total),
            None => Reporter::new(total),
        };
        match p {
            RunProgress::Pile {
                t_s,
                mean_kinetic_energy_j,
            } => {
                let (dt, total) = self.pile_clock.get().unwrap_or((1.0, 1.0));
                b.1.get_or_insert_with(|| new(total.ceil() as u64)).update(
                    scoop::engine::Clock::new(dt).step_nearest(*t_s),
                    *t_s,
                    *mean_kinetic_energy_j,
                );
            }
            RunProgress::Scoop(s) => {
                close(&mut b.1);
                b.0.get_or_insert_with(|| new(s.total_steps)).update_phase(
                    s.done_steps,
                    s.t_s,
                    s.phase,
                );
            }
        }
    }

    fn finish(&self) {
        let mut b = self.steps.borrow_mut();
        close(&mut b.0);
        close(&mut b.1);
        if let Some(bar) = &self.runs_bar {
            bar.finish_and_clear();
        }
    }
}

/// Each run's line: from the merged records when the whole sweep ran, else
/// the shard's own outcomes and how to merge them.
fn print_outcomes(
    sweep: &scoop::sweep::Sweep,
    result: &scoop::sweep::SweepResult,
    out: &Path,
    path: &Path,
) {
    use scoop::sweep::RunOutcome;
    match &result.merged {
        Some(doc) => {
            for r in &doc.records {
                let skipped = result
                    .outcomes
                    .iter()
                    .any(|(name, o)| &r.name == name && matches!(o, RunOutcome::Skipped(_)));
                let mark = if skipped { " [done before]" } else { "" };
                println!("{}{mark}", sweep_record_line(r));
            }
            if sweep.replicas > 1 {
                println!("mean +- standard error of the mean over each run's replicas:");
                for g in &doc.groups {
                    println!("{}", sweep_group_line(g));
                }
            }
            println!(
                "wrote {} and {}",
                out.join("sweep.json").display(),
                out.join("sweep.csv").display()
            );
        }
        None => {
            for (name, outcome) in &result.outcomes {
                match outcome {
                    RunOutcome::Done(s) | RunOutcome::Skipped(s) => {
                        let run = sweep.runs.iter().find(|r| &r.name == name);
                        let record = match run {
                            Some(run) => scoop::sweep::SweepRecord::of(
                                run,
                                scoop::sweep::RunStatus::Done,
                                Some(s),
                                None,
                            ),
                            None => continue,
                        };
                        let skipped = if matches!(outcome, RunOutcome::Skipped(_)) {
                            " [done before]"
                        } else {
                            ""
                        };
                        println!("{}{skipped}", sweep_record_line(&record));
                    }
                    RunOutcome::Failed(m) => println!("{name}: FAILED: {m}"),
                }
            }
            println!(
                "shard {} done: merge the shards with `scoop merge {} --out DIR --from OTHER_DIR ...`",
                result.shard.map_or("?".into(), |s| s.to_string()),
                path.display()
            );
        }
    }
}

/// The running binary, for the shards: on Linux `/proc/self/exe`, which
/// names it even after its file was replaced or removed (a rebuild while
/// the sweep formed its piles), so that every shard runs the parent's own
/// build; elsewhere the path it was started from.
fn own_executable() -> Result<PathBuf> {
    let running = Path::new("/proc/self/exe");
    if running.exists() {
        return Ok(running.to_path_buf());
    }
    std::env::current_exe().context("finding the scoop executable")
}

/// `scoop check SWEEP`: every run of the sweep loaded and checked as `scoop
/// run` would check it before its first step (its path on its pile where
/// the pile's checkpoint is there), one line a run; an error naming the
/// runs that would be refused, so that a long sweep is not started to find
/// them one by one.
pub(crate) fn check_sweep(path: &Path) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    println!(
        "sweep {} ({}): {} runs",
        sweep.name,
        path.display(),
        sweep.runs.len()
    );
    let mut refused = Vec::new();
    let mut to_form = std::collections::BTreeSet::new();
    for run in &sweep.runs {
        let loaded = &run.loaded;
        match scoop::scooping::check_scoop_path(loaded) {
            Ok(Some(p)) => println!(
                "{}: {} on {} ({} particles), {:.3} s, bucket top speed {:.3} m/s, plough {:.2} cm2",
                run.name,
                p.method,
                loaded.pile.origin,
                p.pile_particles,
                p.duration_s,
                p.bucket_top_speed_m_s,
                p.plough.area_m2 * 1e4
            ),
            Ok(None) => {
                println!(
                    "{}: {} on {}, whose checkpoint {} is formed first (the path is checked on it then)",
                    run.name,
                    loaded.scoop.trajectory.method(),
                    loaded.pile.origin,
                    loaded.checkpoint.display()
                );
                to_form.insert(loaded.checkpoint.clone());
            }
            Err(e) => {
                println!("{}: refused: {e}", run.name);
                refused.push(run.name.as_str());
            }
        }
    }
    if !to_form.is_empty() {
        println!(
            "{} piles to be formed first by `scoop sweep`",
            to_form.len()
        );
    }
    if !refused.is_empty() {
        anyhow::bail!(
            "{} of {} runs would be refused before their first step: {} (each line above says why)",
            refused.len(),
            sweep.runs.len(),
            refused.join(", ")
        );
    }
    println!("ok");
    Ok(())
}
