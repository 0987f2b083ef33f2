//! The particle world on the GPU: its buffers, kernels and cached bind
//! groups, built once from a [`WorldSetup`], and what it tells of itself.

use super::buffers::{BufferId, BufferTable};
use super::motion::MeshMotion;
use super::{batch::*, setup::*, state::*};
use crate::error::EngineError;
use crate::gpu::GpuContext;
use crate::gpu::buffers::{storage_init, storage_zeroed, uniform_init};
use crate::gpu::kernel::Kernels;
use crate::gpu::scan::{self, PrefixScan};
use crate::gpu::types::*;
use glam::DVec3;
use std::collections::HashMap;

/// Counters of the engine, read back at each batch.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    pub steps: u64,
    pub rebuilds: u32,
    pub max_neighbours_seen: u32,
    pub max_wall_candidates_seen: u32,
    /// The most pair contacts one particle held at once, when more than
    /// `CONTACT_SLOTS` (0 otherwise): contacts beyond the slots were
    /// evaluated without tangential history (still with their normal force).
    pub contact_slot_overflow: u32,
    /// More than `MESH_SHARES` when some particle touched more meshes than
    /// that at once (`MESH_SHARES` plus the contacts left out; 0 otherwise):
    /// the mesh wrenches then miss the reaction on the meshes beyond them.
    pub mesh_share_overflow: u32,
    /// The most wall contacts one particle held at once, when more than
    /// `WALL_SLOTS` (0 otherwise): those beyond were evaluated without
    /// tangential history (still with their normal force).
    pub wall_slot_overflow: u32,
}

pub struct World {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) adapter: String,
    pub(super) kernels: Kernels,
    pub(super) params: SimParams,
    pub(super) buffers: BufferTable,
    pub(super) bind_groups: HashMap<&'static str, wgpu::BindGroup>,
    pub(super) scan: PrefixScan,
    /// Readback buffers of the control block and the mesh wrenches, used
    /// in turn by successive batches.
    pub(super) staging: [wgpu::Buffer; 2],
    /// Whether `advance` submits a batch before reading the one before back
    /// ([`overlap_batches`]).
    pub(super) overlap_batches: bool,
    pub(super) meshes: Vec<MeshWall>,
    pub(super) planes: Vec<PlaneWall>,
    /// particles the buffers hold, released or not
    pub(super) n_particles: u32,
    /// (step, particles there from that step on), increasing in both
    pub(super) releases: Vec<(u64, u32)>,
    pub(super) n_clumps: u32,
    pub(super) dt: f64,
    pub(super) step: u64,
    pub(super) stats: Stats,
    /// Each world's runaway speed (`WorldStep::runaway_speed`), m/s.
    pub(super) runaway_speeds: Vec<f64>,
    pub(super) gpu_bytes: u64,
    /// Triangles kept per particle as wall candidates (the kernels'
    /// `WALL_CANDIDATES`).
    pub(super) wall_candidates: u32,
    /// Worlds side by side (1 but for `World::new_batch`; the kernels'
    /// `WORLDS`).
    pub(super) worlds: u32,
    /// Each world's failure, once it failed (side by side only).
    pub(super) world_failures: Vec<Option<super::diagnosis::Diagnosis>>,
    /// Each world's own clock: its step is the engine's plus this (0 but
    /// for a world started again from a saved state part way, side by side).
    pub(super) world_origin: Vec<i64>,
}

