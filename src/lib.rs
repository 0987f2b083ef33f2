//! Scoop: a GPU discrete-element simulator for planning the bucket
//! trajectory of an underground LHD loader.
//!
//! Layers, in the direction data flows: `scene` (JSON in) -> `setup`
//! (scene to engine input) -> the engine crate `dem` (the World on the GPU,
//! through `gpu`, with `physics` and `clump` beside it; re-exported here
//! under their own names) -> the study (`pile`, `scooping`, `sweep`,
//! `optimise`, `report`, `output`).

pub mod bench;
pub mod bucket;
pub mod calibrate;
pub mod error;
pub mod optimise;
pub mod output;
pub mod pile;
pub mod report;
pub mod runner;
pub mod scene;
pub mod scooping;
pub mod setup;
pub mod simulation;
pub mod sweep;
#[cfg(test)]
mod test_log;
pub mod theory;
pub mod trajectory;

/// The engine crate, whole.
pub use dem;
pub use dem::{clump, engine, gpu, physics};
pub use error::ScoopError;
