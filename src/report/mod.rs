//! `scoop report`: the paper's results regenerated from Scoop's own runs.
//! Table 3 (the four methods), Fig. 21 (resistance against time for each
//! insertion depth), Fig. 22 (simulated and theoretical energy against the
//! insertion depth), Fig. 23 (material held against the insertion depth),
//! the methods' cross-sections, and which of the paper's conclusions the
//! runs reproduce. Inputs are run folders (`<dir>/runs/<name>/summary.json`
//! and `timeseries.csv`, as `scoop run` and `scoop sweep` write them).

pub mod sensitivity;

use sensitivity::Verdict;

use crate::error::ScoopError;
use crate::output::plot::{PALETTE, Plot, Series};
use crate::scooping::summary::{Measure, ScoopSummary, measure};
use crate::theory::TheoryParams;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The four methods of the paper's Table 3, in its order.
pub const METHODS: [&str; 4] = ["one_step", "step_by_step", "excavation", "coordinated"];

/// One finished run: its folder and summary.
#[derive(Debug, Clone)]
pub struct RunRecord {
    pub name: String,
    pub dir: PathBuf,
    pub summary: ScoopSummary,
}

impl RunRecord {
    fn method(&self) -> &str {
        &self.summary.method
    }
    /// The optimised trajectory's insertion depth l (m), if this is one.
    pub fn insertion_depth_m(&self) -> Option<f64> {
        self.summary.insertion_depth_m()
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
    move |source| ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The finished runs under `dir/runs/` (a folder counts when its
/// `summary.json` exists), sorted by name.
pub fn read_runs(dir: &Path) -> Result<Vec<RunRecord>, ScoopError> {
    let runs = dir.join("runs");
    let entries = std::fs::read_dir(&runs).map_err(io(&runs))?;
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(io(&runs))?;
        let summary_path = e.path().join("summary.json");
        if !summary_path.exists() {
            continue;
        }
        let summary: ScoopSummary = crate::output::read_record(&summary_path)?;
        out.push(RunRecord {
            name: e.file_name().to_string_lossy().into_owned(),
            dir: e.path(),
            summary,
        });
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// The scoops of one named run: its replicas, the bucket moved across the
/// pile between them (`scoop sweep` with `replicas`), or the run alone.
#[derive(Debug, Clone)]
pub struct RunGroup {
    pub name: String,
    /// The replicas; first the one at the scene's own plane (named as the
    /// group), whose time series and snapshots stand for the group.
    pub runs: Vec<RunRecord>,
}

impl RunGroup {
    fn first(&self) -> &RunRecord {
        &self.runs[0]
    }
    fn method(&self) -> &str {
        self.first().method()
    }
    /// The optimised trajectory's insertion depth l (m), if this is one.
    pub fn insertion_depth_m(&self) -> Option<f64> {
        self.first().insertion_depth_m()
    }
    /// How many scoops the group holds.
    pub fn replicas(&self) -> usize {
        self.runs.len()
    }
    /// The mean of a summary number over the replicas and the standard
    /// error of that mean (None for one replica); NaN where no replica has it.
    pub fn stat(&self, m: Measure) -> (f64, Option<f64>) {
        self.stat_of(|r| (m.of)(&r.summary))
    }
    /// [`RunGroup::stat`] of a number derived from each replica's summary.
    pub fn stat_of(&self, value: impl Fn(&RunRecord) -> f64) -> (f64, Option<f64>) {
        let values: Vec<f64> = self
            .runs
            .iter()
            .map(value)
            .filter(|v| v.is_finite())
            .collect();
        if values.is_empty() {
            return (f64::NAN, None);
        }
        crate::optimise::mean_and_error(&values)
    }
    fn mean(&self, m: Measure) -> f64 {
        self.stat(m).0
    }
}

/// What the report reads of `sweep.json`: which run replicates which.
#[derive(serde::Deserialize)]
struct ReplicaNames {
    records: Vec<ReplicaName>,
}

#[derive(serde::Deserialize)]
struct ReplicaName {
    name: String,
    replica_of: Option<String>,
}

fn read_replica_names(path: &Path) -> Result<ReplicaNames, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The finished runs under `dir/runs/` ([`read_runs`]) in groups of
/// replicas: `dir/sweep.json` (written by `scoop sweep` and `scoop merge`)
/// says which run replicates which (`replica_of`); a run it does not name,
/// or every run when there is no sweep.json, is a group of one. Groups are
/// sorted by name.
pub fn read_groups(dir: &Path) -> Result<Vec<RunGroup>, ScoopError> {
    let runs = read_runs(dir)?;
    let sweep_path = dir.join("sweep.json");
    let mut replica_of = std::collections::HashMap::new();
    if sweep_path.exists() {
        match read_replica_names(&sweep_path) {
            Ok(doc) => {
                for r in doc.records {
                    if let Some(of) = r.replica_of {
                        replica_of.insert(r.name, of);
                    }
                }
            }
            Err(e) => log::warn!(
                "cannot read {e}: each run under {} counts as a group of one",
                dir.display()
            ),
        }
    }
    let mut groups: Vec<RunGroup> = Vec::new();
    for run in runs {
        let of = replica_of
            .get(&run.name)
            .cloned()
            .unwrap_or(run.name.clone());
        match groups.iter_mut().find(|g| g.name == of) {
            Some(g) => g.runs.push(run),
            None => groups.push(RunGroup {
                name: of,
                runs: vec![run],
            }),
        }
    }
    for g in &mut groups {
        // the scene's own plane first, then by name
        g.runs.sort_by_key(|r| (r.name != g.name, r.name.clone()));
    }
    groups.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(groups)
}

/// The groups of one label of a sweep that names its runs
/// `<run>_<label>` (`vary[].labels`, e.g. `one_step_cdt` in
/// scenes/sweeps/rolling_methods.json): those whose name ends with
/// `_<label>`, named without it, so that a report reads them as a sweep of
/// their own. An error names the label when no group has it.
pub fn with_label(
    groups: Vec<RunGroup>,
    label: &str,
    dir: &Path,
) -> Result<Vec<RunGroup>, ScoopError> {
    let suffix = format!("_{label}");
    let kept: Vec<RunGroup> = groups
        .into_iter()
        .filter_map(|mut g| {
            let stem = g.name.strip_suffix(&suffix)?.to_string();
            g.name = stem;
            Some(g)
        })
        .collect();
    if kept.is_empty() {
        return Err(ScoopError::Invalid(format!(
            "--label {label}: no finished run under '{}' is named <run>{suffix}; give a label of the \
             sweep's `labels`",
            dir.join("runs").display()
        )));
    }
    Ok(kept)
}

/// The energy a scoop took per kg it held (`scoop optimise`'s objective;
/// infinite for an empty bucket, which the statistics leave out).
fn energy_per_kg(run: &RunRecord) -> f64 {
    crate::optimise::Objective::EnergyPerMass.value(&run.summary)
}

/// A column of a run's `timeseries.csv` against `t_s`.
fn series(run: &RunRecord, column: &str) -> Result<Vec<(f64, f64)>, ScoopError> {
    crate::output::CsvTable::read_series(&run.dir.join("timeseries.csv"), "t_s", column)
}

fn save_plot(plot: &Plot, path: &Path) -> Result<(), ScoopError> {
    let png = plot
        .render_png()
        .map_err(|e| ScoopError::Invalid(format!("{}: {e}", path.display())))?;
    crate::output::write_atomic(path, &png)
}

/// For a minimum at an end of the depths: how far the energy falls (or
/// rises) from the first depth to the last, and whether that stands out
/// from the scatter (empty without replicas).
fn monotone_evidence(first: &RunGroup, last: &RunGroup) -> String {
    let (a, b) = (first.stat(measure::ENERGY), last.stat(measure::ENERGY));
    let Some(error) = crate::optimise::difference_error(a.1, b.1) else {
        return String::new();
    };
    let change = b.0 - a.0;
    format!(
        "; from the first depth to the last it {} by {} J, {}",
        if change < 0.0 { "falls" } else { "rises" },
        fmt_pm((change.abs(), Some(error)), 1.0, 3),
        if change.abs() > crate::optimise::RESOLVED_SIGMAS * error {
            "beyond twice the error"
        } else {
            "within twice the error"
        }
    )
}

/// A conclusion of the paper, whether the runs reproduce it, and whether
/// the replicas' scatter resolves the comparison it rests on (null without
/// replicas).
fn conclusion(
    claim: &str,
    reproduced: Option<bool>,
    evidence: String,
    resolved: Option<bool>,
) -> Verdict {
    Verdict {
        claim: claim.to_string(),
        reproduced,
        resolved,
        evidence,
    }
}

fn fmt(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".into()
    }
}

/// `mean ± error` (the mean alone without an error), both times `scale`.
fn fmt_pm((mean, error): (f64, Option<f64>), scale: f64, digits: usize) -> String {
    match error {
        Some(e) if mean.is_finite() => {
            format!("{} ± {}", fmt(scale * mean, digits), fmt(scale * e, digits))
        }
        _ => fmt(scale * mean, digits),
    }
}

/// [`fmt_pm`] in scientific notation, the error in the mean's exponent.
fn fmt_pm_sci((mean, error): (f64, Option<f64>)) -> String {
    match error {
        Some(e) if mean.is_finite() && mean != 0.0 => {
            let exp = mean.abs().log10().floor() as i32;
            let k = 10f64.powi(exp);
            format!("({:.3} ± {:.3})e{exp}", mean / k, e / k)
        }
        _ => format!("{mean:.3e}"),
    }
}

/// Whether `a` is above `b` by more than twice the standard error of the
/// difference (None without errors on both).
fn beats(a: (f64, Option<f64>), b: (f64, Option<f64>)) -> Option<bool> {
    let e = crate::optimise::difference_error(a.1, b.1)?;
    Some(a.0 - b.0 > crate::optimise::RESOLVED_SIGMAS * e)
}

/// The group with the largest (`largest`) or smallest mean of `key`, the
/// runner-up, and whether the leader stands out from it beyond twice the
/// standard error of their difference: (leader's method, evidence,
/// resolved).
fn leader(
    groups: &[&RunGroup],
    key: Measure,
    largest: bool,
    scale: f64,
    digits: usize,
) -> (String, String, Option<bool>) {
    let (best, evidence, resolved) = leader_by(
        groups,
        &|g| g.stat(key),
        &|g| g.method().to_string(),
        largest,
        scale,
        digits,
    );
    (
        best.map(|g| g.method().to_string()).unwrap_or_default(),
        evidence,
        resolved,
    )
}

/// [`leader`] of any statistic of the groups, each named by `label`.
fn leader_by<'a>(
    groups: &[&'a RunGroup],
    stat: &dyn Fn(&RunGroup) -> (f64, Option<f64>),
    label: &dyn Fn(&RunGroup) -> String,
    largest: bool,
    scale: f64,
    digits: usize,
) -> (Option<&'a RunGroup>, String, Option<bool>) {
    let sign = if largest { 1.0 } else { -1.0 };
    let mut ranked: Vec<(&'a RunGroup, (f64, Option<f64>))> =
        groups.iter().map(|g| (*g, stat(g))).collect();
    // NaN last either way
    let key = |m: f64| {
        if m.is_finite() {
            -sign * m
        } else {
            f64::INFINITY
        }
    };
    ranked.sort_by(|a, b| key(a.1.0).total_cmp(&key(b.1.0)));
    let Some(&(first, a)) = ranked.first() else {
        return (None, String::new(), None);
    };
    let mut evidence = format!("{} {}", label(first), fmt_pm(a, scale, digits));
    let mut resolved = None;
    if let Some(&(second, b)) = ranked.get(1) {
        let flip = |(m, e): (f64, Option<f64>)| (sign * m, e);
        resolved = beats(flip(a), flip(b));
        let _ = write!(
            evidence,
            " against {} {}{}",
            label(second),
            fmt_pm(b, scale, digits),
            match resolved {
                Some(true) => ": apart by more than twice the error of the difference",
                Some(false) => ": within twice the error of the difference, not resolved",
                None => "",
            }
        );
    }
    (Some(first), evidence, resolved)
}

/// The report's opening: what it was made from, on which adapters, and what
/// a row of replicas shows. Returns the adapters and whether any run has
/// replicas.
fn preamble<'a>(
    md: &mut String,
    methods: &'a [RunGroup],
    depths: &'a [RunGroup],
) -> (std::collections::BTreeSet<&'a str>, bool) {
    let _ = writeln!(md, "# Scoop's runs beside the paper\n");
    let adapters: std::collections::BTreeSet<&str> = methods
        .iter()
        .chain(depths)
        .flat_map(|g| &g.runs)
        .map(|r| r.summary.adapter.as_str())
        .collect();
    let scoops = |gs: &[RunGroup]| gs.iter().map(RunGroup::replicas).sum::<usize>();
    let _ = writeln!(
        md,
        "Generated by `scoop report` from {} method runs ({} scoops) and {} insertion-depth runs ({} scoops); adapter(s): {}.\n",
        methods.len(),
        scoops(methods),
        depths.len(),
        scoops(depths),
        adapters.iter().copied().collect::<Vec<_>>().join(", ")
    );
    let with_replicas = methods.iter().chain(depths).any(|g| g.replicas() > 1);
    if with_replicas {
        let _ = writeln!(
            md,
            "A run of n > 1 scoops (replicas: the bucket's mid-plane moved across the pile by a fraction of a particle \
             between them, `replicas` in docs/sweeps.md) shows the mean ± the standard error of the mean; a single \
             DEM scoop of coarse spheres is one draw from a scatter of several per cent. Time series and snapshots \
             are those of the replica at the scene's own plane.\n"
        );
    }
    (adapters, with_replicas)
}

/// The groups in the paper's order of methods, then any other runs.
fn in_paper_order(methods: &[RunGroup]) -> Vec<&RunGroup> {
    let order = |g: &RunGroup| {
        METHODS
            .iter()
            .position(|m| *m == g.method())
            .unwrap_or(METHODS.len())
    };
    let mut methods: Vec<&RunGroup> = methods.iter().collect();
    methods.sort_by_key(|g| order(g));
    methods
}

/// The mean and standard error of each of `measures` over a group, keyed
/// as in the files (`key`, `key_error`).
fn stats_json(g: &RunGroup, measures: &[Measure]) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    for &measure in measures {
        let (mean, error) = g.stat(measure);
        m.insert(measure.key.to_string(), json!(mean));
        m.insert(format!("{}_error", measure.key), json!(error));
    }
    m
}

/// The paper's insertion depth of a group in mm (NaN for a run of another method).
fn l_mm(g: &RunGroup) -> f64 {
    1000.0 * g.insertion_depth_m().unwrap_or(f64::NAN)
}

/// Table 3: a row a method, Scoop's means beside the paper's numbers.
fn table3(md: &mut String, methods: &[&RunGroup]) -> Vec<Value> {
    let _ = writeln!(md, "## Table 3: the scooping methods\n");
    let _ = writeln!(
        md,
        "| method | n | V_w (m3) | zeta (%) | t_w (s) | f_max (N) | zeta_bar (%/s) | energy (J) | paper V_w | paper zeta | paper t_w | paper f_max | paper zeta_bar | wall (s) |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    let mut table = Vec::new();
    for &group in methods {
        let m = group.method();
        let paper = crate::scooping::run::paper_table3(m);
        let p = |i: usize, scale: f64, d: usize| {
            paper.map_or("-".to_string(), |p| fmt(p[i] * scale, d))
        };
        let _ = writeln!(
            md,
            "| {m} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            group.replicas(),
            fmt_pm_sci(group.stat(measure::V_W)),
            fmt_pm(group.stat(measure::ZETA), 100.0, 1),
            fmt_pm(group.stat(measure::T_W), 1.0, 2),
            fmt_pm(group.stat(measure::F_MAX), 1.0, 1),
            fmt_pm(group.stat(measure::ZETA_PER_S), 100.0, 2),
            fmt_pm(group.stat(measure::ENERGY), 1.0, 3),
            paper.map_or("-".to_string(), |p| format!("{:.3e}", p[0])),
            paper.map_or("-".to_string(), |p| format!("{:.2}%", 100.0 * p[1])),
            p(2, 1.0, 1),
            p(3, 1.0, 2),
            p(4, 100.0, 2),
            fmt(group.mean(measure::WALL), 0),
        );
        let mut row = serde_json::Map::new();
        row.insert("run".into(), json!(group.name));
        row.insert("method".into(), json!(m));
        row.insert("replicas".into(), json!(group.replicas()));
        row.insert(
            "replica_runs".into(),
            json!(group.runs.iter().map(|r| &r.name).collect::<Vec<_>>()),
        );
        // the numbers a sweep's groups average, and the wall time
        let measures: Vec<Measure> = measure::GROUPED
            .iter()
            .copied()
            .chain([measure::WALL])
            .collect();
        row.extend(stats_json(group, &measures));
        row.insert("adapter".into(), json!(group.first().summary.adapter));
        row.insert("particles".into(), json!(group.first().summary.particles));
        row.insert("paper".into(), json!(paper.map(|p| json!({"V_w_m3": p[0], "full_bucket_rate": p[1], "t_w_s": p[2], "f_max_N": p[3], "full_bucket_rate_per_s": p[4]}))));
        table.push(Value::Object(row));
    }
    table
}

/// The methods' cross-sections, copied beside the report; returns their files.
fn cross_sections(
    md: &mut String,
    methods: &[&RunGroup],
    out: &Path,
) -> Result<Vec<String>, ScoopError> {
    let _ = writeln!(
        md,
        "\n## Cross-sections (the paper's Fig. 8, 11, 12, 13, 20)\n"
    );
    let mut snapshot_files = Vec::new();
    for &group in methods {
        let run = group.first();
        let names = &run.summary.snapshots;
        let mut line = format!("- {}:", run.method());
        for name in names {
            let from = run.dir.join(name);
            let file = Path::new(&name)
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let to_name = format!("snapshots/{}_{file}", run.name);
            if let Ok(bytes) = std::fs::read(&from) {
                crate::output::write_atomic(&out.join(&to_name), &bytes)?;
                let _ = write!(line, " [{}]({to_name})", file.trim_end_matches(".png"));
                snapshot_files.push(to_name);
            }
        }
        let _ = writeln!(md, "{line}");
    }
    Ok(snapshot_files)
}

/// What the insertion-depth runs show: their groups by depth, the rows of
/// their table, the depth of the lowest mean energy (and that mean), the
/// pile's slope, the least energy per kg held and the theory's optimum.
struct DepthResults<'a> {
    sorted: Vec<&'a RunGroup>,
    rows: Vec<Value>,
    sim_min: Option<(f64, (f64, Option<f64>))>,
    sim_beta: Option<f64>,
    least_per_kg: Value,
    theory_opt: Option<f64>,
}

/// Fig. 21, 22 and 23 and the table over insertion depths.
fn depth_section<'a>(
    md: &mut String,
    depths: &'a [RunGroup],
    theory: &TheoryParams,
    out: &Path,
    with_replicas: bool,
) -> Result<DepthResults<'a>, ScoopError> {
    let mut depth_rows = Vec::new();
    let mut depth_sorted: Vec<&RunGroup> = depths
        .iter()
        .filter(|g| g.insertion_depth_m().is_some())
        .collect();
    depth_sorted.sort_by(|a, b| {
        a.insertion_depth_m()
            .partial_cmp(&b.insertion_depth_m())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // the depth of the lowest mean energy, and that mean with its error
    let mut sim_min: Option<(f64, (f64, Option<f64>))> = None;
    let theory_opt = crate::theory::l_opt(theory).ok();
    let mut sim_beta = None;
    let mut least_per_kg = Value::Null;
    if !depth_sorted.is_empty() {
        fig21(&depth_sorted, out)?;

        sim_beta = Some(depth_sorted[0].first().summary.pile.geometry.repose_deg);
        let mut at_sim_beta = *theory;
        if let Some(b) = sim_beta {
            at_sim_beta.beta_deg = b;
        }
        let ls: Vec<f64> = depth_sorted
            .iter()
            .filter_map(|g| g.insertion_depth_m())
            .collect();
        let (lo, hi) = (ls[0], ls[ls.len() - 1]);
        let grid: Vec<f64> = (0..=60).map(|i| lo + (hi - lo) * i as f64 / 60.0).collect();
        let theory_curve = |p: &TheoryParams| -> Vec<(f64, f64)> {
            grid.iter()
                .map(|&l| (1000.0 * l, crate::theory::energies(p, l).total))
                .filter(|(_, e)| e.is_finite())
                .collect()
        };
        for g in &depth_sorted {
            let e = g.stat(measure::ENERGY);
            if sim_min.is_none_or(|(_, m)| e.0 < m.0) {
                sim_min = Some((l_mm(g), e));
            }
        }
        fig22(
            &depth_sorted,
            theory,
            sim_beta.map(|_| &at_sim_beta),
            &theory_curve,
            with_replicas,
            out,
        )?;

        fig23(&depth_sorted, (lo, hi), out)?;

        let (rows, least) = depth_table(md, &depth_sorted, theory, &at_sim_beta);
        depth_rows = rows;
        least_per_kg = least;
    }
    Ok(DepthResults {
        sorted: depth_sorted,
        rows: depth_rows,
        sim_min,
        sim_beta,
        least_per_kg,
        theory_opt,
    })
}

/// Fig. 21: the resistance against time at each insertion depth.
fn fig21(depth_sorted: &[&RunGroup], out: &Path) -> Result<(), ScoopError> {
    let mut fig21 = Plot::new(
        "Fig. 21: resistance, optimised trajectory",
        "t (s)",
        "resistance (N)",
    );
    for (i, group) in depth_sorted.iter().enumerate() {
        fig21.add(Series::new(
            format!("l = {:.0} mm", l_mm(group)),
            series(group.first(), "resistance_N")?,
            PALETTE[i % PALETTE.len()],
        ));
    }
    save_plot(&fig21, &out.join("fig21_resistance.png"))?;
    Ok(())
}

/// Fig. 22: the simulated energy against the insertion depth, beside the
/// theory at the paper's slope and (`at_pile_beta`) at the pile's.
fn fig22(
    depth_sorted: &[&RunGroup],
    theory: &TheoryParams,
    at_pile_beta: Option<&TheoryParams>,
    theory_curve: &dyn Fn(&TheoryParams) -> Vec<(f64, f64)>,
    with_replicas: bool,
    out: &Path,
) -> Result<(), ScoopError> {
    let mut fig22 = Plot::new(
        "Fig. 22: energy against insertion depth",
        "l (mm)",
        "energy (J)",
    );
    let mut s = Series::new(
        if with_replicas {
            "Scoop (simulated, mean +- standard error)"
        } else {
            "Scoop (simulated)"
        },
        depth_sorted
            .iter()
            .map(|g| (l_mm(g), g.mean(measure::ENERGY)))
            .collect(),
        PALETTE[0],
    )
    .with_errors(depth_sorted.iter().map(|g| g.stat(measure::ENERGY).1));
    s.markers = true;
    fig22.add(s);
    fig22.add(Series::new(
        "theory, beta 36.9 deg (paper)",
        theory_curve(theory),
        PALETTE[1],
    ));
    if let Some(at_sim_beta) = at_pile_beta {
        let mut t = Series::new(
            format!("theory, beta {:.1} deg (this pile)", at_sim_beta.beta_deg),
            theory_curve(at_sim_beta),
            PALETTE[2],
        );
        t.dashed = true;
        fig22.add(t);
    }
    save_plot(&fig22, &out.join("fig22_energy.png"))?;
    Ok(())
}

/// Fig. 23: the material held against the insertion depth, below the capacity.
fn fig23(depth_sorted: &[&RunGroup], (lo, hi): (f64, f64), out: &Path) -> Result<(), ScoopError> {
    let mut fig23 = Plot::new("Fig. 23: material in the bucket", "l (mm)", "V_w (cm3)");
    let mut s = Series::new(
        "V_w (bulk)",
        depth_sorted
            .iter()
            .map(|g| (l_mm(g), 1e6 * g.mean(measure::V_W)))
            .collect(),
        PALETTE[0],
    )
    .with_errors(
        depth_sorted
            .iter()
            .map(|g| g.stat(measure::V_W).1.map(|e| 1e6 * e)),
    );
    s.markers = true;
    fig23.add(s);
    let cap = depth_sorted[0].first().summary.capacity_m3;
    let mut c = Series::new(
        "capacity V0",
        vec![(1000.0 * lo, 1e6 * cap), (1000.0 * hi, 1e6 * cap)],
        PALETTE[7],
    );
    c.dashed = true;
    fig23.add(c);
    save_plot(&fig23, &out.join("fig23_material.png"))?;
    Ok(())
}

/// The table over insertion depths (its rows for `report.json`) and the
/// depth of the least energy per kg held.
fn depth_table(
    md: &mut String,
    depth_sorted: &[&RunGroup],
    theory: &TheoryParams,
    at_sim_beta: &TheoryParams,
) -> (Vec<Value>, Value) {
    let mut depth_rows = Vec::new();
    let _ = writeln!(md, "\n## The optimised trajectory over insertion depths\n");
    let _ = writeln!(
        md,
        "![Fig. 21](fig21_resistance.png)\n\n![Fig. 22](fig22_energy.png)\n\n![Fig. 23](fig23_material.png)\n"
    );
    let _ = writeln!(
        md,
        "| l (mm) | n | energy (J) | energy per kg held (J/kg) | theory E_s, beta 36.9 (J) | theory E_s, pile's beta (J) | V_w (m3) | zeta (%) | f_max (N) | t_w (s) |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for group in depth_sorted {
        let l = group.insertion_depth_m().unwrap_or(f64::NAN);
        let e_paper = crate::theory::energies(theory, l).total;
        let e_pile = crate::theory::energies(at_sim_beta, l).total;
        let per_kg = group.stat_of(energy_per_kg);
        let _ = writeln!(
            md,
            "| {:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            1000.0 * l,
            group.replicas(),
            fmt_pm(group.stat(measure::ENERGY), 1.0, 3),
            fmt_pm(per_kg, 1.0, 3),
            fmt(e_paper, 3),
            fmt(e_pile, 3),
            fmt_pm_sci(group.stat(measure::V_W)),
            fmt_pm(group.stat(measure::ZETA), 100.0, 1),
            fmt_pm(group.stat(measure::F_MAX), 1.0, 1),
            fmt_pm(group.stat(measure::T_W), 1.0, 2)
        );
        let mut row = serde_json::Map::new();
        row.insert("run".into(), json!(group.name));
        row.insert("l_m".into(), json!(l));
        row.insert("replicas".into(), json!(group.replicas()));
        row.insert("energy_per_kg_J_kg".into(), json!(per_kg.0));
        row.insert("energy_per_kg_J_kg_error".into(), json!(per_kg.1));
        row.insert("theory_energy_paper_beta_J".into(), json!(e_paper));
        row.insert("theory_energy_pile_beta_J".into(), json!(e_pile));
        row.extend(stats_json(
            group,
            &[
                measure::ENERGY,
                measure::V_W,
                measure::ZETA,
                measure::F_MAX,
                measure::T_W,
                measure::WALL,
            ],
        ));
        depth_rows.push(Value::Object(row));
    }
    let (best, evidence, resolved) = leader_by(
        depth_sorted,
        &|g| g.stat_of(energy_per_kg),
        &|g| format!("l = {:.0} mm", l_mm(g)),
        false,
        1.0,
        3,
    );
    let _ = writeln!(
        md,
        "\nLeast energy per kg held (`scoop optimise`'s objective, J/kg): {evidence}."
    );
    let least_per_kg = json!({
        "l_mm": best.map(l_mm),
        "evidence": evidence,
        "resolved": resolved,
    });
    (depth_rows, least_per_kg)
}

/// The paper's conclusions, each reproduced or not by the runs, and whether
/// the replicas' scatter resolves the comparison it rests on.
fn conclusions(methods: &[&RunGroup], d: &DepthResults<'_>) -> Vec<Verdict> {
    let depth_sorted = &d.sorted;
    let (sim_min, theory_opt) = (d.sim_min, d.theory_opt);
    let by = |m: &str| methods.iter().copied().find(|g| g.method() == m);
    let four: Vec<&RunGroup> = METHODS.iter().filter_map(|m| by(m)).collect();
    let mut conclusions = Vec::new();
    if four.len() == 4 {
        let (best_rate, evidence, resolved) = leader(&four, measure::ZETA_PER_S, true, 100.0, 2);
        conclusions.push(conclusion(
            "the coordinated method has the highest full bucket rate per unit time",
            Some(best_rate == "coordinated"),
            format!("highest zeta_bar (%/s): {evidence}"),
            resolved,
        ));
        let (best_fill, evidence, resolved) = leader(&four, measure::ZETA, true, 100.0, 1);
        conclusions.push(conclusion(
            "step-by-step fills the bucket most, coordinated second",
            Some(best_fill == "step_by_step"),
            format!("highest zeta (%): {evidence}"),
            resolved,
        ));
        let (least, evidence, resolved) = leader(&four, measure::ZETA, false, 100.0, 1);
        conclusions.push(conclusion(
            "excavation fills the bucket least",
            Some(least == "excavation"),
            format!("lowest zeta (%): {evidence}"),
            resolved,
        ));
        let (peak, evidence, resolved) = leader(&four, measure::F_MAX, true, 1.0, 1);
        conclusions.push(conclusion(
            "step-by-step meets the highest peak resistance",
            Some(peak == "step_by_step"),
            format!("highest f_max (N): {evidence}"),
            resolved,
        ));
    } else {
        conclusions.push(conclusion(
            "the coordinated method has the highest full bucket rate per unit time",
            None,
            format!("needs runs of all four methods; found {}", four.len()),
            None,
        ));
    }
    if depth_sorted.len() >= 3 {
        let (l_min, e_min) = sim_min.unwrap_or((f64::NAN, (f64::NAN, None)));
        let (first, last) = (depth_sorted[0], depth_sorted[depth_sorted.len() - 1]);
        let interior = l_min > l_mm(first) && l_min < l_mm(last);
        // resolved: both ends lie above the minimum beyond twice the error
        let resolved = match (
            beats(first.stat(measure::ENERGY), e_min),
            beats(last.stat(measure::ENERGY), e_min),
        ) {
            (Some(a), Some(b)) if interior => Some(a && b),
            _ => None,
        };
        conclusions.push(conclusion(
            "the simulated energy falls then rises with the insertion depth",
            Some(interior),
            format!(
                "simulated minimum at l = {l_min:.0} mm ({} J) over {:.0}..{:.0} mm ({} and {} J at the ends){}",
                fmt_pm(e_min, 1.0, 3),
                l_mm(first),
                l_mm(last),
                fmt_pm(first.stat(measure::ENERGY), 1.0, 3),
                fmt_pm(last.stat(measure::ENERGY), 1.0, 3),
                match resolved {
                    Some(true) => "; both ends above it beyond twice the error".to_string(),
                    Some(false) => "; an end within twice the error of it, not resolved".to_string(),
                    None if !interior => monotone_evidence(first, last),
                    None => String::new(),
                }
            ),
            resolved,
        ));
        if let Some(l_t) = theory_opt {
            conclusions.push(conclusion(
                "the simulated optimum lies to the right of the theoretical one",
                Some(l_min > 1000.0 * l_t),
                format!(
                    "simulated {l_min:.0} mm, theoretical (paper's parameters) {:.1} mm",
                    1000.0 * l_t
                ),
                None,
            ));
        }
    } else {
        conclusions.push(conclusion(
            "the simulated energy falls then rises with the insertion depth",
            None,
            format!(
                "needs at least three insertion-depth runs; found {}",
                depth_sorted.len()
            ),
            None,
        ));
    }
    conclusions
}

/// The conclusions in words, and what the runs are.
fn write_conclusions(md: &mut String, conclusions: &[Verdict], sim_beta: Option<f64>) {
    let _ = writeln!(md, "\n## The paper's conclusions\n");
    for c in conclusions {
        let _ = writeln!(md, "- {}: **{}** ({}).", c.claim, c.verdict(), c.evidence);
    }
    let _ = writeln!(
        md,
        "\nThe runs are Scoop's scenes as given (particle size, pile and kinematics in docs/scoop.md): spheres, not the \
         paper's multi-sphere ore, a pile whose slope is{}, the paper's bucket, speeds and materials. Differences from the \
         paper's numbers come first from the particle model, the pile's size and the trajectories' pivots.",
        sim_beta.map_or(" measured from the particles".to_string(), |b| format!(
            " {b:.1} deg (the paper's: 36.9)"
        ))
    );
}

/// Write `out/report.md`, `out/report.json`, the figures and the methods'
/// snapshots. `methods`: groups of runs of the four methods (others are
/// listed too); `depths`: groups of optimised runs over insertion depths
/// (optional). A group of replicas ([`read_groups`]) is one row: its mean,
/// the standard error of the mean, and its first replica's curves.
pub fn write_report(
    methods: &[RunGroup],
    depths: &[RunGroup],
    theory: &TheoryParams,
    out: &Path,
) -> Result<Value, ScoopError> {
    std::fs::create_dir_all(out.join("snapshots")).map_err(io(out))?;
    let mut md = String::new();
    let (adapters, with_replicas) = preamble(&mut md, methods, depths);
    let methods = in_paper_order(methods);
    let table = table3(&mut md, &methods);
    let snapshot_files = cross_sections(&mut md, &methods, out)?;
    let d = depth_section(&mut md, depths, theory, out, with_replicas)?;
    let conclusions = conclusions(&methods, &d);
    write_conclusions(&mut md, &conclusions, d.sim_beta);
    let report = json!({
        "table3": table,
        "depths": d.rows,
        "theory_l_opt_m": d.theory_opt,
        "simulated_l_min_mm": d.sim_min.map(|m| m.0),
        "least_energy_per_kg": d.least_per_kg,
        "conclusions": conclusions,
        "snapshots": snapshot_files,
        "adapters": adapters,
    });
    crate::output::write_atomic(&out.join("report.md"), md.as_bytes())?;
    crate::output::write_json_atomic(&out.join("report.json"), &report)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scooping::summary::tests::{at_depth, example};

    /// A summary of `method` with these readings (the rest made up).
    fn summary(method: &str, zeta: f64, t_w: f64, f_max: f64, rate: f64) -> ScoopSummary {
        let mut s = example(method);
        s.v_w_m3 = zeta * 5.38e-4;
        s.full_bucket_rate = zeta;
        s.t_w_s = t_w;
        s.f_max_n = f_max;
        s.full_bucket_rate_per_s = rate;
        s.energy_j = 2.0;
        s.wall_s = 1.0;
        s
    }

    /// `--label`: the groups of one label, named without it; the other
    /// labels' groups (one ending in the first label's name included) left
    /// out; a label no run has is an error naming it.
    #[test]
    fn a_label_selects_its_groups_and_strips_itself() {
        let group = |name: &str| RunGroup {
            name: name.into(),
            runs: Vec::new(),
        };
        let all = vec![
            group("one_step_constant_torque"),
            group("one_step_constant_torque_own_spin"),
            group("optimised_constant_torque"),
            group("one_step_cdt"),
        ];
        let kept = with_label(all.clone(), "constant_torque", Path::new("d")).unwrap();
        let names: Vec<&str> = kept.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["one_step", "optimised"]);
        let kept = with_label(all.clone(), "cdt", Path::new("d")).unwrap();
        assert_eq!(kept.len(), 1);
        let e = with_label(all, "epsd", Path::new("d"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--label epsd") && e.contains("_epsd"), "{e}");
    }

    fn fake_run(dir: &Path, name: &str, summary: ScoopSummary) -> RunRecord {
        let d = dir.join("runs").join(name);
        std::fs::create_dir_all(d.join("snapshots")).unwrap();
        std::fs::write(d.join("snapshots/00_start.png"), b"png").unwrap();
        std::fs::write(
            d.join("timeseries.csv"),
            "t_s,resistance_N\n0,0\n0.5,3\n1.0,5\n",
        )
        .unwrap();
        let s = summary;
        std::fs::write(d.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        RunRecord {
            name: name.into(),
            dir: d,
            summary: s,
        }
    }

    #[test]
    fn the_report_has_the_tables_figures_and_verdicts() {
        let dir = std::env::temp_dir().join(format!("scoop_report_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let m = |method: &str, zeta: f64, t_w: f64, f_max: f64| {
            summary(method, zeta, t_w, f_max, zeta / t_w)
        };
        for (name, s) in [
            ("one_step", m("one_step", 0.36, 2.5, 18.0)),
            ("step_by_step", m("step_by_step", 0.53, 5.6, 700.0)),
            ("excavation", m("excavation", 0.17, 2.5, 12.0)),
            ("coordinated", m("coordinated", 0.52, 3.1, 31.0)),
        ] {
            fake_run(&dir.join("methods"), name, s);
        }
        // least energy at 60 mm, least per kg held at 90 mm
        for (l, e, held) in [(0.03, 5.0, 1.0), (0.06, 3.0, 0.5), (0.09, 4.0, 1.0)] {
            let mut s = at_depth(m("optimised", 0.5, 2.0, 10.0), l);
            s.energy_j = e;
            s.m_w_kg = held;
            s.pile.geometry.repose_deg = 35.0;
            fake_run(
                &dir.join("depths"),
                &format!("l{:03}", (l * 1000.0) as u32),
                s,
            );
        }
        let methods = read_groups(&dir.join("methods")).unwrap();
        let depths = read_groups(&dir.join("depths")).unwrap();
        assert_eq!(methods.len(), 4);
        let out = dir.join("report");
        let report = write_report(&methods, &depths, &TheoryParams::default(), &out).unwrap();
        for f in [
            "report.md",
            "report.json",
            "fig21_resistance.png",
            "fig22_energy.png",
            "fig23_material.png",
        ] {
            assert!(out.join(f).exists(), "{f}");
        }
        let verdicts: Vec<(String, Option<bool>)> = report["conclusions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                (
                    c["claim"].as_str().unwrap().to_string(),
                    c["reproduced"].as_bool(),
                )
            })
            .collect();
        let verdict = |claim: &str| verdicts.iter().find(|(c, _)| c.contains(claim)).unwrap().1;
        assert_eq!(verdict("coordinated method has the highest"), Some(true));
        assert_eq!(verdict("falls then rises"), Some(true));
        // the theory's optimum (28 mm) lies left of 60 mm
        assert_eq!(verdict("to the right of the theoretical"), Some(true));
        assert_eq!(report["simulated_l_min_mm"], json!(60.0));
        assert_eq!(report["least_energy_per_kg"]["l_mm"], json!(90.0));
        assert!(report["least_energy_per_kg"]["resolved"].is_null());
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("| coordinated |"));
        assert!(
            md.contains("35.93%"),
            "the paper's one-step zeta beside Scoop's"
        );
        assert!(out.join("snapshots/coordinated_00_start.png").exists());
        assert!(
            report["conclusions"]
                .as_array()
                .unwrap()
                .iter()
                .all(|c| c["resolved"].is_null()),
            "one scoop a run says nothing of the scatter"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Replicas named in sweep.json form one row: the mean, its standard
    /// error, and whether a comparison stands out from the scatter.
    #[test]
    fn replicas_give_a_row_of_means_and_errors_and_resolve_comparisons() {
        let dir = std::env::temp_dir().join(format!("scoop_report_rep_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let m = |method: &str, zeta: f64, rate: f64, f_max: f64| {
            summary(method, zeta, 3.0, f_max, rate)
        };
        let methods = dir.join("methods");
        let mut records = Vec::new();
        // coordinated leads zeta_bar clearly; one_step leads zeta within
        // the scatter
        for (method, zetas, rates) in [
            ("one_step", [0.60, 0.70, 0.50], [0.20, 0.21, 0.19]),
            ("step_by_step", [0.55, 0.56, 0.57], [0.10, 0.10, 0.11]),
            ("excavation", [0.10, 0.11, 0.12], [0.05, 0.05, 0.06]),
            ("coordinated", [0.45, 0.46, 0.47], [0.40, 0.41, 0.42]),
        ] {
            for (k, suffix) in ["", "_y-4.40mm", "_y+4.40mm"].iter().enumerate() {
                let name = format!("{method}{suffix}");
                fake_run(
                    &methods,
                    &name,
                    m(method, zetas[k], rates[k], 10.0 + k as f64),
                );
                records.push(json!({"name": name, "replica_of": method, "status": "done"}));
            }
        }
        // a run the sweep does not name is a group of its own
        fake_run(&methods, "extra", m("optimised", 0.7, 0.3, 9.0));
        std::fs::write(
            methods.join("sweep.json"),
            json!({"records": records}).to_string(),
        )
        .unwrap();
        let groups = read_groups(&methods).unwrap();
        let names: Vec<(&str, usize)> = groups
            .iter()
            .map(|g| (g.name.as_str(), g.replicas()))
            .collect();
        assert_eq!(
            names,
            [
                ("coordinated", 3),
                ("excavation", 3),
                ("extra", 1),
                ("one_step", 3),
                ("step_by_step", 3)
            ]
        );
        let one_step = groups.iter().find(|g| g.name == "one_step").unwrap();
        assert_eq!(
            one_step.runs[0].name, "one_step",
            "the scene's own plane first"
        );
        let (mean, error) = one_step.stat(measure::ZETA);
        assert!((mean - 0.6).abs() < 1e-12);
        // sd 0.1 over 3: standard error 0.1 / sqrt(3)
        assert!((error.unwrap() - 0.1 / 3f64.sqrt()).abs() < 1e-12);

        // depths falling monotonically, two replicas each: 5.0, 4.0, 3.0 J
        // +- 0.1, the same mass held (so J/kg falls too)
        let depths = dir.join("depths");
        let mut records = Vec::new();
        for (l, e) in [(0.05, 5.0), (0.07, 4.0), (0.09, 3.0)] {
            let base = format!("l{:03}", (l * 1000.0) as u32);
            for (suffix, de) in [("", -0.1), ("_y+4.40mm", 0.1)] {
                let name = format!("{base}{suffix}");
                let mut s = at_depth(m("optimised", 0.5, 0.2, 10.0), l);
                s.energy_j = e + de;
                s.m_w_kg = 1.0;
                fake_run(&depths, &name, s);
                records.push(json!({"name": name, "replica_of": base, "status": "done"}));
            }
        }
        std::fs::write(
            depths.join("sweep.json"),
            json!({"records": records}).to_string(),
        )
        .unwrap();
        let depth_groups = read_groups(&depths).unwrap();
        assert_eq!(depth_groups.len(), 3);

        let out = dir.join("report");
        let report = write_report(&groups, &depth_groups, &TheoryParams::default(), &out).unwrap();
        let falls = report["conclusions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["claim"].as_str().unwrap().contains("falls then rises"))
            .unwrap()
            .clone();
        assert_eq!(falls["reproduced"], json!(false));
        let evidence = falls["evidence"].as_str().unwrap();
        // a 2.0 J fall; each mean's standard error 0.1, the difference's 0.141
        assert!(
            evidence.contains("falls by 2.000 ± 0.141 J, beyond twice the error"),
            "{evidence}"
        );
        assert_eq!(report["least_energy_per_kg"]["l_mm"], json!(90.0));
        assert_eq!(report["least_energy_per_kg"]["resolved"], json!(true));
        let row = report["table3"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == "one_step")
            .unwrap();
        assert_eq!(row["replicas"], json!(3));
        assert!(
            (row["full_bucket_rate_error"].as_f64().unwrap() - 0.1 / 3f64.sqrt()).abs() < 1e-12
        );
        let conclusion = |claim: &str| {
            report["conclusions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["claim"].as_str().unwrap().contains(claim))
                .unwrap()
                .clone()
        };
        let rate = conclusion("highest full bucket rate per unit time");
        assert_eq!(rate["reproduced"], json!(true));
        assert_eq!(rate["resolved"], json!(true), "{rate}");
        let fill = conclusion("fills the bucket most");
        assert_eq!(
            fill["reproduced"],
            json!(false),
            "one_step leads on the mean"
        );
        assert_eq!(
            fill["resolved"],
            json!(false),
            "but within the scatter: {fill}"
        );
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("| one_step | 3 | "), "{md}");
        assert!(md.contains("60.0 ± 5.8"), "zeta's mean and error: {md}");

        // a damaged sweep.json: warned about, every run a row of its own
        std::fs::write(methods.join("sweep.json"), "{\"records\": [").unwrap();
        let groups = read_groups(&methods).unwrap();
        assert_eq!(groups.len(), 13);
        assert!(groups.iter().all(|g| g.replicas() == 1));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