pub(super) fn f4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl World {
    pub fn new(ctx: &GpuContext, setup: WorldSetup) -> Result<Self, EngineError> {
        Self::build(ctx, setup, 1)
    }

    /// The world of `setup`, which holds `worlds` worlds of one structure
    /// side by side (`World::new_batch` combines them), each
    /// `particles / worlds` particles and `meshes / worlds` meshes.
    pub(super) fn build(
        ctx: &GpuContext,
        setup: WorldSetup,
        worlds: u32,
    ) -> Result<Self, EngineError> {
        let device = ctx.device.clone();
        let n = check_setup(&setup, worlds)?;
        let releases = release_schedule(&setup.release_s, n, setup.dt)?;
        let active = releases
            .iter()
            .take_while(|(step, _)| *step == 0)
            .map(|(_, count)| *count)
            .last()
            .unwrap_or(0);
        let r_max = setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        check_periodic(&setup, r_max)?;
        // each world's grid is the one it has alone
        let (cell, dims, world_cells) = grid_of(&setup, n / worlds, r_max)?;
        let n_cells = world_cells * worlds;
        let n_tri: usize = setup.meshes.iter().map(|m| m.triangles.len()).sum();
        let params = sim_params(&setup, active, cell, dims, n_cells, n_tri);
        let (particles, clumps) = particle_arrays(&setup)?;
        let walls = WallArrays::new(&setup, n_tri)?;
        let batch_poses = u64::from(MAX_BATCH) * setup.meshes.len().max(1) as u64;
        // a particle meets its own world's meshes only
        let per_world_meshes = setup.meshes.len() / worlds as usize;
        let wall_candidates = if per_world_meshes == 0 {
            wall_candidates_needed(&[], r_max + setup.skin)
        } else {
            setup
                .meshes
                .chunks(per_world_meshes)
                .map(|m| wall_candidates_needed(m, r_max + setup.skin))
                .max()
                .unwrap_or(MIN_WALL_CANDIDATES)
        };
        let grid_dims = [
            params.grid_dims[0],
            params.grid_dims[1],
            params.grid_dims[2],
        ];
        let tri_bins = if n_tri == 0 {
            1
        } else {
            triangle_bin_capacity(&setup.meshes, r_max + setup.skin, cell, grid_dims)
        };
        let (sizes, split_history) =
            scratch_sizes(ctx, &setup, (n, n_cells, n_tri), wall_candidates, tri_bins)?;
        let args = DispatchArgs::new(n, n_cells, n_tri);
        let buffers = create_buffers(
            &device,
            &params,
            &walls,
            (&particles, &clumps),
            &sizes,
            &args,
            worlds,
        );
        let kernels = build_kernels(
            ctx,
            &setup,
            &params,
            split_history,
            (wall_candidates, tri_bins, r_max + setup.skin),
            worlds,
        )?;
        let scan = PrefixScan::new(&device, &kernels, &buffers[BufferId::CellStart], n_cells)?;

        let gpu_bytes = buffers.iter().map(|b| b.size()).sum::<u64>();
        let mut bind_groups = HashMap::new();
        for (name, _) in crate::gpu::shaders::KERNELS {
            // the scan binds its own buffers, level by level
            if scan::KERNELS.contains(name) {
                continue;
            }
            let bg = kernels
                .get(name)
                .bind(&device, |b| BufferId::from_name(b).map(|id| &buffers[id]))?;
            bind_groups.insert(*name, bg);
        }
        // two, so that one batch's readback can land while the host reads
        // the one before (World::advance)
        let staging = ["scoop.staging.0", "scoop.staging.1"].map(|label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (std::mem::size_of::<Control>() as u64 * u64::from(worlds)
                    + 32 * batch_poses)
                    .next_multiple_of(16),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        if n_tri > 0 {
            log::debug!(
                "world: {n_tri} triangles into at most {tri_bins} grid-bin entries ({:.1} MiB)",
                (4 * tri_bins) as f64 / (1u64 << 20) as f64
            );
        }
        if wall_candidates > MIN_WALL_CANDIDATES {
            log::info!(
                "world: {wall_candidates} wall candidates kept a particle (its meshes let one be near \
                 that many triangles at once), {:.1} MiB",
                (4 * u64::from(wall_candidates + 1) * u64::from(n)) as f64 / (1u64 << 20) as f64
            );
        }
        if active < n {
            log::info!(
                "world: {active} particles at the start, {} more to be released",
                n - active
            );
        }
        log::info!(
            "world: {n} particles, {} planes, {} meshes ({n_tri} triangles), grid {}x{}x{} cells of {:.2} mm, \
             dt {:.3e} s, {:.1} MiB on {}",
            setup.planes.len(),
            setup.meshes.len(),
            params.grid_dims[0],
            params.grid_dims[1],
            params.grid_dims[2],
            cell * 1e3,
            setup.dt,
            gpu_bytes as f64 / (1u64 << 20) as f64,
            ctx.info.name
        );
        Ok(Self {
            device,
            queue: ctx.queue.clone(),
            adapter: ctx.info.name.clone(),
            kernels,
            params,
            buffers,
            bind_groups,
            scan,
            staging,
            overlap_batches: overlap_batches(&ctx.info),
            meshes: setup.meshes,
            planes: setup.planes,
            n_particles: n,
            releases,
            n_clumps: clumps.count,
            dt: setup.dt,
            step: 0,
            stats: Stats::default(),
            runaway_speeds: vec![setup.runaway_speed; worlds as usize],
            gpu_bytes,
            wall_candidates,
            worlds,
            world_failures: vec![None; worlds as usize],
            world_origin: vec![0; worlds as usize],
        })
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Whether [`World::advance`] overlaps batches (default:
    /// [`overlap_batches`] of the adapter); the results do not depend on it.
    pub fn set_overlap_batches(&mut self, overlap: bool) {
        self.overlap_batches = overlap;
    }

    /// Whether [`World::advance`] overlaps batches.
    pub fn overlaps_batches(&self) -> bool {
        self.overlap_batches
    }

    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Particles the world holds, released or still to come.
    pub fn n_particles(&self) -> u32 {
        self.n_particles
    }

    /// Clumps in the world.
    pub fn n_clumps(&self) -> u32 {
        self.n_clumps
    }

    /// Particles released so far (all but those of a pour still to come).
    pub fn n_released(&self) -> u32 {
        self.params.n_particles
    }

    /// Whether every particle has entered.
    pub fn all_released(&self) -> bool {
        self.params.n_particles == self.n_particles
    }

    /// Time the last particles enter, s (0 when all are there from the start).
    pub fn last_release_s(&self) -> f64 {
        self.releases
            .last()
            .map_or(0.0, |(step, _)| *step as f64 * self.dt)
    }

    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Triangles kept per particle as wall candidates: as many as its
    /// meshes let one particle be near at once, 16 at least.
    pub fn wall_candidates(&self) -> u32 {
        self.wall_candidates
    }

    /// Bytes of GPU memory held by the world's buffers.
    pub fn gpu_bytes(&self) -> u64 {
        self.gpu_bytes
    }

    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    pub fn mesh_names(&self) -> Vec<String> {
        self.meshes.iter().map(|m| m.name.clone()).collect()
    }

    /// The plane walls.
    pub fn planes(&self) -> &[PlaneWall] {
        &self.planes
    }

    /// Mesh `m`'s triangles in world coordinates at the current time (from
    /// its prescribed motion, on the host).
    pub fn mesh_triangles(&self, m: usize) -> Vec<[DVec3; 3]> {
        self.meshes[m].triangles_at(self.world_time(self.world_of_mesh(m)))
    }

    /// Replace a mesh's prescribed motion from now on.
    pub fn set_motion(&mut self, mesh: usize, motion: Box<dyn MeshMotion>) {
        self.meshes[mesh].motion = motion;
    }
}

/// The setup is one the engine can build: particles there, within the
/// limits of the GPU structs, the pair table the materials' square, every
/// particle's material and radius valid. Returns the particle count.
fn check_setup(setup: &WorldSetup, worlds: u32) -> Result<u32, EngineError> {
    let n = setup.particles.len();
    if n == 0 {
        return Err(EngineError::Invalid("the scene has no particles".into()));
    }
    if n > INDEX_MASK as usize {
        return Err(EngineError::Invalid(format!(
            "{n} particles: at most {INDEX_MASK} are supported (27 bits of a neighbour-list entry)"
        )));
    }
    if setup.planes.len() > MAX_PLANES as usize {
        return Err(EngineError::Invalid(format!(
            "{} planes: at most {MAX_PLANES} are supported; use a mesh for the others",
            setup.planes.len()
        )));
    }
    if setup.meshes.len() > (MAX_MESHES * worlds) as usize {
        return Err(EngineError::Invalid(format!(
            "{} meshes: at most {MAX_MESHES} are supported; merge some meshes",
            setup.meshes.len() / worlds as usize
        )));
    }
    let n_mat = setup.materials.len();
    if setup.pairs.len() != n_mat * n_mat {
        return Err(EngineError::Invalid(
            "pair table size does not match the materials".into(),
        ));
    }
    for (i, p) in setup.particles.iter().enumerate() {
        if p.material as usize >= n_mat || p.radius.is_nan() || p.radius <= 0.0 {
            return Err(EngineError::Invalid(format!(
                "particle {i}: bad material or radius"
            )));
        }
    }
    Ok(n as u32)
}

/// The bit of each periodic axis (`SimParams::clumps[2]`, the kernels'
/// `PERIODIC_AXES`).
pub(super) fn periodic_bits(periodic: [bool; 3]) -> u32 {
    (0..3).filter(|&a| periodic[a]).map(|a| 1u32 << a).sum()
}

/// Periodic axes the kernels can honour: clumps are not wrapped (their
/// components would part from their centre of mass), and a plane with a
/// normal component along a periodic axis would cut the period.
fn check_periodic(setup: &WorldSetup, r_max: f64) -> Result<(), EngineError> {
    if periodic_bits(setup.periodic) == 0 {
        return Ok(());
    }
    const AXES: [&str; 3] = ["x", "y", "z"];
    if !setup.clumps.is_empty() {
        return Err(EngineError::Invalid(
            "a periodic domain holds spheres only: clumps cannot cross a periodic boundary yet"
                .into(),
        ));
    }
    for (k, p) in setup.planes.iter().enumerate() {
        let n = p.normal.normalize();
        for a in (0..3).filter(|&a| setup.periodic[a]) {
            if n[a].abs() > 1e-9 {
                return Err(EngineError::Invalid(format!(
                    "plane {k}: its normal {n} has a component along the periodic axis {}: \
                     a plane across a periodic axis would cut the period; make its normal \
                     perpendicular to {} or the axis not periodic",
                    AXES[a], AXES[a]
                )));
            }
        }
    }
    // A mesh meets the one image of a particle that can reach it: one
    // wider than the period less twice the reach would meet a particle and
    // that particle's image, unless it spans the period exactly (a floor or
    // a wall across the whole period tiles with its images, and each
    // particle meets one of them). Checked at the mesh's starting pose.
    let reach = r_max + setup.skin;
    let period = setup.domain_max - setup.domain_min;
    for m in &setup.meshes {
        let tris = m.triangles_at(0.0);
        for a in (0..3).filter(|&a| setup.periodic[a]) {
            let (lo, hi) = tris
                .iter()
                .flatten()
                .fold((f64::MAX, f64::MIN), |(lo, hi), v| {
                    (lo.min(v[a]), hi.max(v[a]))
                });
            let tiles = (hi - lo - period[a]).abs() <= 1e-6 * period[a];
            if hi - lo > period[a] - 2.0 * reach && !tiles {
                return Err(EngineError::Invalid(format!(
                    "mesh '{}' spans {:.4} m along the periodic axis {}, more than the period \
                     ({:.4} m) less twice the reach of a particle ({:.4} m): it would meet a \
                     particle and that particle's image; narrow the mesh, make it span the period \
                     exactly, or lengthen the domain",
                    m.name,
                    hi - lo,
                    AXES[a],
                    period[a],
                    reach
                )));
            }
        }
    }
    Ok(())
}

/// The neighbour grid: cells at least one interaction range wide,
/// coarsened if the domain would need far more cells than particles.
/// Along a periodic axis the period is cut into a whole number of cells,
/// at least three (so that the 27-cell stencil meets each cell once).
/// Returns the cell size, the cells along each axis and their count.
fn grid_of(setup: &WorldSetup, n: u32, r_max: f64) -> Result<(f64, DVec3, u32), EngineError> {
    let extent = setup.domain_max - setup.domain_min;
    let mut cell = 2.0 * r_max + setup.skin;
    let cap = (8.0 * n as f64).max(65_536.0);
    while (extent / cell).ceil().max(DVec3::ONE).element_product() > cap {
        cell *= 1.25;
    }
    let mut dims = (extent / cell).ceil().max(DVec3::ONE);
    for a in (0..3).filter(|&a| setup.periodic[a]) {
        let whole = (extent[a] / cell).floor();
        if whole < 3.0 {
            return Err(EngineError::Invalid(format!(
                "the periodic axis {} is {:.4} m long, but the neighbour search needs at least \
                 three cells of {:.4} m (twice the largest radius plus the skin) along it: \
                 make the domain at least {:.4} m long there, or the axis not periodic",
                ["x", "y", "z"][a],
                extent[a],
                cell,
                3.0 * cell
            )));
        }
        dims[a] = whole;
    }
    let n_cells = dims.element_product() as u32;
    Ok((cell, dims, n_cells))
}

/// The uniform parameters every kernel reads.
fn sim_params(
    setup: &WorldSetup,
    active: u32,
    cell: f64,
    dims: DVec3,
    n_cells: u32,
    n_tri: usize,
) -> SimParams {
    let n_mat = setup.materials.len();
    let history_width = setup.rolling.history_width();
    let k = setup.max_neighbours;
    SimParams {
        n_particles: active,
        n_cells,
        n_planes: setup.planes.len() as u32,
        n_meshes: setup.meshes.len() as u32,
        n_triangles: n_tri as u32,
        n_materials: n_mat as u32,
        max_neighbours: k,
        history_width,
        grid_dims: [
            dims.x as u32,
            dims.y as u32,
            dims.z as u32,
            setup.rolling.code(),
        ],
        grid_origin: f4(setup.domain_min, cell as f32),
        gravity_dt: f4(setup.gravity, setup.dt as f32),
        domain_min: f4(setup.domain_min, setup.skin as f32),
        domain_max: f4(setup.domain_max, setup.runaway_speed as f32),
        clumps: [
            setup.clumps.len() as u32,
            u32::from(
                setup
                    .particles
                    .iter()
                    .all(|p| p.material == setup.particles[0].material),
            ),
            periodic_bits(setup.periodic),
            0,
        ],
    }
}

/// The particles' state as the GPU holds it, in the given order (the
/// first step sorts it).
struct ParticleArrays {
    pos: Vec<[f32; 4]>,
    vel: Vec<[f32; 4]>,
    omega: Vec<[f32; 4]>,
    ident: Vec<[u32; 4]>,
}

/// The particles' arrays and the clumps' tables (which rewrite their
/// components' entries).
fn particle_arrays(setup: &WorldSetup) -> Result<(ParticleArrays, ClumpTables), EngineError> {
    let n = setup.particles.len();
    // Particle state, in the given order (the first step sorts it).
    // ident: original id, material, clump (NO_CLUMP for a sphere), and a
    // component's share of its clump's mass (f32 bits) for the readback.
    let mut pos = Vec::with_capacity(n);
    let mut vel = Vec::with_capacity(n);
    let mut omega = Vec::with_capacity(n);
    let mut ident = Vec::with_capacity(n);
    for (i, p) in setup.particles.iter().enumerate() {
        let density = setup.materials[p.material as usize].density;
        let mass = crate::physics::material::sphere_mass(p.radius, density);
        let inertia = 0.4 * mass * p.radius * p.radius;
        pos.push(f4(p.position, p.radius as f32));
        vel.push(f4(p.velocity, (1.0 / mass) as f32));
        omega.push(f4(p.angular_velocity, (1.0 / inertia) as f32));
        ident.push([i as u32, p.material, NO_CLUMP, 0]);
    }
    let clumps = ClumpTables::new(
        &setup.clumps,
        &setup.particles,
        &mut pos,
        &mut vel,
        &mut omega,
        &mut ident,
    )?;
    Ok((
        ParticleArrays {
            pos,
            vel,
            omega,
            ident,
        },
        clumps,
    ))
}

/// The pair table, the planes and the meshes' triangles as the GPU holds
/// them.
struct WallArrays {
    pairs: Vec<PairParams>,
    planes: Vec<Plane>,
    mesh_info: Vec<MeshInfo>,
    tri_local: Vec<[f32; 4]>,
    tri_mesh: Vec<u32>,
    tri_world_init: Vec<[f32; 4]>,
}

impl WallArrays {
    fn new(setup: &WorldSetup, n_tri: usize) -> Result<Self, EngineError> {
        let pairs: Vec<PairParams> = setup.pairs.iter().map(|p| p.to_gpu()).collect();
        let planes: Vec<Plane> = setup
            .planes
            .iter()
            .map(|p| Plane {
                point: f4(p.point, 0.0),
                normal: f4(p.normal.normalize(), 0.0),
                material: p.material,
                ..Default::default()
            })
            .collect();
        let mut mesh_info = Vec::new();
        let mut tri_local = Vec::with_capacity(3 * n_tri);
        let mut tri_mesh = Vec::with_capacity(n_tri);
        let mut first = 0u32;
        for (m, mesh) in setup.meshes.iter().enumerate() {
            mesh_info.push(MeshInfo {
                material: mesh.material,
                first_triangle: first,
                n_triangles: mesh.triangles.len() as u32,
                pad0: 0,
                torque_reference: f4(mesh.torque_reference, 0.0),
            });
            for t in &mesh.triangles {
                for &v in t {
                    let vertex = mesh.vertices.get(v as usize).ok_or_else(|| {
                        EngineError::Invalid(format!(
                            "mesh '{}': vertex index {v} out of range",
                            mesh.name
                        ))
                    })?;
                    tri_local.push(f4(*vertex, 0.0));
                }
                tri_mesh.push(m as u32);
            }
            first += mesh.triangles.len() as u32;
        }
        // World triangles carry their mesh index in w of the first vertex.
        let tri_world_init: Vec<[f32; 4]> = tri_local
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let w = if i % 3 == 0 {
                    f32::from_bits(tri_mesh[i / 3])
                } else {
                    0.0
                };
                [v[0], v[1], v[2], w]
            })
            .collect();

        Ok(Self {
            pairs,
            planes,
            mesh_info,
            tri_local,
            tri_mesh,
            tri_world_init,
        })
    }
}

/// The zeroed scratch buffers and their sizes in bytes.
struct ScratchSizes(Vec<(BufferId, u64)>);

impl ScratchSizes {
    fn bytes(&self, id: BufferId) -> u64 {
        // The ids are create_buffers' scratch arm's; a miss is a programming error.
        self.0
            .iter()
            .find(|(b, _)| *b == id)
            .map(|(_, bytes)| *bytes)
            .unwrap_or_else(|| panic!("no scratch size for buffer {}", id.name()))
    }
}

/// The sizes of the buffers the kernels fill (zeroed at the start), and
/// whether the pair histories are split in two halves; refused where one
/// would outgrow a binding of this adapter, with what to change.
fn scratch_sizes(
    ctx: &GpuContext,
    setup: &WorldSetup,
    (n, n_cells, n_tri): (u32, u32, usize),
    wall_candidates: u32,
    tri_bins: u64,
) -> Result<(ScratchSizes, bool), EngineError> {
    let history_width = setup.rolling.history_width();
    let k = setup.max_neighbours;
    let p_groups = n.div_ceil(WG);
    let nu = n as u64;
    let ku = u64::from(k);
    let hw = u64::from(history_width);
    let batch_poses = u64::from(MAX_BATCH) * setup.meshes.len().max(1) as u64;
    let limit = ctx.limits.max_storage_buffer_binding_size;
    let pair_table = pair_history_bytes(n as usize, history_width);
    let split_history = pair_table > limit;
    let sizes: Vec<(BufferId, u64)> = vec![
        (BufferId::RefPos, 16 * nu),
        (
            BufferId::Load,
            16 * u64::from(setup.rolling.load_vec4s()) * nu,
        ),
        (BufferId::PosScratch, 16 * nu),
        (BufferId::VelScratch, 16 * nu),
        (BufferId::OmegaScratch, 16 * nu),
        (BufferId::IdentScratch, 16 * nu),
        (BufferId::ParticleCell, 4 * nu),
        (BufferId::SortedOld, 4 * nu),
        (BufferId::CellStart, 4 * u64::from(n_cells)),
        (BufferId::CellFill, 4 * u64::from(n_cells)),
        (BufferId::NbrList, 4 * nu * (ku + 1)),
        // histories by original id, only for touching pairs and walls;
        // the pairs' in two halves where one table outgrows a binding
        // (shaders/shared/pair_history.wgsl)
        (
            BufferId::ContactHist,
            pair_table / if split_history { 2 } else { 1 },
        ),
        (
            BufferId::ContactHistHi,
            if split_history { pair_table / 2 } else { 16 },
        ),
        // the triangles' grid bins (a world without meshes never binds them
        // to more than a placeholder)
        (
            BufferId::TriCellFill,
            if n_tri == 0 {
                16
            } else {
                4 * u64::from(n_cells)
            },
        ),
        (
            BufferId::TriCellStart,
            if n_tri == 0 {
                16
            } else {
                4 * (u64::from(n_cells) + 1)
            },
        ),
        (BufferId::TriBinned, 4 * tri_bins.max(4)),
        (BufferId::WallCand, 4 * nu * u64::from(wall_candidates + 1)),
        // (a world without meshes never writes it)
        (
            BufferId::WallTouching,
            if n_tri == 0 {
                16
            } else {
                // its touching ones are at most its candidates
                4 * nu * u64::from(wall_candidates)
            },
        ),
        (BufferId::WallHist, 16 * nu * u64::from(WALL_SLOTS) * hw),
        (BufferId::SlotMask, 8 * nu),
        (BufferId::TriRef, 16 * 3 * n_tri as u64),
        (BufferId::MeshPose, 80 * batch_poses),
        (
            BufferId::WrenchPartial,
            32 * u64::from(p_groups) * setup.meshes.len().max(1) as u64,
        ),
        (BufferId::WrenchSeries, 32 * batch_poses),
        // per particle: near a wall? and the list of those that are
        (BufferId::WallFlag, 4 * nu),
        (BufferId::WallParticles, 4 * nu),
    ];
    for (id, bytes) in sizes
        .iter()
        .chain([(BufferId::Pos, 16 * nu), (BufferId::Vel, 16 * nu)].iter())
    {
        if *bytes > limit {
            // Every buffer that can outgrow a binding grows with the particles.
            let fit = limit / (*bytes / nu).max(1);
            let advice = if *id == BufferId::NbrList {
                format!(
                    "use a smaller neighbour.max_neighbours ({k} now) or fewer particles \
                     (at most {fit} fit at this max_neighbours), or a larger GPU"
                )
            } else if *id == BufferId::TriBinned {
                format!(
                    "the meshes' {n_tri} triangles may fill {tri_bins} grid-bin entries: remesh the finest mesh \
                     coarser, or use a larger GPU"
                )
            } else if *id == BufferId::WallCand {
                format!(
                    "a particle can be near {wall_candidates} mesh triangles at once: remesh the finest \
                     mesh coarser where it is flat, use fewer particles (at most {fit} fit), or a larger GPU"
                )
            } else {
                format!("use at most {fit} particles on this adapter, or a larger GPU")
            };
            return Err(EngineError::SceneTooLarge {
                adapter: ctx.info.name.clone(),
                buffer: id.name().into(),
                bytes: *bytes,
                limit,
                advice,
            });
        }
    }

    Ok((ScratchSizes(sizes), split_history))
}

/// Every buffer of the world: the parameters, the control block, walls,
/// particles, clumps, the zeroed scratch of `sizes` and the dispatch
/// arguments.
fn create_buffers(
    device: &wgpu::Device,
    params: &SimParams,
    walls: &WallArrays,
    (particles, clumps): (&ParticleArrays, &ClumpTables),
    sizes: &ScratchSizes,
    args: &DispatchArgs,
    worlds: u32,
) -> BufferTable {
    let none = wgpu::BufferUsages::empty();
    let control = Control {
        force_rebuild: 1,
        error_particle: u32::MAX,
        error_step: u32::MAX,
        ..Default::default()
    };
    BufferTable::new(|id| {
        use BufferId::*;
        let label = id.label();
        match id {
            Params => uniform_init(device, label, params),
            Control => storage_init(device, label, &vec![control; worlds as usize], none),
            Pairs => storage_init(device, label, &walls.pairs, none),
            Planes => storage_init(device, label, &walls.planes, none),
            Meshes => storage_init(device, label, &walls.mesh_info, none),
            TriLocal => storage_init(device, label, &walls.tri_local, none),
            TriMesh => storage_init(device, label, &walls.tri_mesh, none),
            TriWorld => storage_init(device, label, &walls.tri_world_init, none),
            Pos => storage_init(device, label, &particles.pos, none),
            Vel => storage_init(device, label, &particles.vel, none),
            Omega => storage_init(device, label, &particles.omega, none),
            Ident => storage_init(device, label, &particles.ident, none),
            ClumpInfo => storage_bytes(device, label, &clumps.info),
            ClumpMass => storage_bytes(device, label, &clumps.mass),
            BodyOffset => storage_bytes(device, label, &clumps.body_offset),
            ClumpPos => storage_bytes(device, label, &clumps.position),
            ClumpVel => storage_bytes(device, label, &clumps.velocity),
            ClumpQuat => storage_bytes(device, label, &clumps.orientation),
            ClumpMomentum => storage_bytes(device, label, &clumps.momentum_body),
            SlotOf => storage_bytes(device, label, &clumps.slot_of),
            RefPos | Load | PosScratch | VelScratch | OmegaScratch | IdentScratch
            | ParticleCell | SortedOld | CellStart | CellFill | NbrList | ContactHist
            | ContactHistHi | TriCellFill | TriCellStart | TriBinned | WallCand | WallTouching
            | WallHist | SlotMask | TriRef | MeshPose | WrenchPartial | WrenchSeries | WallFlag
            | WallParticles => storage_zeroed(device, label, sizes.bytes(id)),
            RebuildArgsFull => storage_init(device, label, &args.rebuild_full, none),
            RebuildArgs => storage_init(
                device,
                label,
                &vec![0u32; args.rebuild_full.len()],
                wgpu::BufferUsages::INDIRECT,
            ),
            WallArgs => storage_init(device, label, &[0u32; 4], wgpu::BufferUsages::INDIRECT),
            WorldSteps => storage_init(
                device,
                label,
                &vec![
                    WorldStep {
                        runaway_speed: params.domain_max[3],
                        ..Default::default()
                    };
                    worlds as usize
                ],
                none,
            ),
        }
    })
}

/// A storage buffer of a clump table's bytes (an empty table: storage_init's
/// one zero byte).
fn storage_bytes<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, data: &[T]) -> wgpu::Buffer {
    storage_init(
        device,
        label,
        bytemuck::cast_slice::<T, u8>(data),
        wgpu::BufferUsages::empty(),
    )
}

