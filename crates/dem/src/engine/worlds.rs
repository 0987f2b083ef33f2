//! Worlds side by side: K independent worlds of one structure stepped as
//! one, each kernel dispatched once for all of them. Each world keeps its
//! own coordinates (nothing is offset), contacts stay within a world, and
//! its sums, lists and list rebuilds are its own (`WORLDS` and `WorldStep`
//! in shaders/shared/types.wgsl), so a world's bits are those it has alone.

use super::buffers::BufferId;
use super::setup::*;
use super::state::EngineState;
use super::world::World;
use crate::error::EngineError;
use crate::gpu::GpuContext;
use crate::gpu::types::{Control, MAX_MESHES};
use glam::DVec3;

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
        let runaway: Vec<f64> = setups.iter().map(|s| s.runaway_speed).collect();
        let combined = combine(setups)?;
        let mut world = Self::build(ctx, combined, worlds as u32)?;
        for (w, speed) in runaway.into_iter().enumerate() {
            world.set_runaway_speed(w, speed);
        }
        Ok(world)
    }

    /// World `w`'s runaway speed (m/s): a particle faster than this stops
    /// the world (each world's own: a world that takes another's place
    /// brings its own, [`WorldSetup::runaway_speed`]).
    pub fn set_runaway_speed(&mut self, w: usize, speed: f64) {
        self.runaway_speeds[w] = speed;
        let size = std::mem::size_of::<crate::gpu::types::WorldStep>();
        self.queue.write_buffer(
            &self.buffers[BufferId::WorldSteps],
            (w * size + std::mem::offset_of!(crate::gpu::types::WorldStep, runaway_speed)) as u64,
            bytemuck::bytes_of(&(speed as f32)),
        );
    }

    /// How many worlds this engine steps side by side.
    pub fn worlds(&self) -> u32 {
        self.worlds
    }

    /// The meshes each world holds (world `w`'s are `w M .. (w + 1) M`).
    pub fn meshes_per_world(&self) -> usize {
        self.meshes.len() / self.worlds as usize
    }

    /// The particles each world holds (world `w`'s are `w N .. (w + 1) N`).
    pub fn particles_per_world(&self) -> u32 {
        self.n_particles / self.worlds
    }

    /// The world mesh `m` belongs to.
    pub fn world_of_mesh(&self, m: usize) -> usize {
        m / self.meshes_per_world().max(1)
    }

    /// World `w`'s own step count: the engine's, unless the world was
    /// started again part way ([`World::restore_world_particles`]).
    pub fn world_steps(&self, w: usize) -> u64 {
        self.step.wrapping_add_signed(self.world_origin[w])
    }

    /// World `w`'s own time, s (its meshes move on it).
    pub fn world_time(&self, w: usize) -> f64 {
        self.world_steps(w) as f64 * self.dt
    }

    /// Start world `w` of worlds side by side again from the particles of
    /// `state`, a state of one world alone with the structure of each of
    /// these (a settled pile, say), while the other worlds go on: what
    /// [`World::restore_particles`] does for a world alone, into world
    /// `w`'s share of the buffers, its ids and partner ids moved to world
    /// `w`'s, and world `w`'s clock set to the state's step. Its meshes
    /// keep their motions (set them with [`World::set_motion`]), its
    /// failure is forgotten. From here world `w` steps, bit for bit, as a
    /// world alone started from `state` would.
    pub fn restore_world_particles(
        &mut self,
        w: usize,
        state: &EngineState,
    ) -> Result<(), EngineError> {
        let worlds = self.worlds as usize;
        if w >= worlds {
            return Err(EngineError::Invalid(format!(
                "world {w}: this engine has {worlds} worlds side by side"
            )));
        }
        let n = self.particles_per_world() as usize;
        let (a, b) = (&state.params, &self.params);
        let differs = |what: &str, saved: u64, here: u64| {
            EngineError::Invalid(format!(
                "the saved particles do not fit world {w}: {what} {saved} saved, {here} a world here"
            ))
        };
        if a.n_particles as usize != n {
            return Err(differs("particles", a.n_particles.into(), n as u64));
        }
        if a.clumps[0] != 0 {
            return Err(EngineError::Invalid(format!(
                "the saved particles of world {w} are in {} clumps: worlds side by side hold spheres only (for now)",
                a.clumps[0]
            )));
        }
        let triangles_per_world = b.n_triangles / self.worlds;
        self.check_particles_fit(state, &format!("world {w}"), triangles_per_world)?;
        let saved = |id: BufferId| {
            state.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state lacks buffer '{}'", id.name()))
            })
        };
        // the particles' share of the buffers, with the ids, the slot map,
        // the pair partners and the wall-history triangle keys of world w
        let shift = self.world_shift(w);
        for id in [
            BufferId::Pos,
            BufferId::Vel,
            BufferId::Omega,
            BufferId::RefPos,
            BufferId::BodyOffset,
            BufferId::SlotMask,
            BufferId::Ident,
            BufferId::SlotOf,
            BufferId::WallHist,
        ] {
            let size = self.buffers[id].size() as usize;
            let bytes = saved(id)?;
            // a world's rows (the buffer may be padded to 16 bytes)
            let share = size / (worlds * n) * n;
            if !super::state::fits_padded(share, bytes.len()) {
                return Err(EngineError::Invalid(format!(
                    "saved buffer '{}' has {} bytes, a world's share here {share}",
                    id.name(),
                    bytes.len()
                )));
            }
            let bytes = shift.apply(id, &bytes[..share], n);
            self.queue
                .write_buffer(&self.buffers[id], (w * share) as u64, &bytes);
        }
        self.write_world_pair_history(w, state, shift)?;
        let control = Control {
            force_rebuild: 1,
            step_total: state.step as u32,
            error_particle: u32::MAX,
            error_step: u32::MAX,
            ..Default::default()
        };
        let size = std::mem::size_of::<Control>();
        self.queue.write_buffer(
            &self.buffers[BufferId::Control],
            (w * size) as u64,
            bytemuck::bytes_of(&control),
        );
        self.queue.submit([]);
        self.world_origin[w] = state.step as i64 - self.step as i64;
        self.world_failures[w] = None;
        Ok(())
    }
}

