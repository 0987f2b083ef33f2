//! The runs a report reads: each finished run's folder and summary, and
//! replicas grouped by the sweep's names.

use super::*;

/// One finished run: its folder and summary.
#[derive(Debug, Clone)]
pub struct RunRecord {
    pub name: String,
    pub dir: PathBuf,
    pub summary: ScoopSummary,
}

impl RunRecord {
    pub(super) fn method(&self) -> &str {
        &self.summary.method
    }
    /// The optimised trajectory's insertion depth l (m), if this is one.
    pub fn insertion_depth_m(&self) -> Option<f64> {
        self.summary.insertion_depth_m()
    }
}

pub(super) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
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
    pub(super) fn first(&self) -> &RunRecord {
        &self.runs[0]
    }
    pub(super) fn method(&self) -> &str {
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
    pub(super) fn mean(&self, m: Measure) -> f64 {
        self.stat(m).0
    }
}

/// What the report reads of `sweep.json`: which run replicates which.
#[derive(serde::Deserialize)]
pub(super) struct ReplicaNames {
    records: Vec<ReplicaName>,
}

#[derive(serde::Deserialize)]
pub(super) struct ReplicaName {
    name: String,
    replica_of: Option<String>,
}

pub(super) fn read_replica_names(path: &Path) -> Result<ReplicaNames, String> {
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
    } else if let Some(sweep) = runs
        .iter()
        .find_map(|r| r.summary.scene_file.split_once('#').map(|(f, _)| f))
    {
        // a sweep's runs without its sweep.json: one still under way
        log::warn!(
            "no {} (the sweep has not finished): each run counts as a group of one; \
             `scoop merge {sweep} --out {}` writes it from the runs finished so far",
            sweep_path.display(),
            dir.display()
        );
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
pub(super) fn energy_per_kg(run: &RunRecord) -> f64 {
    crate::optimise::Objective::EnergyPerMass.value(&run.summary)
}

/// A column of a run's `timeseries.csv` against `t_s`.
pub(super) fn series(run: &RunRecord, column: &str) -> Result<Vec<(f64, f64)>, ScoopError> {
    crate::output::CsvTable::read_series(&run.dir.join("timeseries.csv"), "t_s", column)
}
