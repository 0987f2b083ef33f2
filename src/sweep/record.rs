//! What a sweep writes of its runs, as the types that write it and read it
//! back: `runs/<name>/error.json` of a failed run, and `sweep.json`'s
//! records (one a run), groups (one a named run, its replicas' means) and
//! the document that holds them; `sweep.csv` and `sweep_groups.csv` are
//! the same records as tables.

use super::spec::{Sweep, SweepRun};
use crate::output::json_number;
use crate::scooping::summary::ScoopSummary;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A run's state in the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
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

/// `runs/<name>/error.json`: why a run failed (the sweep goes on, and a
/// later sweep of the same scene runs it again).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunError {
    pub run: String,
    pub scene_file: String,
    pub scene_hash: String,
    pub error: String,
    pub wall_s: f64,
}

/// One run in `sweep.json`: which run, whether it is done, and the numbers
/// of its summary (all null until it is).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub name: String,
    pub index: usize,
    pub scene: String,
    /// the dot path a generated run varies, and the value put there
    pub varied_path: Option<String>,
    pub value: Value,
    pub status: RunStatus,
    pub scene_hash: String,
    pub method: Option<String>,
    #[serde(rename = "V_w_m3")]
    pub v_w_m3: Option<f64>,
    pub full_bucket_rate: Option<f64>,
    pub t_w_s: Option<f64>,
    #[serde(rename = "f_max_N")]
    pub f_max_n: Option<f64>,
    pub full_bucket_rate_per_s: Option<f64>,
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "energy_particles_J")]
    pub energy_particles_j: Option<f64>,
    #[serde(rename = "energy_weight_J")]
    pub energy_weight_j: Option<f64>,
    pub wall_s: Option<f64>,
    pub adapter: Option<String>,
    pub particles: Option<u32>,
    pub steps: Option<u64>,
    /// the optimised trajectory's insertion depth
    pub l_m: Option<f64>,
    pub error: Option<String>,
    pub replica_of: Option<String>,
    pub y_offset_m: Option<f64>,
}

/// A number of a summary as a record holds it: a NaN (null in the summary)
/// stays null.
fn measured(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl SweepRecord {
    /// The record of `run` with `status`, from its summary (done) or its
    /// error message (failed).
    pub fn of(
        run: &SweepRun,
        status: RunStatus,
        summary: Option<&ScoopSummary>,
        error: Option<&str>,
    ) -> Self {
        let num = |f: fn(&ScoopSummary) -> f64| summary.and_then(|s| measured(f(s)));
        Self {
            name: run.name.clone(),
            index: run.index,
            scene: run.scene_file.display().to_string(),
            varied_path: run.varied.as_ref().map(|v| v.path.clone()),
            value: run.varied.as_ref().map_or(Value::Null, |v| v.value.clone()),
            status,
            scene_hash: run.hash().to_string(),
            method: summary.map(|s| s.method.clone()),
            v_w_m3: num(|s| s.v_w_m3),
            full_bucket_rate: num(|s| s.full_bucket_rate),
            t_w_s: num(|s| s.t_w_s),
            f_max_n: num(|s| s.f_max_n),
            full_bucket_rate_per_s: num(|s| s.full_bucket_rate_per_s),
            energy_j: num(|s| s.energy_j),
            energy_particles_j: num(|s| s.energy_particles_j),
            energy_weight_j: num(|s| s.energy_weight_j),
            wall_s: num(|s| s.wall_s),
            adapter: summary.map(|s| s.adapter.clone()),
            particles: summary.map(|s| s.particles),
            steps: summary.map(|s| s.steps),
            l_m: summary.and_then(ScoopSummary::insertion_depth_m),
            error: error.map(str::to_string),
            replica_of: run.replica.as_ref().map(|r| r.of.clone()),
            y_offset_m: run.replica.as_ref().map(|r| r.y_offset_m),
        }
    }

    /// The named run this record belongs to: its replica group, or itself.
    pub fn group(&self) -> &str {
        self.replica_of.as_deref().unwrap_or(&self.name)
    }

    /// The numbers a group of replicas averages, with their names in the
    /// files, in the files' order (`scoop report` averages the same).
    pub fn measures(&self) -> [(&'static str, Option<f64>); 8] {
        [
            ("V_w_m3", self.v_w_m3),
            ("full_bucket_rate", self.full_bucket_rate),
            ("t_w_s", self.t_w_s),
            ("f_max_N", self.f_max_n),
            ("full_bucket_rate_per_s", self.full_bucket_rate_per_s),
            ("energy_J", self.energy_j),
            ("energy_particles_J", self.energy_particles_j),
            ("energy_weight_J", self.energy_weight_j),
        ]
    }

    /// `sweep.csv`'s columns, in order, and this record's fields in them.
    pub fn csv_columns(&self) -> Vec<(&'static str, Value)> {
        let opt = |x: Option<f64>| x.map_or(Value::Null, json_number);
        let text = |s: &Option<String>| s.clone().map_or(Value::Null, Value::String);
        let mut c = vec![
            ("name", Value::String(self.name.clone())),
            ("status", Value::String(self.status.as_str().into())),
            ("value", self.value.clone()),
            ("method", text(&self.method)),
        ];
        c.extend(self.measures().map(|(k, v)| (k, opt(v))));
        c.extend([
            ("wall_s", opt(self.wall_s)),
            ("adapter", text(&self.adapter)),
            ("particles", self.particles.map_or(Value::Null, Value::from)),
            ("steps", self.steps.map_or(Value::Null, Value::from)),
            ("l_m", opt(self.l_m)),
            ("error", text(&self.error)),
            ("replica_of", text(&self.replica_of)),
            ("y_offset_m", opt(self.y_offset_m)),
        ]);
        c
    }
}

/// A mean over a group's done replicas and the standard error of that mean
/// (null below two).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroupMean {
    pub mean: Option<f64>,
    pub error: Option<f64>,
}

impl GroupMean {
    fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let (m, e) = crate::optimise::mean_and_error(values);
        Self {
            mean: Some(m),
            error: e,
        }
    }
}

