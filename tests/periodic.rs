//! Periodic boundaries (`WorldSetup::periodic`, a scene's
//! `domain.periodic`): particles wrap, pairs meet across the boundary
//! through the nearest image exactly as inside the domain, meshes meet a
//! particle's image, and what the kernels cannot honour is refused.

mod common;
use common::*;
use glam::DVec3;
use scoop::engine::World;
use scoop::physics::material::{effective_youngs, hertz_impact, sphere_mass};
use scoop::physics::periodic::PeriodicBox;

const R: f64 = 0.003;
const G: f64 = 9.81;

/// A slab periodic along y: [-0.05, 0.05] m across, 0.1 m period.
fn slab_bed(particles: Vec<scoop::engine::Particle>) -> Bed {
    let mut bed = Bed::new(particles);
    bed.domain = (DVec3::new(-0.1, -0.05, -0.1), DVec3::new(0.1, 0.05, 0.1));
    bed.periodic = [false, true, false];
    bed
}

/// A sphere in free flight through the periodic faces keeps its velocity
/// and spin to the bit (wrapping touches the position only), and comes back
/// through the other face one period along.
#[test]
fn a_sphere_crossing_the_boundary_keeps_its_momentum_bit_for_bit() {
    let ctx = context();
    let v = DVec3::new(0.1, 1.0, -0.05);
    let mut s = sphere(DVec3::new(0.0, 0.045, 0.0), v, R);
    s.angular_velocity = DVec3::new(3.0, -7.0, 11.0);
    let mut bed = slab_bed(vec![s]);
    bed.gravity = DVec3::ZERO;
    let dt = bed.dt;
    let mut world = bed.world(&ctx);
    // 0.14 m along y: out through y = 0.05 twice, on to y = -0.015
    let steps = 7_000u64;
    world.advance(steps).unwrap();
    let p = &world.read_particles().unwrap()[0];
    assert_eq!(p.velocity, v.as_vec3().as_dvec3(), "velocity changed");
    assert_eq!(
        p.angular_velocity,
        DVec3::new(3.0, -7.0, 11.0).as_vec3().as_dvec3(),
        "spin changed"
    );
    let t = steps as f64 * dt;
    let expected_y = 0.045 + t - 0.2;
    eprintln!(
        "after {t} s: y = {:.6} m (expected {expected_y:.6}), x = {:.6} m",
        p.position.y, p.position.x
    );
    assert!(
        (p.position.y - expected_y).abs() < 1e-5,
        "y {}",
        p.position.y
    );
    assert!((p.position.x - v.x * t).abs() < 1e-5);
    assert!((p.position.z - v.z * t).abs() < 1e-5);
}

/// The velocities of a colliding pair after its impact (gravity off), the
/// pair starting at `a` and `b` and approaching along `dir` at v each way.
fn rebound(
    bed_of: impl Fn(Vec<scoop::engine::Particle>) -> Bed,
    a: DVec3,
    b: DVec3,
    dir: DVec3,
) -> (DVec3, DVec3) {
    let ctx = context();
    let v = 0.5;
    let m = sphere_mass(R, ORE.density);
    let h = hertz_impact(m / 2.0, R / 2.0, effective_youngs(&ORE, &ORE), 2.0 * v);
    let mut bed = bed_of(vec![sphere(a, v * dir, R), sphere(b, -v * dir, R)]);
    bed.gravity = DVec3::ZERO;
    bed.dt = h.duration / 200.0;
    bed.ore_ore = interaction(0.5, 0.5, 0.0);
    let mut world = bed.world(&ctx);
    world.advance(600).unwrap();
    let s = world.read_particles().unwrap();
    (s[0].velocity, s[1].velocity)
}

/// A pair that meets across the periodic faces (along y, and across the
/// corner of a box periodic in x and y) rebounds as the same pair meeting
/// inside the domain: the restitution given, and the same velocities to
/// what 32-bit positions resolve (a separation taken across a 0.1 m period
/// rounds at 7.5e-9 m, some 5e-4 of the impact's largest overlap).
#[test]
fn a_pair_touching_across_the_boundary_gets_the_same_force_as_inside() {
    let gap = 1.05 * R;
    // along y: one sphere just below y = 0.05, the other just above y = -0.05
    let inside = rebound(
        slab_bed,
        DVec3::new(0.0, -gap, 0.0),
        DVec3::new(0.0, gap, 0.0),
        DVec3::Y,
    );
    let across = rebound(
        slab_bed,
        DVec3::new(0.0, 0.05 - gap, 0.0),
        DVec3::new(0.0, -0.05 + gap, 0.0),
        DVec3::Y,
    );
    eprintln!("along y: inside {inside:?}, across {across:?}");
    // e = 0.5 at 2v = 1 m/s: each leaves at 0.25 m/s
    assert!((inside.0.y + 0.25).abs() < 0.01, "{inside:?}");
    for (p, q) in [(inside.0, across.0), (inside.1, across.1)] {
        assert!((p - q).length() < 2e-3 * 0.25, "{p} against {q}");
    }
    // across the corner of a box periodic in x and y, approaching diagonally
    let corner_bed = |particles| {
        let mut bed = Bed::new(particles);
        bed.domain = (DVec3::new(-0.05, -0.05, -0.1), DVec3::new(0.05, 0.05, 0.1));
        bed.periodic = [true, true, false];
        bed
    };
    let diag = DVec3::new(1.0, 1.0, 0.0).normalize();
    let off = gap * diag;
    let inside = rebound(corner_bed, -off, off, diag);
    let c = DVec3::new(0.05, 0.05, 0.0);
    let across = rebound(corner_bed, c - off, -c + off, diag);
    eprintln!("across the corner: inside {inside:?}, across {across:?}");
    assert!((inside.0.dot(diag) + 0.25).abs() < 0.01, "{inside:?}");
    for (p, q) in [(inside.0, across.0), (inside.1, across.1)] {
        assert!((p - q).length() < 2e-3 * 0.25, "{p} against {q}");
    }
}

