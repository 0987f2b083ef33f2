//! Merging a sweep's runs (from one results folder or several shards' ones)
//! into `sweep.json` and `sweep.csv`.

use super::run::run_dir;
use super::spec::{Sweep, SweepRun};
use crate::error::ScoopError;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The summary numbers (and strings) a merged record carries, in order.
pub const RECORD_NUMBERS: [&str; 14] = [
    "method",
    "V_w_m3",
    "full_bucket_rate",
    "t_w_s",
    "f_max_N",
    "full_bucket_rate_per_s",
    "energy_J",
    "energy_particles_J",
    "energy_weight_J",
    "wall_s",
    "adapter",
    "particles",
    "steps",
    "l_m",
];

/// A run's state in the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// Its `summary.json` has the run's scene hash.
    Done,
    /// Its `error.json` has the run's scene hash (and no summary does).
    Failed,
    /// Neither: not run yet (or run for another version of the sweep).
    Missing,
}

impl RunStatus {
    pub fn as_str(&self) -> &'static str {
        match self {
            RunStatus::Done => "done",
            RunStatus::Failed => "failed",
            RunStatus::Missing => "missing",
        }
    }
}

/// What [`merge`] wrote.
pub struct MergeReport {
    /// `sweep.json`'s content.
    pub document: Value,
    /// One record per run, in sweep order (also `document["records"]`).
    pub records: Vec<Value>,
    /// One per named run, its replicas' mean and error ([`group_records`];
    /// also `document["groups"]`).
    pub groups: Vec<Value>,
    /// Runs copied into the results folder from the other folders.
    pub copied: usize,
    pub done: usize,
    pub failed: usize,
    pub missing: usize,
}

pub(crate) fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The file's JSON if it exists, parses and carries `hash` as `scene_hash`.
/// A file that does not parse, or has no `scene_hash`, is warned about: its
/// run counts as not finished.
fn matching(path: &Path, hash: &str) -> Option<Value> {
    if !path.exists() {
        return None;
    }
    match read_json(path) {
        Ok(v) if v["scene_hash"].as_str() == Some(hash) => Some(v),
        Ok(v) if v["scene_hash"].is_string() => {
            log::debug!("{} is for another scene hash: ignored", path.display());
            None
        }
        Ok(_) => {
            log::warn!(
                "{} has no scene_hash (not a file Scoop wrote, or damaged): the run is treated as \
                 not finished and `scoop sweep` runs it again",
                path.display()
            );
            None
        }
        Err(e) => {
            log::warn!(
                "cannot read {e}: the run is treated as not finished and `scoop sweep` runs it again"
            );
            None
        }
    }
}

/// The merged record of `run` with `status`, from its summary (done) or
/// its error message (failed).
pub fn record_of(
    run: &SweepRun,
    status: RunStatus,
    summary: Option<&Value>,
    error: Option<&str>,
) -> Value {
    let mut record = serde_json::Map::new();
    record.insert("name".into(), json!(run.name));
    record.insert("index".into(), json!(run.index));
    record.insert("scene".into(), json!(run.scene_file.display().to_string()));
    record.insert(
        "varied_path".into(),
        run.varied.as_ref().map_or(Value::Null, |v| json!(v.path)),
    );
    record.insert(
        "value".into(),
        run.varied.as_ref().map_or(Value::Null, |v| v.value.clone()),
    );
    record.insert("status".into(), json!(status.as_str()));
    record.insert("scene_hash".into(), json!(run.hash()));
    for key in RECORD_NUMBERS {
        let value = match (key, summary) {
            ("l_m", Some(s)) => s
                .pointer("/trajectory/optimised/l_m")
                .cloned()
                .unwrap_or(Value::Null),
            (_, Some(s)) => s.get(key).cloned().unwrap_or(Value::Null),
            (_, None) => Value::Null,
        };
        record.insert(key.into(), value);
    }
    record.insert("error".into(), error.map_or(Value::Null, |e| json!(e)));
    record.insert(
        "replica_of".into(),
        run.replica.as_ref().map_or(Value::Null, |r| json!(r.of)),
    );
    record.insert(
        "y_offset_m".into(),
        run.replica
            .as_ref()
            .map_or(Value::Null, |r| json!(r.y_offset_m)),
    );
    Value::Object(record)
}

/// The numbers of which a group of replicas gets the mean and its standard
/// error: those of [`RECORD_NUMBERS`] that a scoop measures, `V_w_m3` to
/// `energy_weight_J` (`scoop report` averages the same).
pub const GROUP_NUMBERS: &[&str] = RECORD_NUMBERS.as_slice().split_at(9).0.split_at(1).1;

