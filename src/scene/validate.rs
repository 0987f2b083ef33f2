//! Checks a parsed [`Scene`] for values out of range and inconsistencies.
//!
//! Returns the first problem found, as a [`SceneError`] naming the JSON path,
//! what is expected and how to fix it. Nothing is clamped. Harmless oddities
//! (overlapping list particles, unused materials, ...) are reported with
//! `log::warn!`.

use std::collections::HashMap;
use std::path::Path;

use super::SceneError;
use super::clumps::clump_shape;
use super::mesh::build_mesh;
use super::particles::{AXES, MAX_PARTICLES, PourAmount, lattice_layout, pour_plan};
use super::spec::{BoxRegion, MotionSpec, ParticleGroupSpec, Scene};

type R = Result<(), SceneError>;

fn bad(path: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::invalid(path, message)
}

pub(crate) fn check_finite3(path: &str, v: &[f64; 3]) -> R {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(bad(
                format!("{path}[{i}]"),
                format!("expected a finite number, got {x}"),
            ));
        }
    }
    Ok(())
}

fn check_finite(path: &str, x: f64) -> R {
    if x.is_finite() {
        Ok(())
    } else {
        Err(bad(path, format!("expected a finite number, got {x}")))
    }
}

fn check_positive(path: &str, x: f64, what: &str) -> R {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(bad(
            path,
            format!(
                "{what} must be a finite number > 0, got {}",
                super::show_number(x)
            ),
        ))
    }
}

/// A positive value inside the range Scoop simulates: beyond it the f32
/// state on the adapter loses the contact (or the step needed runs to zero),
/// so such a value is a unit slip, not a scene.
fn check_range(path: &str, x: f64, (lo, hi): (f64, f64), what: &str) -> R {
    check_positive(path, x, what)?;
    if x < lo || x > hi {
        return Err(bad(
            path,
            format!(
                "{what} = {x:e} is outside the range Scoop simulates, {lo:e} to {hi:e}; check the unit"
            ),
        ));
    }
    Ok(())
}

/// Particle radii, m: 1 um to 10 m.
pub(crate) const RADIUS_RANGE_M: (f64, f64) = (1e-6, 10.0);

/// A particle radius: positive and inside [`RADIUS_RANGE_M`].
pub(crate) fn check_radius(path: &str, r: f64) -> R {
    check_range(path, r, RADIUS_RANGE_M, "radius_m (metres)")
}

fn check_name(path: &str, name: &str, what: &str) -> R {
    if name.trim().is_empty() {
        Err(bad(
            path,
            format!("{what} must not be empty; give it a name"),
        ))
    } else {
        Ok(())
    }
}

/// Index of material `name`, or an error listing the defined materials.
pub(crate) fn check_material(scene: &Scene, path: &str, name: &str) -> Result<usize, SceneError> {
    scene.material_index(name).ok_or_else(|| {
        let known: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
        bad(
            path,
            format!(
                "unknown material '{name}'; defined materials are [{}]; add it to `materials` or \
                 fix the name",
                known.join(", ")
            ),
        )
    })
}

fn check_box(path: &str, b: &BoxRegion) -> R {
    check_finite3(&format!("{path}.min_m"), &b.min_m)?;
    check_finite3(&format!("{path}.max_m"), &b.max_m)?;
    for (a, name) in AXES.iter().enumerate() {
        if b.max_m[a] <= b.min_m[a] {
            return Err(bad(
                format!("{path}.max_m[{a}]"),
                format!(
                    "max_m must be greater than min_m on every axis, but on {name} it is {} <= {}; \
                     swap or fix the corners",
                    b.max_m[a], b.min_m[a]
                ),
            ));
        }
    }
    Ok(())
}

