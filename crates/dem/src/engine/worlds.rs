//! Worlds side by side: K independent worlds of one structure stepped as
//! one, each kernel dispatched once for all of them. Each world keeps its
//! own coordinates (nothing is offset), contacts stay within a world, and
//! its sums, lists and list rebuilds are its own (`WORLDS` and `WorldStep`
//! in shaders/shared/types.wgsl), so a world's bits are those it has alone.

use super::setup::*;
use super::world::World;
use crate::error::EngineError;
use crate::gpu::GpuContext;
use crate::gpu::types::MAX_MESHES;

/// The most worlds one engine steps side by side (`MAX_WORLDS` of
/// shaders/shared/step_begin_body.wgsl: one workgroup word each).
pub const MAX_WORLDS: usize = 64;

impl World {
    /// Worlds side by side, from setups of one structure: the same number
    /// of particles, the same planes, materials, domain, grid, time step and
    /// models, and meshes of the same triangle counts (their shapes and
    /// motions, and the particles' states, are each world's own). World `w`
    /// then holds particles `w N .. (w + 1) N` (ids as
    /// [`World::read_particles`] gives them) and meshes `w M .. (w + 1) M`
    /// (as [`super::Advance::wrenches`] gives them). Not yet: clumps,
    /// particles released during the run.
    pub fn new_batch(ctx: &GpuContext, setups: Vec<WorldSetup>) -> Result<Self, EngineError> {
        let worlds = setups.len();
        let combined = combine(setups)?;
        Self::build(ctx, combined, worlds as u32)
    }

    /// How many worlds this engine steps side by side.
    pub fn worlds(&self) -> u32 {
        self.worlds
    }
}

/// One setup holding every world's particles and meshes in world order,
/// the shared rest from the first, after checking that the worlds are of
/// one structure.
fn combine(setups: Vec<WorldSetup>) -> Result<WorldSetup, EngineError> {
    if setups.is_empty() || setups.len() > MAX_WORLDS {
        return Err(EngineError::Invalid(format!(
            "{} worlds side by side: give 1 to {MAX_WORLDS}",
            setups.len()
        )));
    }
    let first = &setups[0];
    let n = first.particles.len();
    let m = first.meshes.len();
    if m > MAX_MESHES as usize {
        return Err(EngineError::Invalid(format!(
            "{m} meshes a world: at most {MAX_MESHES} are supported; merge some meshes"
        )));
    }
    for (w, s) in setups.iter().enumerate() {
        let differs = |what: &str| {
            EngineError::Invalid(format!(
                "world {w} differs from world 0 in its {what}: worlds side by side share one structure"
            ))
        };
        if s.particles.len() != n {
            return Err(differs("particle count"));
        }
        if !s.clumps.is_empty() {
            return Err(EngineError::Invalid(format!(
                "world {w} has clumps: worlds side by side hold spheres only (for now)"
            )));
        }
        if !s.release_s.is_empty() {
            return Err(EngineError::Invalid(format!(
                "world {w} releases particles during the run: worlds side by side start with all of \
                 theirs (for now)"
            )));
        }
        let planes_same = s.planes.len() == first.planes.len()
            && s.planes.iter().zip(&first.planes).all(|(a, b)| {
                a.point == b.point && a.normal == b.normal && a.material == b.material
            });
        if !planes_same {
            return Err(differs("planes"));
        }
        let meshes_same = s.meshes.len() == m
            && s.meshes
                .iter()
                .zip(&first.meshes)
                .all(|(a, b)| a.triangles.len() == b.triangles.len());
        if !meshes_same {
            return Err(differs("meshes' triangle counts"));
        }
        if s.materials != first.materials || s.pairs != first.pairs {
            return Err(differs("materials"));
        }
        if s.domain_min != first.domain_min
            || s.domain_max != first.domain_max
            || s.periodic != first.periodic
        {
            return Err(differs("domain"));
        }
        if s.dt != first.dt
            || s.skin != first.skin
            || s.gravity != first.gravity
            || s.max_neighbours != first.max_neighbours
            || s.rolling != first.rolling
            || s.runaway_speed != first.runaway_speed
        {
            return Err(differs("time step, skin, gravity or models"));
        }
        let r_max = |s: &WorldSetup| s.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        if r_max(s) != r_max(first) {
            // the grid's cell follows the largest radius
            return Err(differs("largest particle radius"));
        }
    }
    let mut setups = setups.into_iter();
    let mut combined = setups.next().expect("one world at least");
    for s in setups {
        combined.particles.extend(s.particles);
        combined.meshes.extend(s.meshes);
    }
    Ok(combined)
}
