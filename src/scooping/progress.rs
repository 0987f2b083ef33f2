//! A scoop's saved progress, so that a stopped scoop continues.

use super::accumulate::*;
use crate::error::ScoopError;
use crate::output::CsvTable;
use std::path::Path;

/// A scoop stopped part way: the world's state at an output event, and the
/// run's own: steps done, accumulators, the time-series rows and the
/// snapshots written. Saved to `<out>/scoop.partial` every
/// `SCOOP_AUTOSAVE_S` of wall time; a run of the same scene on the same
/// pile checkpoint into the same folder continues from it.
pub(crate) struct ScoopPartial {
    pub(crate) state: crate::engine::EngineState,
    pub(crate) done: u64,
    pub(crate) acc: Accumulator,
    pub(crate) rows: Vec<Vec<f64>>,
    pub(crate) snapshots: Vec<String>,
    pub(crate) wall_s: f64,
}

/// What a scoop's saved progress holds beside the engine state: the pile it
/// runs on (a hash of its checkpoint), the steps done, the accumulators and
/// the time series' rows as f64 bit patterns (JSON's decimal floats need not
/// parse back to the same bits), the snapshots written, the wall time.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct ScoopProgressFields {
    pub(crate) pile: String,
    pub(crate) done: u64,
    pub(crate) acc_bits: Vec<u64>,
    pub(crate) row_bits: Vec<Vec<u64>>,
    pub(crate) snapshots: Vec<String>,
    pub(crate) wall_s: f64,
}

/// The progress file of a scoop under way.
pub fn scoop_partial_path(out: &Path) -> std::path::PathBuf {
    out.join("scoop.partial")
}

/// What identifies the pile a scoop started from: a hash of its checkpoint's bytes.
pub(crate) fn pile_identity(checkpoint: &Path) -> Option<String> {
    std::fs::read(checkpoint)
        .ok()
        .map(|b| crate::scene::fnv1a64_hex(&b))
}

/// The kind of run a scoop's progress file is marked with.
pub(crate) const SCOOP_PARTIAL: &str = "scoop_partial";

#[allow(clippy::too_many_arguments)]
pub(crate) fn save_scoop_partial(
    saved: &mut crate::runner::SavedProgress,
    state: &crate::engine::EngineState,
    pile: &str,
    done: u64,
    acc: &Accumulator,
    table: &CsvTable,
    snapshots: &[String],
    wall_s: f64,
) -> Result<(), ScoopError> {
    let row_bits = table.row_bits();
    saved.save(
        state,
        &ScoopProgressFields {
            pile: pile.to_string(),
            done,
            acc_bits: acc.to_bits(),
            row_bits,
            snapshots: snapshots.to_vec(),
            wall_s,
        },
        &format!("after {done} steps"),
    )
}

/// The scoop progress at `path`, if there is one of this scene on this pile.
pub(crate) fn load_scoop_partial(
    saved: &crate::runner::SavedProgress,
    pile: &str,
) -> Option<ScoopPartial> {
    saved.load(|state, fields: ScoopProgressFields| {
        if fields.pile != pile {
            return Err("the progress of a scoop of another pile (formed again since)".into());
        }
        Ok(ScoopPartial {
            state,
            done: fields.done,
            acc: Accumulator::from_bits(&fields.acc_bits).ok_or("no accumulators")?,
            rows: fields
                .row_bits
                .iter()
                .map(|r| r.iter().map(|&b| f64::from_bits(b)).collect())
                .collect(),
            snapshots: fields.snapshots,
            wall_s: fields.wall_s,
        })
    })
}
