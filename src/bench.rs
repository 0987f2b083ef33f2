//! The benchmark bed of the Engine and Performance issues: N spheres of the
//! paper's iron ore settled in an open-topped steel box, then timed.
//!
//! The bed: ore (density 3940 kg/m3, G 5e7 Pa, nu 0.25), radius 3 mm with a
//! 5 % uniform spread; steel walls (7850 kg/m3, 1e10 Pa, 0.30) as a mesh
//! box of 10 triangles; ore-ore e 0.5, mu 0.9, mu_r 0.15; ore-steel e 0.5,
//! mu 0.4, mu_r 0.05; constant-torque rolling; dt 0.2 of the Rayleigh time
//! of the smallest sphere; skin 0.2 diameters; 32 neighbours. The spheres
//! start on a dense jittered lattice (spacing 2.06 r_max, jitter 0.02 r_max)
//! filling a square base to a height of about half its width, so they start
//! nearly touching and compact under gravity.

use crate::engine::{Fixed, Particle, RigidPose, RollingModel, World, WorldSetup};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::physics::material::{pair_table, rayleigh_time};
use crate::physics::timestep::{StepCheck, check_time_step};
use crate::physics::{Interaction, Material};
use crate::scene::{GeometrySpec, SplitMix64, build_mesh};
use glam::DVec3;
use std::time::Instant;

/// Mean sphere radius, m.
pub const RADIUS_M: f64 = 0.003;
/// Relative half-width of the uniform radius distribution.
pub const RADIUS_SPREAD: f64 = 0.05;
/// Lattice spacing in units of the largest radius.
pub const SPACING: f64 = 2.06;
/// Lattice jitter in units of the largest radius.
pub const JITTER: f64 = 0.02;
/// Time step as a fraction of the Rayleigh time.
pub const RAYLEIGH_FRACTION: f64 = 0.2;
/// Default steps to let the bed fall and settle before timing.
pub const DEFAULT_SETTLE_STEPS: u64 = 3000;
/// Default timed steps.
pub const DEFAULT_STEPS: u64 = 500;

/// Ore: the paper's iron ore.
pub const ORE: Material = Material {
    density: 3940.0,
    shear_modulus: 5e7,
    poisson_ratio: 0.25,
};
/// Steel: the box walls.
pub const STEEL: Material = Material {
    density: 7850.0,
    shear_modulus: 1e10,
    poisson_ratio: 0.30,
};

/// How tall the benchmark bed is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BedHeight {
    /// About half the width of its square base: the bed of the LIGGGHTS
    /// comparison (a 30,000 bed is 20 layers on a 40 x 40 base).
    #[default]
    HalfWidth,
    /// At most this many lattice layers, on the narrowest square base that
    /// holds the count in them (a large bed fills all of them). Beds
    /// of every size then fall the same height and settle alike, to the same
    /// contacts per sphere: the bed for a scaling study (the half-width bed
    /// of a million spheres is 63 layers and still falling after thousands
    /// of steps).
    Layers(u32),
}

/// Lattice sites in the first `layers` layers on a base of `side` x `side`
/// sites: odd layers sit in the pockets of the even ones, one site fewer a
/// row (see `bed_setup_with`).
fn lattice_capacity(side: u32, layers: u32) -> u64 {
    let (side, layers) = (u64::from(side), u64::from(layers));
    let shifted = if side > 1 { side - 1 } else { side };
    layers.div_ceil(2) * side * side + (layers / 2) * shifted * shifted
}

/// Sites per side of the square base, and the layers filled, for `n` spheres.
fn lattice_shape(n: u32, height: BedHeight) -> (u32, u32) {
    let n = n.max(1);
    let side = match height {
        BedHeight::HalfWidth => {
            // side^2 * side / 2 = n: the height is about half the width.
            let mut side = (2.0 * f64::from(n)).cbrt().ceil().max(1.0) as u64;
            while side > 1 && (side - 1).pow(3) >= 2 * u64::from(n) {
                side -= 1;
            }
            side as u32
        }
        BedHeight::Layers(layers) => {
            let layers = layers.max(1);
            let mut side = (f64::from(n) / f64::from(layers)).sqrt().floor().max(1.0) as u32;
            while lattice_capacity(side, layers) < u64::from(n) {
                side += 1;
            }
            side
        }
    };
    let mut layers = 1;
    while lattice_capacity(side, layers) < u64::from(n) {
        layers += 1;
    }
    (side, layers)
}

