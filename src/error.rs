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
    /// A run that stopped part way; what it finished is kept (the message
    /// says where), `cause` says why it stopped.
    #[error("{message}: {cause}")]
    RunStopped {
        message: String,
        #[source]
        cause: Box<ScoopError>,
    },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// An error and its causes, each after a colon, leaving out a cause whose
/// text the message already holds (the library's errors quote their sources).
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        source = cause.source();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_names_each_cause_once() {
        let io = ScoopError::Io {
            path: "out/timeseries.csv".into(),
            source: std::io::Error::other("disk full"),
        };
        let stopped = ScoopError::RunStopped {
            message: "the run stopped after t = 0.1 s".into(),
            cause: Box::new(io),
        };
        // the messages quote their sources: nothing is said twice
        assert_eq!(
            chain(&stopped),
            "the run stopped after t = 0.1 s: out/timeseries.csv: disk full"
        );
    }
}
