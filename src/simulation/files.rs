//! The per-interval extras of a plain run: VTK files and cross-section PNGs.

use crate::engine::{ParticleState, World};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::snapshot::{SectionView, SnapshotRenderer};
use crate::scene::LoadedScene;
use std::path::{Path, PathBuf};

/// Which extras a run writes at every output interval.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntervalExtras {
    /// `DIR/vtk/step_<n>.vtp` (particles) and the walls
    pub vtk: bool,
    /// `DIR/snapshots/t_<n>.png`: the section through the pile
    pub snapshots: bool,
}

/// The extras' folders and the renderer of the snapshots.
pub struct IntervalFiles {
    vtk: Option<PathBuf>,
    snapshots: Option<(PathBuf, SnapshotRenderer, SectionView)>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ScoopError + '_ {
    move |source| ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

impl IntervalFiles {
    /// Makes the folders the extras go to before the first step: a file in
    /// their place is refused before any work.
    pub fn new(
        ctx: &GpuContext,
        loaded: &LoadedScene,
        out: &Path,
        extras: IntervalExtras,
    ) -> Result<Self, ScoopError> {
        let snapshots = if extras.snapshots {
            let s = &loaded.scene;
            let (y0, half) = loaded.scene.section_plane();
            let window = [
                s.domain.min_m[0],
                s.domain.max_m[0],
                s.domain.min_m[2],
                s.domain.max_m[2],
            ];
            let view = SectionView::new(y0, half, window, 1000, 1.0);
            let dir = out.join("snapshots");
            std::fs::create_dir_all(&dir).map_err(io(&dir))?;
            Some((dir, SnapshotRenderer::new(ctx)?, view))
        } else {
            None
        };
        let vtk = extras.vtk.then(|| out.join("vtk"));
        if let Some(dir) = &vtk {
            std::fs::create_dir_all(dir).map_err(|e| {
                ScoopError::Invalid(format!(
                    "cannot create the VTK folder {} (--vtk): {e}; move what is there or choose another --out",
                    dir.display()
                ))
            })?;
        }
        Ok(Self { vtk, snapshots })
    }

    /// This interval's files.
    pub fn write(
        &mut self,
        ctx: &GpuContext,
        world: &World,
        particles: &[ParticleState],
    ) -> Result<(), ScoopError> {
        let step = world.steps_done();
        if let Some(dir) = &self.vtk {
            crate::output::vtk::write_world_vtk(dir, &format!("step_{step:08}"), particles, world)?;
        }
        if let Some((dir, renderer, view)) = &mut self.snapshots {
            let outlines = crate::output::section::wall_outlines(world, view.y0, view.window);
            let shot = renderer.render(ctx, particles, view, &outlines, world.time())?;
            crate::output::snapshot::save_png(&shot, &dir.join(format!("t_{step:08}.png")))?;
        }
        Ok(())
    }
}
