//! The pile a scoop starts from: its checkpoint, formed first where it is
//! missing, refused where it cannot serve.

use super::spec::LoadedScoop;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::pile::checkpoint;
use crate::scooping::summary::Formation;
use std::path::{Path, PathBuf};

/// Form the pile if its checkpoint is missing; returns whether it was
/// formed now, and its record if so. A checkpoint that is there but cannot serve this scoop is
/// refused ([`usable_checkpoint`]), never formed over.
pub fn ensure_checkpoint(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<Formation, ScoopError> {
    Ok(obtain_pile(ctx, loaded, true, on_pile_check)?.0)
}

/// The folder where a pile formed for a scoop writes its report, its
/// pictures and its progress: one of its own beside the checkpoint
/// (`<checkpoint stem>_formation/`), so that nothing there (a pile scene
/// copied beside its checkpoint, another pile's files) is written over.
pub fn formation_dir(checkpoint: &Path) -> PathBuf {
    let parent = checkpoint
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = checkpoint
        .file_stem()
        .map_or("pile".into(), |s| s.to_string_lossy().into_owned());
    parent.join(format!("{stem}_formation"))
}

/// The scoop's pile checkpoint, read and checked; `None` where there is no
/// file. A file that is there and cannot serve this scoop (not a
/// checkpoint, damaged, of another pile scene or another physics, a folder)
/// is an error that says what it is and how to form the right one: Scoop
/// never forms a pile over it.
pub fn usable_checkpoint(
    loaded: &LoadedScoop,
) -> Result<Option<checkpoint::PileCheckpoint>, ScoopError> {
    let path = &loaded.checkpoint;
    if path.symlink_metadata().is_err() {
        return Ok(None);
    }
    let form = format!(
        "form it with `scoop pile {} --out DIR` and set pile.checkpoint to DIR/{}, or move {} away and \
         run again to form the pile there",
        loaded.pile.origin,
        loaded.pile.scene.pile.checkpoint,
        path.display()
    );
    if path.is_dir() {
        return Err(ScoopError::StaleCheckpoint(format!(
            "the pile checkpoint {} is a folder, not a checkpoint file: {form}",
            path.display()
        )));
    }
    checkpoint::load(path, Some(&loaded.pile.source_hash))
        .map(Some)
        .map_err(|e| {
            ScoopError::StaleCheckpoint(format!("{e}. Scoop does not form a pile over it: {form}"))
        })
}

/// The pile a scoop starts from: its checkpoint when there is one (refused
/// when unusable), else, with `form`, formed now into the checkpoint's path
/// (its report in [`formation_dir`]); without `form` a missing checkpoint is
/// an error naming the command that forms it. Returns what was formed (as
/// in [`ensure_checkpoint`]) and the checkpoint.
pub(crate) fn obtain_pile(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    form: bool,
    on_pile_check: impl FnMut(f64, f64),
) -> Result<(Formation, checkpoint::PileCheckpoint), ScoopError> {
    if let Some(usable) = usable_checkpoint(loaded)? {
        return Ok((Formation::reused(), usable));
    }
    let dir = formation_dir(&loaded.checkpoint);
    if !form {
        return Err(ScoopError::StaleCheckpoint(format!(
            "no pile checkpoint at {}: form it first (`scoop pile {} --out DIR`, with pile.checkpoint set to \
             DIR/{}; or `scoop run` of this scene, which forms it there), or pass --form-pile",
            loaded.checkpoint.display(),
            loaded.pile.origin,
            loaded.pile.scene.pile.checkpoint
        )));
    }
    log::info!(
        "no pile checkpoint at {}: forming the pile of {} first (its report into {})",
        loaded.checkpoint.display(),
        loaded.pile.origin,
        dir.display()
    );
    let report = crate::pile::build::form_pile_to(
        ctx,
        &loaded.pile,
        &dir,
        &loaded.checkpoint,
        on_pile_check,
    )?;
    if !report.formation.settled {
        log::warn!(
            "the pile did not settle (mean kinetic energy {:.3e} J per particle); the scoop starts from the state reached",
            report.formation.mean_kinetic_energy_j
        );
    }
    let formed = checkpoint::load(&loaded.checkpoint, Some(&loaded.pile.source_hash))?;
    Ok((
        Formation {
            formed_now: true,
            pile: Some(report.summary),
        },
        formed,
    ))
}