/// Spheres colliding in a box periodic along all three axes (gravity off,
/// no walls): the pairs that touch across a face are found (counted by
/// their raw separation), total momentum is kept to round-off and energy
/// is lost in the collisions; and the same run twice gives the same bytes.
#[test]
fn a_fully_periodic_cluster_keeps_its_momentum_and_repeats_to_the_byte() {
    let ctx = context();
    let run = || -> (World, Vec<u8>) {
        let mut rng = Lcg(11);
        let mut particles = lattice(DVec3::splat(-0.0195), [6, 6, 6], 0.0065, R, 0.2 * R, 5);
        for p in &mut particles {
            p.velocity = DVec3::new(rng.signed(), rng.signed(), rng.signed()) * 0.5;
        }
        let mut bed = Bed::new(particles);
        bed.domain = (DVec3::splat(-0.02), DVec3::splat(0.02));
        bed.periodic = [true; 3];
        bed.gravity = DVec3::ZERO;
        bed.dt = 1e-5;
        bed.ore_ore = interaction(0.5, 0.5, 0.1);
        let mut world = bed.world(&ctx);
        world.advance(1_500).unwrap();
        let bytes = world
            .save_state()
            .unwrap()
            .to_bytes(&serde_json::Value::Null);
        (world, bytes)
    };
    let (world, first) = run();
    let box_ = PeriodicBox {
        min: DVec3::splat(-0.02),
        max: DVec3::splat(0.02),
        axes: [true; 3],
    };
    let s = world.read_particles().unwrap();
    let by_id = |id: u32| s.iter().find(|p| p.id == id).unwrap();
    let pairs = world.neighbour_pairs(true).unwrap();
    let across = pairs
        .iter()
        .filter(|&&(i, j)| {
            let d = by_id(i).position - by_id(j).position;
            d.abs().max_element() > 0.02
        })
        .count();
    for &(i, j) in &pairs {
        let d = box_.distance(by_id(i).position, by_id(j).position);
        assert!(d < 2.0 * R + 2e-5, "listed as touching at {d} m");
    }
    eprintln!(
        "{} touching pairs, {across} of them across a face",
        pairs.len()
    );
    assert!(across > 0, "no pair touched across a periodic face");
    for p in &s {
        let inside = p.position.cmpge(DVec3::splat(-0.02)).all()
            && p.position.cmplt(DVec3::splat(0.02)).all();
        assert!(
            inside,
            "particle {} at {} outside the box",
            p.id, p.position
        );
    }
    let (p1, e1) = momentum_energy(&s);
    let mut rng = Lcg(11);
    let v0: Vec<DVec3> = (0..216)
        .map(|_| DVec3::new(rng.signed(), rng.signed(), rng.signed()) * 0.5)
        .collect();
    let m = sphere_mass(R, ORE.density);
    let p0: DVec3 = v0.iter().map(|v| m * *v).sum();
    let e0: f64 = v0.iter().map(|v| 0.5 * m * v.length_squared()).sum();
    let scale: f64 = v0.iter().map(|v| m * v.length()).sum();
    eprintln!(
        "momentum drift {:.3e} of {scale:.3e}; energy {e0:.4e} -> {e1:.4e}",
        (p1 - p0).length()
    );
    assert!((p1 - p0).length() < 1e-5 * scale, "momentum {p0} -> {p1}");
    assert!(e1 < 0.9 * e0, "no energy lost: {e0} -> {e1}");
    let (_, second) = run();
    assert!(
        first == second,
        "the same periodic run gave different bytes"
    );
}

