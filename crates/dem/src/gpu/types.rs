//! Host mirrors of the structs in `shaders/shared/types.wgsl`, one each, with
//! the same names and field order and explicit padding. `tests/layout.rs`
//! reflects the WGSL with naga and checks every offset and size against these.

use bytemuck::{Pod, Zeroable};

/// Workgroup size of the per-particle, per-cell and per-triangle kernels.
pub const WG: u32 = 64;
/// Workgroup size (and block length) of the prefix scan.
pub const SCAN_WG: u32 = 256;
/// Most meshes one scene may hold.
pub const MAX_MESHES: u32 = 8;
/// Most planes one scene may hold (with the triangle candidates, a particle's
/// wall contacts are indexed by the bits of a u32 in `wall_forces`).
pub const MAX_PLANES: u32 = 16;
/// Triangle candidates kept per particle at a list build.
/// The fewest wall candidates kept per particle (the kernels'
/// `WALL_CANDIDATES` default); a world keeps more where its meshes need
/// them (`World::wall_candidates`).
pub const MIN_WALL_CANDIDATES: u32 = 16;
/// Wall contacts with history a particle can hold at once.
pub const WALL_SLOTS: u32 = 8;
/// Meshes one particle may touch at once with its reaction on each read back
/// (a box corner built of meshes is three).
pub const MESH_SHARES: u32 = 3;
/// Pair contacts with tangential history a particle can hold at once (its
/// history table, kept by original id; see `shaders/shared/types.wgsl`).
pub const CONTACT_SLOTS: u32 = 16;
/// Neighbour-list entry: "this pair touched on the last step".
pub const IN_CONTACT: u32 = 0x8000_0000;
/// Neighbour-list entry: the contact's slot is `(entry >> SLOT_SHIFT) & SLOT_BITS`.
pub const SLOT_SHIFT: u32 = 27;
pub const SLOT_BITS: u32 = 0xf;
/// Neighbour-list entry: the partner's index (27 bits).
pub const INDEX_MASK: u32 = 0x07ff_ffff;
/// `Control::error_code` values.
pub const ERR_NAN: u32 = 1;
pub const ERR_ESCAPED: u32 = 2;
pub const ERR_RUNAWAY: u32 = 3;
pub const ERR_WALL_TOUCH: u32 = 4;
/// More triangle-bin entries than the world bounded (shaders/tri_bin_scan.wgsl).
pub const ERR_TRI_BINS: u32 = 5;

