//! Particle generation: explicit lists, jittered cubic lattices, and pours
//! from an inlet (waves of lattice spheres released at a mass rate).

use super::SceneError;
use super::clumps::{ClumpShape, clump_shape};
use super::rng::SplitMix64;
use super::spec::{BoxRegion, ClumpShapeSpec, ParticleGroupSpec, Scene};
use super::validate::{check_finite3, check_material};
use crate::physics::material::sphere_mass;

/// Most particles a scene may generate in total. Guards against a typo (a
/// radius in mm instead of m) allocating all memory.
pub const MAX_PARTICLES: u64 = 100_000_000;

/// Initial state of one particle, as generated from the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleInit {
    /// Centre, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Index into `Scene::materials`.
    pub material: u32,
    /// Time the particle enters the simulation, s (0 for all but poured ones).
    pub release_s: f64,
    /// The clump (index into [`Generated::clumps`]) this sphere is a
    /// component of; `None` for a free sphere.
    pub clump: Option<u32>,
}

/// Placement of a lattice group, computed from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LatticeLayout {
    /// Sites per axis.
    pub n: [u64; 3],
    /// Lattice spacing d = 2 r (1+s) (1+jitter), m.
    pub spacing: f64,
    /// Position of site (0, 0, 0), m.
    pub first: [f64; 3],
    /// Largest radius r (1+s), m.
    pub r_max: f64,
    /// Sites available: n[0] n[1] n[2] (saturating).
    pub capacity: u64,
    /// Spheres to generate: min(count, capacity).
    pub total: u64,
}

/// Checks a lattice group's own parameters and lays it out. `path` is the
/// group's JSON path with the variant, e.g. `$.particles[0].lattice`.
pub(crate) fn lattice_layout(
    path: &str,
    region: &BoxRegion,
    radius_m: f64,
    radius_spread: f64,
    jitter: f64,
    count: Option<u64>,
) -> Result<LatticeLayout, SceneError> {
    check_finite3(&format!("{path}.region.min_m"), &region.min_m)?;
    check_finite3(&format!("{path}.region.max_m"), &region.max_m)?;
    for (axis, name) in AXES.iter().enumerate() {
        if region.max_m[axis] <= region.min_m[axis] {
            return Err(SceneError::invalid(
                format!("{path}.region.max_m[{axis}]"),
                format!(
                    "region max_m must be greater than min_m on every axis, but on {name} it is {} \
                     <= {}; swap or fix the corners",
                    region.max_m[axis], region.min_m[axis]
                ),
            ));
        }
    }
    super::validate::check_radius(&format!("{path}.radius_m"), radius_m)?;
    if !(radius_spread.is_finite() && (0.0..1.0).contains(&radius_spread)) {
        return Err(SceneError::invalid(
            format!("{path}.radius_spread"),
            format!(
                "radius_spread must be in [0, 1) (radii are drawn in [r(1-s), r(1+s)]), got \
                 {radius_spread}"
            ),
        ));
    }
    if !(jitter.is_finite() && (0.0..=0.5).contains(&jitter)) {
        return Err(SceneError::invalid(
            format!("{path}.jitter"),
            format!("jitter must be in [0, 0.5] (a fraction of the largest radius), got {jitter}"),
        ));
    }
    if count == Some(0) {
        return Err(SceneError::invalid(
            format!("{path}.count"),
            "count must be at least 1; leave it out to fill the region",
        ));
    }
    let r_max = radius_m * (1.0 + radius_spread);
    let spacing = 2.0 * r_max * (1.0 + jitter);
    let mut n = [0u64; 3];
    let mut first = [0.0; 3];
    for axis in 0..3 {
        let width = region.max_m[axis] - region.min_m[axis];
        // Site k sits at first + k d; with the sites of one axis spread over
        // (n-1) d and a margin of at least d/2 = r_max (1+jitter) on each side,
        // a jittered sphere (offset <= jitter r_max, radius <= r_max) stays
        // inside the region. So n = floor(width / d).
        let fit = (width / spacing).floor();
        if fit.is_nan() || fit < 1.0 {
            return Err(SceneError::invalid(
                format!("{path}.region"),
                format!(
                    "the region is too small for the radius: it is {width} m along {}, but one \
                     sphere needs 2 r (1+radius_spread) (1+jitter) = {spacing} m; enlarge the \
                     region or reduce radius_m, radius_spread or jitter",
                    AXES[axis]
                ),
            ));
        }
        n[axis] = if fit >= u64::MAX as f64 {
            u64::MAX
        } else {
            fit as u64
        };
        first[axis] = if axis < 2 {
            // x and y: centre the lattice in the region.
            region.min_m[axis] + 0.5 * (width - (fit - 1.0) * spacing)
        } else {
            // z: start at the bottom.
            region.min_m[axis] + 0.5 * spacing
        };
    }
    let capacity = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
    let total = count.map_or(capacity, |c| c.min(capacity));
    if total > MAX_PARTICLES {
        return Err(SceneError::invalid(
            path.to_string(),
            format!(
                "this lattice would generate {total} particles, more than the limit of \
                 {MAX_PARTICLES}; check radius_m (it is in metres) or set count"
            ),
        ));
    }
    Ok(LatticeLayout {
        n,
        spacing,
        first,
        r_max,
        capacity,
        total,
    })
}

pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];

/// A clump generated from a scene: its components are the particles
/// `first .. first + offsets_body_m.len()` of [`Generated::particles`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClumpInit {
    pub first: usize,
    pub mass_kg: f64,
    /// principal moments of inertia of the union, kg m²
    pub principal_moments_kg_m2: [f64; 3],
    /// centre of mass, m
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    /// body (principal) frame to world, unit quaternion (x, y, z, w)
    pub orientation_xyzw: [f64; 4],
    /// component centres in the body frame, m
    pub offsets_body_m: Vec<[f64; 3]>,
}

/// Everything a scene's groups generate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Generated {
    /// spheres and clump components
    pub particles: Vec<ParticleInit>,
    pub clumps: Vec<ClumpInit>,
}

/// The particles of every group ([`generate`] without the clumps' bodies).
pub fn generate_particles(scene: &Scene) -> Result<Vec<ParticleInit>, SceneError> {
    Ok(generate(scene)?.particles)
}

/// Puts one particle of equivalent radius `radius` at `position`: a sphere,
/// or a clump of `shape` at a random orientation (uniform over rotations,
/// Shoemake's method: three more draws). Returns its mass.
#[allow(clippy::too_many_arguments)]
fn place(
    out: &mut Generated,
    shape: Option<&ClumpShape>,
    position: [f64; 3],
    radius: f64,
    velocity: [f64; 3],
    material: u32,
    density: f64,
    release_s: f64,
    rng: &mut SplitMix64,
) -> f64 {
    let Some(shape) = shape else {
        out.particles.push(ParticleInit {
            position,
            velocity,
            angular_velocity: [0.0; 3],
            radius,
            material,
            release_s,
            clump: None,
        });
        return sphere_mass(radius, density);
    };
    let (u1, u2, u3) = (rng.next_f64(), rng.next_f64(), rng.next_f64());
    let tau = 2.0 * std::f64::consts::PI;
    let q = glam::DQuat::from_xyzw(
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    )
    .normalize();
    let body = &shape.body;
    let mp = &body.mass_properties;
    let mass = density * mp.volume_m3 * radius.powi(3);
    let moments = mp.principal_moments_m5 * (density * radius.powi(5));
    let centre = glam::DVec3::from_array(position);
    let index = out.clumps.len() as u32;
    let first = out.particles.len();
    let mut offsets = Vec::with_capacity(body.component_radii_m.len());
    for (offset, r) in body
        .component_offsets_body_m
        .iter()
        .zip(&body.component_radii_m)
    {
        let offset = *offset * radius;
        offsets.push(offset.to_array());
        out.particles.push(ParticleInit {
            position: (centre + q * offset).to_array(),
            velocity,
            angular_velocity: [0.0; 3],
            radius: r * radius,
            material,
            release_s,
            clump: Some(index),
        });
    }
    out.clumps.push(ClumpInit {
        first,
        mass_kg: mass,
        principal_moments_kg_m2: moments.to_array(),
        position,
        velocity,
        orientation_xyzw: q.to_array(),
        offsets_body_m: offsets,
    });
    mass
}

