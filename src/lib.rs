//! Scoop: a GPU discrete-element simulator for planning the bucket
//! trajectory of an underground LHD loader.
//!
//! Layers, in the direction data flows: `scene` (JSON in) -> `setup`
//! (scene to engine input) -> `engine` (the World on the GPU, through
//! `gpu`) with `physics` (contact law, time step) beside it.

pub mod bench;
pub mod bucket;
pub mod clump;
pub mod engine;
pub mod error;
pub mod gpu;
pub mod optimise;
pub mod output;
pub mod physics;
pub mod pile;
pub mod report;
pub mod scene;
pub mod scooping;
pub mod setup;
pub mod sweep;
pub mod theory;
pub mod trajectory;

pub use error::ScoopError;
