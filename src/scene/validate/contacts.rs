//! The contact law's inputs: the materials, the interactions between pairs
//! of them (every pair that can touch needs one), and the neighbour list
//! that finds the contacts.

use std::collections::HashMap;

use super::{MAX_FRICTION, R, bad, check_material, check_name, check_range};
use crate::scene::spec::Scene;

pub(super) fn materials(scene: &Scene) -> R {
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

pub(super) fn interactions(scene: &Scene) -> R {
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

pub(super) fn neighbour(scene: &Scene) -> R {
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
pub(super) fn coverage(scene: &Scene) -> R {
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
