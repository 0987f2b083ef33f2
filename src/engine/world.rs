//! The particle world on the GPU: buffers, cached bind groups, and the step
//! encoder. Many steps go into one submission; the host reads back once per
//! batch (the control block and every step's mesh wrenches).

use super::diagnosis::{Diagnosis, Failure};
use super::motion::{MeshMotion, RigidPose};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::gpu::buffers::{
    map_read, map_read_after, read_back, storage_init, storage_zeroed, uniform_init,
};
use crate::gpu::kernel::Kernels;
use crate::gpu::scan::PrefixScan;
use crate::gpu::types::*;
use crate::physics::ContactParams;
use glam::{DVec3, Vec3};
use std::collections::HashMap;

/// Most steps encoded in one submission.
pub const MAX_BATCH: u32 = 256;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RollingModel {
    /// Constant directional torque (type A) against the spin relative to
    /// the contact partner, as dem-physics.md states EDEM's standard model
    #[default]
    ConstantTorque,
    /// the same torque against each particle's own spin (Scoop before
    /// 2026-12-17, and a literal reading of EDEM's manual)
    ConstantTorqueOwnSpin,
    /// elastic-plastic spring-dashpot (type C)
    Epsd,
}

impl RollingModel {
    /// Every model, by the name a scene's `rolling_model` gives it.
    pub const NAMED: [(&'static str, RollingModel); 3] = [
        ("constant_torque", RollingModel::ConstantTorque),
        (
            "constant_torque_own_spin",
            RollingModel::ConstantTorqueOwnSpin,
        ),
        ("epsd", RollingModel::Epsd),
    ];

    /// The name a scene gives the model.
    pub fn name(self) -> &'static str {
        Self::NAMED
            .iter()
            .find(|(_, m)| *m == self)
            .map_or("constant_torque", |(n, _)| *n)
    }

    /// The model a scene's name stands for.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::NAMED
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, m)| *m)
    }

    /// The model's code in a saved state (`SimParams::grid_dims[3]`). Codes
    /// 0 and 1 are those older states carry: their constant torque braked
    /// each particle's own spin.
    pub fn code(self) -> u32 {
        match self {
            RollingModel::ConstantTorqueOwnSpin => 0,
            RollingModel::Epsd => 1,
            RollingModel::ConstantTorque => 2,
        }
    }

    /// vec4s of load per particle (shaders/shared/rolling_load.wgsl): force
    /// and torque, and the partners' spins a relative brake is taken against.
    pub fn load_vec4s(self) -> u32 {
        match self {
            RollingModel::ConstantTorque => 3,
            _ => 2,
        }
    }

    /// History vec4s per contact: the tangential spring, and the EPSD moment.
    pub fn history_width(self) -> u32 {
        match self {
            RollingModel::Epsd => 2,
            _ => 1,
        }
    }
}

/// One sphere at the start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    pub position: DVec3,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
    pub radius: f64,
    pub material: u32,
}

/// An infinite plane wall; particles live on the side the normal points to.
#[derive(Clone, Copy, Debug)]
pub struct PlaneWall {
    pub point: DVec3,
    pub normal: DVec3,
    pub material: u32,
}

/// A triangle-mesh wall with prescribed motion.
pub struct MeshWall {
    pub name: String,
    pub material: u32,
    /// vertices in the mesh's own frame
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// torque reference point, in the mesh's frame
    pub torque_reference: DVec3,
    pub motion: Box<dyn MeshMotion>,
}

impl MeshWall {
    /// The mesh's triangles in the world at time `t` of its motion.
    pub fn triangles_at(&self, t: f64) -> Vec<[DVec3; 3]> {
        let pose = self.motion.pose_at(t);
        self.triangles
            .iter()
            .map(|tri| {
                tri.map(|v| {
                    pose.to_world(self.vertices.get(v as usize).copied().unwrap_or_default())
                })
            })
            .collect()
    }
}

/// A rigid clump of component spheres (see `crate::clump`): its components
/// are the setup's particles `first .. first + offsets_body.len()`, whose
/// radii and materials they keep; their positions and velocities follow
/// from the clump's pose.
#[derive(Clone, Debug)]
pub struct ClumpSetup {
    pub first: u32,
    /// component centres in the body (principal, centred) frame, m
    pub offsets_body: Vec<DVec3>,
    pub mass: f64,
    /// principal moments of inertia, kg m²
    pub principal_moments: DVec3,
    pub state: crate::clump::RigidState,
}

/// Everything the engine needs; built from a scene by `crate::setup`.
pub struct WorldSetup {
    pub materials: Vec<crate::physics::Material>,
    /// n x n, row-major
    pub pairs: Vec<ContactParams>,
    pub particles: Vec<Particle>,
    /// When each particle enters, s (non-decreasing); empty: all at t = 0.
    /// Particles still to come do not exist for the kernels: they wait at
    /// the end of the particle arrays, past `SimParams::n_particles`.
    pub release_s: Vec<f64>,
    /// Rigid clumps made of some of the particles (empty: all are spheres).
    pub clumps: Vec<ClumpSetup>,
    pub planes: Vec<PlaneWall>,
    pub meshes: Vec<MeshWall>,
    pub gravity: DVec3,
    pub dt: f64,
    pub domain_min: DVec3,
    pub domain_max: DVec3,
    /// absolute skin distance, m
    pub skin: f64,
    pub max_neighbours: u32,
    pub rolling: RollingModel,
    /// speed above which a particle is a runaway, m/s
    pub runaway_speed: f64,
}

/// Force and torque (about the mesh's reference point) exerted by the particles on a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: DVec3,
    pub torque: DVec3,
}

/// Whether `World::advance` keeps one batch in flight while it encodes the
/// next and reads the one before back: on a GPU, so that the host's
/// encoding and readback hide behind the adapter's work (not measured yet:
/// no GPU has been lent); not on a CPU adapter, whose device is the host's
/// own cores: on lavapipe (2 cores) the optimised scoop took 127 s
/// overlapped against 114 s in turn with the driver's two worker threads,
/// and 124 against 120 s on its single queue thread (`LP_NUM_THREADS=0`).
/// `SCOOP_OVERLAP_BATCHES=1` or `0` overrides; the results are the same
/// bit for bit either way.
pub fn overlap_batches(info: &wgpu::AdapterInfo) -> bool {
    let default = info.device_type != wgpu::DeviceType::Cpu;
    match std::env::var("SCOOP_OVERLAP_BATCHES")
        .as_deref()
        .map(str::trim)
    {
        Err(_) => default,
        Ok("1") => true,
        Ok("0") => false,
        Ok(other) => {
            log::warn!(
                "SCOOP_OVERLAP_BATCHES={other:?} is neither 0 nor 1: batches {} on this adapter",
                if default { "overlap" } else { "run in turn" }
            );
            default
        }
    }
}

/// A batch submitted and not yet read back.
struct InFlight {
    batch: u32,
    /// Which of the two staging buffers its readback goes to.
    slot: usize,
    submission: wgpu::SubmissionIndex,
}

/// What one call to `advance` did: every step's wrench on every mesh.
#[derive(Clone, Debug, Default)]
pub struct Advance {
    pub steps: u64,
    pub t_start: f64,
    pub dt: f64,
    /// wrenches[mesh][step]
    pub wrenches: Vec<Vec<Wrench>>,
}

impl Advance {
    /// The wrench at the last step (the value at the output time).
    pub fn last(&self, mesh: usize) -> Wrench {
        self.wrenches[mesh].last().copied().unwrap_or_default()
    }

    /// The mean over all steps (the interval average: keeps the work).
    pub fn mean(&self, mesh: usize) -> Wrench {
        let w = &self.wrenches[mesh];
        if w.is_empty() {
            return Wrench::default();
        }
        let n = w.len() as f64;
        Wrench {
            force: w.iter().map(|x| x.force).sum::<DVec3>() / n,
            torque: w.iter().map(|x| x.torque).sum::<DVec3>() / n,
        }
    }

    /// The largest force magnitude over the steps (keeps the peak).
    pub fn peak_force(&self, mesh: usize) -> f64 {
        self.wrenches[mesh]
            .iter()
            .map(|w| w.force.length())
            .fold(0.0, f64::max)
    }
}

/// The steps one call to [`World::advance`] should cover at most: it keeps
/// every step's wrench on every mesh (48 bytes each), so longer stretches are
/// advanced in pieces of this size (3 MiB a mesh).
pub const MAX_ADVANCE_STEPS: u64 = 1 << 16;

/// One particle's state as read back, in original order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleState {
    pub id: u32,
    pub position: DVec3,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
    pub radius: f64,
    pub mass: f64,
    pub material: u32,
}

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

// Slots of the rebuild dispatch arguments.
const SLOT_PARTICLES: usize = 0;
const SLOT_CELLS: usize = 1;
const SLOT_TRIANGLES: usize = 2;
/// One workgroup (wall_list).
const SLOT_ONE: usize = 3;
const SLOT_SCAN: usize = 4;

