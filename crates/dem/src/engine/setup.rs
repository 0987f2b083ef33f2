//! What a world is built from: the particles, planes and meshes, the
//! clumps and the release schedule, as the caller gives them.

use super::motion::MeshMotion;
use super::world::*;
use crate::error::EngineError;
use crate::physics::ContactParams;
use glam::DVec3;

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
    /// LIGGGHTS 3.8's `rolling_friction cdt`: each contact's torque
    /// `mu_r F_n,elastic R_eff` along that contact's own relative spin (its
    /// torsional part removed); against a wall, the particle's own spin and
    /// the lever `R - overlap/2`. Applied as a torque, not a capped brake.
    Cdt,
}

impl RollingModel {
    /// Every model, by the name a scene's `rolling_model` gives it.
    pub const NAMED: [(&'static str, RollingModel); 4] = [
        ("constant_torque", RollingModel::ConstantTorque),
        (
            "constant_torque_own_spin",
            RollingModel::ConstantTorqueOwnSpin,
        ),
        ("epsd", RollingModel::Epsd),
        ("cdt", RollingModel::Cdt),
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
            RollingModel::Cdt => 3,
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

/// The shortest and the longest edge of `triangles` over `vertices`, m
/// (None without triangles): how fine a mesh is against the particles.
pub fn edge_range(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Option<(f64, f64)> {
    let mut range: Option<(f64, f64)> = None;
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let (Some(&pa), Some(&pb)) = (vertices.get(a), vertices.get(b)) else {
                continue;
            };
            let e = pa.distance(pb);
            range = Some(range.map_or((e, e), |(lo, hi)| (lo.min(e), hi.max(e))));
        }
    }
    range
}

impl MeshWall {
    /// The shortest and the longest triangle edge, m ([`edge_range`]).
    pub fn edge_range(&self) -> Option<(f64, f64)> {
        edge_range(&self.vertices, &self.triangles)
    }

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

/// Everything the engine needs to build a world (the caller builds it: Scoop
/// from its scene files).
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
    /// Axes (x, y, z) along which the domain is periodic: its two faces are
    /// one, particles wrap and meet through the nearest image, and meshes
    /// meet a particle's image that can reach them. No plane's normal may
    /// have a component along one, and the period must hold three
    /// neighbour-grid cells (`World::new` refuses otherwise).
    pub periodic: [bool; 3],
    /// absolute skin distance, m
    pub skin: f64,
    pub max_neighbours: u32,
    pub rolling: RollingModel,
    /// speed above which a particle is a runaway, m/s
    pub runaway_speed: f64,
}

/// `ident.z` of a free sphere (`NO_CLUMP` in `shaders/shared/types.wgsl`).
pub const NO_CLUMP: u32 = u32::MAX;

/// The clumps' GPU tables, and their components' initial state written
/// into the particle arrays.
pub(super) struct ClumpTables {
    pub(super) count: u32,
    pub(super) info: Vec<[u32; 4]>,
    pub(super) mass: Vec<[f32; 4]>,
    pub(super) body_offset: Vec<[f32; 4]>,
    pub(super) position: Vec<[f32; 4]>,
    pub(super) velocity: Vec<[f32; 4]>,
    pub(super) orientation: Vec<[f32; 4]>,
    /// angular momentum in the body frame (what the kernel keeps)
    pub(super) momentum_body: Vec<[f32; 4]>,
    pub(super) slot_of: Vec<u32>,
}

impl ClumpTables {
    pub(super) fn new(
        clumps: &[ClumpSetup],
        particles: &[Particle],
        pos: &mut [[f32; 4]],
        vel: &mut [[f32; 4]],
        omega: &mut [[f32; 4]],
        ident: &mut [[u32; 4]],
    ) -> Result<Self, EngineError> {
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
            let bad = |why: String| EngineError::Invalid(format!("clump {c}: {why}"));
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
pub(super) fn release_schedule(
    release_s: &[f64],
    n: u32,
    dt: f64,
) -> Result<Vec<(u64, u32)>, EngineError> {
    if release_s.is_empty() {
        return Ok(vec![(0, n)]);
    }
    if release_s.len() != n as usize {
        return Err(EngineError::Invalid(format!(
            "{} release times for {n} particles",
            release_s.len()
        )));
    }
    let mut out: Vec<(u64, u32)> = Vec::new();
    let mut last = 0.0f64;
    for (i, &t) in release_s.iter().enumerate() {
        if !(t.is_finite() && t >= last) {
            return Err(EngineError::Invalid(format!(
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

/// Cell-triangle distance tests one mesh may take for
/// [`most_triangles_in_reach`] before the bound is given up (a mesh far
/// finer than the particles over a large domain).
const MAX_REACH_TESTS: u64 = 100_000_000;

/// The distance from `p` to the triangle `a b c` (the closest point by
/// its Voronoi regions: a vertex, an edge or the face).
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length();
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // a degenerate triangle: the nearest of its edges' ends
        return ap.length().min(bp.length()).min(cp.length());
    }
    let (v, w) = (vb / denom, vc / denom);
    (p - (a + ab * v + ac * w)).length()
}

/// An upper bound on how many triangles one particle can be within
/// `reach` of at once: space in cubic cells of side `cell`, and in each
/// cell the triangles within `reach` plus the cell's half diagonal of its
/// centre, which holds every triangle within `reach` of any point of the
/// cell. None when that would take more than [`MAX_REACH_TESTS`] tests.
pub fn most_triangles_in_reach(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    reach: f64,
    cell: f64,
) -> Option<usize> {
    if !(reach.is_finite() && cell.is_finite() && cell > 0.0) {
        return None;
    }
    let grown = reach + 0.5 * 3f64.sqrt() * cell;
    let mut count: std::collections::HashMap<[i64; 3], usize> = std::collections::HashMap::new();
    let mut tests = 0u64;
    for t in triangles {
        let Some([a, b, c]) = t
            .iter()
            .map(|&i| vertices.get(i as usize).copied())
            .collect::<Option<Vec<DVec3>>>()
            .and_then(|v| <[DVec3; 3]>::try_from(v).ok())
        else {
            continue;
        };
        let lo = ((a.min(b).min(c) - DVec3::splat(grown)) / cell).floor();
        let hi = ((a.max(b).max(c) + DVec3::splat(grown)) / cell).floor();
        let span = hi - lo + DVec3::ONE;
        tests = tests.saturating_add((span.x * span.y * span.z) as u64);
        if tests > MAX_REACH_TESTS {
            return None;
        }
        for i in lo.x as i64..=hi.x as i64 {
            for j in lo.y as i64..=hi.y as i64 {
                for k in lo.z as i64..=hi.z as i64 {
                    let centre = (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * cell;
                    if point_triangle_distance(centre, a, b, c) < grown {
                        *count.entry([i, j, k]).or_default() += 1;
                    }
                }
            }
        }
    }
    Some(count.values().copied().max().unwrap_or(0))
}

/// Wall candidates a particle's row must hold for these meshes: the sum of
/// each mesh's [`most_triangles_in_reach`] (a particle near several meshes
/// may be near all of their triangles at once), at least
/// `MIN_WALL_CANDIDATES`; where a mesh is too fine over too large a span to
/// be bounded, 256 for it, with a warning (a run that meets more stops
/// with a wall candidate overflow naming the count).
/// The most entries the meshes' triangles can fill in the grid's bins at a
/// list build (shaders/shared/tri_bins.wgsl), whatever their poses: a
/// triangle's box along an axis spans at most its longest edge plus twice
/// `reach`, so at most `floor((edge + 2 reach) / cell) + 2` cells of width
/// `cell` (the narrowest of the grid's), and no more than the grid has.
pub fn triangle_bin_capacity(meshes: &[MeshWall], reach: f64, cell: f64, dims: [u32; 3]) -> u64 {
    let mut total = 0u64;
    for m in meshes {
        for t in &m.triangles {
            let v = |i: u32| m.vertices.get(i as usize).copied().unwrap_or(DVec3::ZERO);
            let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
            let edge = a.distance(b).max(b.distance(c)).max(c.distance(a));
            let per_axis = ((edge + 2.0 * reach) / cell).floor() + 2.0;
            let cells: u64 = dims
                .iter()
                .map(|&d| {
                    if per_axis.is_finite() {
                        (per_axis as u64).min(u64::from(d))
                    } else {
                        u64::from(d)
                    }
                })
                .product();
            total = total.saturating_add(cells);
        }
    }
    total.max(1)
}

pub fn wall_candidates_needed(meshes: &[MeshWall], reach: f64) -> u32 {
    let sum: usize = meshes
        .iter()
        .map(|m| {
            most_triangles_in_reach(&m.vertices, &m.triangles, reach, reach / 4.0).unwrap_or_else(|| {
                log::warn!(
                    "mesh {}: too fine over too large a span to bound how many of its triangles one \
                     particle can be near; 256 are kept a particle, and a run stops with a wall candidate \
                     overflow where a particle is near more; remesh with edges of about a particle diameter \
                     where the surface is flat",
                    m.name
                );
                256
            })
        })
        .sum();
    (sum.min(u32::MAX as usize) as u32).max(crate::gpu::types::MIN_WALL_CANDIDATES)
}