/// What worlds side by side share, and the shapes of a world's meshes:
/// worlds of one structure can step side by side ([`World::new_batch`]);
/// a setup of the same shape as a world's can take its place part way
/// ([`World::restore_world_particles`] and [`World::set_motion`]: its
/// particles' state and its meshes' motions are its own, nothing else).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldShape {
    particles: usize,
    clumps: usize,
    releases: usize,
    planes: Vec<(DVec3, DVec3, u32)>,
    mesh_triangle_counts: Vec<usize>,
    mesh_shapes: Vec<MeshShape>,
    materials: Vec<crate::physics::Material>,
    pairs: Vec<crate::physics::ContactParams>,
    domain: (DVec3, DVec3, [bool; 3]),
    stepping: (f64, f64, DVec3, u32, RollingModel),
    /// the grid's cell follows the largest radius
    largest_radius: f64,
}

/// A mesh as a world's shape holds it: all of it but its motion.
#[derive(Debug, Clone, PartialEq)]
struct MeshShape {
    material: u32,
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    torque_reference: DVec3,
}

impl WorldShape {
    pub fn of(s: &WorldSetup) -> Self {
        Self {
            particles: s.particles.len(),
            clumps: s.clumps.len(),
            releases: s.release_s.len(),
            planes: s
                .planes
                .iter()
                .map(|p| (p.point, p.normal, p.material))
                .collect(),
            mesh_triangle_counts: s.meshes.iter().map(|m| m.triangles.len()).collect(),
            mesh_shapes: s
                .meshes
                .iter()
                .map(|m| MeshShape {
                    material: m.material,
                    vertices: m.vertices.clone(),
                    triangles: m.triangles.clone(),
                    torque_reference: m.torque_reference,
                })
                .collect(),
            materials: s.materials.clone(),
            pairs: s.pairs.clone(),
            domain: (s.domain_min, s.domain_max, s.periodic),
            stepping: (s.dt, s.skin, s.gravity, s.max_neighbours, s.rolling),
            largest_radius: s.particles.iter().map(|p| p.radius).fold(0.0, f64::max),
        }
    }

    /// What of a world's structure differs between the two (worlds side by
    /// side need none), by name; their meshes' shapes may differ.
    pub fn structure_differs(&self, other: &Self) -> Option<&'static str> {
        if self.particles != other.particles {
            Some("particle count")
        } else if self.clumps != other.clumps || self.releases != other.releases {
            Some("clumps or particles released during the run")
        } else if self.planes != other.planes {
            Some("planes")
        } else if self.mesh_triangle_counts != other.mesh_triangle_counts {
            Some("meshes' triangle counts")
        } else if self.materials != other.materials || self.pairs != other.pairs {
            Some("materials")
        } else if self.domain != other.domain {
            Some("domain")
        } else if self.stepping != other.stepping {
            Some("time step, skin, gravity or models")
        } else if self.largest_radius != other.largest_radius {
            Some("largest particle radius")
        } else {
            None
        }
    }

    /// What differs between the two, by name, their meshes' shapes too
    /// (one world can then not take the other's place).
    pub fn differs(&self, other: &Self) -> Option<&'static str> {
        self.structure_differs(other).or_else(|| {
            (self.mesh_shapes != other.mesh_shapes).then_some("meshes' shapes or materials")
        })
    }

    /// Why worlds of this shape cannot step side by side, if they cannot.
    pub fn refused_side_by_side(&self) -> Option<String> {
        if self.clumps > 0 {
            Some("clumps: worlds side by side hold spheres only (for now)".into())
        } else if self.releases > 0 {
            Some(
                "particles released during the run: worlds side by side start with all of theirs (for now)"
                    .into(),
            )
        } else if self.mesh_triangle_counts.len() > MAX_MESHES as usize {
            Some(format!(
                "{} meshes a world: at most {MAX_MESHES} are supported; merge some meshes",
                self.mesh_triangle_counts.len()
            ))
        } else {
            None
        }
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
    let first = WorldShape::of(&setups[0]);
    for (w, s) in setups.iter().enumerate() {
        let shape = WorldShape::of(s);
        if let Some(why) = shape.refused_side_by_side() {
            return Err(EngineError::Invalid(format!("world {w} has {why}")));
        }
        if let Some(what) = shape.structure_differs(&first) {
            return Err(EngineError::Invalid(format!(
                "world {w} differs from world 0 in its {what}: worlds side by side share one structure"
            )));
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