pub struct World {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    kernels: Kernels,
    params: SimParams,
    buffers: HashMap<&'static str, wgpu::Buffer>,
    bind_groups: HashMap<&'static str, wgpu::BindGroup>,
    scan: PrefixScan,
    /// Readback buffers of the control block and the mesh wrenches, used
    /// in turn by successive batches.
    staging: [wgpu::Buffer; 2],
    /// Whether `advance` submits a batch before reading the one before back
    /// ([`overlap_batches`]).
    overlap_batches: bool,
    meshes: Vec<MeshWall>,
    planes: Vec<PlaneWall>,
    /// particles the buffers hold, released or not
    n_particles: u32,
    /// (step, particles there from that step on), increasing in both
    releases: Vec<(u64, u32)>,
    n_clumps: u32,
    dt: f64,
    step: u64,
    stats: Stats,
    runaway_speed: f64,
    gpu_bytes: u64,
}

/// Bytes of the pair-history table of `n` particles in one piece:
/// CONTACT_SLOTS slots of `history_width` vec4s each.
fn pair_history_bytes(n: usize, history_width: u32) -> u64 {
    16 * n as u64 * u64::from(CONTACT_SLOTS) * u64::from(history_width)
}

/// The pair-history table in one piece from its halves (`lo`: each
/// particle's slots below HALF_SLOTS, `hi`: the rest), `half` bytes a
/// particle in each; see shaders/shared/pair_history.wgsl.
fn join_pair_history<T: Copy>(lo: &[T], hi: &[T], half: usize) -> Vec<T> {
    lo.chunks_exact(half)
        .zip(hi.chunks_exact(half))
        .flat_map(|(a, b)| a.iter().chain(b).copied())
        .collect()
}

/// The halves of a pair-history table in one piece, `half` a particle each.
fn split_pair_history<T: Copy>(table: &[T], half: usize) -> (Vec<T>, Vec<T>) {
    let rows = table.chunks_exact(2 * half);
    let lo = rows.clone().flat_map(|r| &r[..half]).copied().collect();
    let hi = rows.flat_map(|r| &r[half..]).copied().collect();
    (lo, hi)
}