/// Validates the whole scene. `base_dir` resolves STL paths.
pub(crate) fn validate(scene: &Scene, base_dir: &Path) -> R {
    check_name("$.name", &scene.name, "the scene name")?;
    check_finite3("$.gravity_m_s2", &scene.gravity_m_s2)?;
    let g = scene.gravity_m_s2.iter().map(|x| x * x).sum::<f64>().sqrt();
    if g > 1e3 {
        return Err(bad(
            "$.gravity_m_s2",
            format!(
                "gravity of {g:e} m/s² is beyond what Scoop simulates (1e3 m/s² at most); it is in m/s², e.g. [0, 0, -9.81]"
            ),
        ));
    }
    materials(scene)?;
    interactions(scene)?;
    check_box("$.domain", &scene.domain)?;
    time(scene)?;
    walls(scene, base_dir)?;
    particles(scene)?;
    in_front_of_planes(scene)?;
    neighbour(scene)?;
    pile(scene)?;
    coverage(scene)?;
    output_interval(scene)?;
    warnings(scene);
    Ok(())
}

/// An output interval below the time step would write (and sync) the
/// output every step; the step is known once the particles are.
fn output_interval(scene: &Scene) -> R {
    let every = scene.time.output_interval_s;
    match scene.time_step_s() {
        Some(dt) if every < dt => Err(bad(
            "$.time.output_interval_s",
            format!(
                "output_interval_s = {every:e} s is below the time step ({dt:.4e} s{}); give at \
                 least one time step",
                if scene.time.dt_s.is_some() {
                    ", $.time.dt_s"
                } else {
                    ", from $.time.rayleigh_fraction"
                }
            ),
        )),
        _ => Ok(()),
    }
}

fn materials(scene: &Scene) -> R {
    if scene.materials.is_empty() {
        return Err(bad("$.materials", "at least one material is required"));
    }
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, m) in scene.materials.iter().enumerate() {
        let p = format!("$.materials[{i}]");
        check_name(&format!("{p}.name"), &m.name, "the material name")?;
        if let Some(j) = seen.insert(m.name.as_str(), i) {
            return Err(bad(
                format!("{p}.name"),
                format!(
                    "material name '{}' is already used by $.materials[{j}]; material names must \
                     be unique",
                    m.name
                ),
            ));
        }
        check_range(
            &format!("{p}.density_kg_m3"),
            m.density_kg_m3,
            (1.0, 1e5),
            "density_kg_m3 (kg/m³)",
        )?;
        check_range(
            &format!("{p}.shear_modulus_pa"),
            m.shear_modulus_pa,
            (1e3, 1e13),
            "shear_modulus_pa (Pa)",
        )?;
        let nu = m.poisson_ratio;
        let pp = format!("{p}.poisson_ratio");
        if !nu.is_finite() {
            return Err(bad(pp, format!("expected a finite number, got {nu}")));
        }
        if nu >= 0.5 {
            return Err(bad(
                pp,
                format!(
                    "Poisson's ratio must be below 0.5 (0.5 is incompressible, the contact law \
                     divides by zero), got {nu}; typical values are 0.2 to 0.35"
                ),
            ));
        }
        if nu <= -1.0 {
            return Err(bad(
                pp,
                format!("Poisson's ratio must be above -1, got {nu}"),
            ));
        }
    }
    Ok(())
}