/// One named run of a sweep in `sweep.json`'s `groups`: its replicas'
/// count, how many are done and failed, and the mean and error of each
/// measure over the done ones. Without replicas, one group a run with its
/// own numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupRecord {
    pub name: String,
    pub value: Value,
    pub method: Option<String>,
    pub l_m: Option<f64>,
    pub replicas: usize,
    pub done: usize,
    pub failed: usize,
    #[serde(rename = "V_w_m3")]
    pub v_w_m3: Option<f64>,
    #[serde(rename = "V_w_m3_error")]
    pub v_w_m3_error: Option<f64>,
    pub full_bucket_rate: Option<f64>,
    pub full_bucket_rate_error: Option<f64>,
    pub t_w_s: Option<f64>,
    pub t_w_s_error: Option<f64>,
    #[serde(rename = "f_max_N")]
    pub f_max_n: Option<f64>,
    #[serde(rename = "f_max_N_error")]
    pub f_max_n_error: Option<f64>,
    pub full_bucket_rate_per_s: Option<f64>,
    pub full_bucket_rate_per_s_error: Option<f64>,
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "energy_J_error")]
    pub energy_j_error: Option<f64>,
    #[serde(rename = "energy_particles_J")]
    pub energy_particles_j: Option<f64>,
    #[serde(rename = "energy_particles_J_error")]
    pub energy_particles_j_error: Option<f64>,
    #[serde(rename = "energy_weight_J")]
    pub energy_weight_j: Option<f64>,
    #[serde(rename = "energy_weight_J_error")]
    pub energy_weight_j_error: Option<f64>,
}

impl GroupRecord {
    /// The group of `runs` (the records of one named run) called `name`.
    pub fn of(name: &str, runs: &[&SweepRecord]) -> Self {
        let done: Vec<&SweepRecord> = runs
            .iter()
            .copied()
            .filter(|r| r.status == RunStatus::Done)
            .collect();
        let first = done.first().copied().unwrap_or(runs[0]);
        let mean = |k: usize| {
            let values: Vec<f64> = done.iter().filter_map(|r| r.measures()[k].1).collect();
            GroupMean::of(&values)
        };
        let m: Vec<GroupMean> = (0..8).map(mean).collect();
        Self {
            name: name.to_string(),
            value: first.value.clone(),
            method: first.method.clone(),
            l_m: first.l_m,
            replicas: runs.len(),
            done: done.len(),
            failed: runs
                .iter()
                .filter(|r| r.status == RunStatus::Failed)
                .count(),
            v_w_m3: m[0].mean,
            v_w_m3_error: m[0].error,
            full_bucket_rate: m[1].mean,
            full_bucket_rate_error: m[1].error,
            t_w_s: m[2].mean,
            t_w_s_error: m[2].error,
            f_max_n: m[3].mean,
            f_max_n_error: m[3].error,
            full_bucket_rate_per_s: m[4].mean,
            full_bucket_rate_per_s_error: m[4].error,
            energy_j: m[5].mean,
            energy_j_error: m[5].error,
            energy_particles_j: m[6].mean,
            energy_particles_j_error: m[6].error,
            energy_weight_j: m[7].mean,
            energy_weight_j_error: m[7].error,
        }
    }