fn f4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl World {
    pub fn new(ctx: &GpuContext, setup: WorldSetup) -> Result<Self, ScoopError> {
        let device = ctx.device.clone();
        let n = setup.particles.len();
        if n == 0 {
            return Err(ScoopError::Invalid("the scene has no particles".into()));
        }
        if n > INDEX_MASK as usize {
            return Err(ScoopError::Invalid(format!(
                "{n} particles: at most {INDEX_MASK} are supported (27 bits of a neighbour-list entry)"
            )));
        }
        if setup.planes.len() > MAX_PLANES as usize {
            return Err(ScoopError::Invalid(format!(
                "{} planes: at most {MAX_PLANES} are supported; use a mesh for the others",
                setup.planes.len()
            )));
        }
        if setup.meshes.len() > MAX_MESHES as usize {
            return Err(ScoopError::Invalid(format!(
                "{} meshes: at most {MAX_MESHES} are supported; merge some meshes",
                setup.meshes.len()
            )));
        }
        let n_mat = setup.materials.len();
        if setup.pairs.len() != n_mat * n_mat {
            return Err(ScoopError::Invalid(
                "pair table size does not match the materials".into(),
            ));
        }
        for (i, p) in setup.particles.iter().enumerate() {
            if p.material as usize >= n_mat || p.radius.is_nan() || p.radius <= 0.0 {
                return Err(ScoopError::Invalid(format!(
                    "particle {i}: bad material or radius"
                )));
            }
        }
        let n = n as u32;
        let releases = release_schedule(&setup.release_s, n, setup.dt)?;
        let active = releases
            .iter()
            .take_while(|(step, _)| *step == 0)
            .map(|(_, count)| *count)
            .last()
            .unwrap_or(0);

        // Grid: cells at least one interaction range wide; coarsened if the
        // domain would need far more cells than particles.
        let r_max = setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let extent = setup.domain_max - setup.domain_min;
        let mut cell = 2.0 * r_max + setup.skin;
        let cap = (8.0 * n as f64).max(65_536.0);
        while (extent / cell).ceil().max(DVec3::ONE).element_product() > cap {
            cell *= 1.25;
        }
        let dims = (extent / cell).ceil().max(DVec3::ONE);
        let n_cells = dims.element_product() as u32;

        let n_tri: usize = setup.meshes.iter().map(|m| m.triangles.len()).sum();
        let history_width = setup.rolling.history_width();
        let k = setup.max_neighbours;
        let params = SimParams {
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
                0,
                0,
            ],
        };

        // Particle state, in the given order (the first step sorts it).
        // ident: original id, material, clump (NO_CLUMP for a sphere), and a
        // component's share of its clump's mass (f32 bits) for the readback.
        let mut pos = Vec::with_capacity(n as usize);
        let mut vel = Vec::with_capacity(n as usize);
        let mut omega = Vec::with_capacity(n as usize);
        let mut ident = Vec::with_capacity(n as usize);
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
                        ScoopError::Invalid(format!(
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

        let p_groups = n.div_ceil(WG);
        let nu = n as u64;
        let ku = u64::from(k);
        let hw = u64::from(history_width);
        let batch_poses = u64::from(MAX_BATCH) * setup.meshes.len().max(1) as u64;
        let limit = ctx.limits.max_storage_buffer_binding_size;
        let pair_table = pair_history_bytes(n as usize, history_width);
        let split_history = pair_table > limit;
        let sizes: Vec<(&'static str, u64)> = vec![
            ("ref_pos", 16 * nu),
            ("load", 16 * u64::from(setup.rolling.load_vec4s()) * nu),
            ("pos_scratch", 16 * nu),
            ("vel_scratch", 16 * nu),
            ("omega_scratch", 16 * nu),
            ("ident_scratch", 16 * nu),
            ("particle_cell", 4 * nu),
            ("sorted_old", 4 * nu),
            ("cell_start", 4 * u64::from(n_cells)),
            ("cell_fill", 4 * u64::from(n_cells)),
            ("nbr_list", 4 * nu * (ku + 1)),
            // histories by original id, only for touching pairs and walls;
            // the pairs' in two halves where one table outgrows a binding
            // (shaders/shared/pair_history.wgsl)
            (
                "contact_hist",
                pair_table / if split_history { 2 } else { 1 },
            ),
            (
                "contact_hist_hi",
                if split_history { pair_table / 2 } else { 16 },
            ),
            ("wall_cand", 4 * nu * u64::from(MAX_WALL_CANDIDATES + 1)),
            ("wall_hist", 16 * nu * u64::from(WALL_SLOTS) * hw),
            ("slot_mask", 8 * nu),
            ("tri_ref", 16 * 3 * n_tri as u64),
            ("mesh_pose", 80 * batch_poses),
            (
                "wrench_partial",
                32 * u64::from(p_groups) * setup.meshes.len().max(1) as u64,
            ),
            ("wrench_series", 32 * batch_poses),
            // per particle: near a wall? and the list of those that are
            ("wall_flag", 4 * nu),
            ("wall_particles", 4 * nu),
        ];
        for (name, bytes) in sizes
            .iter()
            .chain([("pos", 16 * nu), ("vel", 16 * nu)].iter())
        {
            if *bytes > limit {
                // Every buffer that can outgrow a binding grows with the particles.
                let fit = limit / (*bytes / nu).max(1);
                let advice = if *name == "nbr_list" {
                    format!(
                        "use a smaller neighbour.max_neighbours ({k} now) or fewer particles \
                         (at most {fit} fit at this max_neighbours), or a larger GPU"
                    )
                } else {
                    format!("use at most {fit} particles on this adapter, or a larger GPU")
                };
                return Err(ScoopError::SceneTooLarge {
                    adapter: ctx.info.name.clone(),
                    buffer: (*name).into(),
                    bytes: *bytes,
                    limit,
                    advice,
                });
            }
        }

        let mut buffers: HashMap<&'static str, wgpu::Buffer> = HashMap::new();
        let none = wgpu::BufferUsages::empty();
        buffers.insert("params", uniform_init(&device, "scoop.params", &params));
        let control = Control {
            force_rebuild: 1,
            error_particle: u32::MAX,
            error_step: u32::MAX,
            ..Default::default()
        };
        buffers.insert(
            "control",
            storage_init(&device, "scoop.control", &[control], none),
        );
        buffers.insert("pairs", storage_init(&device, "scoop.pairs", &pairs, none));
        buffers.insert(
            "planes",
            storage_init(&device, "scoop.planes", &planes, none),
        );
        buffers.insert(
            "meshes",
            storage_init(&device, "scoop.meshes", &mesh_info, none),
        );
        buffers.insert(
            "tri_local",
            storage_init(&device, "scoop.tri_local", &tri_local, none),
        );
        buffers.insert(
            "tri_mesh",
            storage_init(&device, "scoop.tri_mesh", &tri_mesh, none),
        );
        buffers.insert(
            "tri_world",
            storage_init(&device, "scoop.tri_world", &tri_world_init, none),
        );
        buffers.insert("pos", storage_init(&device, "scoop.pos", &pos, none));
        buffers.insert("vel", storage_init(&device, "scoop.vel", &vel, none));
        buffers.insert("omega", storage_init(&device, "scoop.omega", &omega, none));
        buffers.insert("ident", storage_init(&device, "scoop.ident", &ident, none));
        for (name, data) in [
            (
                "clump_info",
                bytemuck::cast_slice::<[u32; 4], u8>(&clumps.info),
            ),
            ("clump_mass", bytemuck::cast_slice(&clumps.mass)),
            ("body_offset", bytemuck::cast_slice(&clumps.body_offset)),
            ("clump_pos", bytemuck::cast_slice(&clumps.position)),
            ("clump_vel", bytemuck::cast_slice(&clumps.velocity)),
            ("clump_quat", bytemuck::cast_slice(&clumps.orientation)),
            (
                "clump_momentum",
                bytemuck::cast_slice(&clumps.momentum_body),
            ),
            ("slot_of", bytemuck::cast_slice(&clumps.slot_of)),
        ] {
            buffers.insert(name, storage_init(&device, name, data, none));
        }
        for (name, bytes) in &sizes {
            buffers.insert(name, storage_zeroed(&device, name, *bytes));
        }
        // Branches on these are resolved when the pipelines are built, so a
        // CPU adapter never runs the other model's code under a lane mask;
        // and one workgroup size is chosen per kind of adapter.
        let kernels = Kernels::new(
            &device,
            &[
                (
                    "EPSD",
                    f64::from(u8::from(setup.rolling == RollingModel::Epsd)),
                ),
                (
                    "RELATIVE_SPIN",
                    f64::from(u8::from(setup.rolling == RollingModel::ConstantTorque)),
                ),
                ("SINGLE_MATERIAL", f64::from(params.clumps[1])),
                // step_begin's threads (see its header)
                ("BEGIN_WG", if ctx.is_software() { 64.0 } else { 256.0 }),
                ("SPLIT_HISTORY", f64::from(u8::from(split_history))),
            ],
        )?;
        let scan = PrefixScan::new(&device, &kernels, &buffers["cell_start"], n_cells)?;
        // Full sizes of every rebuild dispatch, by slot; step_begin copies
        // them (or zeros) into the indirect arguments each step.
        let mut args_full: Vec<u32> = Vec::new();
        for groups in [
            p_groups,
            n_cells.div_ceil(WG),
            (n_tri as u32).div_ceil(WG),
            1,
        ] {
            args_full.extend(dispatch_dims(groups));
        }
        for groups in scan.level_groups() {
            args_full.extend(dispatch_dims(groups));
        }
        buffers.insert(
            "rebuild_args_full",
            storage_init(&device, "scoop.rebuild_args_full", &args_full, none),
        );
        buffers.insert(
            "rebuild_args",
            storage_init(
                &device,
                "scoop.rebuild_args",
                &vec![0u32; args_full.len()],
                wgpu::BufferUsages::INDIRECT,
            ),
        );
        // wall_forces' dispatch, written by wall_list at each list build
        buffers.insert(
            "wall_args",
            storage_init(
                &device,
                "scoop.wall_args",
                &[0u32; 4],
                wgpu::BufferUsages::INDIRECT,
            ),
        );
        let gpu_bytes = buffers.values().map(|b| b.size()).sum::<u64>();
        let mut bind_groups = HashMap::new();
        for (name, _) in crate::gpu::shaders::KERNELS {
            if name.starts_with("scan_") {
                continue;
            }
            let bg = kernels.get(name).bind(&device, |b| buffers.get(b))?;
            bind_groups.insert(*name, bg);
        }
        // two, so that one batch's readback can land while the host reads
        // the one before (World::advance)
        let staging = ["scoop.staging.0", "scoop.staging.1"].map(|label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (std::mem::size_of::<Control>() as u64 + 32 * batch_poses)
                    .next_multiple_of(16),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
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
            runaway_speed: setup.runaway_speed,
            gpu_bytes,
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

    /// The clumps' state (centre of mass, velocity, orientation, body-frame
    /// angular velocity), in setup order.
    pub fn read_clumps(&self) -> Result<Vec<crate::clump::RigidState>, ScoopError> {
        let nc = self.n_clumps as usize;
        if nc == 0 {
            return Ok(Vec::new());
        }
        let read = |name: &str| -> Result<Vec<[f32; 4]>, ScoopError> {
            read_back(&self.device, &self.queue, &self.buffers[name], nc)
        };
        let (x, v, q, pi) = (
            read("clump_pos")?,
            read("clump_vel")?,
            read("clump_quat")?,
            read("clump_momentum")?,
        );
        let inertia = read("clump_mass")?;
        let v3 = |a: [f32; 4]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
        Ok((0..nc)
            .map(|c| crate::clump::RigidState {
                position: v3(x[c]),
                velocity: v3(v[c]),
                orientation: glam::DQuat::from_xyzw(
                    q[c][0].into(),
                    q[c][1].into(),
                    q[c][2].into(),
                    q[c][3].into(),
                ),
                angular_velocity_body: v3(pi[c]) / v3(inertia[c]),
            })
            .collect())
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
        self.meshes[m].triangles_at(self.time())
    }

    /// Replace a mesh's prescribed motion from now on.
    pub fn set_motion(&mut self, mesh: usize, motion: Box<dyn MeshMotion>) {
        self.meshes[mesh].motion = motion;
    }

    /// Advance `steps` time steps, in batches of at most MAX_BATCH steps per
    /// submission. Stops with a diagnosis if the run diverges.
    pub fn advance(&mut self, steps: u64) -> Result<Advance, ScoopError> {
        let mut out = Advance {
            steps: 0,
            t_start: self.time(),
            dt: self.dt,
            wrenches: vec![
                Vec::with_capacity(steps.min(MAX_ADVANCE_STEPS) as usize);
                self.meshes.len()
            ],
        };
        let mut left = steps;
        // With `overlap_batches`, the next batch is encoded and submitted
        // before the host waits for the one in flight, so the adapter is not
        // idle while the host encodes (16-29 us a step on lavapipe, as much
        // as a small scene's whole step on a GPU) and reads back. The GPU
        // work and its order are those of one batch after the other.
        let mut in_flight: Option<InFlight> = None;
        loop {
            if !self.overlap_batches
                && let Some(done) = in_flight.take()
            {
                self.finish_batch(done, &mut out)?;
            }
            let next = if left > 0 {
                let first = self.step + in_flight.as_ref().map_or(0, |f| u64::from(f.batch));
                self.release_due(first);
                // A batch ends where the next particles enter.
                let until_release = self
                    .releases
                    .iter()
                    .find(|(step, count)| *step > first && *count > self.params.n_particles)
                    .map_or(u64::MAX, |(step, _)| step - first);
                let batch = left.min(u64::from(MAX_BATCH)).min(until_release) as u32;
                left -= u64::from(batch);
                let slot = in_flight.as_ref().map_or(0, |f| 1 - f.slot);
                Some(self.submit_batch(batch, first, slot))
            } else {
                None
            };
            if let Some(done) = in_flight.take()
                && let Err(e) = self.finish_batch(done, &mut out)
            {
                // A divergence froze the state (the integrators stop on the
                // error flag), so the batch behind it changed nothing; a
                // list overflow does not freeze it, but ends the run (no
                // caller goes on from one). Let the batch drain before the
                // caller reads the world for its diagnosis.
                if next.is_some() {
                    let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
                }
                return Err(e);
            }
            match next {
                Some(f) => in_flight = Some(f),
                None => break,
            }
        }
        Ok(out)
    }

    /// Bring in the particles whose release step has come by step `at`:
    /// they already wait in the slots past the released ones (a rebuild only
    /// sorts released particles), so raising the count and forcing a list
    /// rebuild is all.
    fn release_due(&mut self, at: u64) {
        let due = self
            .releases
            .iter()
            .take_while(|(step, _)| *step <= at)
            .map(|(_, count)| *count)
            .last()
            .unwrap_or(0);
        if due > self.params.n_particles {
            log::debug!(
                "step {at}: {} particles enter ({} in all)",
                due - self.params.n_particles,
                due
            );
            self.set_released(due);
        }
    }

    /// Set the number of released particles and rebuild the lists on the next step.
    fn set_released(&mut self, count: u32) {
        self.params.n_particles = count;
        self.queue
            .write_buffer(&self.buffers["params"], 0, bytemuck::bytes_of(&self.params));
        self.queue.write_buffer(
            &self.buffers["control"],
            std::mem::offset_of!(Control, force_rebuild) as u64,
            bytemuck::bytes_of(&1u32),
        );
    }

    /// Encode and submit `batch` steps from step `first_step`, their
    /// readback into staging buffer `slot`.
    fn submit_batch(&mut self, batch: u32, first_step: u64, slot: usize) -> InFlight {
        let n_meshes = self.meshes.len();
        self.upload_batch(batch, first_step);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("scoop.batch"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("scoop.steps"),
                timestamp_writes: None,
            });
            let mut passes = Passes::One(&mut pass);
            self.encode_steps(&mut passes, batch);
        }
        let control_bytes = std::mem::size_of::<Control>() as u64;
        let series_bytes = 32 * u64::from(batch) * n_meshes as u64;
        let staging = &self.staging[slot];
        encoder.copy_buffer_to_buffer(&self.buffers["control"], 0, staging, 0, control_bytes);
        if series_bytes > 0 {
            encoder.copy_buffer_to_buffer(
                &self.buffers["wrench_series"],
                0,
                staging,
                control_bytes,
                series_bytes,
            );
        }
        let submission = self.queue.submit([encoder.finish()]);
        InFlight {
            batch,
            slot,
            submission,
        }
    }

    /// Wait for a submitted batch, read its control block and wrenches back
    /// into `out`, and move the world's clock on by it (or stop it at the
    /// failing step).
    fn finish_batch(&mut self, done: InFlight, out: &mut Advance) -> Result<(), ScoopError> {
        let InFlight {
            batch,
            slot,
            submission,
        } = done;
        let n_meshes = self.meshes.len();
        let control_bytes = std::mem::size_of::<Control>() as u64;
        let series_bytes = 32 * u64::from(batch) * n_meshes as u64;
        let raw: Vec<u32> = map_read_after(
            &self.device,
            &self.staging[slot],
            control_bytes + series_bytes,
            Some(submission),
        )?;
        let words = std::mem::size_of::<Control>() / 4;
        let control: Control = bytemuck::pod_read_unaligned(bytemuck::cast_slice(&raw[..words]));
        let series: &[f32] = bytemuck::cast_slice(&raw[words..]);
        for s in 0..batch as usize {
            for (m, trace) in out.wrenches.iter_mut().enumerate() {
                let o = 8 * (s * n_meshes + m);
                let v = |k: usize| {
                    DVec3::new(
                        series[o + k] as f64,
                        series[o + k + 1] as f64,
                        series[o + k + 2] as f64,
                    )
                };
                trace.push(Wrench {
                    force: v(0),
                    torque: v(4),
                });
            }
        }
        let first_step = self.step;
        let previous_overflow = self.stats.contact_slot_overflow;
        let previous_mesh_overflow = self.stats.mesh_share_overflow;
        let previous_wall_overflow = self.stats.wall_slot_overflow;
        let (mesh_overflow, wall_overflow) = control.overflows();
        self.step += u64::from(batch);
        out.steps += u64::from(batch);
        self.stats = Stats {
            steps: self.step,
            rebuilds: control.rebuild_count,
            max_neighbours_seen: self
                .stats
                .max_neighbours_seen
                .max(control.max_neighbours_seen),
            max_wall_candidates_seen: self
                .stats
                .max_wall_candidates_seen
                .max(control.max_wall_candidates_seen),
            contact_slot_overflow: self
                .stats
                .contact_slot_overflow
                .max(control.contact_slot_overflow),
            mesh_share_overflow: self.stats.mesh_share_overflow.max(mesh_overflow),
            wall_slot_overflow: self.stats.wall_slot_overflow.max(wall_overflow),
        };
        if wall_overflow > previous_wall_overflow {
            log::warn!(
                "a particle touched {} walls at once; the {} beyond the first {WALL_SLOTS} were evaluated \
                 without tangential history (friction underestimated there): fewer planes, or a mesh \
                 without folds finer than a particle, keep contacts within the slots",
                wall_overflow,
                wall_overflow - WALL_SLOTS
            );
        }
        if mesh_overflow > previous_mesh_overflow {
            log::warn!(
                "a particle touched more than {MESH_SHARES} meshes at once ({} contacts beyond them): the \
                 forces and torques read back for the meshes miss its reaction on the others (its own \
                 motion is right); join meshes that meet at a corner into one mesh, or make fixed walls planes",
                mesh_overflow - MESH_SHARES
            );
        }
        if control.contact_slot_overflow > previous_overflow {
            log::warn!(
                "a particle held {} contacts at once; the {} beyond the first {CONTACT_SLOTS} were evaluated \
                 without tangential history (friction underestimated there): a size distribution this wide \
                 needs more contact slots than Scoop keeps",
                control.contact_slot_overflow,
                control.contact_slot_overflow - CONTACT_SLOTS
            );
        }
        if control.error_code != 0 {
            // The state froze at the failing step: the world's clock stops there too.
            self.step = (u64::from(control.error_step) + 1).clamp(first_step, self.step);
            return Err(self.diagnose(&control));
        }
        if control.max_neighbours_seen > self.params.max_neighbours {
            return Err(ScoopError::NeighbourOverflow {
                seen: control.max_neighbours_seen,
                capacity: self.params.max_neighbours,
            });
        }
        if control.max_wall_candidates_seen > MAX_WALL_CANDIDATES {
            return Err(ScoopError::WallCandidateOverflow {
                seen: control.max_wall_candidates_seen,
                capacity: MAX_WALL_CANDIDATES,
            });
        }
        Ok(())
    }

    fn diagnose(&self, control: &Control) -> ScoopError {
        let failure = match control.error_code {
            ERR_NAN => Failure::NotFinite,
            ERR_ESCAPED => Failure::Escaped,
            _ => Failure::Runaway,
        };
        let state = self.read_particles().ok();
        let p = state
            .as_ref()
            .and_then(|s| s.get(control.error_particle as usize).copied());
        let step = u64::from(control.error_step);
        ScoopError::Diverged(Box::new(Diagnosis {
            failure,
            particle: control.error_particle,
            step,
            time_s: step as f64 * self.dt,
            position: p.map(|p| p.position).unwrap_or(DVec3::NAN),
            velocity: p.map(|p| p.velocity).unwrap_or(DVec3::NAN),
            radius: p.map(|p| p.radius).unwrap_or(f64::NAN),
            dt_s: self.dt,
            runaway_speed: self.runaway_speed,
        }))
    }

    /// Upload every step's mesh poses for the `batch` steps from step
    /// `first_step`, and restart the batch's step counter.
    fn upload_batch(&self, batch: u32, first_step: u64) {
        let n_meshes = self.meshes.len();
        if n_meshes > 0 {
            let mut poses = Vec::with_capacity(batch as usize * n_meshes);
            for s in 0..batch {
                let t = (first_step + u64::from(s)) as f64 * self.dt;
                for m in &self.meshes {
                    let p: RigidPose = m.motion.pose_at(t);
                    let q = p.orientation.normalize();
                    poses.push(MeshPose {
                        position: f4(p.position, 0.0),
                        orientation: [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
                        velocity: f4(p.velocity, 0.0),
                        angular_velocity: f4(p.angular_velocity, 0.0),
                        torque_reference: f4(p.to_world(m.torque_reference), 0.0),
                    });
                }
            }
            self.queue
                .write_buffer(&self.buffers["mesh_pose"], 0, bytemuck::cast_slice(&poses));
        }
        // step_in_batch is the first field of the control block
        self.queue
            .write_buffer(&self.buffers["control"], 0, bytemuck::bytes_of(&0u32));
    }

    fn dispatch(&self, passes: &mut Passes, kernel: &'static str, groups: u32) {
        passes.run(kernel, |pass| {
            pass.set_pipeline(&self.kernels.get(kernel).pipeline);
            pass.set_bind_group(0, &self.bind_groups[kernel], &[]);
            let [x, y, z] = dispatch_dims(groups);
            pass.dispatch_workgroups(x, y, z);
        });
    }

    fn dispatch_rebuild(&self, passes: &mut Passes, kernel: &'static str, slot: usize) {
        self.dispatch_indirect(passes, kernel, "rebuild_args", 12 * slot as u64);
    }

    /// Dispatch `kernel` with the workgroup counts at `offset` in buffer `args`.
    fn dispatch_indirect(
        &self,
        passes: &mut Passes,
        kernel: &'static str,
        args: &'static str,
        offset: u64,
    ) {
        passes.run(kernel, |pass| {
            pass.set_pipeline(&self.kernels.get(kernel).pipeline);
            pass.set_bind_group(0, &self.bind_groups[kernel], &[]);
            pass.dispatch_workgroups_indirect(&self.buffers[args], offset);
        });
    }

    /// The steps of a batch: each step's kernels, with the end of one step
    /// and the start of the next in one dispatch (`step_turn`) between them.
    fn encode_steps(&self, pass: &mut Passes, steps: u32) {
        for s in 0..steps {
            self.encode_step(pass, s == 0);
        }
        if steps > 0 {
            self.dispatch(pass, "step_end", 1);
        }
    }

    /// One step, from its start (in `step_begin` for the batch's first step,
    /// else in `step_turn` after the previous step's end) to its last force
    /// and integration kernels; the step ends in the next dispatch.
    fn encode_step(&self, pass: &mut Passes, first_in_batch: bool) {
        let p_groups = self.n_particles.div_ceil(WG);
        let has_tri = self.params.n_triangles > 0;
        let has_walls = has_tri || self.params.n_planes > 0;
        // the meshes placed and the rebuild decided, in one workgroup
        let begin = if first_in_batch {
            "step_begin"
        } else {
            "step_turn"
        };
        self.dispatch(pass, begin, 1);
        // The rebuild: every dispatch sized by step_begin (zero when not needed).
        self.dispatch_rebuild(pass, "grid_clear", SLOT_CELLS);
        self.dispatch_rebuild(pass, "grid_count", SLOT_PARTICLES);
        let args = &self.buffers["rebuild_args"];
        pass.run("scan", |pass| {
            self.scan.encode(pass, &self.kernels, |pass, level| {
                pass.dispatch_workgroups_indirect(args, 12 * (SLOT_SCAN + level) as u64);
            })
        });
        self.dispatch_rebuild(pass, "grid_scatter", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "grid_cell_sort", SLOT_CELLS);
        self.dispatch_rebuild(pass, "reorder_gather", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "reorder_commit", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "neighbour_build", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "wall_candidates", SLOT_PARTICLES);
        if has_walls {
            self.dispatch_rebuild(pass, "wall_list", SLOT_ONE);
        }
        if has_tri {
            self.dispatch_rebuild(pass, "mesh_ref", SLOT_TRIANGLES);
        }
        self.dispatch(pass, "contact_forces", p_groups);
        if has_walls {
            // only the particles near a wall (wall_list's list)
            self.dispatch_indirect(pass, "wall_forces", "wall_args", 0);
        }
        self.dispatch(pass, "integrate", p_groups);
        if self.n_clumps > 0 {
            self.dispatch(pass, "clump_step", self.n_clumps.div_ceil(WG));
        }
    }

    /// Time each kernel over `steps` steps (at most 32) with timestamp queries,
    /// one timed pass per kernel; returns (kernel, mean ms per step), in step
    /// order. The steps are real: the world advances. Needs an adapter with
    /// timestamp queries (lavapipe has them).
    pub fn profile(&mut self, steps: u32) -> Result<Vec<(String, f64)>, ScoopError> {
        if !self
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return Err(ScoopError::Invalid(format!(
                "adapter '{}' has no timestamp queries",
                self.adapter
            )));
        }
        let steps = steps.clamp(1, 32);
        let per_step = 24u32;
        let count = 2 * per_step * steps;
        let queries = self.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("scoop.profile"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let resolve = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scoop.profile.resolve"),
            size: 8 * u64::from(count),
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scoop.profile.staging"),
            size: 8 * u64::from(count),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.upload_batch(steps, self.step);
        let mut labels = Vec::new();
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("scoop.profile"),
            });
        {
            let mut passes = Passes::Timed {
                encoder: &mut encoder,
                queries: &queries,
                labels: &mut labels,
            };
            self.encode_steps(&mut passes, steps);
        }
        let used = 2 * labels.len() as u32;
        encoder.resolve_query_set(&queries, 0..used, &resolve, 0);
        encoder.copy_buffer_to_buffer(&resolve, 0, &staging, 0, 8 * u64::from(used));
        self.queue.submit([encoder.finish()]);
        let ticks: Vec<u64> = map_read(&self.device, &staging, 8 * u64::from(used))?;
        self.step += u64::from(steps);
        let period_ms = f64::from(self.queue.get_timestamp_period()) * 1e-6;
        let mut out: Vec<(String, f64)> = Vec::new();
        for (k, label) in labels.iter().enumerate() {
            let ms =
                ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * period_ms / f64::from(steps);
            match out.iter_mut().find(|(l, _)| l == label) {
                Some((_, total)) => *total += ms,
                None => out.push((label.to_string(), ms)),
            }
        }
        Ok(out)
    }

    /// The particles' state, in their original order.
    /// Particles still to be released are not there, and not returned.
    pub fn read_particles(&self) -> Result<Vec<ParticleState>, ScoopError> {
        let n = self.params.n_particles as usize;
        let pos: Vec<[f32; 4]> = read_back(&self.device, &self.queue, &self.buffers["pos"], n)?;
        let vel: Vec<[f32; 4]> = read_back(&self.device, &self.queue, &self.buffers["vel"], n)?;
        let omega: Vec<[f32; 4]> = read_back(&self.device, &self.queue, &self.buffers["omega"], n)?;
        let ident: Vec<[u32; 4]> = read_back(&self.device, &self.queue, &self.buffers["ident"], n)?;
        decode_particles(&pos, &vel, &omega, &ident)
    }

    /// Original ids in memory order (cell order after the last rebuild).
    pub fn memory_order(&self) -> Result<Vec<u32>, ScoopError> {
        let ident: Vec<[u32; 4]> = read_back(
            &self.device,
            &self.queue,
            &self.buffers["ident"],
            self.params.n_particles as usize,
        )?;
        Ok(ident.iter().map(|m| m[0]).collect())
    }

    /// Each particle's neighbour-list entries, in memory order.
    fn neighbour_entries(&self) -> Result<Vec<Vec<u32>>, ScoopError> {
        let n = self.params.n_particles as usize;
        let stride = self.params.max_neighbours as usize + 1;
        let list: Vec<u32> = read_back(
            &self.device,
            &self.queue,
            &self.buffers["nbr_list"],
            n * stride,
        )?;
        Ok(list
            .chunks(stride)
            .map(|row| row[1..=row[0] as usize].to_vec())
            .collect())
    }

    /// The particles `wall_forces` visits (those near a wall at the last list
    /// build), as memory indices in list order; for the compaction tests.
    pub fn wall_listed(&self) -> Result<Vec<u32>, ScoopError> {
        let control: Vec<Control> =
            read_back(&self.device, &self.queue, &self.buffers["control"], 1)?;
        let count = control[0].wall_particle_count as usize;
        if count == 0 {
            return Ok(Vec::new());
        }
        read_back(
            &self.device,
            &self.queue,
            &self.buffers["wall_particles"],
            count,
        )
    }

    /// Particle-particle contacts (pairs, counted once) and particle-wall
    /// contacts touching at the last step.
    pub fn contact_counts(&self) -> Result<(u64, u64), ScoopError> {
        let n = self.params.n_particles as usize;
        let pp = self
            .neighbour_entries()?
            .iter()
            .flatten()
            .filter(|&&e| e & IN_CONTACT != 0)
            .count() as u64;
        let hw = self.params.history_width as usize;
        let slots = WALL_SLOTS as usize;
        let hist: Vec<[f32; 4]> = read_back(
            &self.device,
            &self.queue,
            &self.buffers["wall_hist"],
            n * slots * hw,
        )?;
        let walls = (0..n * slots)
            .filter(|&s| hist[s * hw][3].to_bits() != 0)
            .count() as u64;
        Ok((pp / 2, walls))
    }

    /// Every pair of the current neighbour lists (or only those touching at
    /// the last step) as (id, id) with id < id, sorted; for the all-pairs
    /// comparison tests.
    pub fn neighbour_pairs(&self, touching_only: bool) -> Result<Vec<(u32, u32)>, ScoopError> {
        let n = self.params.n_particles as usize;
        let list = self.neighbour_entries()?;
        let order = self.memory_order()?;
        let mut pairs = Vec::new();
        for i in 0..n {
            for &e in &list[i] {
                if touching_only && e & IN_CONTACT == 0 {
                    continue;
                }
                let (a, b) = (order[i], order[(e & INDEX_MASK) as usize]);
                pairs.push((a.min(b), a.max(b)));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        Ok(pairs)
    }

    /// Every pair contact history held, as (id, partner id, slot, tangential
    /// spring) by original ids, sorted, and the touching list entries as
    /// (id, partner id, slot), sorted: each entry must name a held slot whose
    /// partner is the entry's, for the history-table tests.
    #[allow(clippy::type_complexity)]
    pub fn pair_histories(
        &self,
    ) -> Result<(Vec<(u32, u32, u32, [f32; 3])>, Vec<(u32, u32, u32)>), ScoopError> {
        let n = self.params.n_particles as usize;
        let hw = self.params.history_width as usize;
        let slots = CONTACT_SLOTS as usize;
        let hist = self.pair_history_table()?;
        let masks: Vec<[u32; 2]> =
            read_back(&self.device, &self.queue, &self.buffers["slot_mask"], n)?;
        let mut held = Vec::new();
        for (id, mask) in masks.iter().enumerate() {
            for s in 0..slots {
                if mask[0] & (1 << s) != 0 {
                    let h = hist[(id * slots + s) * hw];
                    held.push((id as u32, h[3].to_bits(), s as u32, [h[0], h[1], h[2]]));
                }
            }
        }
        held.sort_by_key(|h| (h.0, h.1, h.2));
        let list = self.neighbour_entries()?;
        let order = self.memory_order()?;
        let mut entries = Vec::new();
        for i in 0..n {
            for &e in &list[i] {
                if e & IN_CONTACT != 0 {
                    let slot = (e >> SLOT_SHIFT) & SLOT_BITS;
                    entries.push((order[i], order[(e & INDEX_MASK) as usize], slot));
                }
            }
        }
        entries.sort_unstable();
        Ok((held, entries))
    }

    /// Whether the pair histories are kept in two halves (a table in one
    /// piece would outgrow a storage binding on this adapter).
    pub fn pair_history_split(&self) -> bool {
        self.buffers["contact_hist_hi"].size() == self.buffers["contact_hist"].size()
    }

    /// The pair-history table in one piece (CONTACT_SLOTS x history_width
    /// vec4s per original id), however the world keeps it.
    fn pair_history_table(&self) -> Result<Vec<[f32; 4]>, ScoopError> {
        let vec4s = pair_history_bytes(self.n_particles as usize, self.params.history_width) / 16;
        let read = |name: &str, count: u64| {
            read_back::<[f32; 4]>(
                &self.device,
                &self.queue,
                &self.buffers[name],
                count as usize,
            )
        };
        if !self.pair_history_split() {
            return read("contact_hist", vec4s);
        }
        let half = vec4s as usize / self.n_particles as usize / 2;
        Ok(join_pair_history(
            &read("contact_hist", vec4s / 2)?,
            &read("contact_hist_hi", vec4s / 2)?,
            half,
        ))
    }

    /// Write a saved state's pair histories into this world's table(s),
    /// whichever way the state kept them: in one piece, in halves, or (saved
    /// before the halves existed) in one piece with no `contact_hist_hi`.
    fn upload_pair_history(&self, state: &EngineState) -> Result<(), ScoopError> {
        let saved = |name: &str| {
            state
                .buffers
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, b)| b.as_slice())
        };
        let lo = saved("contact_hist").ok_or_else(|| {
            ScoopError::Invalid("the saved state lacks buffer 'contact_hist'".into())
        })?;
        let n = self.n_particles as usize;
        let bytes = pair_history_bytes(n, self.params.history_width) as usize;
        let half = bytes / n / 2;
        let table = match saved("contact_hist_hi") {
            Some(hi) if hi.len() == lo.len() && lo.len() == bytes / 2 => {
                join_pair_history(lo, hi, half)
            }
            _ => lo.to_vec(),
        };
        if table.len() != bytes {
            return Err(ScoopError::Invalid(format!(
                "the saved pair histories have {} bytes, this world's have {bytes}",
                table.len()
            )));
        }
        if self.pair_history_split() {
            let (a, b) = split_pair_history(&table, half);
            self.queue
                .write_buffer(&self.buffers["contact_hist"], 0, &a);
            self.queue
                .write_buffer(&self.buffers["contact_hist_hi"], 0, &b);
        } else {
            self.queue
                .write_buffer(&self.buffers["contact_hist"], 0, &table);
        }
        Ok(())
    }

    /// The GPU buffers by name (for tests and tools that inspect the state).
    pub fn buffer(&self, name: &str) -> Option<&wgpu::Buffer> {
        self.buffers.get(name)
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }
}