/// Layout description used by the layout test: (WGSL struct name, size, fields).
pub trait GpuLayout {
    const WGSL_NAME: &'static str;
    fn field_offsets() -> Vec<(&'static str, usize)>;
}

macro_rules! gpu_layout {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl GpuLayout for $ty {
            const WGSL_NAME: &'static str = stringify!($ty);
            fn field_offsets() -> Vec<(&'static str, usize)> {
                vec![$((stringify!($field), core::mem::offset_of!($ty, $field))),*]
            }
        }
    };
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct SimParams {
    pub n_particles: u32,
    pub n_cells: u32,
    pub n_planes: u32,
    pub n_meshes: u32,
    pub n_triangles: u32,
    pub n_materials: u32,
    pub max_neighbours: u32,
    pub history_width: u32,
    /// nx, ny, nz, rolling model (`RollingModel::code`: 0 own-spin constant torque, 1 EPSD, 2 constant torque, 3 cdt)
    pub grid_dims: [u32; 4],
    /// grid origin, cell size
    pub grid_origin: [f32; 4],
    /// gravity, time step
    pub gravity_dt: [f32; 4],
    /// domain min, neighbour skin
    pub domain_min: [f32; 4],
    /// domain max, runaway speed
    pub domain_max: [f32; 4],
    /// number of clumps; 1 when every particle has one material; the
    /// periodic axes (bit a for axis a); unused
    pub clumps: [u32; 4],
}
gpu_layout!(SimParams {
    n_particles,
    n_cells,
    n_planes,
    n_meshes,
    n_triangles,
    n_materials,
    max_neighbours,
    history_width,
    grid_dims,
    grid_origin,
    gravity_dt,
    domain_min,
    domain_max,
    clumps
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct PairParams {
    pub e_star: f32,
    pub g_star: f32,
    pub damping: f32,
    pub static_friction: f32,
    pub rolling_friction: f32,
    pub pad0: f32,
    pub pad1: f32,
    pub pad2: f32,
}
gpu_layout!(PairParams {
    e_star,
    g_star,
    damping,
    static_friction,
    rolling_friction,
    pad0,
    pad1,
    pad2
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct Plane {
    pub point: [f32; 4],
    pub normal: [f32; 4],
    pub material: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}
gpu_layout!(Plane {
    point,
    normal,
    material,
    pad0,
    pad1,
    pad2
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct MeshInfo {
    pub material: u32,
    pub first_triangle: u32,
    pub n_triangles: u32,
    pub pad0: u32,
    pub torque_reference: [f32; 4],
}
gpu_layout!(MeshInfo {
    material,
    first_triangle,
    n_triangles,
    pad0,
    torque_reference
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct MeshPose {
    pub position: [f32; 4],
    pub orientation: [f32; 4],
    pub velocity: [f32; 4],
    pub angular_velocity: [f32; 4],
    /// the torque reference point at this pose, world frame
    pub torque_reference: [f32; 4],
}
gpu_layout!(MeshPose {
    position,
    orientation,
    velocity,
    angular_velocity,
    torque_reference
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct Control {
    pub step_in_batch: u32,
    pub step_total: u32,
    pub rebuild: u32,
    pub rebuild_count: u32,
    pub force_rebuild: u32,
    pub max_disp_bits: u32,
    pub max_mesh_disp_bits: u32,
    pub max_neighbours_seen: u32,
    pub max_wall_candidates_seen: u32,
    pub error_code: u32,
    pub error_particle: u32,
    pub error_step: u32,
    pub contact_slot_overflow: u32,
    /// Particles near a wall at the last list build, and the workgroups of
    /// `wall_forces` over them.
    pub wall_particle_count: u32,
    pub wall_group_count: u32,
    /// Wall contacts left out, as bit flags (see `shaders/shared/types.wgsl`):
    /// bits 0-15 for meshes beyond `MESH_SHARES`, 16-31 for wall contacts
    /// beyond `WALL_SLOTS`; [`Control::overflows`] reads them.
    pub wall_overflow_bits: u32,
}

impl Control {
    /// The most meshes one particle touched at once and the most wall
    /// contacts it held, each only when over `MESH_SHARES` / `WALL_SLOTS`
    /// (0 otherwise), from `wall_overflow_bits`.
    pub fn overflows(&self) -> (u32, u32) {
        let most = |bits: u32, base: u32| {
            if bits == 0 {
                0
            } else {
                base + 32 - bits.leading_zeros()
            }
        };
        (
            most(self.wall_overflow_bits & 0xffff, MESH_SHARES),
            most(self.wall_overflow_bits >> 16, WALL_SLOTS),
        )
    }
}
gpu_layout!(Control {
    step_in_batch,
    step_total,
    rebuild,
    rebuild_count,
    force_rebuild,
    max_disp_bits,
    max_mesh_disp_bits,
    max_neighbours_seen,
    max_wall_candidates_seen,
    error_code,
    error_particle,
    error_step,
    contact_slot_overflow,
    wall_particle_count,
    wall_group_count,
    wall_overflow_bits
});

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct ScanParams {
    pub count: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}
/// A world's part of a step (`shaders/shared/types.wgsl`), one per world
/// side by side: decided in `step_begin` and `wall_list`, not saved.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct WorldStep {
    /// 1 when the world rebuilds its lists this step.
    pub rebuild: u32,
    /// Added to a slot from the scan over every world's cells to give the
    /// particle's index in its own world's range (wrapping).
    pub sort_shift: u32,
    /// The world's first workgroup of `wall_forces`.
    pub wall_group_start: u32,
    /// Above this speed (m/s) a particle of the world is a runaway (set by
    /// the host: each world's own).
    pub runaway_speed: f32,
}

gpu_layout!(WorldStep {
    rebuild,
    sort_shift,
    wall_group_start,
    runaway_speed,
});

gpu_layout!(ScanParams {
    count,
    pad0,
    pad1,
    pad2
});

/// Workgroup counts for `groups` workgroups as a 2-D dispatch (at most
/// 65,535 per dimension); the kernels index with `linear_index`.
pub fn dispatch_dims(groups: u32) -> [u32; 3] {
    if groups == 0 {
        return [0, 0, 0];
    }
    let x = groups.min(65_535);
    [x, groups.div_ceil(x), 1]
}