/// The clump shape of a lattice or pour group, if any.
fn group_shape(
    path: &str,
    clump: &Option<ClumpShapeSpec>,
) -> Result<Option<ClumpShape>, SceneError> {
    clump
        .as_ref()
        .map(|c| clump_shape(&format!("{path}.clump"), c))
        .transpose()
}

/// Generates the particles of every group, in order (list particles in list
/// order; lattice particles x fastest, then y, then z; a clump's components
/// one after the other), and the clumps.
///
/// Re-checks each group's own parameters (material, radii, region, ...), so
/// it is safe on a scene that was not validated; errors name the group's JSON
/// path. It does not check the domain: that is [`super::parse_scene`]'s job.
pub fn generate(scene: &Scene) -> Result<Generated, SceneError> {
    let mut out = Generated::default();
    let mut total: u64 = 0;
    for (gi, group) in scene.particles.iter().enumerate() {
        match group {
            ParticleGroupSpec::List {
                material,
                particles,
            } => {
                let path = format!("$.particles[{gi}].list");
                let mi = material_u32(scene, &format!("{path}.material"), material)?;
                for (pi, p) in particles.iter().enumerate() {
                    let pp = format!("{path}.particles[{pi}]");
                    check_finite3(&format!("{pp}.position_m"), &p.position_m)?;
                    check_finite3(&format!("{pp}.velocity_m_s"), &p.velocity_m_s)?;
                    check_finite3(
                        &format!("{pp}.angular_velocity_rad_s"),
                        &p.angular_velocity_rad_s,
                    )?;
                    super::validate::check_radius(&format!("{pp}.radius_m"), p.radius_m)?;
                    out.particles.push(ParticleInit {
                        position: p.position_m,
                        velocity: p.velocity_m_s,
                        angular_velocity: p.angular_velocity_rad_s,
                        radius: p.radius_m,
                        material: mi,
                        release_s: 0.0,
                        clump: None,
                    });
                }
                total += particles.len() as u64;
            }
            ParticleGroupSpec::Lattice {
                material,
                region,
                radius_m,
                radius_spread,
                count,
                mass_kg,
                seed,
                jitter,
                velocity_m_s,
                clump,
                below_slope,
            } => {
                let path = format!("$.particles[{gi}].lattice");
                let mi = material_u32(scene, &format!("{path}.material"), material)?;
                check_finite3(&format!("{path}.velocity_m_s"), velocity_m_s)?;
                check_mass(&path, *mass_kg)?;
                let mut mass_left = mass_kg.unwrap_or(f64::INFINITY);
                let shape = group_shape(&path, clump)?;
                // a clump's sites are spaced by its bounding sphere
                let bound = shape.as_ref().map_or(1.0, |s| s.bound);
                let lay = lattice_layout(
                    &path,
                    region,
                    *radius_m * bound,
                    *radius_spread,
                    *jitter,
                    *count,
                )?;
                total = total.saturating_add(lay.total);
                if total > MAX_PARTICLES {
                    return Err(too_many(&path, total));
                }
                // A count above the capacity is reported (log::warn!) by validation.
                out.particles
                    .reserve(usize::try_from(lay.total).unwrap_or(0));
                let density = scene.materials[mi as usize].density_kg_m3;
                let mut rng = SplitMix64::new(*seed);
                let sphere = SphereDraw::new(&lay, *radius_m, *radius_spread, *jitter);
                for site in lay
                    .sites()
                    .take(usize::try_from(lay.total).unwrap_or(usize::MAX))
                {
                    if mass_left <= 0.0 {
                        break;
                    }
                    let (position, radius) = sphere.draw(site, &mut rng);
                    if below_slope
                        .as_ref()
                        .is_some_and(|c| !c.keeps(position, region.min_m[2]))
                    {
                        continue;
                    }
                    mass_left -= place(
                        &mut out,
                        shape.as_ref(),
                        position,
                        radius,
                        *velocity_m_s,
                        mi,
                        density,
                        0.0,
                        &mut rng,
                    );
                }
            }
            ParticleGroupSpec::Pour {
                material,
                radius_m,
                radius_spread,
                seed,
                jitter,
                velocity_m_s,
                ..
            } => {
                let path = format!("$.particles[{gi}].pour");
                let mi = material_u32(scene, &format!("{path}.material"), material)?;
                let plan = pour_plan(scene, &path, group)?;
                let mut rng = SplitMix64::new(*seed);
                let sphere = SphereDraw::new(&plan.wave, *radius_m, *radius_spread, *jitter);
                let density = scene.materials[mi as usize].density_kg_m3;
                let (mut poured, mut poured_mass) = (0u64, 0.0f64);
                let done = |n: u64, m: f64| match plan.amount {
                    PourAmount::Count(c) => n >= c,
                    PourAmount::Mass(kg) => m >= kg,
                };
                while !done(poured, poured_mass) {
                    // A wave enters when the mass before it has been poured.
                    let release_s = plan.start_s + poured_mass / plan.mass_rate_kg_s;
                    for site in plan.wave.sites() {
                        if done(poured, poured_mass) {
                            break;
                        }
                        let (position, radius) = sphere.draw(site, &mut rng);
                        poured += 1;
                        poured_mass += place(
                            &mut out,
                            plan.shape.as_ref(),
                            position,
                            radius,
                            *velocity_m_s,
                            mi,
                            density,
                            release_s,
                            &mut rng,
                        );
                        total = total.saturating_add(1);
                        if total > MAX_PARTICLES {
                            return Err(too_many(&path, total));
                        }
                    }
                }
            }
        }
        if total > MAX_PARTICLES {
            return Err(too_many(&format!("$.particles[{gi}]"), total));
        }
    }
    Ok(out)
}

