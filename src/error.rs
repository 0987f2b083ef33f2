//! The library's errors. Each says what went wrong, with the numbers, and
//! what to do about it.

use crate::scene::SceneError;

#[derive(Debug, thiserror::Error)]
pub enum ScoopError {
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// What the engine refused or met (the adapter, the shaders, the time
    /// step, a divergence, a list overflow).
    #[error(transparent)]
    Engine(#[from] dem::EngineError),
    #[error("invalid setup: {0}")]
    Invalid(String),
    /// An output path where a file exists that no Scoop command wrote.
    #[error(
        "refusing to write over '{path}': the file exists and no Scoop command wrote it (it is not listed in \
         {ledger}); move it away, or give another output folder"
    )]
    NotOurs { path: String, ledger: String },
    /// A pile checkpoint that cannot serve this scene (another scene's, or
    /// formed with other physics); the message names the file and the fix.
    #[error("{0}")]
    StaleCheckpoint(String),
    /// The work stopped on purpose, its finished part kept (the message says
    /// why and how to go on).
    #[error("stopped: {0}")]
    Stopped(String),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}
