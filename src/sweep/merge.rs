//! Merging a sweep's runs (from one results folder or several shards' ones)
//! into `sweep.json` and `sweep.csv`.

use super::record::{GroupRecord, RunError, RunStatus, SweepDocument, SweepRecord};
use super::run::run_dir;
use super::spec::Sweep;
use crate::error::ScoopError;
use crate::scooping::summary::ScoopSummary;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// What [`merge`] wrote.
pub struct MergeReport {
    /// `sweep.json`'s content: one record per run in sweep order, one group
    /// per named run.
    pub document: SweepDocument,
    /// Runs copied into the results folder from the other folders.
    pub copied: usize,
    pub done: usize,
    pub failed: usize,
    pub missing: usize,
}

/// `sweep.json` read back; a file that is not one is an error naming it.
pub fn read_sweep_document(path: &Path) -> Result<SweepDocument, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The scene hash a run's file carries, read before the rest of it.
#[derive(Deserialize)]
struct Hashed {
    scene_hash: Option<String>,
}

/// The `scene_hash` of the JSON file at `path` (None: it has none), or why
/// it cannot be read.
pub(crate) fn scene_hash_of(path: &Path) -> Result<Option<String>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str::<Hashed>(&text)
        .map(|h| h.scene_hash)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// The run's file at `path` (its summary or its error) if it exists, reads
/// as one and carries `hash`. A file that does not, or has no
/// `scene_hash`, is warned about: its run counts as not finished.
pub(crate) fn matching<T: DeserializeOwned>(path: &Path, hash: &str) -> Option<T> {
    if !path.exists() {
        return None;
    }
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            log::warn!(
                "cannot read {}: {e}: the run is treated as not finished and `scoop sweep` runs it again",
                path.display()
            );
            return None;
        }
    };
    match serde_json::from_str::<Hashed>(&text) {
        Ok(Hashed {
            scene_hash: Some(h),
        }) if h == hash => match serde_json::from_str::<T>(&text) {
            Ok(record) => Some(record),
            Err(e) => {
                log::warn!(
                    "{} is not the record this version of Scoop writes ({e}): the run is treated as \
                     not finished and `scoop sweep` runs it again",
                    path.display()
                );
                None
            }
        },
        Ok(Hashed {
            scene_hash: Some(_),
        }) => {
            log::debug!("{} is for another scene hash: ignored", path.display());
            None
        }
        Ok(Hashed { scene_hash: None }) => {
            log::warn!(
                "{} has no scene_hash (not a file Scoop wrote, or damaged): the run is treated as \
                 not finished and `scoop sweep` runs it again",
                path.display()
            );
            None
        }
        Err(e) => {
            log::warn!(
                "cannot read {}: {e}: the run is treated as not finished and `scoop sweep` runs it again",
                path.display()
            );
            None
        }
    }
}

/// Copies the files of `from` into `to` (made if missing), sub-folders
/// too; `summary.json` and `error.json` last and atomically, so a copy cut
/// off midway does not pass for a finished run.
fn copy_run(from: &Path, to: &Path) -> Result<(), ScoopError> {
    fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
        move |source| ScoopError::Io {
            path: path.display().to_string(),
            source,
        }
    }
    fn copy_tree(from: &Path, to: &Path, top: bool) -> Result<(), ScoopError> {
        std::fs::create_dir_all(to).map_err(io(to))?;
        for entry in std::fs::read_dir(from).map_err(io(from))? {
            let entry = entry.map_err(io(from))?;
            let src = entry.path();
            let name = entry.file_name();
            let dst = to.join(&name);
            let kind = entry.file_type().map_err(io(&src))?;
            if kind.is_dir() {
                copy_tree(&src, &dst, false)?;
            } else if kind.is_file()
                && name != crate::output::ownership::LEDGER
                && !(top && (name == "summary.json" || name == "error.json"))
            {
                crate::output::ownership::claim(&dst)?;
                std::fs::copy(&src, &dst).map_err(io(&dst))?;
            }
        }
        Ok(())
    }
    copy_tree(from, to, true)?;
    if from.join("summary.json").exists() {
        // a finished run: an error of an earlier try here no longer applies
        crate::output::ownership::remove_ours(&to.join("error.json"))?;
    }
    for name in ["error.json", "summary.json"] {
        let src = from.join(name);
        if src.exists() {
            let bytes = std::fs::read(&src).map_err(io(&src))?;
            crate::output::write_atomic(&to.join(name), &bytes)?;
        }
    }
    Ok(())
}