/// One record per named run of the sweep, in sweep order: its replicas'
/// count, how many are done and failed, and for each of [`GROUP_NUMBERS`]
/// the mean over the done replicas and the standard error of that mean
/// (`<key>_error`, null below two done replicas). Without replicas, one
/// group per run with its own numbers.
pub fn group_records(records: &[Value]) -> Vec<Value> {
    let mut order: Vec<String> = Vec::new();
    let mut members: std::collections::HashMap<String, Vec<&Value>> = Default::default();
    for r in records {
        let of = r["replica_of"]
            .as_str()
            .or(r["name"].as_str())
            .unwrap_or_default()
            .to_string();
        if !members.contains_key(&of) {
            order.push(of.clone());
        }
        members.entry(of).or_default().push(r);
    }
    order
        .into_iter()
        .map(|name| {
            let runs = &members[&name];
            let done: Vec<&&Value> = runs.iter().filter(|r| r["status"] == "done").collect();
            let first = done.first().copied().unwrap_or(&runs[0]);
            let mut g = serde_json::Map::new();
            g.insert("name".into(), json!(name));
            g.insert("value".into(), first["value"].clone());
            g.insert("method".into(), first["method"].clone());
            g.insert("l_m".into(), first["l_m"].clone());
            g.insert("replicas".into(), json!(runs.len()));
            g.insert("done".into(), json!(done.len()));
            let failed = runs.iter().filter(|r| r["status"] == "failed").count();
            g.insert("failed".into(), json!(failed));
            for &key in GROUP_NUMBERS {
                let values: Vec<f64> = done.iter().filter_map(|r| r[key].as_f64()).collect();
                let (mean, error) = if values.is_empty() {
                    (None, None)
                } else {
                    let (m, e) = crate::optimise::mean_and_error(&values);
                    (Some(m), e)
                };
                g.insert(key.into(), json!(mean));
                g.insert(format!("{key}_error"), json!(error));
            }
            Value::Object(g)
        })
        .collect()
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

const CSV_COLUMNS: [&str; 3] = ["name", "status", "value"];

fn to_csv(records: &[Value]) -> String {
    let columns: Vec<&str> = CSV_COLUMNS
        .iter()
        .copied()
        .chain(RECORD_NUMBERS)
        .chain(["error", "replica_of", "y_offset_m"])
        .collect();
    table_csv(&columns, records)
}

/// `sweep_groups.csv`: a group's fields, each number beside its error.
fn groups_csv(groups: &[Value]) -> String {
    let mut columns: Vec<String> = [
        "name", "value", "method", "l_m", "replicas", "done", "failed",
    ]
    .map(String::from)
    .to_vec();
    for &key in GROUP_NUMBERS {
        columns.push(key.to_string());
        columns.push(format!("{key}_error"));
    }
    let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
    table_csv(&columns, groups)
}

fn table_csv(columns: &[&str], records: &[Value]) -> String {
    let mut out = columns.join(",");
    out.push('\n');
    for r in records {
        let row: Vec<String> = columns.iter().map(|c| csv_field(&r[*c])).collect();
        out.push_str(&row.join(","));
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
fn write_curves(out: &Path, records: &[Value]) -> Result<bool, ScoopError> {
    use crate::output::plot::{PALETTE, Plot, Series};
    let path = out.join("sweep_curves.png");
    let mut groups: Vec<&str> = Vec::new();
    let mut runs: Vec<(&str, &str)> = Vec::new();
    for r in records {
        let (Some(name), Some(group)) = (
            r["name"].as_str(),
            r["replica_of"].as_str().or(r["name"].as_str()),
        ) else {
            continue;
        };
        if r["status"] == "done" && !groups.contains(&group) {
            groups.push(group);
            runs.push((group, name));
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
            matching(&run_dir(d, &run.name).join("summary.json"), hash).map(|s| (k, s))
        });
        let found = found_done
            .map(|(k, s)| (k, RunStatus::Done, s))
            .or_else(|| {
                dirs.iter().enumerate().find_map(|(k, d)| {
                    matching(&run_dir(d, &run.name).join("error.json"), hash)
                        .map(|e| (k, RunStatus::Failed, e))
                })
            });
        let record = match found {
            None => {
                missing += 1;
                record_of(run, RunStatus::Missing, None, None)
            }
            Some((k, status, value)) => {
                if k > 0 {
                    copy_run(&run_dir(dirs[k], &run.name), &run_dir(out, &run.name))?;
                    copied += 1;
                }
                match status {
                    RunStatus::Done => {
                        done += 1;
                        record_of(run, status, Some(&value), None)
                    }
                    _ => {
                        failed += 1;
                        record_of(run, status, None, value["error"].as_str())
                    }
                }
            }
        };
        records.push(record);
    }
    let groups = group_records(&records);
    let document = json!({
        "sweep": sweep.name,
        "description": sweep.description,
        "sweep_file": sweep.origin,
        "runs": sweep.runs.len(),
        "done": done,
        "failed": failed,
        "missing": missing,
        "replicas": sweep.replicas,
        "records": records,
        "groups": groups,
    });
    crate::output::write_json_atomic(&out.join("sweep.json"), &document)?;
    crate::output::write_atomic(&out.join("sweep.csv"), to_csv(&records).as_bytes())?;
    crate::output::write_atomic(
        &out.join("sweep_groups.csv"),
        groups_csv(&groups).as_bytes(),
    )?;
    write_curves(out, &records)?;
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
        records,
        groups,
        copied,
        done,
        failed,
        missing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_average_what_a_scoop_measures() {
        assert_eq!(
            GROUP_NUMBERS,
            [
                "V_w_m3",
                "full_bucket_rate",
                "t_w_s",
                "f_max_N",
                "full_bucket_rate_per_s",
                "energy_J",
                "energy_particles_J",
                "energy_weight_J",
            ]
        );
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field(&json!(null)), "");
        assert_eq!(csv_field(&json!(0.03)), "0.03");
        assert_eq!(csv_field(&json!("a,b")), "\"a,b\"");
        assert_eq!(csv_field(&json!("say \"x\"")), "\"say \"\"x\"\"\"");
    }
}
