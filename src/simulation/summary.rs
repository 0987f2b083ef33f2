//! A plain run's `summary.json`, as the types that write it and read it
//! back. Numbers that could not be computed (a run stopped before its first
//! interval has no kinetic energy) are null, and read back as NaN.

use crate::engine::Wrench;
use crate::output::null_as_nan;
use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Completed,
    /// the engine stopped it: a particle ran away (the time step, the stiffness)
    Diverged,
    Failed,
}

/// A mesh wall's force and torque (the torque about its reference point).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WrenchRecord {
    #[serde(rename = "force_N")]
    pub force_n: [Option<f64>; 3],
    #[serde(rename = "torque_Nm")]
    pub torque_nm: [Option<f64>; 3],
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl From<&Wrench> for WrenchRecord {
    fn from(w: &Wrench) -> Self {
        Self {
            force_n: w.force.to_array().map(finite),
            torque_nm: w.torque.to_array().map(finite),
        }
    }
}

/// What a run measured on one mesh wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshRecord {
    pub name: String,
    /// the last step's
    #[serde(rename = "final")]
    pub last: WrenchRecord,
    /// the mean over every step of the run
    pub run_mean: WrenchRecord,
    #[serde(rename = "peak_force_N", deserialize_with = "null_as_nan")]
    pub peak_force_n: f64,
}

/// Which files the run wrote beside the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFiles {
    pub timeseries: String,
}

/// `summary.json` of `scoop run` on a plain scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub scene: String,
    pub scene_file: String,
    pub scene_hash: String,
    pub scoop_version: String,
    pub status: RunStatus,
    pub error: Option<String>,
    pub adapter: String,
    pub backend: String,
    pub device_type: String,
    pub particles: usize,
    #[serde(deserialize_with = "null_as_nan")]
    pub dt_s: f64,
    pub steps: u64,
    pub steps_planned: u64,
    pub output_steps: u64,
    pub intervals: u64,
    #[serde(deserialize_with = "null_as_nan")]
    pub simulated_s: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub setup_s: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub wall_s: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub particle_steps_per_s: f64,
    pub rebuilds: u32,
    pub max_neighbours_seen: u32,
    pub contact_slot_overflow: u32,
    pub mesh_share_overflow: u32,
    pub wall_slot_overflow: u32,
    #[serde(
        rename = "final_mean_kinetic_energy_J",
        deserialize_with = "null_as_nan"
    )]
    pub final_mean_kinetic_energy_j: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub final_max_speed_m_s: f64,
    pub meshes: Vec<MeshRecord>,
    pub files: RunFiles,
}