/// Speed of a fall through the whole domain height (sets the runaway speed).
fn fall_speed(setup: &WorldSetup) -> f64 {
    (2.0 * setup.gravity.length() * (setup.domain_max.z - setup.domain_min.z)).sqrt()
}

/// The fastest impact the bed sees. The spheres start at rest and fall
/// together; the bottom layer stops on the floor first, then each layer
/// lands on the one below, so the top layer lands after a free fall through
/// every gap below it. Layers stack d / sqrt(2) apart, each sphere in the
/// pocket of four at distance d below it, so closing a gap of d - 2 r_mean
/// along that distance drops it sqrt(2) times as far.
fn impact_speed(setup: &WorldSetup) -> f64 {
    let n = setup.particles.len().max(1) as f64;
    let r_max = setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let r_mean = setup.particles.iter().map(|p| p.radius).sum::<f64>() / n;
    let z_top = setup
        .particles
        .iter()
        .map(|p| p.position.z)
        .fold(0.0, f64::max);
    let d = SPACING * r_max;
    let dz = d / std::f64::consts::SQRT_2;
    let layers = (z_top / dz + 0.5).round().max(1.0);
    let fall = layers * std::f64::consts::SQRT_2 * (d - 2.0 * r_mean).max(0.0);
    (2.0 * setup.gravity.length() * fall).sqrt()
}

/// The benchmark bed with `particles` spheres; `seed` draws radii and jitter.
pub fn bed_setup(particles: u32, seed: u64) -> WorldSetup {
    bed_setup_with(particles, seed, BedHeight::HalfWidth)
}

/// The benchmark bed of `particles` spheres, as tall as `height` says.
pub fn bed_setup_with(particles: u32, seed: u64, height: BedHeight) -> WorldSetup {
    let r_max = RADIUS_M * (1.0 + RADIUS_SPREAD);
    let r_min = RADIUS_M * (1.0 - RADIUS_SPREAD);
    let d = SPACING * r_max;
    let (side, _) = lattice_shape(particles, height);
    let width = f64::from(side) * d;
    // Square layers, each offset by half a spacing from the one below and
    // d / sqrt(2) above it: every sphere sits in the pocket of four below (a
    // face-centred cubic stacking), so the bed packs densely without the
    // free-standing columns a simple cubic lattice leaves. A base of one
    // site has no pockets: its column stands d apart.
    let dz = if side > 1 {
        d / std::f64::consts::SQRT_2
    } else {
        d
    };
    let box_min = DVec3::ZERO;

    let mut rng = SplitMix64::new(seed);
    let mut list = Vec::with_capacity(particles as usize);
    let mut k = 0u32;
    'fill: loop {
        // odd layers in the pockets (a base of one site is a column: no pockets)
        let shifted = k % 2 == 1 && side > 1;
        let per_row = if shifted { side - 1 } else { side };
        let base = if shifted { 1.0 } else { 0.5 };
        for j in 0..per_row {
            for i in 0..per_row {
                if list.len() == particles as usize {
                    break 'fill;
                }
                let radius = RADIUS_M * (1.0 + RADIUS_SPREAD * rng.next_signed());
                let site = box_min
                    + DVec3::new(
                        (f64::from(i) + base) * d,
                        (f64::from(j) + base) * d,
                        0.5 * d + f64::from(k) * dz,
                    );
                let mut jitter = || JITTER * r_max * rng.next_signed();
                let offset = DVec3::new(jitter(), jitter(), jitter());
                list.push(Particle {
                    position: site + offset,
                    velocity: DVec3::ZERO,
                    angular_velocity: DVec3::ZERO,
                    radius,
                    material: 0,
                });
            }
        }
        k += 1;
    }
    let bed_height = 0.5 * d + f64::from(k) * dz;
    // The box: the lattice's footprint, twice the bed's height.
    let box_size = DVec3::new(width, width, 2.0 * bed_height);

    let materials = vec![ORE, STEEL];
    let pairs = pair_table(&materials, |a, b| match (a, b) {
        (0, 0) => Some(Interaction {
            restitution: 0.5,
            static_friction: 0.9,
            rolling_friction: 0.15,
        }),
        (0, 1) | (1, 0) => Some(Interaction {
            restitution: 0.5,
            static_friction: 0.4,
            rolling_friction: 0.05,
        }),
        _ => None,
    });

    let geometry = GeometrySpec::Box {
        center_m: (box_min + 0.5 * box_size).to_array(),
        size_m: box_size.to_array(),
        open_top: true,
    };
    let mesh = build_mesh(&geometry, std::path::Path::new("."), "$.bench.box").unwrap_or_default();
    let walls = crate::setup::mesh_wall(
        "box",
        1,
        mesh,
        DVec3::new(0.5 * width, 0.5 * width, 0.0),
        Box::new(Fixed(RigidPose::IDENTITY)),
    );

    // Room around the box, and above it for the headroom of the open top.
    let margin = DVec3::splat(4.0 * r_max);
    let domain_min = box_min - margin;
    let domain_max = box_min + box_size + margin + DVec3::new(0.0, 0.0, bed_height);
    let mut setup = WorldSetup {
        dt: RAYLEIGH_FRACTION * rayleigh_time(r_min, &ORE),
        materials,
        pairs,
        particles: list,
        release_s: Vec::new(),
        clumps: Vec::new(),
        planes: Vec::new(),
        meshes: vec![walls],
        gravity: DVec3::new(0.0, 0.0, -9.81),
        domain_min,
        domain_max,
        periodic: [false; 3],
        skin: 0.4 * r_max,
        max_neighbours: 32,
        rolling: RollingModel::ConstantTorque,
        runaway_speed: 0.0,
    };
    setup.runaway_speed = (20.0 * fall_speed(&setup)).max(10.0);
    setup
}

