//! The walls: planes and meshes, their names, materials and motion, how far
//! they reach outside the domain (their geometry goes to the adapter in
//! 32-bit floats), and which side of a plane the particles start on.

use std::collections::HashMap;
use std::path::Path;

use super::{R, WALL_REACH_DOMAINS, bad, check_finite, check_finite3, check_material, check_name};
use crate::scene::mesh::build_mesh;
use crate::scene::spec::{BoxRegion, MotionSpec, ParticleGroupSpec, PlaneSpec, Scene};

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

pub(super) fn walls(scene: &Scene, base_dir: &Path) -> R {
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
        let (far, limit) = outside_domain(&scene.domain.region(), pl.point_m);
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
        if !corners(&scene.domain.region())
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
            .map(|&v| (outside_domain(&scene.domain.region(), v), v))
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

/// Every particle group in front of every plane: a particle meets a plane
/// only on the side its normal points to, so one placed behind it would
/// pass through it (and leave the domain, which then reads as a
/// divergence). Lattices and pours by their region's corners (the region
/// may touch the plane), listed particles by their centres.
pub(super) fn in_front_of_planes(scene: &Scene) -> R {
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
fn in_front_of(plane: &PlaneSpec, x: [f64; 3]) -> f64 {
    let n = crate::scene::mesh::unit(plane.normal).unwrap_or([0.0; 3]);
    (0..3).map(|a| (x[a] - plane.point_m[a]) * n[a]).sum()
}

/// How far `x` lies outside `domain`, m (0 inside), and the limit.
fn outside_domain(domain: &BoxRegion, x: [f64; 3]) -> (f64, f64) {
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