/// A group's `mass_kg` (lattice or pour), if given, is a finite mass > 0.
pub(crate) fn check_mass(path: &str, mass_kg: Option<f64>) -> Result<(), SceneError> {
    match mass_kg {
        Some(m) if !(m.is_finite() && m > 0.0) => Err(SceneError::invalid(
            format!("{path}.mass_kg"),
            format!("mass_kg must be a finite number > 0 (kg), got {m}"),
        )),
        _ => Ok(()),
    }
}

fn too_many(path: &str, total: u64) -> SceneError {
    SceneError::invalid(
        path.to_string(),
        format!(
            "the scene would have at least {total} particles, more than the limit of \
             {MAX_PARTICLES}; check the radii (they are in metres) or set count"
        ),
    )
}

fn material_u32(scene: &Scene, path: &str, name: &str) -> Result<u32, SceneError> {
    let i = check_material(scene, path, name)?;
    u32::try_from(i)
        .map_err(|_| SceneError::invalid(path.to_string(), "too many materials (more than 2^32)"))
}

// Why lattice spheres never overlap. Let r_max = r (1+s), j = jitter and
// d = 2 r_max (1+j). Two different sites differ by a multiple k >= 1 of d
// along at least one axis. Each centre is moved by at most j r_max along that
// axis, so after jitter their separation along it is at least
//     d - 2 j r_max = 2 r_max (1+j) - 2 j r_max = 2 r_max >= r_a + r_b,
// and the distance between centres is at least that separation. So the spheres
// at most touch (with probability zero). Likewise the margin d/2 =
// r_max (1+j) from the outermost sites to the region faces keeps every sphere
// inside the region.
impl LatticeLayout {
    /// The sites in generation order: x fastest, then y, then z (bottom up).
    pub(crate) fn sites(&self) -> impl Iterator<Item = [u64; 3]> + '_ {
        (0..self.n[2]).flat_map(move |k| {
            (0..self.n[1]).flat_map(move |j| (0..self.n[0]).map(move |i| [i, j, k]))
        })
    }
}