    /// The mean and error of each measure, named as in the files, in order.
    pub fn measures(&self) -> [(&'static str, GroupMean); 8] {
        let g = |mean, error| GroupMean { mean, error };
        [
            ("V_w_m3", g(self.v_w_m3, self.v_w_m3_error)),
            (
                "full_bucket_rate",
                g(self.full_bucket_rate, self.full_bucket_rate_error),
            ),
            ("t_w_s", g(self.t_w_s, self.t_w_s_error)),
            ("f_max_N", g(self.f_max_n, self.f_max_n_error)),
            (
                "full_bucket_rate_per_s",
                g(
                    self.full_bucket_rate_per_s,
                    self.full_bucket_rate_per_s_error,
                ),
            ),
            ("energy_J", g(self.energy_j, self.energy_j_error)),
            (
                "energy_particles_J",
                g(self.energy_particles_j, self.energy_particles_j_error),
            ),
            (
                "energy_weight_J",
                g(self.energy_weight_j, self.energy_weight_j_error),
            ),
        ]
    }

    /// `sweep_groups.csv`'s columns, in order, and this group's fields in them.
    pub fn csv_columns(&self) -> Vec<(String, Value)> {
        let opt = |x: Option<f64>| x.map_or(Value::Null, json_number);
        let mut c = vec![
            ("name".to_string(), Value::String(self.name.clone())),
            ("value".into(), self.value.clone()),
            (
                "method".into(),
                self.method.clone().map_or(Value::Null, Value::String),
            ),
            ("l_m".into(), opt(self.l_m)),
            ("replicas".into(), Value::from(self.replicas)),
            ("done".into(), Value::from(self.done)),
            ("failed".into(), Value::from(self.failed)),
        ];
        for (key, m) in self.measures() {
            c.push((key.to_string(), opt(m.mean)));
            c.push((format!("{key}_error"), opt(m.error)));
        }
        c
    }
}

/// One record per named run, in sweep order (first appearance).
pub fn group_records(records: &[SweepRecord]) -> Vec<GroupRecord> {
    let mut order: Vec<&str> = Vec::new();
    let mut members: std::collections::HashMap<&str, Vec<&SweepRecord>> = Default::default();
    for r in records {
        let of = r.group();
        if !members.contains_key(of) {
            order.push(of);
        }
        members.entry(of).or_default().push(r);
    }
    order
        .into_iter()
        .map(|name| GroupRecord::of(name, &members[name]))
        .collect()
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepDocument {
    pub sweep: String,
    pub description: String,
    pub sweep_file: String,
    pub runs: usize,
    pub done: usize,
    pub failed: usize,
    pub missing: usize,
    pub replicas: usize,
    pub records: Vec<SweepRecord>,
    pub groups: Vec<GroupRecord>,
}

impl SweepDocument {
    /// The document of `sweep` with these records.
    pub fn new(sweep: &Sweep, records: Vec<SweepRecord>) -> Self {
        let count = |s: RunStatus| records.iter().filter(|r| r.status == s).count();
        Self {
            sweep: sweep.name.clone(),
            description: sweep.description.clone(),
            sweep_file: sweep.origin.clone(),
            runs: sweep.runs.len(),
            done: count(RunStatus::Done),
            failed: count(RunStatus::Failed),
            missing: count(RunStatus::Missing),
            replicas: sweep.replicas,
            groups: group_records(&records),
            records,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scooping::summary::tests::{at_depth, example};

    /// A done record carries its summary's numbers, the optimised
    /// trajectory's l_m among them; a NaN (null in the file) stays null.
    #[test]
    fn a_record_takes_its_numbers_from_the_summary() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sweeps");
        let depths = crate::sweep::load_sweep(&root.join("depths.json")).unwrap();
        let mut s = at_depth(example("optimised"), 0.05);
        s.v_w_m3 = 1e-4;
        s.energy_j = f64::NAN;
        let r = SweepRecord::of(&depths.runs[0], RunStatus::Done, Some(&s), None);
        assert_eq!(r.l_m, Some(0.05));
        assert_eq!(r.v_w_m3, Some(1e-4));
        assert_eq!(r.method.as_deref(), Some("optimised"));
        assert_eq!(r.energy_j, None);
        let value = serde_json::to_value(&r).unwrap();
        assert_eq!(value["status"], "done");
        assert!(value["energy_J"].is_null() && value["error"].is_null());
        assert_eq!(serde_json::from_value::<SweepRecord>(value).unwrap(), r);
        let columns: Vec<&str> = r.csv_columns().iter().map(|(c, _)| *c).collect();
        assert_eq!(
            columns.join(","),
            "name,status,value,method,V_w_m3,full_bucket_rate,t_w_s,f_max_N,full_bucket_rate_per_s,\
             energy_J,energy_particles_J,energy_weight_J,wall_s,adapter,particles,steps,l_m,error,\
             replica_of,y_offset_m"
        );
        // a group of one failed and two done: the means of the done ones
        let mut a = r.clone();
        a.f_max_n = Some(10.0);
        let mut b = r.clone();
        b.f_max_n = Some(14.0);
        let mut c = r.clone();
        (c.status, c.f_max_n) = (RunStatus::Failed, None);
        let g = GroupRecord::of("l050", &[&a, &b, &c]);
        assert_eq!((g.replicas, g.done, g.failed), (3, 2, 1));
        assert_eq!(g.f_max_n, Some(12.0));
        assert!((g.f_max_n_error.unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(g.energy_j, None);
    }
}
