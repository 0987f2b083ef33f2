//! Batch sweeps: many scoops from one sweep file, run one after another into
//! one results folder, resumable, splittable into shards, and merged into
//! one table (docs/sweeps.md).
//!
//! A sweep file names its runs explicitly (`runs`: a name and a scoop
//! scene) and generates more (`vary`: one scene, a dot path into its JSON
//! and a list of values substituted there). [`load_sweep`] reads it and
//! parses every run's scene; [`run_sweep`] runs them into
//! `OUT/runs/<name>/`, skipping those already done; [`merge`] collects the
//! runs' summaries into `OUT/sweep.json` and `OUT/sweep.csv`.

mod batch;
pub mod lock;
mod merge;
mod record;
mod run;
mod spec;

pub use batch::run_sweep_batched;
pub use lock::ShardLock;
pub use merge::{MergeReport, merge, read_sweep_document};
pub use record::{
    GroupMean, GroupRecord, RunError, RunStatus, SweepDocument, SweepRecord, group_records,
};
pub use run::{
    JOBS_PARENT_ENV, RunAction, RunOutcome, RunProgress, RunStart, SweepResult, claims_dir,
    ensure_piles, run_sweep,
};
pub use spec::{
    Replica, Shard, Sweep, SweepRun, Varied, load_sweep, parse_sweep, replica_group, replica_name,
};
