//! Pile checkpoints: the settled pile's complete engine state (positions,
//! velocities, spins, contact histories, materials through the scene) and
//! the scene it came from, in one file. Any number of scoops start from it.

use crate::engine::{EngineState, World};
use crate::error::ScoopError;
use crate::scene::LoadedScene;
use serde::{Deserialize, Serialize};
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

/// What a pile checkpoint says of itself beside the engine state.
#[derive(Debug, Serialize, Deserialize)]
struct PileHeader {
    /// "pile"
    kind: String,
    scene_hash: String,
    /// the pile scene, as JSON
    scene: serde_json::Value,
    time_s: f64,
    #[serde(default)]
    adapter: String,
}

fn encode<T: Serialize>(fields: &T) -> Result<serde_json::Value, ScoopError> {
    serde_json::to_value(fields)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode a checkpoint: {e}")))
}

/// Save the world's state with its scene, atomically.
pub fn save(path: &Path, world: &World, loaded: &LoadedScene) -> Result<(), ScoopError> {
    let state = world.save_state()?;
    let header = PileHeader {
        kind: "pile".into(),
        scene_hash: loaded.source_hash.clone(),
        scene: encode(&loaded.scene)?,
        time_s: world.time(),
        adapter: world.adapter().to_string(),
    };
    crate::output::write_atomic(path, &state.to_bytes(&encode(&header)?))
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
    let header: PileHeader = serde_json::from_value(extra)
        .map_err(|e| ScoopError::Invalid(format!("{origin}: not a pile checkpoint ({e})")))?;
    if header.kind != "pile" {
        return Err(ScoopError::Invalid(format!(
            "{origin}: not a pile checkpoint"
        )));
    }
    let scene_hash = header.scene_hash;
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
    if let Some(Ok(model)) = header
        .scene
        .get("rolling_model")
        .map(|m| serde_json::from_value::<crate::scene::RollingModel>(m.clone()))
    {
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
        scene: header.scene,
        scene_hash,
        time_s: header.time_s,
    })
}
