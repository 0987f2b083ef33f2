//! `optimise.json`, the record of a search (written after every
//! evaluation, so that a stopped search says what it had found), as the
//! types that write it and read it back.

use super::{Objective, OptimiseOptions, mean_and_error};
use crate::output::null_as_nan;
use crate::scooping::summary::ScoopSummary;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A number of a summary as a record holds it: NaN (null in the summary) as None.
fn measured(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// One scoop of an evaluation: where its bucket ran, what it measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicaRun {
    pub y_offset_m: f64,
    /// infinite for an empty bucket (null in the file)
    #[serde(deserialize_with = "null_as_nan")]
    pub objective: f64,
    /// read back from a finished run of the same scene, not run again
    pub reused: bool,
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "M_w_kg")]
    pub m_w_kg: Option<f64>,
    pub full_bucket_rate: Option<f64>,
    /// its folder
    pub run: String,
}

impl ReplicaRun {
    pub fn of(
        summary: &ScoopSummary,
        objective: Objective,
        y_offset_m: f64,
        reused: bool,
        dir: &Path,
    ) -> Self {
        Self {
            y_offset_m,
            objective: objective.value(summary),
            reused,
            energy_j: measured(summary.energy_j),
            m_w_kg: measured(summary.m_w_kg),
            full_bucket_rate: measured(summary.full_bucket_rate),
            run: dir.display().to_string(),
        }
    }
}

/// One evaluation of the objective: a depth (and speed), the mean over its
/// replicas and the standard error of that mean (None for one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationRecord {
    pub l_m: f64,
    pub forward_m_s: Option<f64>,
    #[serde(deserialize_with = "null_as_nan")]
    pub objective: f64,
    pub objective_error: Option<f64>,
    /// every replica read back
    pub reused: bool,
    /// the means over the replicas (None unless every replica has it)
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "M_w_kg")]
    pub m_w_kg: Option<f64>,
    pub full_bucket_rate: Option<f64>,
    /// the run's folder, for an evaluation of one scoop
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<String>,
    /// its scoops, for an evaluation of several
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replicas: Option<Vec<ReplicaRun>>,
    /// how many of its scoops were read back (not in the file)
    #[serde(skip)]
    pub reused_runs: usize,
}

impl EvaluationRecord {
    /// The evaluation at depth `l` (and `speed`) of these scoops (one or more).
    pub fn of(l_m: f64, forward_m_s: Option<f64>, runs: Vec<ReplicaRun>) -> Self {
        let values: Vec<f64> = runs.iter().map(|r| r.objective).collect();
        let (objective, objective_error) = mean_and_error(&values);
        let mean = |f: fn(&ReplicaRun) -> Option<f64>| {
            let v: Vec<f64> = runs.iter().filter_map(f).collect();
            (v.len() == runs.len()).then(|| mean_and_error(&v).0)
        };
        let reused_runs = runs.iter().filter(|r| r.reused).count();
        let (run, replicas) = match runs.len() {
            1 => (Some(runs[0].run.clone()), None),
            _ => (None, Some(runs.clone())),
        };
        Self {
            l_m,
            forward_m_s,
            objective,
            objective_error,
            reused: reused_runs == runs.len(),
            energy_j: mean(|r| r.energy_j),
            m_w_kg: mean(|r| r.m_w_kg),
            full_bucket_rate: mean(|r| r.full_bucket_rate),
            run,
            replicas,
            reused_runs,
        }
    }
}

/// The best depth at one forward speed (a 2-D search's depth line).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BestDepth {
    pub forward_m_s: f64,
    pub depths_simulated: usize,
    pub l_best_m: f64,
    pub objective_best: f64,
}

/// The next-best evaluation at another depth or speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunnerUp {
    pub l_m: f64,
    pub forward_m_s: Option<f64>,
    #[serde(deserialize_with = "null_as_nan")]
    pub objective: f64,
    pub objective_error: Option<f64>,
}

/// Whether the optimum stands out from the runner-up beyond twice the
/// standard error of their difference (`resolved` None without replicas).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimumResolution {
    pub runner_up: RunnerUp,
    #[serde(deserialize_with = "null_as_nan")]
    pub difference: f64,
    pub difference_error: Option<f64>,
    pub resolved: Option<bool>,
}

/// What a finished search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    pub l_opt_m: f64,
    pub forward_m_s_opt: Option<f64>,
    pub objective_opt: f64,
    pub objective_opt_error: Option<f64>,
    pub optimum_resolution: Option<OptimumResolution>,
    pub replicas: usize,
    /// whether the bracket shrank below the tolerance
    pub converged: bool,
    /// the Coulomb model's optimum with the paper's parameters
    pub theory_l_opt_m: Option<f64>,
    pub adapter: String,
}

/// `optimise.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimiseRecord {
    pub scene: String,
    pub finished: bool,
    pub objective: Objective,
    pub options: OptimiseOptions,
    pub best_so_far: Option<EvaluationRecord>,
    pub best_l_by_speed: Vec<BestDepth>,
    pub evaluations: Vec<EvaluationRecord>,
    /// the finished search's optimum (absent while it runs)
    #[serde(flatten)]
    pub optimum: Option<Optimum>,
}