/// The kernels, with the choices resolved when the pipelines are built.
fn build_kernels(
    ctx: &GpuContext,
    setup: &WorldSetup,
    params: &SimParams,
    split_history: bool,
    (wall_candidates, tri_bins, tri_reach): (u32, u64, f64),
    worlds: u32,
) -> Result<Kernels, EngineError> {
    // Branches on these are resolved when the pipelines are built, so a
    // CPU adapter never runs the other model's code under a lane mask;
    // and one workgroup size is chosen per kind of adapter.
    Kernels::new(
        &ctx.device,
        &[
            (
                "EPSD",
                f64::from(u8::from(setup.rolling == RollingModel::Epsd)),
            ),
            (
                "RELATIVE_SPIN",
                f64::from(u8::from(setup.rolling == RollingModel::ConstantTorque)),
            ),
            (
                "CDT",
                f64::from(u8::from(setup.rolling == RollingModel::Cdt)),
            ),
            ("SINGLE_MATERIAL", f64::from(params.clumps[1])),
            ("PERIODIC_AXES", f64::from(params.clumps[2])),
            ("WALL_CANDIDATES", f64::from(wall_candidates)),
            ("TRI_BIN_CAPACITY", tri_bins.min(u64::from(u32::MAX)) as f64),
            // as f32 on the adapter, and a hair wider: binning more is safe
            ("TRI_BIN_REACH", tri_reach * (1.0 + 1e-5)),
            // step_begin's threads (see its header)
            ("BEGIN_WG", if ctx.is_software() { 64.0 } else { 256.0 }),
            ("SPLIT_HISTORY", f64::from(u8::from(split_history))),
            ("WORLDS", f64::from(worlds)),
        ],
    )
}

/// The indirect arguments of the neighbour-list rebuild: the full size of
/// each of its dispatches, by slot; step_begin copies them (or zeros) into
/// `rebuild_args` each step.
struct DispatchArgs {
    rebuild_full: Vec<u32>,
}

impl DispatchArgs {
    fn new(n: u32, n_cells: u32, n_tri: usize) -> Self {
        let p_groups = n.div_ceil(WG);
        let mut rebuild_full: Vec<u32> = Vec::new();
        for groups in [
            p_groups,
            n_cells.div_ceil(WG),
            (n_tri as u32).div_ceil(WG),
            1,
        ] {
            rebuild_full.extend(dispatch_dims(groups));
        }
        for groups in PrefixScan::level_groups_of(n_cells) {
            rebuild_full.extend(dispatch_dims(groups));
        }
        Self { rebuild_full }
    }
}
