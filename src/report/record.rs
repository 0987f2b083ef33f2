//! `report.json`: what `scoop report` found, as named types. A mean is
//! over a row's replicas (NaN, written null, where no replica has it) and
//! its `_error` the standard error of that mean (null for one scoop), keyed
//! as the summaries key the same numbers.

use super::runs::{RunGroup, energy_per_kg};
use super::sensitivity::{DepthPoint, LeastDepth, MethodRow, ReportParts, Verdict};
use crate::scooping::summary::{PaperRow, measure};
use serde::Serialize;
use std::collections::BTreeSet;

/// The means both tables give of a group, with their errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroupMeans {
    #[serde(rename = "V_w_m3")]
    pub v_w_m3: f64,
    #[serde(rename = "V_w_m3_error")]
    pub v_w_m3_error: Option<f64>,
    pub full_bucket_rate: f64,
    pub full_bucket_rate_error: Option<f64>,
    pub t_w_s: f64,
    pub t_w_s_error: Option<f64>,
    #[serde(rename = "f_max_N")]
    pub f_max_n: f64,
    #[serde(rename = "f_max_N_error")]
    pub f_max_n_error: Option<f64>,
    #[serde(rename = "energy_J")]
    pub energy_j: f64,
    #[serde(rename = "energy_J_error")]
    pub energy_j_error: Option<f64>,
    /// the energy over the mass held, J/kg (`scoop optimise`'s objective)
    #[serde(rename = "energy_per_kg_J_kg")]
    pub energy_per_kg_j_kg: f64,
    #[serde(rename = "energy_per_kg_J_kg_error")]
    pub energy_per_kg_j_kg_error: Option<f64>,
    pub wall_s: f64,
    pub wall_s_error: Option<f64>,
}

impl GroupMeans {
    /// The means of a group of replicas.
    pub fn of(group: &RunGroup) -> Self {
        let (v_w_m3, v_w_m3_error) = group.stat(measure::V_W);
        let (full_bucket_rate, full_bucket_rate_error) = group.stat(measure::ZETA);
        let (t_w_s, t_w_s_error) = group.stat(measure::T_W);
        let (f_max_n, f_max_n_error) = group.stat(measure::F_MAX);
        let (energy_j, energy_j_error) = group.stat(measure::ENERGY);
        let (energy_per_kg_j_kg, energy_per_kg_j_kg_error) = group.stat_of(energy_per_kg);
        let (wall_s, wall_s_error) = group.stat(measure::WALL);
        Self {
            v_w_m3,
            v_w_m3_error,
            full_bucket_rate,
            full_bucket_rate_error,
            t_w_s,
            t_w_s_error,
            f_max_n,
            f_max_n_error,
            energy_j,
            energy_j_error,
            energy_per_kg_j_kg,
            energy_per_kg_j_kg_error,
            wall_s,
            wall_s_error,
        }
    }
}

/// A row of Table 3: one method's group of scoops.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table3Row {
    /// the group's name (its first replica's run)
    pub run: String,
    pub method: String,
    pub replicas: usize,
    pub replica_runs: Vec<String>,
    #[serde(flatten)]
    pub means: GroupMeans,
    pub full_bucket_rate_per_s: f64,
    pub full_bucket_rate_per_s_error: Option<f64>,
    #[serde(rename = "energy_particles_J")]
    pub energy_particles_j: f64,
    #[serde(rename = "energy_particles_J_error")]
    pub energy_particles_j_error: Option<f64>,
    #[serde(rename = "energy_weight_J")]
    pub energy_weight_j: f64,
    #[serde(rename = "energy_weight_J_error")]
    pub energy_weight_j_error: Option<f64>,
    /// the adapter of the group's first replica
    pub adapter: String,
    pub particles: u32,
    /// the paper's row of this method (none for a method it has not)
    pub paper: Option<PaperRow>,
}

