//! What every long run shares: its progress saved as it goes (the
//! engine's state and the run's own fields, marked with the run's kind and
//! scene), loaded when the same run starts again into the same folder, and
//! removed when it finishes. A pile's formation, a scoop and a plain run
//! each keep theirs with [`SavedProgress`].

use crate::engine::{Advance, EngineState, MAX_ADVANCE_STEPS, World};
use crate::error::ScoopError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Wall time between saves of a long run's progress, s, unless
/// `SCOOP_AUTOSAVE_S` says otherwise (0: at every check).
pub const AUTOSAVE_S: f64 = 60.0;

pub fn autosave_every() -> Result<Duration, ScoopError> {
    let Ok(v) = std::env::var("SCOOP_AUTOSAVE_S") else {
        return Ok(std::time::Duration::from_secs_f64(AUTOSAVE_S));
    };
    match v.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && (0.0..=1e9).contains(&s) => {
            Ok(std::time::Duration::from_secs_f64(s))
        }
        _ => Err(ScoopError::Invalid(format!(
            "SCOOP_AUTOSAVE_S = '{v}' is not a number of seconds >= 0: it is the wall time \
             between saves of a long run's progress (default {AUTOSAVE_S} s, 0: at every check); \
             set it to e.g. 60 or unset it"
        ))),
    }
}

fn encode<T: Serialize>(fields: &T) -> Result<serde_json::Value, ScoopError> {
    serde_json::to_value(fields)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode a run's progress: {e}")))
}

/// Steps `world` on by `steps` in pieces of at most [`MAX_ADVANCE_STEPS`]
/// (`advance` keeps every step's wrenches, so one call over a long span
/// would hold them all at once), handing each piece to `each`; the steps
/// made.
pub fn advance_in_pieces(
    world: &mut World,
    steps: u64,
    mut each: impl FnMut(&Advance),
) -> Result<u64, ScoopError> {
    let mut done = 0;
    while done < steps {
        let adv = world.advance((steps - done).min(MAX_ADVANCE_STEPS))?;
        each(&adv);
        done += adv.steps;
    }
    Ok(done)
}

/// A long run's saved progress: its file, whose it is, and how often it is
/// saved (`SCOOP_AUTOSAVE_S`, [`autosave_every`]).
pub struct SavedProgress {
    path: PathBuf,
    kind: &'static str,
    scene_hash: String,
    every: Duration,
    last: Instant,
}

impl SavedProgress {
    /// The progress of a run of `kind` of the scene with `scene_hash`, at `path`.
    pub fn new(path: PathBuf, kind: &'static str, scene_hash: &str) -> Result<Self, ScoopError> {
        Ok(Self {
            path,
            kind,
            scene_hash: scene_hash.to_string(),
            every: autosave_every()?,
            last: Instant::now(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The progress saved before, checked by `accept` ([`load_progress`]).
    pub fn load<F: DeserializeOwned, T>(
        &self,
        accept: impl FnOnce(EngineState, F) -> Result<T, String>,
    ) -> Option<T> {
        load_progress(&self.path, self.kind, &self.scene_hash, accept)
    }

    /// Whether a save is due: the wall time since the last one.
    pub fn due(&self) -> bool {
        self.last.elapsed() >= self.every
    }

    /// Saves the world's state with `fields` ([`save_progress`]).
    pub fn save<F: Serialize>(
        &mut self,
        state: &EngineState,
        fields: &F,
        what: &str,
    ) -> Result<(), ScoopError> {
        save_progress(&self.path, state, self.kind, &self.scene_hash, fields, what)?;
        self.last = Instant::now();
        Ok(())
    }

    /// The run has finished: its progress file goes ([`remove_progress`]).
    pub fn finish(&self) {
        remove_progress(&self.path);
    }
}

/// What marks a run's saved progress as whose it is.
#[derive(Serialize, Deserialize)]
struct ProgressHeader<F> {
    kind: String,
    scene_hash: String,
    #[serde(flatten)]
    fields: F,
}

/// Which run a progress file is of, read before its fields.
#[derive(Deserialize)]
struct ProgressMark {
    kind: Option<String>,
    scene_hash: Option<String>,
}

/// The progress of a long run (a pile's formation, a scoop, a plain run),
/// saved as it goes so that a stopped run continues: the world's state and
/// the run's own `fields`, marked with the run's `kind` and `scene_hash`.
/// Written atomically; logs `what` (where the run stands).
pub fn save_progress<F: Serialize>(
    path: &Path,
    state: &EngineState,
    kind: &str,
    scene_hash: &str,
    fields: &F,
    what: &str,
) -> Result<(), ScoopError> {
    let header = ProgressHeader {
        kind: kind.to_string(),
        scene_hash: scene_hash.to_string(),
        fields,
    };
    crate::output::write_atomic(path, &state.to_bytes(&encode(&header)?))?;
    log::info!("progress saved {what} to {}", path.display());
    Ok(())
}

/// The progress saved at `path` by [`save_progress`] for `kind` and
/// `scene_hash`, checked by `accept` (which says why it does not fit); none
/// where there is no file. A file of another kind, another scene, or one
/// `accept` refuses or that cannot be read is set aside with a warning:
/// the run starts from the beginning and overwrites it.
pub fn load_progress<F: DeserializeOwned, T>(
    path: &Path,
    kind: &str,
    scene_hash: &str,
    accept: impl FnOnce(EngineState, F) -> Result<T, String>,
) -> Option<T> {
    let bytes = std::fs::read(path).ok()?;
    let origin = path.display().to_string();
    let loaded = EngineState::from_bytes(&bytes, &origin)
        .map_err(|e| format!("unreadable ({e})"))
        .and_then(|(state, fields)| {
            let mark: ProgressMark =
                serde_json::from_value(fields.clone()).map_err(|e| format!("unreadable ({e})"))?;
            if mark.kind.as_deref() != Some(kind) || mark.scene_hash.as_deref() != Some(scene_hash)
            {
                return Err("the progress of another scene's run".into());
            }
            let fields: F = serde_json::from_value(fields)
                .map_err(|e| format!("not the progress this version of Scoop saves ({e})"))?;
            accept(state, fields)
        });
    match loaded {
        Ok(t) => Some(t),
        Err(why) => {
            log::warn!("{origin}: {why}; starting from the beginning");
            None
        }
    }
}

/// The run a progress file was saved for has finished: remove the file (a
/// warning, not an error, where it cannot be: the results are written).
pub fn remove_progress(path: &Path) {
    if let Err(e) = crate::output::ownership::remove_ours(path) {
        log::warn!("could not remove the saved progress: {e}");
    }
}
