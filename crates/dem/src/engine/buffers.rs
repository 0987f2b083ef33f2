//! Every GPU buffer of a world, from one table: its id, the name the
//! kernels' WGSL binds it by, and its wgpu label. Host code indexes the
//! world's buffers by [`BufferId`], so that a misspelt buffer does not
//! compile; the kernels are bound by their reflected binding names through
//! [`BufferId::from_name`], and a test without an adapter
//! (`tests/shaders.rs`) checks every kernel's bindings against the table.

macro_rules! buffer_table {
    ($($(#[doc = $doc:literal])* $id:ident => $name:literal, $label:literal;)*) => {
        /// A buffer of the world, one per WGSL binding name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum BufferId {
            $($(#[doc = $doc])* $id,)*
        }

        impl BufferId {
            /// Every buffer, in the order the world creates them (and
            /// indexes them: `ALL[id as usize] == id`).
            pub const ALL: &'static [BufferId] = &[$(BufferId::$id),*];

            /// The name the kernels' WGSL binds the buffer by, and the one a
            /// saved state keeps it under.
            pub const fn name(self) -> &'static str {
                match self {
                    $(BufferId::$id => $name,)*
                }
            }

            /// The label wgpu reports the buffer by (in validation errors
            /// and GPU captures).
            pub const fn label(self) -> &'static str {
                match self {
                    $(BufferId::$id => $label,)*
                }
            }

            /// The buffer a WGSL binding of this name is bound to.
            pub fn from_name(name: &str) -> Option<Self> {
                match name {
                    $($name => Some(BufferId::$id),)*
                    _ => None,
                }
            }
        }
    };
}

buffer_table! {
    /// The uniform parameters every kernel reads (`SimParams`).
    Params => "params", "scoop.params";
    /// The control block: step counters, the rebuild flag, the counters
    /// read back at each batch, the first error.
    Control => "control", "scoop.control";
    /// Contact constants of each pair of materials, n x n.
    Pairs => "pairs", "scoop.pairs";
    Planes => "planes", "scoop.planes";
    /// Each mesh's material, triangle range and torque reference.
    Meshes => "meshes", "scoop.meshes";
    /// The meshes' triangles in their own frames, three vertices each.
    TriLocal => "tri_local", "scoop.tri_local";
    /// The mesh of each triangle.
    TriMesh => "tri_mesh", "scoop.tri_mesh";
    /// The triangles placed at the step's poses (the mesh index in w of the
    /// first vertex).
    TriWorld => "tri_world", "scoop.tri_world";
    /// Particle centre (xyz) and radius (w), in memory order.
    Pos => "pos", "scoop.pos";
    /// Particle velocity (xyz) and inverse mass (w).
    Vel => "vel", "scoop.vel";
    /// Particle angular velocity (xyz) and inverse moment of inertia (w).
    Omega => "omega", "scoop.omega";
    /// Original id, material, clump and mass share of each particle.
    Ident => "ident", "scoop.ident";
    /// Each clump's first component (original id) and component count.
    ClumpInfo => "clump_info", "clump_info";
    /// Each clump's principal moments of inertia (xyz) and mass (w).
    ClumpMass => "clump_mass", "clump_mass";
    /// Per original particle id: its centre in its clump's body frame.
    BodyOffset => "body_offset", "body_offset";
    ClumpPos => "clump_pos", "clump_pos";
    ClumpVel => "clump_vel", "clump_vel";
    /// Each clump's body-to-world rotation.
    ClumpQuat => "clump_quat", "clump_quat";
    /// Each clump's angular momentum in the body frame.
    ClumpMomentum => "clump_momentum", "clump_momentum";
    /// Per original particle id: its slot in the particle arrays.
    SlotOf => "slot_of", "slot_of";
    /// Centres at the last neighbour-list build (the skin's reference).
    RefPos => "ref_pos", "ref_pos";
    /// Force and torque on each particle, accumulated over a step.
    Load => "load", "load";
    PosScratch => "pos_scratch", "pos_scratch";
    VelScratch => "vel_scratch", "vel_scratch";
    OmegaScratch => "omega_scratch", "omega_scratch";
    IdentScratch => "ident_scratch", "ident_scratch";
    /// The grid cell of each particle.
    ParticleCell => "particle_cell", "particle_cell";
    /// The memory order before the last sort.
    SortedOld => "sorted_old", "sorted_old";
    /// Each cell's first particle (the prefix scan of the counts).
    CellStart => "cell_start", "cell_start";
    CellFill => "cell_fill", "cell_fill";
    /// Each particle's neighbour count and entries.
    NbrList => "nbr_list", "nbr_list";
    /// Pair contact histories by original id (the lower half where the
    /// table is split).
    ContactHist => "contact_hist", "contact_hist";
    /// The upper half of the pair histories where one table would outgrow a
    /// binding (16 bytes otherwise).
    ContactHistHi => "contact_hist_hi", "contact_hist_hi";
    /// The triangles binned into each cell: its count, then its cursor.
    TriCellFill => "tri_cell_fill", "tri_cell_fill";
    /// Each cell's first binned triangle (n_cells + 1: the last is the end).
    TriCellStart => "tri_cell_start", "tri_cell_start";
    /// The binned triangles, cell by cell, ascending within a cell.
    TriBinned => "tri_binned", "tri_binned";
    /// Each particle's candidate walls.
    WallCand => "wall_cand", "wall_cand";
    /// Each particle's touching candidates at the step (wall_forces' scratch).
    WallTouching => "wall_touching", "wall_touching";
    /// Wall contact histories by original id.
    WallHist => "wall_hist", "wall_hist";
    /// The occupied pair (x) and wall (y) history slots by original id.
    SlotMask => "slot_mask", "slot_mask";
    /// The triangles at the last list build (the skin's reference).
    TriRef => "tri_ref", "tri_ref";
    /// Each mesh's pose at each step of the batch.
    MeshPose => "mesh_pose", "mesh_pose";
    /// The mesh wrenches summed by workgroup.
    WrenchPartial => "wrench_partial", "wrench_partial";
    /// Each mesh's wrench at each step of the batch (read back).
    WrenchSeries => "wrench_series", "wrench_series";
    /// Per particle: near a wall at the last list build?
    WallFlag => "wall_flag", "wall_flag";
    /// The particles near a wall, ascending.
    WallParticles => "wall_particles", "wall_particles";
    /// The full sizes of the rebuild's dispatches, by slot.
    RebuildArgsFull => "rebuild_args_full", "scoop.rebuild_args_full";
    /// The rebuild's indirect arguments (full or zero, as step_begin decides).
    RebuildArgs => "rebuild_args", "scoop.rebuild_args";
    /// wall_forces' indirect arguments, written by wall_list.
    WallArgs => "wall_args", "scoop.wall_args";
    /// Each world's part of the step (`WorldStep`): its rebuild, its sort
    /// shift and its first workgroup of wall_forces.
    WorldSteps => "worlds", "scoop.worlds";
}

impl BufferId {
    /// How many buffers a world holds.
    pub const COUNT: usize = Self::ALL.len();
}

/// The world's buffers, one per [`BufferId`], indexed by it.
pub(super) struct BufferTable {
    buffers: [wgpu::Buffer; BufferId::COUNT],
}

impl BufferTable {
    /// Every buffer, created by `create` in the order of [`BufferId::ALL`].
    pub(super) fn new(mut create: impl FnMut(BufferId) -> wgpu::Buffer) -> Self {
        Self {
            buffers: std::array::from_fn(|i| create(BufferId::ALL[i])),
        }
    }

    /// Every buffer, in the order of [`BufferId::ALL`].
    pub(super) fn iter(&self) -> impl Iterator<Item = &wgpu::Buffer> {
        self.buffers.iter()
    }
}

impl std::ops::Index<BufferId> for BufferTable {
    type Output = wgpu::Buffer;

    fn index(&self, id: BufferId) -> &wgpu::Buffer {
        &self.buffers[id as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::BufferId;

    #[test]
    fn ids_index_the_table_and_names_find_their_ids() {
        for (i, &id) in BufferId::ALL.iter().enumerate() {
            assert_eq!(id as usize, i, "{id:?}");
            assert_eq!(BufferId::from_name(id.name()), Some(id));
            assert!(
                id.label() == id.name() || id.label() == format!("scoop.{}", id.name()),
                "{id:?}: label {}",
                id.label()
            );
        }
        let mut names: Vec<&str> = BufferId::ALL.iter().map(|id| id.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), BufferId::COUNT, "a name given twice");
        assert_eq!(BufferId::from_name("no_such_buffer"), None);
    }
}
