//! Worlds side by side: K independent worlds of one structure stepped as
//! one, each kernel dispatched once for all of them. Each world keeps its
//! own coordinates (nothing is offset), contacts stay within a world, and
//! its sums, lists and list rebuilds are its own (`WORLDS` and `WorldStep`
//! in shaders/shared/types.wgsl), so a world's bits are those it has alone.

use super::buffers::BufferId;
use super::setup::*;
use super::state::{EngineState, join_pair_history, pair_history_bytes, split_pair_history};
use super::world::World;
use crate::error::EngineError;
use crate::gpu::GpuContext;
use crate::gpu::types::{Control, MAX_MESHES, WALL_SLOTS};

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
        if a.n_planes != b.n_planes {
            return Err(differs("planes", a.n_planes.into(), b.n_planes.into()));
        }
        let triangles_per_world = b.n_triangles / self.worlds;
        if a.n_triangles > triangles_per_world {
            return Err(differs(
                "triangles (at most)",
                a.n_triangles.into(),
                triangles_per_world.into(),
            ));
        }
        if a.history_width != b.history_width {
            return Err(differs(
                "history vec4s per contact (rolling model)",
                a.history_width.into(),
                b.history_width.into(),
            ));
        }
        if state.dt.to_bits() != self.dt.to_bits() {
            return Err(EngineError::Invalid(format!(
                "the saved particles were stepped with dt = {:.6e} s, this world uses {:.6e} s",
                state.dt, self.dt
            )));
        }
        let saved = |id: BufferId| {
            state.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state lacks buffer '{}'", id.name()))
            })
        };
        // the ids of world w are those alone plus w N: in the slots, in
        // the slot map (its index and its values), in the partners of the
        // pair histories
        let first = (w * n) as u32;
        let shift_words = |bytes: &[u8], every: usize, at: usize| -> Vec<u8> {
            let mut words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
            for k in (at..words.len()).step_by(every) {
                words[k] = words[k].wrapping_add(first);
            }
            bytemuck::cast_slice(&words).to_vec()
        };
        let write = |id: BufferId, bytes: &[u8]| -> Result<(), EngineError> {
            let per_world = bytes.len();
            let buf = &self.buffers[id];
            if !per_world.is_multiple_of(n) || ((w + 1) * per_world) as u64 > buf.size() {
                return Err(EngineError::Invalid(format!(
                    "saved buffer '{}' has {per_world} bytes, a world's share here {} of {}",
                    id.name(),
                    buf.size() / worlds as u64,
                    buf.size()
                )));
            }
            self.queue.write_buffer(buf, (w * per_world) as u64, bytes);
            Ok(())
        };
        for id in [
            BufferId::Pos,
            BufferId::Vel,
            BufferId::Omega,
            BufferId::RefPos,
        ] {
            write(id, &saved(id)?[..16 * n])?;
        }
        write(
            BufferId::BodyOffset,
            &saved(BufferId::BodyOffset)?[..16 * n],
        )?;
        write(BufferId::SlotMask, &saved(BufferId::SlotMask)?[..8 * n])?;
        write(
            BufferId::Ident,
            &shift_words(&saved(BufferId::Ident)?[..16 * n], 4, 0),
        )?;
        write(
            BufferId::SlotOf,
            &shift_words(&saved(BufferId::SlotOf)?[..4 * n], 1, 0),
        )?;
        // pair histories: the partner's id in the first vec4's w of a slot
        let hw = self.params.history_width as usize;
        let row = pair_history_bytes(1, self.params.history_width) as usize;
        let lo = saved(BufferId::ContactHist)?;
        let table = match state.saved(BufferId::ContactHistHi) {
            Some(hi) if hi.len() == lo.len() && lo.len() == n * row / 2 => {
                join_pair_history(lo, hi, row / 2)
            }
            _ => lo.to_vec(),
        };
        if table.len() != n * row {
            return Err(EngineError::Invalid(format!(
                "the saved pair histories have {} bytes, a world's here {}",
                table.len(),
                n * row
            )));
        }
        let table = shift_words(&table, 4 * hw, 3);
        if self.pair_history_split() {
            let (lo, hi) = split_pair_history(&table, row / 2);
            write(BufferId::ContactHist, &lo)?;
            write(BufferId::ContactHistHi, &hi)?;
        } else {
            write(BufferId::ContactHist, &table)?;
        }
        // wall histories: a triangle's key (past the planes') moves to
        // world w's triangles
        let wall = saved(BufferId::WallHist)?;
        let wall_row = 16 * WALL_SLOTS as usize * hw;
        if wall.len() != n * wall_row {
            return Err(EngineError::Invalid(format!(
                "the saved wall histories have {} bytes, a world's here {}",
                wall.len(),
                n * wall_row
            )));
        }
        let mut words: Vec<u32> = bytemuck::pod_collect_to_vec(wall);
        let tri_first = w as u32 * triangles_per_world;
        for k in (3..words.len()).step_by(4 * hw) {
            if words[k] > self.params.n_planes {
                words[k] += tri_first;
            }
        }
        write(BufferId::WallHist, bytemuck::cast_slice(&words))?;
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