/// The bed as LIGGGHTS input (benches/liggghts/in.bed): a data file for
/// `atom_style granular` (`id type diameter density x y z`; type 1 ore) and
/// `params.in`, the `variable` lines for the time step, skin and box width.
pub fn liggghts_files(setup: &WorldSetup) -> (String, String) {
    use std::fmt::Write as _;
    let (lo, hi) = (setup.domain_min, setup.domain_max);
    let mut data = format!(
        "LIGGGHTS data file: Scoop benchmark bed, {} spheres\n\n{} atoms\n{} atom types\n\n\
         {:.9} {:.9} xlo xhi\n{:.9} {:.9} ylo yhi\n{:.9} {:.9} zlo zhi\n\nAtoms\n\n",
        setup.particles.len(),
        setup.particles.len(),
        setup.materials.len(),
        lo.x,
        hi.x,
        lo.y,
        hi.y,
        lo.z,
        hi.z
    );
    for (i, p) in setup.particles.iter().enumerate() {
        let density = setup.materials[p.material as usize].density;
        let _ = writeln!(
            data,
            "{} {} {:.9e} {} {:.9e} {:.9e} {:.9e}",
            i + 1,
            p.material + 1,
            2.0 * p.radius,
            density,
            p.position.x,
            p.position.y,
            p.position.z
        );
    }
    let width = setup
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter().map(|v| v.x))
        .fold(0.0, f64::max);
    let params = format!(
        "# Scoop benchmark bed: {} spheres\nvariable dt equal {:e}\nvariable skin equal {:e}\n\
         variable width equal {:e}\n",
        setup.particles.len(),
        setup.dt,
        setup.skin,
        width
    );
    (data, params)
}

/// `scoop bench --out FILE`: the cases timed so far (rewritten after each).
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchFile<'a> {
    pub scoop_version: &'static str,
    pub adapter: String,
    pub results: &'a [BenchResult],
}