/// The GPU buffers that carry a run from one step to the next; everything
/// else is rebuilt or rewritten before it is read.
pub const STATE_BUFFERS: &[&str] = &[
    "control",
    "clump_info",
    "clump_mass",
    "body_offset",
    "clump_pos",
    "clump_vel",
    "clump_quat",
    "clump_momentum",
    "slot_of",
    "pos",
    "vel",
    "omega",
    "ident",
    "ref_pos",
    "nbr_list",
    "contact_hist",
    "contact_hist_hi",
    "wall_cand",
    "wall_flag",
    "wall_particles",
    "wall_args",
    "wall_hist",
    "slot_mask",
    "tri_world",
    "tri_ref",
];

/// A world's complete state, raw and in memory order: restoring it into a
/// world built from the same setup continues the run bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineState {
    pub step: u64,
    pub dt: f64,
    pub params: SimParams,
    pub buffers: Vec<(String, Vec<u8>)>,
}

impl World {
    /// Read the state back (blocks).
    pub fn save_state(&self) -> Result<EngineState, ScoopError> {
        let mut buffers = Vec::new();
        for name in STATE_BUFFERS {
            let buf = &self.buffers[name];
            let bytes: Vec<u8> = read_back(&self.device, &self.queue, buf, buf.size() as usize)?;
            buffers.push((name.to_string(), bytes));
        }
        Ok(EngineState {
            step: self.step,
            dt: self.dt,
            params: self.params,
            buffers,
        })
    }