/// A row of Table 3 by the paper's (EDEM's) definitions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperDefinitionsRow {
    pub run: String,
    pub method: String,
    pub full_bucket_rate_solid: f64,
    pub full_bucket_rate_solid_error: Option<f64>,
    pub full_bucket_rate_struck: f64,
    pub full_bucket_rate_struck_error: Option<f64>,
    #[serde(rename = "f_max_sampled_N")]
    pub f_max_sampled_n: f64,
    #[serde(rename = "f_max_sampled_N_error")]
    pub f_max_sampled_n_error: Option<f64>,
    #[serde(rename = "energy_paper_J")]
    pub energy_paper_j: f64,
    #[serde(rename = "energy_paper_J_error")]
    pub energy_paper_j_error: Option<f64>,
}

/// A row of the table over insertion depths: one depth's group of the
/// optimised trajectory, beside the theory's energy at that depth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DepthRow {
    pub run: String,
    /// the insertion depth l (m)
    pub l_m: f64,
    pub replicas: usize,
    /// the Coulomb model's E_s(l) at the paper's slope, 36.9 deg
    #[serde(rename = "theory_energy_paper_beta_J")]
    pub theory_energy_paper_beta_j: f64,
    /// the same at the pile's own slope
    #[serde(rename = "theory_energy_pile_beta_J")]
    pub theory_energy_pile_beta_j: f64,
    #[serde(flatten)]
    pub means: GroupMeans,
}

/// The insertion depth of the least energy per kg held (`scoop
/// optimise`'s objective).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeastEnergyPerKg {
    pub l_mm: Option<f64>,
    /// the leader and the runner-up, with their errors
    pub evidence: String,
    /// whether the lead stands out from the scatter (null without replicas)
    pub resolved: Option<bool>,
}

/// `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub table3: Vec<Table3Row>,
    pub table3_paper_definitions: Vec<PaperDefinitionsRow>,
    pub depths: Vec<DepthRow>,
    /// the Coulomb model's optimum depth (m) at the given parameters
    pub theory_l_opt_m: Option<f64>,
    /// the depth of the lowest mean simulated energy (mm)
    pub simulated_l_min_mm: Option<f64>,
    /// none without insertion-depth runs
    pub least_energy_per_kg: Option<LeastEnergyPerKg>,
    pub conclusions: Vec<Verdict>,
    /// the methods' cross-sections copied beside the report
    pub snapshots: Vec<String>,
    pub adapters: BTreeSet<String>,
}

/// A finite number, or none (as a number written null reads back).
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl From<&Report> for ReportParts {
    fn from(report: &Report) -> Self {
        let table3 = report
            .table3
            .iter()
            .map(|r| MethodRow {
                method: r.method.clone(),
                replicas: Some(r.replicas),
                full_bucket_rate: finite(r.means.full_bucket_rate),
                full_bucket_rate_error: r.means.full_bucket_rate_error.and_then(finite),
                full_bucket_rate_per_s: finite(r.full_bucket_rate_per_s),
                full_bucket_rate_per_s_error: r.full_bucket_rate_per_s_error.and_then(finite),
                f_max_n: finite(r.means.f_max_n),
                f_max_n_error: r.means.f_max_n_error.and_then(finite),
                energy_j: finite(r.means.energy_j),
                energy_j_error: r.means.energy_j_error.and_then(finite),
                energy_per_kg_j_kg: finite(r.means.energy_per_kg_j_kg),
                energy_per_kg_j_kg_error: r.means.energy_per_kg_j_kg_error.and_then(finite),
            })
            .collect();
        let depths = report
            .depths
            .iter()
            .map(|d| DepthPoint {
                l_mm: 1000.0 * d.l_m,
                replicas: d.replicas,
                energy_j: finite(d.means.energy_j),
                energy_j_error: d.means.energy_j_error.and_then(finite),
                energy_per_kg_j_kg: finite(d.means.energy_per_kg_j_kg),
                energy_per_kg_j_kg_error: d.means.energy_per_kg_j_kg_error.and_then(finite),
                f_max_n: finite(d.means.f_max_n),
                f_max_n_error: d.means.f_max_n_error.and_then(finite),
            })
            .collect();
        Self {
            table3,
            conclusions: report.conclusions.clone(),
            depths,
            least_energy_per_kg: report.least_energy_per_kg.as_ref().map(|l| LeastDepth {
                l_mm: l.l_mm,
                resolved: l.resolved,
            }),
        }
    }
}