fn interactions(scene: &Scene) -> R {
    let mut seen: HashMap<(usize, usize), usize> = HashMap::new();
    for (i, it) in scene.interactions.iter().enumerate() {
        let p = format!("$.interactions[{i}]");
        let a = check_material(scene, &format!("{p}.materials[0]"), &it.materials[0])?;
        let b = check_material(scene, &format!("{p}.materials[1]"), &it.materials[1])?;
        if let Some(j) = seen.insert((a.min(b), a.max(b)), i) {
            return Err(bad(
                format!("{p}.materials"),
                format!(
                    "duplicate interaction for the pair ('{}', '{}'), already given at \
                     $.interactions[{j}]; remove one of them",
                    it.materials[0], it.materials[1]
                ),
            ));
        }
        let e = it.restitution;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            return Err(bad(
                format!("{p}.restitution"),
                format!("restitution must be in (0, 1], got {e}"),
            ));
        }
        for (field, v) in [
            ("static_friction", it.static_friction),
            ("rolling_friction", it.rolling_friction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    format!("{p}.{field}"),
                    format!("{field} must be a finite number >= 0, got {v}"),
                ));
            }
            if v > MAX_FRICTION {
                return Err(bad(
                    format!("{p}.{field}"),
                    format!(
                        "{field} = {v:e} is beyond any material (ore, rock and steel lie within 0-1.5), and \
                         {MAX_FRICTION:.0} already stops all sliding or rolling; use at most {MAX_FRICTION:.0}"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn time(scene: &Scene) -> R {
    let t = &scene.time;
    check_positive("$.time.duration_s", t.duration_s, "duration_s (s)")?;
    check_positive(
        "$.time.output_interval_s",
        t.output_interval_s,
        "output_interval_s (s)",
    )?;
    if t.output_interval_s > t.duration_s {
        return Err(bad(
            "$.time.output_interval_s",
            format!(
                "output_interval_s ({}) must not exceed duration_s ({}); shorten the interval",
                super::show_number(t.output_interval_s),
                super::show_number(t.duration_s)
            ),
        ));
    }
    if let Some(dt) = t.dt_s {
        check_positive("$.time.dt_s", dt, "dt_s (s)")?;
    }
    let f = t.rayleigh_fraction;
    if !(f.is_finite() && f > 0.0 && f <= 1.0) {
        return Err(bad(
            "$.time.rayleigh_fraction",
            format!("rayleigh_fraction must be in (0, 1], got {f}; 0.1 to 0.3 is usual"),
        ));
    }
    Ok(())
}

fn wall_name<'a>(seen: &mut HashMap<&'a str, String>, path: &str, name: &'a str) -> R {
    check_name(&format!("{path}.name"), name, "the wall name")?;
    if let Some(other) = seen.insert(name, path.to_string()) {
        return Err(bad(
            format!("{path}.name"),
            format!(
                "wall name '{name}' is already used by {other}; planes and meshes share one \
                 namespace of wall names, so rename one of them"
            ),
        ));
    }
    Ok(())
}

/// Friction coefficients (static and rolling), at most: the adapter's 32-bit
/// arithmetic holds far more, but no material comes near.
pub(crate) const MAX_FRICTION: f64 = 1000.0;

/// Walls may reach this many domain sizes (its largest extent) outside the
/// domain. A wall's geometry goes to the adapter in 32-bit floats, and a
/// triangle's closest point (a plane's distance) is computed from its
/// vertices (its point): 100 sizes of a 0.45 m domain resolve a particle's
/// contact to about 1e-5 m, a vertex 1e20 m away to nothing (particles fall
/// through the floor).
pub(crate) const WALL_REACH_DOMAINS: f64 = 100.0;

/// Every particle group in front of every plane: a particle meets a plane
/// only on the side its normal points to, so one placed behind it would
/// pass through it (and leave the domain, which then reads as a
/// divergence). Lattices and pours by their region's corners (the region
/// may touch the plane), listed particles by their centres.
fn in_front_of_planes(scene: &Scene) -> R {
    let places = scene.particles.iter().enumerate().flat_map(|(gi, g)| {
        let boxed = |path: String, r: &BoxRegion| vec![(path, corners(r))];
        match g {
            ParticleGroupSpec::List { particles, .. } => particles
                .iter()
                .enumerate()
                .map(|(pi, p)| {
                    (
                        format!("$.particles[{gi}].list.particles[{pi}].position_m"),
                        vec![p.position_m],
                    )
                })
                .collect(),
            ParticleGroupSpec::Lattice { region, .. } => {
                boxed(format!("$.particles[{gi}].lattice.region"), region)
            }
            ParticleGroupSpec::Pour { inlet, .. } => {
                boxed(format!("$.particles[{gi}].pour.inlet"), inlet)
            }
        }
    });
    // Rounding of a region drawn against the plane is no reason to refuse.
    let size = (0..3)
        .map(|a| scene.domain.max_m[a] - scene.domain.min_m[a])
        .fold(0.0, f64::max);
    let tolerance = 1e-9 * size;
    for (path, points) in places {
        for (i, pl) in scene.planes.iter().enumerate() {
            for x in &points {
                let ahead = in_front_of(pl, *x);
                if ahead < -tolerance {
                    return Err(bad(
                        path,
                        format!(
                            "{x:?} m lies {:.4} m behind plane '{}' ($.planes[{i}]): particles meet a plane only \
                             on the side its normal {:?} points to, so these would pass through it; keep the \
                             particles in front of it, or move the plane",
                            -ahead, pl.name, pl.normal
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The 8 corners of a box.
fn corners(b: &BoxRegion) -> Vec<[f64; 3]> {
    (0..8usize)
        .map(|c| {
            [0, 1, 2].map(|a| {
                if c >> a & 1 == 1 {
                    b.max_m[a]
                } else {
                    b.min_m[a]
                }
            })
        })
        .collect()
}

/// How far `x` lies in front of a plane (on the side its normal points
/// to), m; negative behind it. 0 for a zero normal (refused elsewhere).
fn in_front_of(plane: &super::spec::PlaneSpec, x: [f64; 3]) -> f64 {
    let n = super::mesh::unit(plane.normal).unwrap_or([0.0; 3]);
    (0..3).map(|a| (x[a] - plane.point_m[a]) * n[a]).sum()
}

/// How far `x` lies outside `domain`, m (0 inside), and the limit.
fn outside_domain(domain: &super::spec::BoxRegion, x: [f64; 3]) -> (f64, f64) {
    let (lo, hi) = (domain.min_m, domain.max_m);
    let mut d2 = 0.0;
    let mut size: f64 = 0.0;
    for a in 0..3 {
        let e = (lo[a] - x[a]).max(x[a] - hi[a]).max(0.0);
        d2 += e * e;
        size = size.max(hi[a] - lo[a]);
    }
    (d2.sqrt(), WALL_REACH_DOMAINS * size)
}

fn walls(scene: &Scene, base_dir: &Path) -> R {
    let mut seen: HashMap<&str, String> = HashMap::new();
    for (i, pl) in scene.planes.iter().enumerate() {
        let p = format!("$.planes[{i}]");
        wall_name(&mut seen, &p, &pl.name)?;
        check_finite3(&format!("{p}.point_m"), &pl.point_m)?;
        check_finite3(&format!("{p}.normal"), &pl.normal)?;
        if pl.normal.iter().all(|&x| x == 0.0) {
            return Err(bad(
                format!("{p}.normal"),
                "the plane normal must not be zero; give the direction the plane faces, e.g. \
                 [0, 0, 1]",
            ));
        }
        check_material(scene, &format!("{p}.material"), &pl.material)?;
        let (far, limit) = outside_domain(&scene.domain, pl.point_m);
        if far.is_nan() || far > limit {
            return Err(bad(
                format!("{p}.point_m"),
                format!(
                    "the point {:?} m lies {far:.3e} m outside the domain, more than {WALL_REACH_DOMAINS:.0} \
                     times its size: the adapter computes distances to the plane from this point in 32-bit \
                     floats; give a point of the plane near the domain (any point of it will do)",
                    pl.point_m
                ),
            ));
        }
        // A particle meets a plane only on the side its normal points to:
        // a plane with the whole domain behind it holds nothing back.
        let n = pl.normal;
        if !corners(&scene.domain)
            .into_iter()
            .any(|c| in_front_of(pl, c) > 0.0)
        {
            return Err(bad(
                format!("{p}.normal"),
                format!(
                    "the plane faces away from the whole domain: its normal {n:?} points out of it, and \
                     particles meet a plane only on the side its normal points to; reverse the normal to \
                     {:?}",
                    n.map(|x| if x == 0.0 { 0.0 } else { -x })
                ),
            ));
        }
    }
    for (i, m) in scene.meshes.iter().enumerate() {
        let p = format!("$.meshes[{i}]");
        wall_name(&mut seen, &p, &m.name)?;
        check_material(scene, &format!("{p}.material"), &m.material)?;
        let mesh = build_mesh(&m.geometry, base_dir, &format!("{p}.geometry"))?;
        let farthest = mesh
            .vertices
            .iter()
            .map(|&v| (outside_domain(&scene.domain, v), v))
            .max_by(|a, b| a.0.0.total_cmp(&b.0.0));
        if let Some(((far, limit), v)) = farthest
            && (far.is_nan() || far > limit)
        {
            return Err(bad(
                format!("{p}.geometry"),
                format!(
                    "a vertex at {v:?} m lies {far:.3e} m outside the domain, more than \
                     {WALL_REACH_DOMAINS:.0} times its size: the adapter finds contacts with a triangle \
                     from its vertices in 32-bit floats, which then miss particles; make the mesh smaller \
                     (a floor a few times the domain's size is enough)"
                ),
            ));
        }
        if let MotionSpec::Linear {
            velocity_m_s,
            start_s,
            end_s,
        } = &m.motion
        {
            let mp = format!("{p}.motion.linear");
            check_finite3(&format!("{mp}.velocity_m_s"), velocity_m_s)?;
            check_finite(&format!("{mp}.start_s"), *start_s)?;
            if *start_s < 0.0 {
                return Err(bad(
                    format!("{mp}.start_s"),
                    format!("start_s must be >= 0 (the simulation starts at t = 0), got {start_s}"),
                ));
            }
            if let Some(end) = end_s {
                check_finite(&format!("{mp}.end_s"), *end)?;
                if *end <= *start_s {
                    return Err(bad(
                        format!("{mp}.end_s"),
                        format!("end_s ({end}) must be greater than start_s ({start_s})"),
                    ));
                }
            }
        }
        if let Some(r) = &m.torque_reference_m {
            check_finite3(&format!("{p}.torque_reference_m"), r)?;
        }
    }
    Ok(())
}

fn inside(domain: &BoxRegion, x: &[f64; 3]) -> Option<usize> {
    (0..3).find(|&a| !(x[a] >= domain.min_m[a] && x[a] <= domain.max_m[a]))
}

fn particles(scene: &Scene) -> R {
    if scene.particles.is_empty() {
        return Err(bad(
            "$.particles",
            "at least one particle group is required",
        ));
    }
    let d = &scene.domain;
    let mut total: u64 = 0;
    let mut lattices: Vec<(String, &BoxRegion)> = Vec::new();
    // ((group, index), position, radius) of every list particle, for the
    // overlap warning.
    let mut listed: Vec<Listed> = Vec::new();
    for (gi, g) in scene.particles.iter().enumerate() {
        match g {
            ParticleGroupSpec::List {
                material,
                particles,
            } => {
                let gp = format!("$.particles[{gi}].list");
                check_material(scene, &format!("{gp}.material"), material)?;
                if particles.is_empty() {
                    log::warn!("{gp}.particles: empty particle list");
                }
                for (pi, p) in particles.iter().enumerate() {
                    let pp = format!("{gp}.particles[{pi}]");
                    check_finite3(&format!("{pp}.position_m"), &p.position_m)?;
                    check_radius(&format!("{pp}.radius_m"), p.radius_m)?;
                    check_finite3(&format!("{pp}.velocity_m_s"), &p.velocity_m_s)?;
                    check_finite3(
                        &format!("{pp}.angular_velocity_rad_s"),
                        &p.angular_velocity_rad_s,
                    )?;
                    if let Some(a) = inside(d, &p.position_m) {
                        return Err(bad(
                            format!("{pp}.position_m[{a}]"),
                            format!(
                                "the particle centre must be inside the domain: {} = {} is \
                                 outside [{}, {}]; move the particle or enlarge $.domain",
                                AXES[a], p.position_m[a], d.min_m[a], d.max_m[a]
                            ),
                        ));
                    }
                    listed.push(((gi, pi), p.position_m, p.radius_m));
                }
                total = total.saturating_add(particles.len() as u64);
            }
            ParticleGroupSpec::Lattice {
                material,
                region,
                radius_m,
                radius_spread,
                count,
                seed: _,
                jitter,
                velocity_m_s,
                clump,
                mass_kg,
            } => {
                let gp = format!("$.particles[{gi}].lattice");
                check_material(scene, &format!("{gp}.material"), material)?;
                super::particles::check_mass(&gp, *mass_kg)?;
                check_finite3(&format!("{gp}.velocity_m_s"), velocity_m_s)?;
                let bound = match clump {
                    Some(c) => clump_shape(&format!("{gp}.clump"), c)?.bound,
                    None => 1.0,
                };
                let lay = lattice_layout(
                    &gp,
                    region,
                    *radius_m * bound,
                    *radius_spread,
                    *jitter,
                    *count,
                )?;
                for (a, name) in AXES.iter().enumerate() {
                    if region.min_m[a] < d.min_m[a] || region.max_m[a] > d.max_m[a] {
                        return Err(bad(
                            format!("{gp}.region"),
                            format!(
                                "the lattice region must lie inside the domain, but on {name} it \
                                 spans [{}, {}] and the domain [{}, {}]; shrink the region or \
                                 enlarge $.domain",
                                region.min_m[a], region.max_m[a], d.min_m[a], d.max_m[a]
                            ),
                        ));
                    }
                }
                if count.is_some_and(|c| lay.capacity < c) {
                    log::warn!(
                        "{gp}.count: the region holds only {} spheres (spacing {} m), fewer than \
                         count = {}; only {} will be generated",
                        lay.capacity,
                        lay.spacing,
                        count.unwrap_or(0),
                        lay.total
                    );
                }
                total = total.saturating_add(lay.total);
                lattices.push((gp, region));
            }
            ParticleGroupSpec::Pour { inlet, .. } => {
                let gp = format!("$.particles[{gi}].pour");
                let plan = pour_plan(scene, &gp, g)?;
                for (a, name) in AXES.iter().enumerate() {
                    if inlet.min_m[a] < d.min_m[a] || inlet.max_m[a] > d.max_m[a] {
                        return Err(bad(
                            format!("{gp}.inlet"),
                            format!(
                                "the inlet must lie inside the domain, but on {name} it spans \
                                 [{}, {}] and the domain [{}, {}]; move the inlet or enlarge \
                                 $.domain",
                                inlet.min_m[a], inlet.max_m[a], d.min_m[a], d.max_m[a]
                            ),
                        ));
                    }
                }
                let mass = match plan.amount {
                    PourAmount::Count(c) => c as f64 * plan.mean_sphere_kg,
                    PourAmount::Mass(kg) => kg,
                };
                let end = plan.start_s + mass / plan.mass_rate_kg_s;
                if end > scene.time.duration_s {
                    log::warn!(
                        "{gp}: the pour lasts until about {end:.3} s, past time.duration_s = {} s; \
                         the rest is never poured and the pile never counts as settled",
                        scene.time.duration_s
                    );
                }
                total = total.saturating_add(plan.max_spheres);
                lattices.push((gp, inlet));
            }
        }
    }
    if total == 0 {
        return Err(bad(
            "$.particles",
            "the scene has no particles; add particles to a list group or a lattice group",
        ));
    }
    if total > MAX_PARTICLES {
        return Err(bad(
            "$.particles",
            format!(
                "the scene would have {total} particles, more than the limit of {MAX_PARTICLES}; \
                 check the radii (they are in metres) or set count"
            ),
        ));
    }
    for (i, (pa, ra)) in lattices.iter().enumerate() {
        for (pb, rb) in &lattices[i + 1..] {
            if (0..3).all(|a| ra.min_m[a] < rb.max_m[a] && rb.min_m[a] < ra.max_m[a]) {
                log::warn!("{pb}.region overlaps {pa}.region: their particles will overlap");
            }
        }
    }
    let _ = warn_list_overlaps(&listed);
    Ok(())
}

/// A listed particle: ((group index, particle index), centre, radius).
type Listed = ((usize, usize), [f64; 3], f64);

/// Warns about overlapping list particles (allowed: the engine pushes them
/// apart) and returns the number of overlapping pairs. Uses a uniform grid,
/// so it is linear in the particle count for similar radii.
fn warn_list_overlaps(listed: &[Listed]) -> usize {
    let r_max = listed.iter().map(|p| p.2).fold(0.0, f64::max);
    if listed.len() < 2 || r_max <= 0.0 {
        return 0;
    }
    let cell = 2.0 * r_max;
    let key = |x: &[f64; 3]| -> [i64; 3] { [0, 1, 2].map(|a| (x[a] / cell).floor() as i64) };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in listed.iter().enumerate() {
        grid.entry(key(&p.1)).or_default().push(i);
    }
    let mut count = 0usize;
    for (i, (pa, xa, ra)) in listed.iter().enumerate() {
        let k = key(xa);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let near = [
                        k[0].saturating_add(dx),
                        k[1].saturating_add(dy),
                        k[2].saturating_add(dz),
                    ];
                    let Some(cell) = grid.get(&near) else {
                        continue;
                    };
                    for &j in cell {
                        if j <= i {
                            continue;
                        }
                        let (pb, xb, rb) = &listed[j];
                        let dist = (0..3).map(|a| (xa[a] - xb[a]).powi(2)).sum::<f64>().sqrt();
                        let overlap = ra + rb - dist;
                        if overlap > 0.0 {
                            count += 1;
                            if count <= 5 {
                                log::warn!(
                                    "$.particles[{}].list.particles[{}] and \
                                     $.particles[{}].list.particles[{}] overlap by {overlap} m; \
                                     allowed, the engine will push them apart",
                                    pa.0,
                                    pa.1,
                                    pb.0,
                                    pb.1
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    if count > 5 {
        log::warn!("{count} pairs of listed particles overlap in all (first 5 shown)");
    }
    count
}

fn pile(scene: &Scene) -> R {
    let p = &scene.pile;
    check_positive(
        "$.pile.settle_kinetic_energy_j",
        p.settle_kinetic_energy_j,
        "the settling threshold",
    )?;
    check_finite("$.pile.settle_after_s", p.settle_after_s)?;
    if p.settle_after_s < 0.0 || p.settle_after_s >= scene.time.duration_s {
        return Err(bad(
            "$.pile.settle_after_s",
            format!(
                "settle_after_s must be in [0, time.duration_s = {}) s, got {}",
                scene.time.duration_s, p.settle_after_s
            ),
        ));
    }
    check_positive(
        "$.pile.check_interval_s",
        p.check_interval_s,
        "the check interval",
    )?;
    if let Some(y) = p.section_y_m {
        check_finite("$.pile.section_y_m", y)?;
        if y < scene.domain.min_m[1] || y > scene.domain.max_m[1] {
            return Err(bad(
                "$.pile.section_y_m",
                format!("the section plane y = {y} m lies outside the domain"),
            ));
        }
    }
    if let Some(h) = p.section_half_thickness_m {
        check_positive(
            "$.pile.section_half_thickness_m",
            h,
            "the section half-thickness",
        )?;
    }
    if p.checkpoint.trim().is_empty() || p.checkpoint.contains('/') || p.checkpoint.contains('\\') {
        return Err(bad(
            "$.pile.checkpoint",
            "give a plain file name (it is written into the output folder)",
        ));
    }
    if let Some(c) = &p.cut {
        check_finite("$.pile.cut.toe_x_m", c.toe_x_m)?;
        if !(c.angle_deg.is_finite() && c.angle_deg > 0.0 && c.angle_deg < 90.0) {
            return Err(bad(
                "$.pile.cut.angle_deg",
                format!(
                    "the cut slope must lie in (0, 90) degrees, got {}",
                    c.angle_deg
                ),
            ));
        }
        if let Some(h) = c.crest_height_m {
            check_positive("$.pile.cut.crest_height_m", h, "the crest height")?;
        }
        check_positive("$.pile.cut.relax_max_s", c.relax_max_s, "the relaxing time")?;
    }
    Ok(())
}

fn neighbour(scene: &Scene) -> R {
    let n = &scene.neighbour;
    let f = n.skin_fraction;
    if !(f.is_finite() && f > 0.0 && f <= 2.0) {
        return Err(bad(
            "$.neighbour.skin_fraction",
            format!(
                "skin_fraction must be in (0, 2] (a fraction of the largest diameter), got {f}"
            ),
        ));
    }
    if !(4..=128).contains(&n.max_neighbours) {
        return Err(bad(
            "$.neighbour.max_neighbours",
            format!(
                "max_neighbours must be in [4, 128], got {}",
                n.max_neighbours
            ),
        ));
    }
    Ok(())
}

/// A material index and the JSON path of its first user.
type User = (usize, String);

/// Every pair of materials that can touch needs an interaction.
fn coverage(scene: &Scene) -> R {
    // Material index -> JSON path of its first user.
    let mut particle_mats: Vec<User> = Vec::new();
    for (gi, g) in scene.particles.iter().enumerate() {
        let material = g.material();
        let i = check_material(scene, &format!("$.particles[{gi}]"), material)?;
        if !particle_mats.iter().any(|(m, _)| *m == i) {
            particle_mats.push((i, format!("$.particles[{gi}]")));
        }
    }
    let mut wall_mats: Vec<User> = Vec::new();
    let walls = scene
        .planes
        .iter()
        .enumerate()
        .map(|(i, p)| (format!("$.planes[{i}]"), &p.material))
        .chain(
            scene
                .meshes
                .iter()
                .enumerate()
                .map(|(i, m)| (format!("$.meshes[{i}]"), &m.material)),
        );
    for (path, material) in walls {
        let i = check_material(scene, &path, material)?;
        if !wall_mats.iter().any(|(m, _)| *m == i) {
            wall_mats.push((i, path));
        }
    }
    let mut pairs: Vec<(&User, &User)> = Vec::new();
    for (k, a) in particle_mats.iter().enumerate() {
        for b in &particle_mats[k..] {
            pairs.push((a, b));
        }
        for b in &wall_mats {
            pairs.push((a, b));
        }
    }
    for ((a, pa), (b, pb)) in pairs {
        if scene.interaction(*a, *b).is_none() {
            let na = &scene.materials[*a].name;
            let nb = &scene.materials[*b].name;
            let users = if pa == pb {
                format!("'{na}' is used by {pa}")
            } else {
                format!("'{na}' is used by {pa} and '{nb}' by {pb}")
            };
            return Err(bad(
                "$.interactions",
                format!(
                    "no interaction for the materials '{na}' and '{nb}', which can touch \
                     ({users}); \
                     add an entry {{\"materials\": [\"{na}\", \"{nb}\"], \"restitution\": ..., \
                     \"static_friction\": ...}} to `interactions`"
                ),
            ));
        }
    }
    Ok(())
}

fn warnings(scene: &Scene) {
    for (i, m) in scene.materials.iter().enumerate() {
        let used = scene.particles.iter().any(|g| g.material() == m.name)
            || scene.planes.iter().any(|p| p.material == m.name)
            || scene.meshes.iter().any(|w| w.material == m.name);
        if !used {
            log::warn!("$.materials[{i}]: material '{}' is not used", m.name);
        }
    }
    if let (Some(dt), Some(tr)) = (scene.time.dt_s, scene.rayleigh_time_s()) {
        if dt <= tr {
            return;
        }
        log::warn!(
            "$.time.dt_s: dt_s = {dt} s exceeds the Rayleigh time {tr} s; contacts will likely be \
             unstable (0.1 to 0.3 of the Rayleigh time is usual)"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_overlap_count() {
        let l = |i, x: f64, r| ((0, i), [x, 0.0, 0.0], r);
        // 0-1 overlap, 1-2 touch exactly (not an overlap), 3 far away, 4 inside 3.
        let listed = [
            l(0, 0.0, 0.125),
            l(1, 0.125, 0.125),
            l(2, 0.375, 0.125),
            l(3, 5.0, 0.5),
            l(4, 5.1, 0.01),
        ];
        assert_eq!(warn_list_overlaps(&listed), 2);
        assert_eq!(warn_list_overlaps(&listed[..1]), 0);
    }
}