    /// Continue from `state`. The world must have been built from the same
    /// setup (same particles, walls, grid and time step), else the state is
    /// refused with what differs.
    pub fn restore_state(&mut self, state: &EngineState) -> Result<(), ScoopError> {
        // The released count is part of the state (a pour may be under way).
        let same_world = SimParams {
            n_particles: self.params.n_particles,
            ..state.params
        } == self.params;
        if !same_world
            || state.params.n_particles > self.n_particles
            || state.dt.to_bits() != self.dt.to_bits()
        {
            return Err(ScoopError::Invalid(format!(
                "the saved state does not fit this world (saved: {} particles, {} meshes, {} triangles, grid {:?}, \
                 dt {:.4e} s; this world: {} particles, {} meshes, {} triangles, grid {:?}, dt {:.4e} s)",
                state.params.n_particles,
                state.params.n_meshes,
                state.params.n_triangles,
                &state.params.grid_dims[..3],
                state.dt,
                self.params.n_particles,
                self.params.n_meshes,
                self.params.n_triangles,
                &self.params.grid_dims[..3],
                self.dt
            )));
        }
        self.upload_saved(state, STATE_BUFFERS)?;
        self.params.n_particles = state.params.n_particles;
        self.queue
            .write_buffer(&self.buffers["params"], 0, bytemuck::bytes_of(&self.params));
        self.queue.submit([]);
        self.step = state.step;
        Ok(())
    }
}