/// A bed in a box periodic along x and y, on a floor plate that spans the
/// period exactly (it tiles with its images), settles as a layer with no
/// edges and puts its weight on the floor within 1%.
#[test]
fn a_periodic_bed_puts_its_weight_on_the_floor() {
    let ctx = context();
    let h = 0.02;
    let particles = lattice(
        DVec3::new(-h + 1.1 * R, -h + 1.1 * R, 1.1 * R),
        [6, 6, 4],
        2.2 * R,
        R,
        0.05 * R,
        3,
    );
    let mut bed = Bed::new(particles);
    bed.meshes.push(floor_plate(h, 0.0));
    bed.domain = (DVec3::new(-h, -h, -0.01), DVec3::new(h, h, 0.1));
    bed.periodic = [true, true, false];
    bed.ore_ore = interaction(0.3, 0.5, 0.1);
    bed.ore_steel = interaction(0.3, 0.5, 0.1);
    let mut world = bed.world(&ctx);
    world.advance(10_000).unwrap();
    let a = world.advance(1_000).unwrap();
    let s = world.read_particles().unwrap();
    let w: f64 = s.iter().map(|p| p.mass * G).sum();
    let fz = -a.mean(0).force.z;
    eprintln!(
        "periodic bed of {}: floor force {fz:.5} N, weight {w:.5} N",
        s.len()
    );
    assert!((fz - w).abs() / w < 0.01, "floor carries {fz} N of {w} N");
    assert!(
        s.iter().all(|p| p.position.z > 0.5 * R),
        "a sphere fell through"
    );
}

/// A mesh that reaches past a periodic face meets the particles on both
/// sides: a sphere above the plate and a sphere whose image is above it
/// both come to rest on it, and the plate carries both weights.
#[test]
fn a_mesh_near_the_boundary_meets_a_particle_through_its_image() {
    let ctx = context();
    let direct = sphere(DVec3::new(0.0, 0.035, 1.2 * R), DVec3::ZERO, R);
    // its image at y = 0.055 lies over the plate
    let through = sphere(DVec3::new(0.0, -0.045, 1.2 * R), DVec3::ZERO, R);
    let mut bed = slab_bed(vec![direct, through]);
    let mut plate = floor_plate(0.02, 0.0);
    for v in &mut plate.vertices {
        v.y += 0.04; // y from 0.02 to 0.06: across the face y = 0.05
    }
    bed.meshes.push(plate);
    bed.ore_steel = interaction(0.3, 0.5, 0.0);
    let mut world = bed.world(&ctx);
    world.advance(10_000).unwrap();
    let a = world.advance(1_000).unwrap();
    let s = world.read_particles().unwrap();
    let rest = R - static_overlap(R, &STEEL, G);
    for p in &s {
        eprintln!("sphere {} at {}", p.id, p.position);
        assert!(
            (p.position.z - rest).abs() < 0.05 * R,
            "sphere {} at z {} not at rest on the plate ({rest})",
            p.id,
            p.position.z
        );
    }
    let w = 2.0 * sphere_mass(R, ORE.density) * G;
    let fz = -a.mean(0).force.z;
    assert!((fz - w).abs() / w < 0.01, "plate carries {fz} N of {w} N");
}

/// What the kernels cannot honour is refused when the world is built,
/// naming what to change: a period shorter than three grid cells, a plane
/// across a periodic axis, clumps, and a mesh wider than the period.
#[test]
fn what_a_periodic_domain_cannot_hold_is_refused() {
    let ctx = context();
    let err = |bed: Bed| match bed.try_world(&ctx) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    let one = || vec![sphere(DVec3::ZERO, DVec3::ZERO, R)];

    let mut short = slab_bed(one());
    short.domain.0.y = -0.008;
    short.domain.1.y = 0.008;
    let e = err(short);
    assert!(
        e.contains("periodic axis y") && e.contains("three cells"),
        "{e}"
    );

    let mut tilted = slab_bed(one());
    tilted.planes.push(plane(
        DVec3::new(0.0, 0.0, -0.05),
        DVec3::new(0.0, 0.2, 1.0),
        1,
    ));
    let e = err(tilted);
    assert!(
        e.contains("plane 0") && e.contains("periodic axis y"),
        "{e}"
    );
    // a plane along the periodic axis is fine
    let mut floor = slab_bed(one());
    floor
        .planes
        .push(plane(DVec3::new(0.0, 0.0, -0.05), DVec3::Z, 1));
    assert!(floor.try_world(&ctx).is_ok());

    let mut wide = slab_bed(one());
    let mut plate = floor_plate(0.048, -0.05);
    plate.name = "wide".into();
    wide.meshes.push(plate);
    let e = err(wide);
    assert!(
        e.contains("mesh 'wide'") && e.contains("periodic axis y"),
        "{e}"
    );

    let mut clumped = slab_bed(vec![
        sphere(DVec3::ZERO, DVec3::ZERO, R),
        sphere(DVec3::new(R, 0.0, 0.0), DVec3::ZERO, R),
    ]);
    clumped.clumps.push(scoop::engine::ClumpSetup {
        first: 0,
        offsets_body: vec![
            DVec3::new(-0.5 * R, 0.0, 0.0),
            DVec3::new(0.5 * R, 0.0, 0.0),
        ],
        mass: 2.0 * sphere_mass(R, ORE.density),
        principal_moments: DVec3::splat(1e-9),
        state: scoop::clump::RigidState::at_rest(DVec3::new(0.5 * R, 0.0, 0.0)),
    });
    let e = err(clumped);
    assert!(e.contains("clumps"), "{e}");
}
