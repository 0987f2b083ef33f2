//! The particle groups: listed particles, lattices and pours, each inside
//! the domain, and the scene's particle count within what Scoop simulates.

use std::collections::HashMap;

use super::{R, bad, check_finite3, check_material, check_radius};
use crate::scene::SceneError;
use crate::scene::clumps::clump_shape;
use crate::scene::particles::{
    AXES, LatticeLayout, MAX_PARTICLES, PourAmount, PourPlan, lattice_layout, pour_plan,
};
use crate::scene::spec::{BoxRegion, ClumpShapeSpec, ParticleGroupSpec, ParticleSpec, Scene};

fn inside(domain: &BoxRegion, x: &[f64; 3]) -> Option<usize> {
    (0..3).find(|&a| !(x[a] >= domain.min_m[a] && x[a] <= domain.max_m[a]))
}

/// Every particle group, in file order: a group's own checks first, then the
/// scene's particle count, which is only known once every group is.
pub(super) fn particles(scene: &Scene) -> R {
    if scene.particles.is_empty() {
        return Err(bad(
            "$.particles",
            "at least one particle group is required",
        ));
    }
    let d = &scene.domain.region();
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
                list_group(scene, gi, material, particles, &mut listed)?;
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
                below_slope,
            } => {
                let gp = format!("$.particles[{gi}].lattice");
                if let Some(c) = below_slope {
                    slope_clip(&format!("{gp}.below_slope"), c)?;
                }
                let bound = lattice_particle(scene, &gp, material, *mass_kg, velocity_m_s, clump)?;
                let lay = lattice_layout(
                    &gp,
                    region,
                    *radius_m * bound,
                    *radius_spread,
                    *jitter,
                    *count,
                )?;
                lattice_inside_domain(&gp, region, d)?;
                warn_short_lattice(&gp, *count, &lay);
                total = total.saturating_add(lay.total);
                lattices.push((gp, region));
            }
            ParticleGroupSpec::Pour { inlet, .. } => {
                let gp = format!("$.particles[{gi}].pour");
                let plan = pour_plan(scene, &gp, g)?;
                inlet_inside_domain(&gp, inlet, d)?;
                warn_late_pour(scene, &gp, &plan);
                total = total.saturating_add(plan.max_spheres);
                lattices.push((gp, inlet));
            }
        }
    }
    check_total(total)?;
    warn_region_overlaps(&lattices);
    let _ = warn_list_overlaps(&listed);
    Ok(())
}

/// A list group `gi`: its material, then each particle's centre, radius and
/// velocities finite (and the radius in range) and its centre inside the
/// domain, since a particle found outside the domain reads as a
/// divergence. Each particle goes into `listed` for the overlap warning.
fn list_group(
    scene: &Scene,
    gi: usize,
    material: &str,
    particles: &[ParticleSpec],
    listed: &mut Vec<Listed>,
) -> R {
    let d = &scene.domain.region();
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
    Ok(())
}

/// What a lattice group's particles are, before the lattice is laid out:
/// the material, the mass limit, the velocity and the clump shape. Returns
/// the clump's bounding radius over its volume-equivalent radius (1 for
/// spheres), since the lattice spacing must hold the whole clump.
fn lattice_particle(
    scene: &Scene,
    gp: &str,
    material: &str,
    mass_kg: Option<f64>,
    velocity_m_s: &[f64; 3],
    clump: &Option<ClumpShapeSpec>,
) -> Result<f64, SceneError> {
    check_material(scene, &format!("{gp}.material"), material)?;
    crate::scene::particles::check_mass(gp, mass_kg)?;
    check_finite3(&format!("{gp}.velocity_m_s"), velocity_m_s)?;
    let bound = match clump {
        Some(c) => clump_shape(&format!("{gp}.clump"), c)?.bound,
        None => 1.0,
    };
    Ok(bound)
}

/// A lattice region inside the domain on every axis: a particle found
/// outside the domain reads as a divergence, so none may start there.
fn lattice_inside_domain(gp: &str, region: &BoxRegion, d: &BoxRegion) -> R {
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
    Ok(())
}

/// Warns when the region holds fewer lattice sites than `count` asks for:
/// allowed (the region is filled), but the scene gets fewer particles than
/// it says.
fn warn_short_lattice(gp: &str, count: Option<u64>, lay: &LatticeLayout) {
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
}

/// A pour's inlet inside the domain on every axis: its waves enter there,
/// and a sphere found outside the domain reads as a divergence.
fn inlet_inside_domain(gp: &str, inlet: &BoxRegion, d: &BoxRegion) -> R {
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
    Ok(())
}

/// Warns when the pour, at its mass rate, would still be pouring at the end
/// of the run: allowed, but the rest is never poured and the pile never
/// settles.
fn warn_late_pour(scene: &Scene, gp: &str, plan: &PourPlan) {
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
}

/// The scene's particle count (a pour's at most): at least one, and within
/// [`MAX_PARTICLES`], since a count beyond it is almost always a radius in
/// millimetres instead of metres, and would allocate all memory.
fn check_total(total: u64) -> R {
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
    Ok(())
}

/// Warns about lattice regions and pour inlets that overlap: allowed, but
/// their particles are generated inside one another.
fn warn_region_overlaps(lattices: &[(String, &BoxRegion)]) {
    for (i, (pa, ra)) in lattices.iter().enumerate() {
        for (pb, rb) in &lattices[i + 1..] {
            if (0..3).all(|a| ra.min_m[a] < rb.max_m[a] && rb.min_m[a] < ra.max_m[a]) {
                log::warn!("{pb}.region overlaps {pa}.region: their particles will overlap");
            }
        }
    }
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

/// A slope clip: a finite toe, an angle in (0, 90] degrees, a finite top.
fn slope_clip(path: &str, c: &crate::scene::spec::SlopeClip) -> R {
    if !c.toe_x_m.is_finite() {
        return Err(bad(
            format!("{path}.toe_x_m"),
            format!("toe_x_m must be a finite x in m, got {}", c.toe_x_m),
        ));
    }
    if !(c.angle_deg > 0.0 && c.angle_deg <= 90.0) {
        return Err(bad(
            format!("{path}.angle_deg"),
            format!(
                "angle_deg must be in (0, 90] degrees (the slope rising towards +x), got {}",
                c.angle_deg
            ),
        ));
    }
    if let Some(top) = c.top_z_m
        && !top.is_finite()
    {
        return Err(bad(
            format!("{path}.top_z_m"),
            format!("top_z_m must be a finite height in m, got {top}"),
        ));
    }
    Ok(())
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