impl World {
    /// Write the saved buffers `names` of `state` into this world's buffers
    /// of the same names (sizes checked).
    fn upload_saved(&self, state: &EngineState, names: &[&str]) -> Result<(), ScoopError> {
        for name in names {
            // the pair histories' one or two tables go together
            match *name {
                "contact_hist" => {
                    self.upload_pair_history(state)?;
                    continue;
                }
                "contact_hist_hi" => continue,
                _ => {}
            }
            let (_, bytes) = state
                .buffers
                .iter()
                .find(|(n, _)| n == name)
                .ok_or_else(|| {
                    ScoopError::Invalid(format!("the saved state lacks buffer '{name}'"))
                })?;
            let buf = &self.buffers[name];
            if bytes.len() as u64 != buf.size() {
                return Err(ScoopError::Invalid(format!(
                    "saved buffer '{name}' has {} bytes, this world's has {}",
                    bytes.len(),
                    buf.size()
                )));
            }
            self.queue.write_buffer(buf, 0, bytes);
        }
        Ok(())
    }
}

/// The buffers that follow the particles into a world with other walls:
/// their state, pair histories, and wall histories (whose keys stay valid
/// when the new world's planes are the same and its meshes extend the old
/// ones: triangle indices of the old meshes do not change).
const PARTICLE_BUFFERS: &[&str] = &[
    "clump_info",
    "clump_mass",
    "body_offset",
    "clump_pos",
    "clump_vel",
    "clump_quat",
    "clump_momentum",
    "slot_of",
    "pos",
    "vel",
    "omega",
    "ident",
    "ref_pos",
    "contact_hist",
    "contact_hist_hi",
    "wall_hist",
    "slot_mask",
];