/// One benchmark case.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchResult {
    pub particles: u32,
    /// lattice layers the bed started in (see `BedHeight`)
    pub layers: u32,
    /// timed steps
    pub steps: u64,
    /// steps run before the timing (settling)
    pub settle_steps: u64,
    pub dt_s: f64,
    /// wall time of the timed steps
    pub wall_s: f64,
    /// wall time of the settling steps
    pub settle_wall_s: f64,
    /// largest sphere speed at the end of the settling, m/s
    pub settle_max_speed_m_s: f64,
    /// largest sphere speed at the end of the timed steps, m/s
    pub max_speed_m_s: f64,
    /// sphere-steps per second (clump components count as spheres)
    pub particle_steps_per_s: f64,
    /// clumps in the bed (0: spheres only), and clump-steps per second
    pub clumps: u32,
    pub clump_steps_per_s: f64,
    /// (2 particle-particle + particle-wall contacts) / particles, at the end
    pub contacts_per_particle: f64,
    pub bytes_per_particle: f64,
    pub gpu_bytes: u64,
    pub adapter: String,
    pub backend: String,
    /// the driver and its version (two lavapipes share one adapter name)
    pub driver: String,
    pub device_type: String,
    /// neighbour-list rebuilds during the timed steps
    pub rebuilds: u32,
    /// the rolling model, as a scene names it
    pub rolling: String,
    /// whether the batches overlapped (`World::advance`: on GPUs by
    /// default, `SCOOP_OVERLAP_BATCHES`)
    pub overlap_batches: bool,
    /// most neighbours any particle had within the skin (of max_neighbours)
    pub max_neighbours_seen: u32,
    /// mean ms per step of each kernel, from timestamp queries after the
    /// timed steps (empty where the adapter has none)
    pub kernel_ms: Vec<(String, f64)>,
}

impl BenchResult {
    /// The per-kernel breakdown as one `key=value` line (`profile particles=N <kernel>_ms=...`).
    pub fn profile_line(&self) -> Option<String> {
        if self.kernel_ms.is_empty() {
            return None;
        }
        let mut line = format!("profile particles={}", self.particles);
        for (k, ms) in &self.kernel_ms {
            line.push_str(&format!(" {k}_ms={ms:.4}"));
        }
        Some(line)
    }
}

impl std::fmt::Display for BenchResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "particles={} clumps={} steps={} wall_s={:.3} particle_steps_per_s={:.0} clump_steps_per_s={:.0} \
             contacts_per_particle={:.2} bytes_per_particle={:.0} adapter={} backend={} rebuilds={} layers={} driver={} rolling={} overlap={}",
            self.particles,
            self.clumps,
            self.steps,
            self.wall_s,
            self.particle_steps_per_s,
            self.clump_steps_per_s,
            self.contacts_per_particle,
            self.bytes_per_particle,
            self.adapter.replace(char::is_whitespace, "_"),
            self.backend.replace(char::is_whitespace, "_"),
            self.rebuilds,
            self.layers,
            self.driver.replace(char::is_whitespace, "_"),
            self.rolling,
            u8::from(self.overlap_batches)
        )
    }
}

fn max_speed(world: &World) -> Result<f64, ScoopError> {
    Ok(world
        .read_particles()?
        .iter()
        .map(|p| p.velocity.length())
        .fold(0.0, f64::max))
}

