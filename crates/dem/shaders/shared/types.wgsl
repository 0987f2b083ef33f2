// Types shared by the kernels. Each has a Pod mirror in src/gpu/types.rs with the
// same name and field order; tests/layout.rs checks the two layouts agree.

const WG: u32 = 64u;
const MAX_MESHES: u32 = 8u;
// Triangles kept per particle as wall-contact candidates at a list build:
// sized per world from its meshes (the most triangles one particle can be
// within reach of, src/engine/world.rs), 16 at least.
override WALL_CANDIDATES: u32 = 16u;
// Wall contacts (planes and triangles) a particle can hold at once, with history.
const WALL_SLOTS: u32 = 8u;
// Meshes whose reaction wall_forces keeps per particle and step.
const MESH_SHARES: u32 = 3u;
const ROLLING_CONSTANT_TORQUE: u32 = 0u;
const ROLLING_EPSD: u32 = 1u;
const ERR_NAN: u32 = 1u;
const ERR_ESCAPED: u32 = 2u;
const ERR_RUNAWAY: u32 = 3u;
// more distinct wall contacts at once than the bits of one u32 mask after the
// planes' (wall_forces)
const ERR_WALL_TOUCH: u32 = 4u;
// more triangle-bin entries than the host bounded (shaders/tri_bin_scan.wgsl)
const ERR_TRI_BINS: u32 = 5u;
// Pair contacts with tangential history a particle can hold at once: a
// per-particle table keyed by the particle's original id (so it never moves
// when the particles are sorted), each slot (tangential spring xyz, partner's
// original id as f32 bits in w), and a u32 of occupied slots.
const CONTACT_SLOTS: u32 = 16u;
// A neighbour-list entry: bit 31 "this pair was in contact on the last step",
// bits 27-30 the contact's slot in the particle's table, bits 0-26 the
// partner's index (so at most 2^27 - 1 particles).
const IN_CONTACT: u32 = 0x80000000u;
const SLOT_SHIFT: u32 = 27u;
const SLOT_BITS: u32 = 0xfu;
const INDEX_MASK: u32 = 0x07ffffffu;
// ident.z of a particle that is a free sphere, not a clump's component.
const NO_CLUMP: u32 = 0xffffffffu;

struct SimParams {
    n_particles: u32,
    n_cells: u32,
    n_planes: u32,
    n_meshes: u32,
    n_triangles: u32,
    n_materials: u32,
    max_neighbours: u32,
    // vec4s of history per contact: 1 (tangential), 2 (tangential + rolling moment)
    history_width: u32,
    // nx, ny, nz, rolling model
    grid_dims: vec4<u32>,
    // grid origin xyz, cell size
    grid_origin: vec4<f32>,
    // gravity xyz, time step
    gravity_dt: vec4<f32>,
    // domain min xyz, neighbour skin
    domain_min: vec4<f32>,
    // domain max xyz, speed above which a particle is a runaway
    domain_max: vec4<f32>,
    // x: number of clumps; y: 1 when every particle has the same material
    // (the contact kernel then needs no partner's ident for the pair
    // parameters); zw unused
    clumps: vec4<u32>,
}

// Derived contact parameters of one material pair (see src/physics/material.rs).
struct PairParams {
    e_star: f32,
    g_star: f32,
    // 2 sqrt(5/6) (-beta): multiplies sqrt(S m*) to give the damping coefficient
    damping: f32,
    static_friction: f32,
    rolling_friction: f32,
    pad0: f32,
    pad1: f32,
    pad2: f32,
}

struct Plane {
    // a point on the plane (xyz); w unused
    point: vec4<f32>,
    // unit normal pointing to the particle side (xyz); w unused
    normal: vec4<f32>,
    material: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct MeshInfo {
    material: u32,
    first_triangle: u32,
    n_triangles: u32,
    pad0: u32,
    // torque reference point in the mesh frame (xyz); w unused
    torque_reference: vec4<f32>,
}

// Pose and velocities of a mesh at one step; uploaded for a whole batch of steps.
struct MeshPose {
    position: vec4<f32>,
    // unit quaternion (x, y, z, w)
    orientation: vec4<f32>,
    velocity: vec4<f32>,
    angular_velocity: vec4<f32>,
    // the torque reference point at this pose, world frame (xyz)
    torque_reference: vec4<f32>,
}

// Control block written by the GPU and read back once per batch.
struct Control {
    step_in_batch: u32,
    step_total: u32,
    rebuild: u32,
    rebuild_count: u32,
    force_rebuild: u32,
    max_disp_bits: atomic<u32>,
    max_mesh_disp_bits: atomic<u32>,
    max_neighbours_seen: atomic<u32>,
    max_wall_candidates_seen: atomic<u32>,
    error_code: atomic<u32>,
    error_particle: atomic<u32>,
    error_step: atomic<u32>,
    // the most contacts one particle held at once, when more than CONTACT_SLOTS
    // (those beyond the slots were evaluated without tangential history)
    contact_slot_overflow: atomic<u32>,
    // particles near a wall at the last list build (wall_list), and the
    // workgroups of wall_forces over them
    wall_particle_count: u32,
    wall_group_count: u32,
    // Wall contacts left out, as bit flags (atomicOr: two counts in one
    // word, so the block and the states saved with it keep their size):
    // bit k-1 (k <= 16) when a particle touched MESH_SHARES + k meshes at
    // once, so the wrench readback missed its reaction on the last k; bit
    // 16 + k-1 when it held WALL_SLOTS + k wall contacts, the last k
    // evaluated without tangential history.
    wall_overflow_bits: atomic<u32>,
}

// Parameters of one level of the multi-level prefix scan.
struct ScanParams {
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// Worlds side by side (World::new_batch): WORLDS independent worlds of one
// structure, world w holding the particles [w N, (w + 1) N), the cells
// [w C, ...), the triangles [w T, ...) and the meshes [w M, ...) of the
// totals in SimParams, each its own Control and WorldStep. Each world's
// sums, lists and rebuilds are its own, so a world's bits do not depend on
// the others.
override WORLDS: u32 = 1u;

// A world's part of the step, decided in step_begin (scratch, not saved).
struct WorldStep {
    // 1 when the world rebuilds its lists this step
    rebuild: u32,
    // added to a sorted slot from the scan over every world's cells to give
    // the particle's index in its own world's range (u32 arithmetic wraps)
    sort_shift: u32,
    // the first of wall_forces' workgroups that are this world's
    wall_group_start: u32,
    // the speed above which a particle of this world is a runaway (m/s,
    // set by the host: each world's own)
    runaway_speed: f32,
}

fn world_of_particle(i: u32, p: SimParams) -> u32 {
    return i / max(p.n_particles / WORLDS, 1u);
}

fn world_of_cell(c: u32, p: SimParams) -> u32 {
    return c / max(p.n_cells / WORLDS, 1u);
}

fn world_of_triangle(t: u32, p: SimParams) -> u32 {
    return t / max(p.n_triangles / WORLDS, 1u);
}

// The first cell (global index) of world w.
fn world_first_cell(w: u32, p: SimParams) -> u32 {
    return w * (p.n_cells / WORLDS);
}

// Linear invocation index for 2-D dispatches (more than 65,535 workgroups).
fn linear_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG + lid;
}