/// Draws the sphere of a lattice site: radius, then jitter x, y, z.
struct SphereDraw<'a> {
    lay: &'a LatticeLayout,
    radius_m: f64,
    spread: f64,
    amp: f64,
}

impl<'a> SphereDraw<'a> {
    fn new(lay: &'a LatticeLayout, radius_m: f64, spread: f64, jitter: f64) -> Self {
        Self {
            lay,
            radius_m,
            spread,
            amp: jitter * lay.r_max,
        }
    }

    fn draw(&self, site: [u64; 3], rng: &mut SplitMix64) -> ([f64; 3], f64) {
        let radius = self.radius_m * (1.0 + self.spread * rng.next_signed());
        let mut position = [0.0; 3];
        for (a, p) in position.iter_mut().enumerate() {
            *p = self.lay.first[a]
                + site[a] as f64 * self.lay.spacing
                + self.amp * rng.next_signed();
        }
        (position, radius)
    }
}

/// How much a pour group pours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PourAmount {
    Count(u64),
    Mass(f64),
}

/// A pour group, checked: its wave (the inlet's lattice), amount and timing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PourPlan {
    /// the clump shape, for a pour of clumps
    pub shape: Option<ClumpShape>,
    pub wave: LatticeLayout,
    pub amount: PourAmount,
    pub mass_rate_kg_s: f64,
    pub start_s: f64,
    /// the lightest possible wave over the mass rate: the shortest time between waves, s
    pub wave_interval_s: f64,
    /// an upper bound on the number of spheres
    pub max_spheres: u64,
    /// the mean sphere's mass, kg
    pub mean_sphere_kg: f64,
}