/// A CSV field: numbers as JSON writes them, strings quoted when needed,
/// null as empty.
fn csv_field(v: &Value) -> String {
    let text = match v {
        Value::Null => return String::new(),
        Value::String(s) => s.clone(),
        v => v.to_string(),
    };
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

fn to_csv(records: &[SweepRecord]) -> String {
    table_csv(records.iter().map(|r| r.csv_columns()))
}

/// `sweep_groups.csv`: a group's fields, each number beside its error.
fn groups_csv(groups: &[GroupRecord]) -> String {
    table_csv(groups.iter().map(|g| g.csv_columns()))
}

/// A table of rows of (column, field); the header is the first row's
/// columns (every row has the same).
fn table_csv<K: AsRef<str>>(rows: impl Iterator<Item = Vec<(K, Value)>>) -> String {
    let mut out = String::new();
    for (k, row) in rows.enumerate() {
        if k == 0 {
            let header: Vec<&str> = row.iter().map(|(c, _)| c.as_ref()).collect();
            out.push_str(&header.join(","));
            out.push('\n');
        }
        let fields: Vec<String> = row.iter().map(|(_, v)| csv_field(v)).collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// Most lines `sweep_curves.png` draws: one colour each.
pub const MAX_CURVES: usize = crate::output::plot::PALETTE.len();

/// `out/sweep_curves.png`: the resistance and the material held against
/// time, a line a run (for a replica group, its first run done), from the
/// runs' `timeseries.csv`, so that a sweep's runs can be told apart at a
/// glance. A run whose time series cannot be read is left out with a
/// warning. With no run to draw, or more than [`MAX_CURVES`], there is no
/// figure, and a stale one is removed: it never disagrees with
/// `sweep.json`. Returns whether it was written.
fn write_curves(out: &Path, records: &[SweepRecord]) -> Result<bool, ScoopError> {
    use crate::output::plot::{PALETTE, Plot, Series};
    let path = out.join("sweep_curves.png");
    let mut groups: Vec<&str> = Vec::new();
    let mut runs: Vec<(&str, &str)> = Vec::new();
    for r in records {
        let group = r.group();
        if r.status == RunStatus::Done && !groups.contains(&group) {
            groups.push(group);
            runs.push((group, r.name.as_str()));
        }
    }
    let mut resistance = Plot::new("resistance", "t (s)", "resistance (N)");
    resistance.height_px = 420;
    let mut held = Plot::new("material in the bucket (bulk)", "t (s)", "volume (cm3)");
    held.height_px = 360;
    if runs.len() <= MAX_CURVES {
        for (k, (group, name)) in runs.iter().enumerate() {
            let csv = run_dir(out, name).join("timeseries.csv");
            let read = |column: &str| crate::output::CsvTable::read_series(&csv, "t_s", column);
            match (read("resistance_N"), read("in_bucket_m3")) {
                (Ok(f), Ok(v)) => {
                    resistance.add(Series::new(*group, f, PALETTE[k]));
                    let v = v.into_iter().map(|(t, m3)| (t, m3 * 1e6)).collect();
                    held.add(Series::new(*group, v, PALETTE[k]));
                }
                (Err(e), _) | (_, Err(e)) => {
                    log::warn!("sweep_curves.png leaves out run '{name}': {e}");
                }
            }
        }
    } else {
        log::info!(
            "sweep_curves.png: {} runs to draw, more than {MAX_CURVES}; see sweep.csv",
            runs.len()
        );
    }
    // a figure that cannot be drawn (no run, no finite point) costs the
    // merge nothing but the figure
    let drawn = if resistance.series.is_empty() {
        None
    } else {
        Plot::stacked_png(&[&resistance, &held])
            .map_err(|e| log::warn!("sweep_curves.png is not drawn: {e}"))
            .ok()
    };
    match drawn {
        Some(bytes) => {
            crate::output::write_atomic(&path, &bytes)?;
            Ok(true)
        }
        None => crate::output::ownership::remove_ours(&path).map(|_| false),
    }
}

/// Merges the runs of `sweep` into `out/sweep.json` and `out/sweep.csv`
/// (both atomic): one record per run in sweep order. A run is looked for in
/// `out/runs/<name>/` and then in each of `from` (other shards' results
/// folders); one found only elsewhere is copied into `out/runs/<name>/`, so
/// that `out` ends up as if the whole sweep had run there.
pub fn merge(sweep: &Sweep, out: &Path, from: &[PathBuf]) -> Result<MergeReport, ScoopError> {
    for dir in from {
        if !dir.is_dir() {
            return Err(ScoopError::Invalid(format!(
                "the results folder to merge from, '{}', {}: give the --out folder of another shard",
                dir.display(),
                if dir.exists() {
                    "is not a folder"
                } else {
                    "does not exist"
                }
            )));
        }
    }
    std::fs::create_dir_all(out.join("runs")).map_err(|source| ScoopError::Io {
        path: out.join("runs").display().to_string(),
        source,
    })?;
    let dirs: Vec<&Path> = std::iter::once(out)
        .chain(from.iter().map(PathBuf::as_path))
        .collect();
    let mut records = Vec::with_capacity(sweep.runs.len());
    let (mut copied, mut done, mut failed, mut missing) = (0, 0, 0, 0);
    for run in &sweep.runs {
        let hash = run.hash();
        let found_done = dirs.iter().enumerate().find_map(|(k, d)| {
            matching::<ScoopSummary>(&run_dir(d, &run.name).join("summary.json"), hash)
                .map(|s| (k, s))
        });
        let record = if let Some((k, summary)) = found_done {
            if k > 0 {
                copy_run(&run_dir(dirs[k], &run.name), &run_dir(out, &run.name))?;
                copied += 1;
            }
            done += 1;
            SweepRecord::of(run, RunStatus::Done, Some(&summary), None)
        } else if let Some((k, error)) = dirs.iter().enumerate().find_map(|(k, d)| {
            matching::<RunError>(&run_dir(d, &run.name).join("error.json"), hash).map(|e| (k, e))
        }) {
            if k > 0 {
                copy_run(&run_dir(dirs[k], &run.name), &run_dir(out, &run.name))?;
                copied += 1;
            }
            failed += 1;
            SweepRecord::of(run, RunStatus::Failed, None, Some(&error.error))
        } else {
            missing += 1;
            SweepRecord::of(run, RunStatus::Missing, None, None)
        };
        records.push(record);
    }
    let document = SweepDocument::new(sweep, records);
    crate::output::write_record_atomic(&out.join("sweep.json"), &document)?;
    crate::output::write_atomic(&out.join("sweep.csv"), to_csv(&document.records).as_bytes())?;
    crate::output::write_atomic(
        &out.join("sweep_groups.csv"),
        groups_csv(&document.groups).as_bytes(),
    )?;
    write_curves(out, &document.records)?;
    log::info!(
        "merged sweep '{}' into {}: {done} done, {failed} failed, {missing} missing{}",
        sweep.name,
        out.join("sweep.json").display(),
        if copied > 0 {
            format!(", {copied} copied from the other folders")
        } else {
            String::new()
        }
    );
    Ok(MergeReport {
        document,
        copied,
        done,
        failed,
        missing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field(&json!(null)), "");
        assert_eq!(csv_field(&json!(0.03)), "0.03");
        assert_eq!(csv_field(&json!("a,b")), "\"a,b\"");
        assert_eq!(csv_field(&json!("say \"x\"")), "\"say \"\"x\"\"\"");
    }
}
