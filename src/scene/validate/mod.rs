//! Checks a parsed [`Scene`] for values out of range and inconsistencies.
//!
//! Returns the first problem found, as a [`SceneError`] naming the JSON path,
//! what is expected and how to fix it. Nothing is clamped. Harmless oddities
//! (overlapping list particles, unused materials, ...) are reported with
//! `log::warn!`.
//!
//! This file holds the checks every part uses (finite, positive, in range,
//! a known material), the limits Scoop simulates and the order the parts
//! are checked in, which decides the error reported first; the parts are
//! the contact law's inputs (`contacts`), the clock and outputs (`time`),
//! the walls (`walls`) and the particle groups (`particles`).

mod contacts;
mod particles;
mod time;
mod walls;

use std::path::Path;

use super::SceneError;
use super::particles::AXES;
use super::spec::{BoxRegion, ParticleGroupSpec, Scene};
use contacts::{coverage, interactions, materials, neighbour};
use particles::particles;
use time::{output_interval, pile, time};
use walls::{in_front_of_planes, walls};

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
    check_box("$.domain", &scene.domain.region())?;
    time(scene)?;
    walls(scene, base_dir)?;
    particles(scene)?;
    in_front_of_planes(scene)?;
    neighbour(scene)?;
    periodic(scene)?;
    pile(scene)?;
    coverage(scene)?;
    output_interval(scene)?;
    warnings(scene);
    Ok(())
}

/// A periodic axis the neighbour search and the walls can honour (the
/// engine checks the same when the world is built, and the meshes' width
/// there): three grid cells to a period, no plane across a periodic axis,
/// spheres only.
fn periodic(scene: &Scene) -> R {
    let d = &scene.domain;
    if !d.is_periodic() {
        return Ok(());
    }
    let cell = 2.0 * scene.max_radius() + scene.skin_m();
    for (a, name) in AXES.iter().enumerate().filter(|(a, _)| d.periodic[*a]) {
        let l = d.max_m[a] - d.min_m[a];
        if l < 3.0 * cell {
            return Err(bad(
                format!("$.domain.periodic[{a}]"),
                format!(
                    "the domain is {l} m along the periodic axis {name}, but the neighbour search \
                     needs at least three cells of {cell:.4} m (the largest diameter plus the skin) \
                     to a period; make the domain at least {:.4} m long there, or the axis not \
                     periodic",
                    3.0 * cell
                ),
            ));
        }
        for (i, pl) in scene.planes.iter().enumerate() {
            let len = pl.normal.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (pl.normal[a] / len).abs() > 1e-9 {
                return Err(bad(
                    format!("$.planes[{i}].normal"),
                    format!(
                        "the normal {:?} has a component along {name}, a periodic axis: a plane \
                         across a periodic axis would cut the period; make the normal \
                         perpendicular to {name} (a wall there is the periodic face itself), or \
                         make the axis not periodic",
                        pl.normal
                    ),
                ));
            }
        }
    }
    let clumps = scene.particles.iter().position(|g| match g {
        ParticleGroupSpec::Lattice { clump, .. } | ParticleGroupSpec::Pour { clump, .. } => {
            clump.is_some()
        }
        _ => false,
    });
    if let Some(g) = clumps {
        return Err(bad(
            format!("$.particles[{g}].clump"),
            "a periodic domain holds spheres only: clumps cannot cross a periodic boundary yet; \
             drop the clump shape or make the domain's axes not periodic",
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
