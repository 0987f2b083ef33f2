//! The settled pile: formation (`formation`, `build`), checkpoints, and
//! measuring its angle of repose (see `docs/repose.md`).

pub mod build;
pub mod checkpoint;
pub mod formation;
pub mod repose;
pub mod summary;
