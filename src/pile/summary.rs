//! `pile.json`, the record of a formed pile, as the types that write it and
//! read it back (a scoop's summary carries it when the scoop formed its
//! pile; `scoop calibrate` reads each test pile's).

use crate::error::ScoopError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a pour released.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PourSummary {
    pub released_particles: u32,
    pub all_released: bool,
    pub last_release_s: f64,
    pub mass_kg: f64,
}

/// What the fill of a fill-and-cut pile left, and the cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutSummary {
    pub filled_particles: usize,
    pub kept_particles: usize,
    /// whether the fill had come to rest before the cut
    pub fill_settled: bool,
    pub fill_time_s: f64,
    pub fill_steps: u64,
    pub toe_x_m: f64,
    pub angle_deg: f64,
    pub crest_height_m: Option<f64>,
}

/// What the fill phase hands to the relaxation after the cut (saved with a
/// formation's progress, so that a resumed relaxation reports it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FillRecord {
    pub pour: Option<PourSummary>,
    pub cut: Option<CutSummary>,
    pub fill_time_s: f64,
}

/// `pile.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PileSummary {
    pub scene: String,
    pub scene_hash: String,
    pub particles: usize,
    pub settled: bool,
    pub settle_time_s: f64,
    #[serde(rename = "mean_kinetic_energy_J")]
    pub mean_kinetic_energy_j: f64,
    #[serde(rename = "settle_threshold_J")]
    pub settle_threshold_j: f64,
    pub angle_of_repose_profile_deg: Option<f64>,
    /// the paper's image method
    pub angle_of_repose_image_deg: Option<f64>,
    pub bulk_density_kg_m3: Option<f64>,
    /// the box the bulk density was measured in: two corners
    pub bulk_density_region_m: Option<[[f64; 3]; 2]>,
    pub section_y_m: f64,
    pub section_half_thickness_m: f64,
    pub dt_s: f64,
    pub steps: u64,
    pub rebuilds: u32,
    pub pour: Option<PourSummary>,
    pub cut: Option<CutSummary>,
    pub checkpoint: String,
    pub adapter: String,
    pub wall_s: f64,
}

impl PileSummary {
    /// The record as JSON (its keys in the file's order).
    pub fn to_json(&self) -> Result<serde_json::Value, ScoopError> {
        serde_json::to_value(self)
            .map_err(|e| ScoopError::Invalid(format!("cannot encode the pile's record: {e}")))
    }

    /// `pile.json` at `path`, or None where there is none that reads as one.
    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        serde_json::from_str(&text).ok()
    }
}