impl World {
    /// Start from the particles of `state` (a settled pile, say) in a world
    /// with the same particles, time step and planes and with more meshes
    /// (a bucket): particle state and contact histories are carried, the
    /// neighbour lists are rebuilt on the next step, and the clock continues
    /// from the state's step (so prescribed motions stay in step).
    pub fn restore_particles(&mut self, state: &EngineState) -> Result<(), ScoopError> {
        let (a, b) = (&state.params, &self.params);
        let differs = |what: &str, saved: u64, here: u64| {
            ScoopError::Invalid(format!(
                "the saved particles do not fit this world: {what} {saved} saved, {here} here"
            ))
        };
        // The buffers' sizes (checked on upload) say the particle capacity;
        // the state says how many of them were released.
        if a.n_particles > self.n_particles {
            return Err(differs(
                "particles",
                a.n_particles.into(),
                self.n_particles.into(),
            ));
        }
        if a.n_planes != b.n_planes {
            return Err(differs("planes", a.n_planes.into(), b.n_planes.into()));
        }
        if a.n_triangles > b.n_triangles {
            return Err(differs(
                "triangles (at most)",
                a.n_triangles.into(),
                b.n_triangles.into(),
            ));
        }
        // The lists are rebuilt; the histories (by original id) need the
        // same width: one vec4, or two with the EPSD rolling moment.
        if a.history_width != b.history_width {
            return Err(differs(
                "history vec4s per contact (rolling model)",
                a.history_width.into(),
                b.history_width.into(),
            ));
        }
        if state.dt.to_bits() != self.dt.to_bits() {
            return Err(ScoopError::Invalid(format!(
                "the saved particles were stepped with dt = {:.6e} s, this world uses {:.6e} s",
                state.dt, self.dt
            )));
        }
        self.upload_saved(state, PARTICLE_BUFFERS)?;
        let control = Control {
            force_rebuild: 1,
            step_total: state.step as u32,
            error_particle: u32::MAX,
            error_step: u32::MAX,
            ..Default::default()
        };
        self.queue
            .write_buffer(&self.buffers["control"], 0, bytemuck::bytes_of(&control));
        self.params.n_particles = a.n_particles;
        self.queue
            .write_buffer(&self.buffers["params"], 0, bytemuck::bytes_of(&self.params));
        self.queue.submit([]);
        self.step = state.step;
        Ok(())
    }
}

/// `ident.z` of a free sphere (`NO_CLUMP` in `shaders/shared/types.wgsl`).
pub const NO_CLUMP: u32 = u32::MAX;

/// The clumps' GPU tables, and their components' initial state written
/// into the particle arrays.
struct ClumpTables {
    count: u32,
    info: Vec<[u32; 4]>,
    mass: Vec<[f32; 4]>,
    body_offset: Vec<[f32; 4]>,
    position: Vec<[f32; 4]>,
    velocity: Vec<[f32; 4]>,
    orientation: Vec<[f32; 4]>,
    /// angular momentum in the body frame (what the kernel keeps)
    momentum_body: Vec<[f32; 4]>,
    slot_of: Vec<u32>,
}

impl ClumpTables {
    fn new(
        clumps: &[ClumpSetup],
        particles: &[Particle],
        pos: &mut [[f32; 4]],
        vel: &mut [[f32; 4]],
        omega: &mut [[f32; 4]],
        ident: &mut [[u32; 4]],
    ) -> Result<Self, ScoopError> {
        let n = particles.len();
        // the GPU tables need one element even without clumps
        let mut t = Self {
            count: clumps.len() as u32,
            info: vec![[0; 4]; clumps.len().max(1)],
            mass: vec![[1.0; 4]; clumps.len().max(1)],
            body_offset: vec![[0.0; 4]; n],
            position: vec![[0.0; 4]; clumps.len().max(1)],
            velocity: vec![[0.0; 4]; clumps.len().max(1)],
            orientation: vec![[0.0, 0.0, 0.0, 1.0]; clumps.len().max(1)],
            momentum_body: vec![[0.0; 4]; clumps.len().max(1)],
            slot_of: (0..n as u32).collect(),
        };
        let mut next_free = 0usize;
        for (c, clump) in clumps.iter().enumerate() {
            let first = clump.first as usize;
            let count = clump.offsets_body.len();
            let bad = |why: String| ScoopError::Invalid(format!("clump {c}: {why}"));
            if count == 0 || first < next_free || first + count > n {
                return Err(bad(format!(
                    "components {first}..{} must be particles of the setup ({n}), after those of the clump before, and at least one",
                    first + count
                )));
            }
            next_free = first + count;
            let i = clump.principal_moments;
            if !(clump.mass.is_finite()
                && clump.mass > 0.0
                && i.is_finite()
                && i.min_element() > 0.0)
            {
                return Err(bad(format!(
                    "mass {} kg and principal moments {i} kg m2 must be finite and > 0",
                    clump.mass
                )));
            }
            let s = &clump.state;
            let q = s.orientation.normalize();
            let w_world = q * s.angular_velocity_body;
            t.info[c] = [first as u32, count as u32, 0, 0];
            t.mass[c] = [i.x as f32, i.y as f32, i.z as f32, clump.mass as f32];
            t.position[c] = f4(s.position, 0.0);
            t.velocity[c] = f4(s.velocity, 0.0);
            t.orientation[c] = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
            t.momentum_body[c] = f4(i * s.angular_velocity_body, 0.0);
            // mass shares by component volume (overlaps shared out pro rata)
            let volume: f64 = particles[first..first + count]
                .iter()
                .map(|p| p.radius.powi(3))
                .sum();
            for (k, offset) in clump.offsets_body.iter().enumerate() {
                let p = &particles[first + k];
                let arm = q * *offset;
                let share = p.radius.powi(3) / volume;
                let m = clump.mass * share;
                t.body_offset[first + k] = f4(*offset, 0.0);
                pos[first + k] = f4(s.position + arm, p.radius as f32);
                vel[first + k] = f4(s.velocity + w_world.cross(arm), (1.0 / clump.mass) as f32);
                omega[first + k] = f4(w_world, (1.0 / (0.4 * m * p.radius * p.radius)) as f32);
                ident[first + k][2] = c as u32;
                ident[first + k][3] = (share as f32).to_bits();
            }
        }
        Ok(t)
    }
}

/// The release schedule: (step, particles there from that step on), one
/// entry per distinct release step. A particle enters at the first step at
/// or after its release time.
fn release_schedule(release_s: &[f64], n: u32, dt: f64) -> Result<Vec<(u64, u32)>, ScoopError> {
    if release_s.is_empty() {
        return Ok(vec![(0, n)]);
    }
    if release_s.len() != n as usize {
        return Err(ScoopError::Invalid(format!(
            "{} release times for {n} particles",
            release_s.len()
        )));
    }
    let mut out: Vec<(u64, u32)> = Vec::new();
    let mut last = 0.0f64;
    for (i, &t) in release_s.iter().enumerate() {
        if !(t.is_finite() && t >= last) {
            return Err(ScoopError::Invalid(format!(
                "particle {i}: release time {t} s; release times must be finite, >= 0 and in the particles' order"
            )));
        }
        last = t;
        // A whisker of tolerance so that t = k dt lands on step k.
        let step = (t / dt - 1e-9).ceil().max(0.0) as u64;
        match out.last_mut() {
            Some((s, count)) if *s == step => *count = i as u32 + 1,
            _ => out.push((step, i as u32 + 1)),
        }
    }
    Ok(out)
}

/// Particles from the raw `pos`, `vel`, `omega` and `ident` buffers (memory
/// order) into their original order.
fn decode_particles(
    pos: &[[f32; 4]],
    vel: &[[f32; 4]],
    omega: &[[f32; 4]],
    ident: &[[u32; 4]],
) -> Result<Vec<ParticleState>, ScoopError> {
    let n = pos.len();
    if vel.len() < n || omega.len() < n || ident.len() < n {
        return Err(ScoopError::Invalid(
            "particle buffers of different lengths".into(),
        ));
    }
    let v3 = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]).as_dvec3();
    let mut out = vec![None; n];
    for k in 0..n {
        let id = ident[k][0] as usize;
        if id >= n {
            return Err(ScoopError::Invalid(format!(
                "particle id {id} out of range ({n} particles)"
            )));
        }
        out[id] = Some(ParticleState {
            id: id as u32,
            position: v3(pos[k]),
            velocity: v3(vel[k]),
            angular_velocity: v3(omega[k]),
            radius: f64::from(pos[k][3]),
            // a clump's component carries its share of the clump's mass
            mass: if ident[k][2] == NO_CLUMP {
                1.0 / f64::from(vel[k][3])
            } else {
                f64::from(f32::from_bits(ident[k][3])) / f64::from(vel[k][3])
            },
            material: ident[k][1],
        });
    }
    out.into_iter()
        .enumerate()
        .map(|(i, p)| {
            p.ok_or_else(|| ScoopError::Gpu(format!("particle {i} missing from readback")))
        })
        .collect()
}

/// Magic and version of the state file format.
const STATE_MAGIC: &[u8; 8] = b"SCOOPST\0";
/// 2: clumps (their state buffers, and `ident.z` is the clump, no longer the id).
/// 3: pair histories per original id (slot tables). 4: the list of particles near a wall.
pub const STATE_FORMAT: u32 = 4;