/// The benchmark bed with each sphere replaced by a clump of the library
/// shape `shape` (`crate::clump::library_names`), at a random orientation
/// and scaled to fit the sphere's bounding sphere: the same sites, so the
/// same bed, with several component spheres per particle. The time step is
/// the bed's rule applied to the smallest component.
pub fn clump_bed_setup(
    particles: u32,
    seed: u64,
    shape: &str,
    height: BedHeight,
) -> Result<WorldSetup, ScoopError> {
    let template = crate::clump::library(shape).ok_or_else(|| {
        ScoopError::Invalid(format!(
            "--clump {shape}: unknown shape; the library has {}",
            crate::clump::library_names().join(", ")
        ))
    })?;
    let body = crate::clump::ClumpBody::from_template(&template, 128)
        .map_err(|e| ScoopError::Invalid(e.to_string()))?;
    let bound = body
        .component_offsets_body_m
        .iter()
        .zip(&body.component_radii_m)
        .map(|(c, r)| c.length() + r)
        .fold(0.0, f64::max);
    let spheres = bed_setup_with(particles, seed, height);
    let mut setup = bed_setup_with(particles, seed, height);
    setup.particles.clear();
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    for p in &spheres.particles {
        let scale = p.radius / bound;
        let (u1, u2, u3) = (rng.next_f64(), rng.next_f64(), rng.next_f64());
        let tau = std::f64::consts::TAU;
        let q = glam::DQuat::from_xyzw(
            (1.0 - u1).sqrt() * (tau * u2).sin(),
            (1.0 - u1).sqrt() * (tau * u2).cos(),
            u1.sqrt() * (tau * u3).sin(),
            u1.sqrt() * (tau * u3).cos(),
        )
        .normalize();
        let first = setup.particles.len() as u32;
        for (o, r) in body
            .component_offsets_body_m
            .iter()
            .zip(&body.component_radii_m)
        {
            setup.particles.push(Particle {
                position: p.position + q * (*o * scale),
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
                radius: r * scale,
                material: 0,
            });
        }
        let mp = body
            .mass_properties
            .scaled(scale)
            .map_err(|e| ScoopError::Invalid(e.to_string()))?;
        setup.clumps.push(crate::engine::ClumpSetup {
            first,
            offsets_body: body
                .component_offsets_body_m
                .iter()
                .map(|o| *o * scale)
                .collect(),
            mass: mp
                .mass_kg(ORE.density)
                .map_err(|e| ScoopError::Invalid(e.to_string()))?,
            principal_moments: mp
                .principal_moments_kg_m2(ORE.density)
                .map_err(|e| ScoopError::Invalid(e.to_string()))?,
            state: crate::clump::RigidState {
                orientation: q,
                ..crate::clump::RigidState::at_rest(p.position)
            },
        });
    }
    let r_min = setup
        .particles
        .iter()
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    setup.dt = RAYLEIGH_FRACTION * rayleigh_time(r_min, &ORE);
    setup.skin = 0.4 * setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    Ok(setup)
}

/// What one benchmark case runs, besides the particle count.
#[derive(Clone, Debug, Default)]
pub struct BenchCase {
    /// steps run untimed first, so that the bed has settled
    pub settle_steps: u64,
    /// timed steps
    pub steps: u64,
    /// a clump library shape for every particle, or spheres
    pub clump: Option<String>,
    pub height: BedHeight,
    /// the rolling model (the bed's default: `constant_torque`)
    pub rolling: RollingModel,
}

