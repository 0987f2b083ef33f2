//! Pile checkpoints: the settled pile's complete engine state (positions,
//! velocities, spins, contact histories, materials through the scene) and
//! the scene it came from, in one file. Any number of scoops start from it.

use crate::engine::{EngineState, World};
use crate::error::ScoopError;
use crate::scene::LoadedScene;
use std::path::Path;

/// What a checkpoint file holds.
pub struct PileCheckpoint {
    pub state: EngineState,
    /// the scene the pile was formed from, as JSON
    pub scene: serde_json::Value,
    /// hash of the scene file's text
    pub scene_hash: String,
    pub time_s: f64,
}

/// Save the world's state with its scene, atomically.
pub fn save(path: &Path, world: &World, loaded: &LoadedScene) -> Result<(), ScoopError> {
    let state = world.save_state()?;
    let extra = serde_json::json!({
        "kind": "pile",
        "scene_hash": loaded.source_hash,
        "scene": serde_json::to_value(&loaded.scene).map_err(|e| ScoopError::Invalid(e.to_string()))?,
        "time_s": world.time(),
        "adapter": world.adapter(),
    });
    crate::output::write_atomic(path, &state.to_bytes(&extra))
}

/// Load a checkpoint; with `expected_hash`, refuse one formed from another scene.
pub fn load(path: &Path, expected_hash: Option<&str>) -> Result<PileCheckpoint, ScoopError> {
    let origin = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ScoopError::Io {
        path: origin.clone(),
        source,
    })?;
    parse(&bytes, &origin, expected_hash)
}

/// A checkpoint from its bytes ([`load`] without the file; `origin` names
/// it in messages).
pub fn parse(
    bytes: &[u8],
    origin: &str,
    expected_hash: Option<&str>,
) -> Result<PileCheckpoint, ScoopError> {
    let origin = origin.to_string();
    let (state, extra) = EngineState::from_bytes(bytes, &origin)?;
    if extra["kind"] != "pile" {
        return Err(ScoopError::Invalid(format!(
            "{origin}: not a pile checkpoint"
        )));
    }
    let scene_hash = extra["scene_hash"].as_str().unwrap_or_default().to_string();
    if let Some(expected) = expected_hash
        && expected != scene_hash
    {
        return Err(ScoopError::StaleCheckpoint(format!(
            "{origin}: this checkpoint was formed from another scene (scene hash {scene_hash}, expected {expected}); \
             form the pile again with `scoop pile` or name the right checkpoint"
        )));
    }
    // The scene names the rolling model; the state says which physics formed
    // the pile. A pile of an older Scoop whose `constant_torque` braked each
    // particle's own spin is stale for today's `constant_torque`.
    let formed_with = state.params.grid_dims[3];
    if let Ok(model) = serde_json::from_value::<crate::scene::RollingModel>(
        extra["scene"]["rolling_model"].clone(),
    ) {
        let model = crate::setup::engine_rolling(model);
        let expected = model.code();
        if formed_with != expected {
            return Err(ScoopError::StaleCheckpoint(format!(
                "{origin}: this pile was formed with another rolling model than its scene's \"{}\" now means \
                 (state code {formed_with}, expected {expected}: an older Scoop's constant_torque braked each \
                 particle's own spin); form the pile again with `scoop pile`, or set \
                 \"rolling_model\": \"constant_torque_own_spin\" in the pile scene to keep the old physics",
                model.name()
            )));
        }
    }
    Ok(PileCheckpoint {
        state,
        scene: extra["scene"].clone(),
        scene_hash,
        time_s: extra["time_s"].as_f64().unwrap_or(0.0),
    })
}

/// The progress of a long run (a pile's formation, a scoop), saved as it
/// goes so that a stopped run continues: the world's state and the run's
/// own `fields`, marked with the run's `kind` and `scene_hash`. Written
/// atomically; logs `what` (where the run stands).
pub fn save_progress(
    path: &Path,
    world: &World,
    kind: &str,
    scene_hash: &str,
    mut fields: serde_json::Value,
    what: &str,
) -> Result<(), ScoopError> {
    let state = world.save_state()?;
    fields["kind"] = kind.into();
    fields["scene_hash"] = scene_hash.into();
    crate::output::write_atomic(path, &state.to_bytes(&fields))?;
    log::info!("progress saved {what} to {}", path.display());
    Ok(())
}

/// The progress saved at `path` by [`save_progress`] for `kind` and
/// `scene_hash`, checked by `accept` (which says why it does not fit); none
/// where there is no file. A file of another kind, another scene, or one
/// `accept` refuses or that cannot be read is set aside with a warning:
/// the run starts from the beginning and overwrites it.
pub fn load_progress<T>(
    path: &Path,
    kind: &str,
    scene_hash: &str,
    accept: impl FnOnce(EngineState, &serde_json::Value) -> Result<T, String>,
) -> Option<T> {
    let bytes = std::fs::read(path).ok()?;
    let origin = path.display().to_string();
    let loaded = EngineState::from_bytes(&bytes, &origin)
        .map_err(|e| format!("unreadable ({e})"))
        .and_then(|(state, fields)| {
            if fields["kind"] != kind || fields["scene_hash"].as_str() != Some(scene_hash) {
                return Err("the progress of another scene's run".into());
            }
            accept(state, &fields)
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