impl EngineState {
    /// The saved particles, in their original order.
    pub fn particles(&self) -> Result<Vec<ParticleState>, ScoopError> {
        let n = self.params.n_particles as usize;
        let buffer = |name: &str| -> Result<&[u8], ScoopError> {
            self.buffers
                .iter()
                .find(|(b, _)| b == name)
                .map(|(_, bytes)| bytes.as_slice())
                .ok_or_else(|| {
                    ScoopError::Invalid(format!("the saved state has no `{name}` buffer"))
                })
        };
        let vec4 = |name: &str| -> Result<Vec<[f32; 4]>, ScoopError> {
            let bytes = buffer(name)?;
            if bytes.len() < n * 16 {
                return Err(ScoopError::Invalid(format!(
                    "the saved `{name}` buffer is too short"
                )));
            }
            Ok(bytemuck::pod_collect_to_vec(&bytes[..n * 16]))
        };
        let ident_bytes = buffer("ident")?;
        if ident_bytes.len() < n * 16 {
            return Err(ScoopError::Invalid(
                "the saved `ident` buffer is too short".into(),
            ));
        }
        let ident: Vec<[u32; 4]> = bytemuck::pod_collect_to_vec(&ident_bytes[..n * 16]);
        decode_particles(&vec4("pos")?, &vec4("vel")?, &vec4("omega")?, &ident)
    }

    /// Serialise with a JSON header (`extra` carries the caller's metadata,
    /// e.g. the scene) followed by the raw buffers.
    /// The clumps of the saved state, as a setup for a world that carries
    /// them on (`World::restore_particles`): tables and pose as saved.
    pub fn clumps(&self) -> Result<Vec<ClumpSetup>, ScoopError> {
        let nc = self.params.clumps[0] as usize;
        let buffer = |name: &str, len: usize| -> Result<Vec<[f32; 4]>, ScoopError> {
            let (_, bytes) = self
                .buffers
                .iter()
                .find(|(n, _)| n == name)
                .ok_or_else(|| {
                    ScoopError::Invalid(format!("the saved state lacks buffer '{name}'"))
                })?;
            if bytes.len() < 16 * len {
                return Err(ScoopError::Invalid(format!(
                    "the saved `{name}` buffer is too short"
                )));
            }
            Ok(bytemuck::pod_collect_to_vec(&bytes[..16 * len]))
        };
        if nc == 0 {
            return Ok(Vec::new());
        }
        let info = buffer("clump_info", nc)?;
        let mass = buffer("clump_mass", nc)?;
        let (x, v, q, w) = (
            buffer("clump_pos", nc)?,
            buffer("clump_vel", nc)?,
            buffer("clump_quat", nc)?,
            buffer("clump_momentum", nc)?,
        );
        let w: Vec<DVec3> = (0..nc)
            .map(|c| {
                DVec3::new(w[c][0].into(), w[c][1].into(), w[c][2].into())
                    / DVec3::new(mass[c][0].into(), mass[c][1].into(), mass[c][2].into())
            })
            .collect();
        let offsets = buffer("body_offset", 0)?;
        let offsets: Vec<[f32; 4]> = self
            .buffers
            .iter()
            .find(|(n, _)| n == "body_offset")
            .map(|(_, b)| bytemuck::pod_collect_to_vec(&b[..b.len() / 16 * 16]))
            .unwrap_or(offsets);
        let d = |a: [f32; 4]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
        (0..nc)
            .map(|c| {
                let (first, count) = (info[c][0].to_bits() as usize, info[c][1].to_bits() as usize);
                let members = offsets.get(first..first + count).ok_or_else(|| {
                    ScoopError::Invalid(format!("saved clump {c}: components out of range"))
                })?;
                Ok(ClumpSetup {
                    first: first as u32,
                    offsets_body: members.iter().map(|o| d(*o)).collect(),
                    mass: mass[c][3].into(),
                    principal_moments: d(mass[c]),
                    state: crate::clump::RigidState {
                        position: d(x[c]),
                        velocity: d(v[c]),
                        orientation: glam::DQuat::from_xyzw(
                            q[c][0].into(),
                            q[c][1].into(),
                            q[c][2].into(),
                            q[c][3].into(),
                        ),
                        angular_velocity_body: w[c],
                    },
                })
            })
            .collect()
    }

    pub fn to_bytes(&self, extra: &serde_json::Value) -> Vec<u8> {
        let header = serde_json::json!({
            "format": STATE_FORMAT,
            // of the buffers' bytes: a damaged file is refused on reading,
            // not simulated (files without it, from before, are read as they are)
            "checksum": buffers_checksum(self.buffers.iter().map(|(_, b)| b.as_slice())),
            "step": self.step,
            "dt_bits": self.dt.to_bits(),
            "params": bytemuck::cast_slice::<SimParams, u32>(std::slice::from_ref(&self.params)),
            "buffers": self.buffers.iter().map(|(n, b)| serde_json::json!({"name": n, "bytes": b.len()})).collect::<Vec<_>>(),
            "extra": extra,
        });
        let header = header.to_string().into_bytes();
        let mut out = Vec::with_capacity(
            16 + header.len() + self.buffers.iter().map(|(_, b)| b.len()).sum::<usize>(),
        );
        out.extend_from_slice(STATE_MAGIC);
        out.extend_from_slice(&STATE_FORMAT.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        for (_, b) in &self.buffers {
            out.extend_from_slice(b);
        }
        out
    }

    /// Parse what `to_bytes` wrote; returns the state and the caller's metadata.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<(Self, serde_json::Value), ScoopError> {
        let bad =
            |what: &str| ScoopError::Invalid(format!("{origin}: not a Scoop state file ({what})"));
        if bytes.len() < 16 || &bytes[..8] != STATE_MAGIC {
            return Err(bad("wrong magic"));
        }
        let format = u32::from_le_bytes(bytes[8..12].try_into().map_err(|_| bad("short"))?);
        if format != STATE_FORMAT {
            return Err(ScoopError::Invalid(format!(
                "{origin}: state format {format}, this Scoop reads format {STATE_FORMAT}; {}",
                if format > STATE_FORMAT {
                    "use a newer Scoop"
                } else {
                    "re-create the file with this Scoop"
                }
            )));
        }
        let len = u32::from_le_bytes(bytes[12..16].try_into().map_err(|_| bad("short"))?) as usize;
        let header: serde_json::Value = serde_json::from_slice(
            bytes
                .get(16..16 + len)
                .ok_or_else(|| bad("truncated header"))?,
        )
        .map_err(|e| bad(&e.to_string()))?;
        let words: Vec<u32> =
            serde_json::from_value(header["params"].clone()).map_err(|e| bad(&e.to_string()))?;
        if words.len() * 4 != std::mem::size_of::<SimParams>() {
            return Err(bad("parameter block size"));
        }
        let params: SimParams = bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words));
        let mut offset = 16 + len;
        let mut buffers = Vec::new();
        for b in header["buffers"]
            .as_array()
            .ok_or_else(|| bad("no buffer list"))?
        {
            let name = b["name"]
                .as_str()
                .ok_or_else(|| bad("buffer name"))?
                .to_string();
            let n = b["bytes"].as_u64().ok_or_else(|| bad("buffer size"))? as usize;
            let data = bytes
                .get(offset..offset + n)
                .ok_or_else(|| bad("truncated buffers"))?;
            buffers.push((name, data.to_vec()));
            offset += n;
        }
        if let Some(expected) = header.get("checksum").and_then(|c| c.as_str()) {
            let actual = buffers_checksum(buffers.iter().map(|(_, b)| b.as_slice()));
            if actual != expected {
                return Err(ScoopError::Invalid(format!(
                    "{origin}: the state file is damaged (checksum {actual}, written as {expected}); \
                     delete it and create it again (a pile checkpoint: `scoop pile`, or a scoop forms the pile itself)"
                )));
            }
        }
        let state = Self {
            step: header["step"].as_u64().ok_or_else(|| bad("step"))?,
            dt: f64::from_bits(header["dt_bits"].as_u64().ok_or_else(|| bad("dt"))?),
            params,
            buffers,
        };
        Ok((state, header["extra"].clone()))
    }
}

/// FNV-1a (64 bits) over the state's buffers in order, as hex.
fn buffers_checksum<'a>(buffers: impl Iterator<Item = &'a [u8]>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in buffers {
        for &x in b {
            h ^= u64::from(x);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// Where a step's dispatches go: into one long pass, or (profiling) each
/// kernel into its own pass with timestamps at its start and end.
enum Passes<'p, 'e> {
    One(&'p mut wgpu::ComputePass<'e>),
    Timed {
        encoder: &'p mut wgpu::CommandEncoder,
        queries: &'p wgpu::QuerySet,
        labels: &'p mut Vec<&'static str>,
    },
}

impl Passes<'_, '_> {
    fn run(&mut self, label: &'static str, f: impl FnOnce(&mut wgpu::ComputePass<'_>)) {
        match self {
            Passes::One(pass) => f(pass),
            Passes::Timed {
                encoder,
                queries,
                labels,
            } => {
                let i = 2 * labels.len() as u32;
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                        query_set: queries,
                        beginning_of_pass_write_index: Some(i),
                        end_of_pass_write_index: Some(i + 1),
                    }),
                });
                f(&mut pass);
                labels.push(label);
            }
        }
    }
}