/// Builds the bed of `particles` spheres (or clumps of the library shape
/// `case.clump`), lets it settle for `case.settle_steps`, then times
/// `case.steps` steps.
pub fn run_bench(
    ctx: &GpuContext,
    particles: u32,
    case: &BenchCase,
) -> Result<BenchResult, ScoopError> {
    let (settle_steps, steps) = (case.settle_steps, case.steps);
    if particles == 0 {
        return Err(ScoopError::Invalid(
            "the benchmark needs at least one particle".into(),
        ));
    }
    if steps == 0 {
        return Err(ScoopError::Invalid(
            "the benchmark needs at least one timed step".into(),
        ));
    }
    if case.height == BedHeight::Layers(0) {
        return Err(ScoopError::Invalid(
            "the bed needs at least one layer (--layers 1 or more)".into(),
        ));
    }
    // Before the bed is built on the host (88 bytes a sphere there): no
    // adapter binds the positions of more spheres than this, and the world
    // then says exactly how many fit.
    let limit = ctx.limits.max_storage_buffer_binding_size;
    if 16 * u64::from(particles) > limit {
        return Err(dem::EngineError::SceneTooLarge {
            adapter: ctx.info.name.clone(),
            buffer: "pos".into(),
            bytes: 16 * u64::from(particles),
            limit,
            advice: format!(
                "use at most {} particles on this adapter, or a larger GPU",
                limit / 16
            ),
        }
        .into());
    }
    let mut setup = match &case.clump {
        Some(shape) => clump_bed_setup(particles, 1, shape, case.height)?,
        None => bed_setup_with(particles, 1, case.height),
    };
    setup.rolling = case.rolling;
    let (_, layers) = lattice_shape(particles, case.height);
    let clumps = setup.clumps.len() as u32;
    let spheres = setup.particles.len() as u32;
    if setup.meshes[0].triangles.is_empty() {
        return Err(ScoopError::Invalid(format!(
            "{particles} particles: the box of the bed could not be built"
        )));
    }
    let r_min = setup
        .particles
        .iter()
        .map(|p| p.radius)
        .fold(f64::INFINITY, f64::min);
    let impact = impact_speed(&setup);
    check_time_step(
        setup.dt,
        &StepCheck {
            materials: &setup.materials,
            particle_materials: &[(0, r_min)],
            pairs: &setup.pairs,
            impact_speed: impact,
        },
    )?;
    let dt = setup.dt;
    let mut world = World::new(ctx, setup)?;

    log::info!(
        "bench: {particles} particles, settling {settle_steps} steps ({:.4} s simulated)",
        crate::engine::Clock::new(dt).time_at(settle_steps)
    );
    let t0 = Instant::now();
    world.advance(settle_steps)?;
    let settle_wall_s = t0.elapsed().as_secs_f64();
    let rebuilds_before = world.stats().rebuilds;
    let settle_max_speed_m_s = max_speed(&world)?;

    log::info!("bench: {particles} particles, timing {steps} steps");
    let t0 = Instant::now();
    world.advance(steps)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let stats = world.stats();

    let (pp, walls) = world.contact_counts()?;
    let max_speed_m_s = max_speed(&world)?;
    // Per-kernel times, measured after the timed steps so they do not disturb them.
    let kernel_ms = match world.profile(16) {
        Ok(k) => k,
        Err(e) => {
            log::info!("bench: no per-kernel breakdown: {e}");
            Vec::new()
        }
    };
    log::info!(
        "bench: {particles} particles, largest speed {settle_max_speed_m_s:.3e} m/s after settling, \
         {max_speed_m_s:.3e} m/s at the end"
    );
    let n = f64::from(spheres);
    Ok(BenchResult {
        particles: spheres,
        layers,
        clumps,
        clump_steps_per_s: f64::from(clumps) * steps as f64 / wall_s.max(1e-12),
        steps,
        settle_steps,
        dt_s: dt,
        wall_s,
        settle_wall_s,
        settle_max_speed_m_s,
        max_speed_m_s,
        particle_steps_per_s: n * steps as f64 / wall_s.max(1e-12),
        contacts_per_particle: (2 * pp + walls) as f64 / n,
        bytes_per_particle: world.gpu_bytes() as f64 / n,
        gpu_bytes: world.gpu_bytes(),
        adapter: ctx.info.name.clone(),
        backend: format!("{:?}", ctx.info.backend),
        driver: format!("{} {}", ctx.info.driver, ctx.info.driver_info)
            .trim()
            .to_string(),
        device_type: format!("{:?}", ctx.info.device_type),
        rebuilds: stats.rebuilds.saturating_sub(rebuilds_before),
        rolling: case.rolling.name().to_string(),
        overlap_batches: world.overlaps_batches(),
        max_neighbours_seen: stats.max_neighbours_seen,
        kernel_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bed_has_the_asked_count_and_no_overlap_on_a_small_case() {
        let heights = [
            BedHeight::HalfWidth,
            BedHeight::Layers(4),
            BedHeight::Layers(50),
        ];
        for (n, height) in [1u32, 7, 1000, 1234]
            .into_iter()
            .flat_map(|n| heights.map(|h| (n, h)))
        {
            let s = bed_setup_with(n, 3, height);
            assert_eq!(s.particles.len(), n as usize);
            assert_eq!(s.meshes[0].triangles.len(), 10);
            let p = &s.particles;
            for a in 0..p.len().min(300) {
                for b in a + 1..p.len().min(300) {
                    let gap = (p[a].position - p[b].position).length() - p[a].radius - p[b].radius;
                    assert!(gap > 0.0, "{a} and {b} overlap by {}", -gap);
                }
            }
            let width = s.meshes[0].vertices.iter().map(|v| v.x).fold(0.0, f64::max);
            for q in p {
                assert!(
                    q.position.cmpgt(s.domain_min).all() && q.position.cmplt(s.domain_max).all()
                );
                // inside the box's walls, not touching them
                for c in [q.position.x, q.position.y] {
                    assert!(
                        c > q.radius && c < width - q.radius,
                        "{n}, {height:?}: {c} in {width}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_bed_is_about_twice_as_wide_as_it_is_high() {
        let (side, layers) = lattice_shape(200_000, BedHeight::HalfWidth);
        assert!(lattice_capacity(side, layers) >= 200_000);
        assert!(lattice_capacity(side, layers - 1) < 200_000);
        let ratio = f64::from(side) / f64::from(layers);
        assert!((1.8..2.2).contains(&ratio), "{side} x {layers}");
    }

    #[test]
    fn a_layered_bed_has_its_layers_on_the_narrowest_base_that_holds_it() {
        for (n, layers) in [
            (10_000u32, 16u32),
            (1_000_000, 16),
            (30_000, 12),
            (7, 3),
            (5, 40),
        ] {
            let (side, filled) = lattice_shape(n, BedHeight::Layers(layers));
            assert!(
                lattice_capacity(side, layers) >= u64::from(n),
                "{n}: {side}"
            );
            if side > 1 {
                assert!(
                    lattice_capacity(side - 1, layers) < u64::from(n),
                    "{n}: {side}"
                );
            }
            // at most as many layers as asked, and each of them needed
            assert!(
                filled <= layers,
                "{n} in {layers} layers on {side}: {filled}"
            );
            assert!(
                lattice_capacity(side, filled - 1) < u64::from(n),
                "{n}: {filled}"
            );
            if n >= 10_000 {
                assert_eq!(filled, layers, "{n} in {layers} layers on {side}");
            }
            let s = bed_setup_with(n, 1, BedHeight::Layers(layers));
            assert_eq!(s.particles.len(), n as usize);
            // the spheres stand in `filled` layers d / sqrt(2) apart
            let d = SPACING * RADIUS_M * (1.0 + RADIUS_SPREAD);
            let z_top = s.particles.iter().map(|p| p.position.z).fold(0.0, f64::max);
            let dz = if side > 1 {
                d / std::f64::consts::SQRT_2
            } else {
                d
            };
            let expected = 0.5 * d + f64::from(filled - 1) * dz;
            assert!(
                (z_top - expected).abs() < 0.05 * d,
                "{n}: top {z_top} against {expected}"
            );
        }
        // a million spheres in 16 layers: about 250 sites a side, 1.6 m wide
        let (side, _) = lattice_shape(1_000_000, BedHeight::Layers(16));
        assert!((245..=255).contains(&side), "{side}");
    }

    #[test]
    fn the_time_step_is_a_fifth_of_the_rayleigh_time() {
        let s = bed_setup(10, 1);
        assert!((1.6e-5..1.9e-5).contains(&s.dt), "{}", s.dt);
    }

    #[test]
    fn the_line_has_the_fields_scripts_read() {
        let r = BenchResult {
            particles: 10,
            layers: 2,
            steps: 5,
            settle_steps: 1,
            dt_s: 1e-5,
            wall_s: 0.5,
            settle_wall_s: 0.1,
            settle_max_speed_m_s: 0.01,
            max_speed_m_s: 0.001,
            particle_steps_per_s: 100.0,
            clumps: 0,
            clump_steps_per_s: 0.0,
            contacts_per_particle: 4.0,
            bytes_per_particle: 1000.0,
            gpu_bytes: 10_000,
            adapter: "llvmpipe (LLVM 15.0.6, 256 bits)".into(),
            backend: "Vulkan".into(),
            driver: "llvmpipe Mesa 22.3.6 (LLVM 15.0.6)".into(),
            device_type: "Cpu".into(),
            rebuilds: 2,
            rolling: "constant_torque".into(),
            overlap_batches: false,
            max_neighbours_seen: 12,
            kernel_ms: vec![("contact_forces".into(), 1.5)],
        };
        assert_eq!(
            r.to_string(),
            "particles=10 clumps=0 steps=5 wall_s=0.500 particle_steps_per_s=100 clump_steps_per_s=0 contacts_per_particle=4.00 \
             bytes_per_particle=1000 adapter=llvmpipe_(LLVM_15.0.6,_256_bits) backend=Vulkan rebuilds=2 \
             layers=2 driver=llvmpipe_Mesa_22.3.6_(LLVM_15.0.6) rolling=constant_torque overlap=0"
        );
    }
}