/// Checks a pour group's own parameters (not the domain) and plans its
/// waves. A wave may only enter once the one before it, moving at the inlet
/// velocity under gravity, has left the inlet box: otherwise the two would
/// overlap and fire each other apart. (Collisions below only slow a wave
/// down, so keep the inlet above the heap.)
pub(crate) fn pour_plan(
    scene: &Scene,
    path: &str,
    group: &ParticleGroupSpec,
) -> Result<PourPlan, SceneError> {
    let ParticleGroupSpec::Pour {
        material,
        inlet,
        radius_m,
        radius_spread,
        count,
        mass_kg,
        mass_rate_kg_s,
        velocity_m_s,
        start_s,
        jitter,
        clump,
        ..
    } = group
    else {
        return Err(SceneError::invalid(path, "not a pour group"));
    };
    let mi = check_material(scene, &format!("{path}.material"), material)?;
    let density = scene.materials[mi].density_kg_m3;
    check_finite3(&format!("{path}.velocity_m_s"), velocity_m_s)?;
    let shape = group_shape(path, clump)?;
    let wave = lattice_layout(
        &format!("{path}.inlet"),
        inlet,
        *radius_m * shape.as_ref().map_or(1.0, |s| s.bound),
        *radius_spread,
        *jitter,
        None,
    )
    .map_err(|e| {
        // lattice_layout names `inlet.region`; the inlet is the region here.
        SceneError::invalid(e.path.replace(".inlet.region", ".inlet"), e.message)
    })?;
    if !(mass_rate_kg_s.is_finite() && *mass_rate_kg_s > 0.0) {
        return Err(SceneError::invalid(
            format!("{path}.mass_rate_kg_s"),
            format!("mass_rate_kg_s must be a finite number > 0 (kg/s), got {mass_rate_kg_s}"),
        ));
    }
    if !(start_s.is_finite() && *start_s >= 0.0) {
        return Err(SceneError::invalid(
            format!("{path}.start_s"),
            format!("start_s must be a finite time >= 0 (s), got {start_s}"),
        ));
    }
    let amount = match (count, mass_kg) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(SceneError::invalid(
                path,
                "give exactly one of `count` (spheres) and `mass_kg` (kg) to say how much to pour",
            ));
        }
        (Some(0), None) => {
            return Err(SceneError::invalid(
                format!("{path}.count"),
                "count must be at least 1",
            ));
        }
        (Some(c), None) => PourAmount::Count(*c),
        (None, Some(m)) => {
            check_mass(path, *mass_kg)?;
            PourAmount::Mass(*m)
        }
    };
    let r_min = radius_m * (1.0 - radius_spread);
    let m_min = sphere_mass(r_min, density);
    let mean_sphere_kg = sphere_mass(*radius_m, density) * (1.0 + radius_spread * radius_spread);
    let max_spheres = match amount {
        PourAmount::Count(c) => c,
        PourAmount::Mass(kg) => {
            let n = (kg / m_min).ceil() + 1.0;
            if n.is_finite() && n < MAX_PARTICLES as f64 {
                n as u64
            } else {
                MAX_PARTICLES + 1
            }
        }
    };
    if max_spheres > MAX_PARTICLES {
        return Err(too_many(path, max_spheres));
    }
    let wave_interval_s = wave.capacity as f64 * m_min / mass_rate_kg_s;
    // One wave only: nothing to clear.
    if max_spheres > wave.capacity {
        let v0 = *velocity_m_s;
        let g = scene.gravity_m_s2;
        let width: Vec<f64> = (0..3).map(|a| inlet.max_m[a] - inlet.min_m[a]).collect();
        let clear = |t: f64| (0..3).any(|a| (v0[a] * t + 0.5 * g[a] * t * t).abs() >= width[a]);
        if !clear(wave_interval_s) {
            // The shortest time in which a wave leaves the inlet, if any.
            let mut hi = wave_interval_s.max(1e-6);
            while !clear(hi) && hi < 1e4 {
                hi *= 2.0;
            }
            let advice = if clear(hi) {
                let mut lo = hi / 2.0;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if clear(mid) { hi = mid } else { lo = mid }
                }
                format!(
                    "a wave needs {hi:.4} s to fall clear of the inlet, so the rate can be at most {:.4} kg/s; lower mass_rate_kg_s, widen the inlet across the fall (more spheres per wave) or make it thinner along it",
                    wave.capacity as f64 * m_min / hi
                )
            } else {
                "the spheres never leave the inlet (no gravity and no inlet velocity); give velocity_m_s"
                    .to_string()
            };
            return Err(SceneError::invalid(
                format!("{path}.mass_rate_kg_s"),
                format!(
                    "at {mass_rate_kg_s} kg/s a new wave of {} spheres ({:.4} kg or more) enters the inlet every {wave_interval_s:.4} s, before the one before it has left: they would overlap; {advice}",
                    wave.capacity,
                    wave.capacity as f64 * m_min
                ),
            ));
        }
    }
    Ok(PourPlan {
        shape,
        wave,
        amount,
        mass_rate_kg_s: *mass_rate_kg_s,
        start_s: *start_s,
        wave_interval_s,
        max_spheres,
        mean_sphere_kg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::spec::*;

    fn scene_with(groups: Vec<ParticleGroupSpec>) -> Scene {
        Scene {
            name: "t".into(),
            description: String::new(),
            gravity_m_s2: default_gravity(),
            materials: vec![MaterialSpec {
                name: "ore".into(),
                density_kg_m3: 3000.0,
                shear_modulus_pa: 1e7,
                poisson_ratio: 0.25,
            }],
            interactions: vec![],
            rolling_model: RollingModel::default(),
            domain: DomainSpec::new([0.0; 3], [1.0; 3]),
            time: TimeSpec {
                duration_s: 1.0,
                output_interval_s: 0.1,
                dt_s: None,
                rayleigh_fraction: 0.25,
            },
            planes: vec![],
            meshes: vec![],
            particles: groups,
            neighbour: NeighbourSpec::default(),
            pile: PileSpec::default(),
            theory: None,
        }
    }

    fn lattice(
        region: BoxRegion,
        r: f64,
        s: f64,
        count: Option<u64>,
        seed: u64,
        jitter: f64,
    ) -> ParticleGroupSpec {
        ParticleGroupSpec::Lattice {
            material: "ore".into(),
            region,
            radius_m: r,
            radius_spread: s,
            count,
            mass_kg: None,
            seed,
            jitter,
            velocity_m_s: [0.0, 0.0, -1.0],
            clump: None,
            below_slope: None,
        }
    }

    fn region(min: [f64; 3], max: [f64; 3]) -> BoxRegion {
        BoxRegion {
            min_m: min,
            max_m: max,
        }
    }

    #[test]
    fn lattice_properties() {
        let reg = region([0.1, 0.2, 0.05], [0.3, 0.35, 0.4]);
        let (r, s, j) = (0.01, 0.2, 0.5);
        let sc = scene_with(vec![lattice(reg.clone(), r, s, None, 9, j)]);
        let ps = generate_particles(&sc).unwrap();
        // d = 2 * 0.012 * 1.5 = 0.036: floor(0.2/0.036)=5, floor(0.15/0.036)=4,
        // floor(0.35/0.036)=9.
        assert_eq!(ps.len(), 5 * 4 * 9);
        for p in &ps {
            assert!(p.radius >= r * (1.0 - s) && p.radius <= r * (1.0 + s));
            assert_eq!(p.velocity, [0.0, 0.0, -1.0]);
            for a in 0..3 {
                assert!(p.position[a] - p.radius >= reg.min_m[a] - 1e-12, "{p:?}");
                assert!(p.position[a] + p.radius <= reg.max_m[a] + 1e-12, "{p:?}");
            }
        }
        let mut min_gap = f64::INFINITY;
        for a in 0..ps.len() {
            for b in a + 1..ps.len() {
                let d: f64 = (0..3)
                    .map(|k| (ps[a].position[k] - ps[b].position[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                min_gap = min_gap.min(d - ps[a].radius - ps[b].radius);
            }
        }
        assert!(min_gap >= -1e-12, "overlap {min_gap}");
        // The jitter actually breaks the lattice: radii are not all equal.
        assert!(ps.iter().any(|p| (p.radius - ps[0].radius).abs() > 1e-4));
    }

    #[test]
    fn lattice_deterministic_and_seeded() {
        let reg = region([0.0; 3], [0.2; 3]);
        let a = generate_particles(&scene_with(vec![lattice(
            reg.clone(),
            0.01,
            0.1,
            Some(300),
            5,
            0.2,
        )]))
        .unwrap();
        let b = generate_particles(&scene_with(vec![lattice(
            reg.clone(),
            0.01,
            0.1,
            Some(300),
            5,
            0.2,
        )]))
        .unwrap();
        let c = generate_particles(&scene_with(vec![lattice(
            reg,
            0.01,
            0.1,
            Some(300),
            6,
            0.2,
        )]))
        .unwrap();
        assert_eq!(a.len(), 300);
        let bits = |v: &[ParticleInit]| -> Vec<u64> {
            v.iter()
                .flat_map(|p| {
                    p.position
                        .iter()
                        .chain(std::iter::once(&p.radius))
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&c));
        // Overlap check on a few hundred particles.
        for i in 0..a.len() {
            for j in i + 1..a.len() {
                let d: f64 = (0..3)
                    .map(|k| (a[i].position[k] - a[j].position[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(d >= a[i].radius + a[j].radius - 1e-12);
            }
        }
    }

    #[test]
    fn count_fills_bottom_up() {
        let reg = region([0.0; 3], [0.1; 3]);
        // d = 0.02 with jitter 0: 5 sites per axis, 25 per layer.
        let ps = generate_particles(&scene_with(vec![lattice(
            reg.clone(),
            0.01,
            0.0,
            Some(30),
            1,
            0.0,
        )]))
        .unwrap();
        assert_eq!(ps.len(), 30);
        assert!(
            ps[..25]
                .iter()
                .all(|p| (p.position[2] - 0.01).abs() < 1e-12)
        );
        assert!(
            ps[25..]
                .iter()
                .all(|p| (p.position[2] - 0.03).abs() < 1e-12)
        );
        assert!((ps[1].position[0] - ps[0].position[0] - 0.02).abs() < 1e-12);
        assert!(ps.iter().all(|p| p.radius == 0.01));
        // count above capacity generates the capacity.
        let ps = generate_particles(&scene_with(vec![lattice(
            reg,
            0.01,
            0.0,
            Some(1000),
            1,
            0.0,
        )]))
        .unwrap();
        assert_eq!(ps.len(), 125);
    }

    #[test]
    fn spread_honoured() {
        let reg = region([0.0; 3], [0.5; 3]);
        let ps = generate_particles(&scene_with(vec![lattice(
            reg,
            0.01,
            0.3,
            Some(2000),
            3,
            0.1,
        )]))
        .unwrap();
        let lo = ps.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min);
        let hi = ps.iter().map(|p| p.radius).fold(0.0, f64::max);
        assert!(lo >= 0.007 && hi <= 0.013);
        // Uniform: with 2000 draws the extremes come close to the bounds.
        assert!(lo < 0.0071 && hi > 0.0129, "{lo} {hi}");
        let mean = ps.iter().map(|p| p.radius).sum::<f64>() / ps.len() as f64;
        assert!((mean - 0.01).abs() < 2e-4, "{mean}");
    }

    #[test]
    fn too_small_region_and_limits() {
        let e = generate_particles(&scene_with(vec![lattice(
            region([0.0; 3], [0.1, 0.1, 0.015]),
            0.01,
            0.0,
            None,
            1,
            0.0,
        )]))
        .unwrap_err();
        assert_eq!(e.path, "$.particles[0].lattice.region");
        assert!(e.message.contains("too small for the radius"), "{e}");
        let e = generate_particles(&scene_with(vec![lattice(
            region([0.0; 3], [1.0; 3]),
            1e-5,
            0.0,
            None,
            1,
            0.0,
        )]))
        .unwrap_err();
        assert!(e.message.contains("limit"), "{e}");
        let mut sc = scene_with(vec![lattice(
            region([0.0; 3], [1.0; 3]),
            0.1,
            0.0,
            None,
            1,
            0.0,
        )]);
        if let ParticleGroupSpec::Lattice { material, .. } = &mut sc.particles[0] {
            *material = "rock".into();
        }
        let e = generate_particles(&sc).unwrap_err();
        assert_eq!(e.path, "$.particles[0].lattice.material");
    }

    #[test]
    fn list_passthrough() {
        let sc = scene_with(vec![ParticleGroupSpec::List {
            material: "ore".into(),
            particles: vec![ParticleSpec {
                position_m: [0.5; 3],
                radius_m: 0.01,
                velocity_m_s: [1.0, 2.0, 3.0],
                angular_velocity_rad_s: [4.0, 5.0, 6.0],
            }],
        }]);
        let ps = generate_particles(&sc).unwrap();
        assert_eq!(
            ps,
            vec![ParticleInit {
                position: [0.5; 3],
                velocity: [1.0, 2.0, 3.0],
                angular_velocity: [4.0, 5.0, 6.0],
                radius: 0.01,
                material: 0,
                release_s: 0.0,
                clump: None,
            }]
        );
    }
}
