//! The analytic verification cases of the physics reference (section 4), on
//! the GPU, each with its tolerance stated.

mod common;
use common::*;
use glam::DVec3;
use scoop::engine::RollingModel;
use scoop::physics::material::{effective_youngs, hertz_impact, sphere_mass};

const R: f64 = 0.003;

/// Case 1: elastic normal impact of a sphere on a rigid (steel) mesh floor:
/// peak force, peak overlap and contact duration match Hertz within 2%.
#[test]
fn elastic_impact_on_a_mesh_matches_hertz() {
    let ctx = context();
    let v0 = 0.5;
    let m = sphere_mass(R, ORE.density);
    let e_star = effective_youngs(&ORE, &STEEL);
    let h = hertz_impact(m, R, e_star, v0);
    let dt = h.duration / 400.0;
    let mut bed = Bed::new(vec![sphere(
        DVec3::new(0.0, 0.0, R + 0.2 * v0 * h.duration),
        DVec3::new(0.0, 0.0, -v0),
        R,
    )]);
    bed.meshes.push(floor_plate(0.05, 0.0));
    bed.gravity = DVec3::ZERO;
    bed.dt = dt;
    bed.ore_steel = interaction(1.0, 0.5, 0.0);
    let mut world = bed.world(&ctx);
    let mut min_z = f64::INFINITY;
    let mut forces = Vec::new();
    for _ in 0..600 {
        let a = world.advance(1).unwrap();
        forces.push(a.last(0).force.z);
        min_z = min_z.min(world.read_particles().unwrap()[0].position.z);
    }
    // The floor is pushed down: force on the mesh is along -z.
    let peak = forces.iter().map(|f| -f).fold(0.0, f64::max);
    let touching = forces.iter().filter(|f| **f < 0.0).count() as f64;
    let overlap = R - min_z;
    let rebound = world.read_particles().unwrap()[0].velocity.z / v0;
    eprintln!(
        "hertz: peak force {peak:.5} N (theory {:.5}), overlap {overlap:.4e} m (theory {:.4e}), duration {:.4e} s (theory {:.4e}), rebound {rebound:.5}",
        h.max_force,
        h.max_overlap,
        touching * dt,
        h.duration
    );
    assert!(
        (peak - h.max_force).abs() / h.max_force < 0.02,
        "peak force {peak} vs Hertz {}",
        h.max_force
    );
    assert!(
        (overlap - h.max_overlap).abs() / h.max_overlap < 0.02,
        "peak overlap {overlap} vs Hertz {}",
        h.max_overlap
    );
    let duration = touching * dt;
    assert!(
        (duration - h.duration).abs() / h.duration < 0.02,
        "duration {duration} vs Hertz {}",
        h.duration
    );
    // e = 1: the sphere leaves at the speed it came (within 0.5%).
    assert!((rebound - 1.0).abs() < 5e-3, "rebound ratio {rebound}");
}

fn rebound_two_spheres(v: f64, e: f64) -> f64 {
    let ctx = context();
    let m = sphere_mass(R, ORE.density);
    let e_star = effective_youngs(&ORE, &ORE);
    let h = hertz_impact(m / 2.0, R / 2.0, e_star, v);
    let gap = 0.05 * v * h.duration;
    let mut bed = Bed::new(vec![
        sphere(
            DVec3::new(-R - gap, 0.0, 0.0),
            DVec3::new(v / 2.0, 0.0, 0.0),
            R,
        ),
        sphere(
            DVec3::new(R + gap, 0.0, 0.0),
            DVec3::new(-v / 2.0, 0.0, 0.0),
            R,
        ),
    ]);
    bed.gravity = DVec3::ZERO;
    bed.dt = h.duration / 200.0;
    bed.ore_ore = interaction(e, 0.5, 0.0);
    let mut world = bed.world(&ctx);
    world.advance(400).unwrap();
    let s = world.read_particles().unwrap();
    (s[1].velocity.x - s[0].velocity.x) / v
}

fn rebound_on_plane(v: f64, e: f64) -> f64 {
    let ctx = context();
    let m = sphere_mass(R, ORE.density);
    let h = hertz_impact(m, R, effective_youngs(&ORE, &STEEL), v);
    let mut bed = Bed::new(vec![sphere(
        DVec3::new(0.0, 0.0, R + 0.05 * v * h.duration),
        DVec3::new(0.0, 0.0, -v),
        R,
    )]);
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    bed.gravity = DVec3::ZERO;
    bed.dt = h.duration / 200.0;
    bed.ore_steel = interaction(e, 0.5, 0.0);
    let mut world = bed.world(&ctx);
    world.advance(400).unwrap();
    world.read_particles().unwrap()[0].velocity.z / v
}

/// Case 2: the total normal force is not clamped, so the rebound ratio
/// equals the input restitution at any speed (within 0.005): at 0.5 at two
/// speeds, and at 0.1 and 0.9 (a model that clamped the force at zero would
/// give about 0.25 for 0.1, the reference's warning).
#[test]
fn restitution_sphere_sphere_equals_the_input() {
    for (v, e) in [(0.2, 0.5), (2.0, 0.5), (0.5, 0.1), (0.5, 0.9)] {
        let ratio = rebound_two_spheres(v, e);
        eprintln!("sphere-sphere v = {v}, e = {e}: rebound ratio {ratio:.5}");
        assert!(
            (ratio - e).abs() < 0.005,
            "v = {v}: rebound ratio {ratio}, expected {e}"
        );
    }
}

#[test]
fn restitution_sphere_plane_equals_the_input() {
    for (v, e) in [(0.2, 0.5), (2.0, 0.5), (0.5, 0.1), (0.5, 0.9)] {
        let ratio = rebound_on_plane(v, e);
        eprintln!("sphere-plane v = {v}, e = {e}: rebound ratio {ratio:.5}");
        assert!(
            (ratio - e).abs() < 0.005,
            "v = {v}: rebound ratio {ratio}, expected {e}"
        );
    }
}

/// A sphere resting on a steel plane at its static overlap, with a start
/// velocity and spin.
fn rolling_world(
    v0: f64,
    spin: f64,
    mu: f64,
    mu_r: f64,
    rolling: RollingModel,
) -> scoop::engine::World {
    let ctx = context();
    let z = R - static_overlap(R, &STEEL, 9.81);
    let mut p = sphere(DVec3::new(-0.15, 0.0, z), DVec3::new(v0, 0.0, 0.0), R);
    p.angular_velocity = DVec3::new(0.0, spin, 0.0);
    let mut bed = Bed::new(vec![p]);
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    bed.ore_steel = interaction(0.5, mu, mu_r);
    bed.rolling = rolling;
    bed.dt = 1e-5;
    bed.domain = (DVec3::new(-0.2, -0.05, -0.05), DVec3::new(0.2, 0.05, 0.05));
    bed.world(&ctx)
}

/// Case 3: sliding to rolling. Slides at mu g until v = omega R, then rolls
/// at 5/7 v0, reached at t = 2 v0 / (7 mu g). Final speed within 1%, the
/// sliding deceleration within 2%, the time within 5%.
#[test]
fn sliding_turns_to_rolling_at_five_sevenths() {
    let (v0, mu, g) = (0.3, 0.3, 9.81);
    let mut world = rolling_world(v0, 0.0, mu, 0.0, RollingModel::ConstantTorque);
    let t_roll = 2.0 * v0 / (7.0 * mu * g);
    let chunk = 100u64;
    let mut t_reached = None;
    let mut decel = None;
    while world.time() < 2.0 * t_roll {
        world.advance(chunk).unwrap();
        let s = world.read_particles().unwrap()[0];
        let slip = s.velocity.x - s.angular_velocity.y * R;
        if decel.is_none() && world.time() >= 0.5 * t_roll {
            decel = Some((v0 - s.velocity.x) / world.time());
        }
        if t_reached.is_none() && slip.abs() < 1e-3 * v0 {
            t_reached = Some(world.time());
        }
    }
    let s = world.read_particles().unwrap()[0];
    let expected = 5.0 / 7.0 * v0;
    eprintln!(
        "slide-roll: v {:.5} (theory {expected:.5}), decel {:.4} (theory {:.4}), t {:?} (theory {t_roll:.5})",
        s.velocity.x,
        decel.unwrap(),
        mu * g,
        t_reached
    );
    assert!(
        (s.velocity.x - expected).abs() / expected < 0.01,
        "rolling speed {} vs {expected}",
        s.velocity.x
    );
    let decel = decel.unwrap();
    assert!(
        (decel - mu * g).abs() / (mu * g) < 0.02,
        "sliding deceleration {decel} vs mu g {}",
        mu * g
    );
    let t = t_reached.expect("never rolled");
    assert!(
        (t - t_roll).abs() / t_roll < 0.05,
        "rolling from t = {t}, expected {t_roll}"
    );
}

fn rolling_deceleration(rolling: RollingModel) -> f64 {
    let (v0, mu_r) = (0.2, 0.05);
    let mut world = rolling_world(v0, v0 / R, 0.5, mu_r, rolling);
    // let the first transient (EPSD spring loading) pass, then measure
    world.advance(2_000).unwrap();
    let v1 = world.read_particles().unwrap()[0].velocity.x;
    let t1 = world.time();
    world.advance(20_000).unwrap();
    let v2 = world.read_particles().unwrap()[0].velocity.x;
    (v1 - v2) / (world.time() - t1)
}

/// Case 4: rolling resistance decelerates a rolling sphere at 5/7 mu_r g,
/// with either model (within 3%).
#[test]
fn rolling_resistance_constant_torque() {
    let a = rolling_deceleration(RollingModel::ConstantTorque);
    let expected = 5.0 / 7.0 * 0.05 * 9.81;
    eprintln!("rolling CT: decel {a:.5} (theory {expected:.5})");
    assert!(
        (a - expected).abs() / expected < 0.03,
        "deceleration {a} vs {expected}"
    );
}

#[test]
fn rolling_resistance_epsd() {
    let a = rolling_deceleration(RollingModel::Epsd);
    let expected = 5.0 / 7.0 * 0.05 * 9.81;
    eprintln!("rolling EPSD: decel {a:.5} (theory {expected:.5})");
    assert!(
        (a - expected).abs() / expected < 0.03,
        "deceleration {a} vs {expected}"
    );
}

/// LIGGGHTS' cdt against a plane: the torque mu_r F_n (R - overlap/2)
/// decelerates a rolling sphere at 5/7 mu_r g (3%), as the other models do.
#[test]
fn rolling_resistance_cdt() {
    let a = rolling_deceleration(RollingModel::Cdt);
    let expected = 5.0 / 7.0 * 0.05 * 9.81;
    eprintln!("rolling cdt: decel {a:.5} (theory {expected:.5})");
    assert!(
        (a - expected).abs() / expected < 0.03,
        "deceleration {a} vs {expected}"
    );
}

/// Two equal spheres pressed into each other along x (gravity off, at rest)
/// and turning about z at +-w, so that their surfaces roll on each other
/// without slipping: no tangential force, only the rolling torque. After
/// one step each spin has changed by torque dt / I, with LIGGGHTS' cdt
/// torque mu_r F_n R_eff (R_eff = R/2; F_n the Hertz spring force at the
/// overlap) against the relative spin, whatever w is (1e-3 at 10 and at
/// 100 rad/s); `constant_torque` at half the coefficient gives the same
/// torque but for its lever, R - overlap/2 for R (1e-3 to that), the
/// equivalence the LIGGGHTS comparison uses.
#[test]
fn cdt_torque_between_two_rolling_spheres_equals_the_closed_form() {
    let ctx = context();
    let overlap: f64 = 2e-5;
    let e_star = effective_youngs(&ORE, &ORE);
    let r_eff = R / 2.0;
    let f_n = 4.0 / 3.0 * e_star * r_eff.sqrt() * overlap.powf(1.5);
    let inertia = 0.4 * sphere_mass(R, ORE.density) * R * R;
    let dt = 1e-6;
    let spin_change = |model: RollingModel, mu_r: f64, w: f64| {
        let x = R - overlap / 2.0;
        let mut a = sphere(DVec3::new(-x, 0.0, 0.0), DVec3::ZERO, R);
        a.angular_velocity = DVec3::new(0.0, 0.0, w);
        let mut b = sphere(DVec3::new(x, 0.0, 0.0), DVec3::ZERO, R);
        b.angular_velocity = DVec3::new(0.0, 0.0, -w);
        let mut bed = Bed::new(vec![a, b]);
        bed.gravity = DVec3::ZERO;
        bed.ore_ore = interaction(0.5, 0.5, mu_r);
        bed.rolling = model;
        bed.dt = dt;
        bed.domain = (DVec3::splat(-0.05), DVec3::splat(0.05));
        let mut world = bed.world(&ctx);
        world.advance(1).unwrap();
        let s = world.read_particles().unwrap();
        (
            s[0].angular_velocity - a.angular_velocity,
            s[1].angular_velocity - b.angular_velocity,
        )
    };
    let mu_r = 0.3;
    let expected = mu_r * f_n * r_eff * dt / inertia;
    for w in [10.0, 100.0] {
        let (da, db) = spin_change(RollingModel::Cdt, mu_r, w);
        eprintln!("cdt at {w} rad/s: spin changes {da:?} / {db:?}, closed form -+{expected:.5e}");
        assert!(
            (da.z + expected).abs() < 1e-3 * expected,
            "A: {da:?} against -{expected}"
        );
        assert!(
            (db.z - expected).abs() < 1e-3 * expected,
            "B: {db:?} against {expected}"
        );
        for d in [da, db] {
            assert!(
                d.x.abs() + d.y.abs() < 1e-6 * expected,
                "off the spin axis: {d:?}"
            );
        }
        let (ca, cb) = spin_change(RollingModel::ConstantTorque, mu_r / 2.0, w);
        eprintln!("constant_torque at {}: {ca:?} / {cb:?}", mu_r / 2.0);
        let ct = expected * (1.0 - overlap / (2.0 * R));
        assert!((ca.z + ct).abs() < 1e-3 * ct, "{ca:?} against -{ct}");
        assert!((cb.z - ct).abs() < 1e-3 * ct, "{cb:?} against {ct}");
    }
}

/// Case 5: an isolated cluster of colliding spheres (gravity off) keeps its
/// total momentum to round-off (1e-5 of the sum of |m v|) and never gains
/// kinetic energy.
#[test]
fn momentum_is_conserved_and_energy_never_grows() {
    let ctx = context();
    let mut rng = Lcg(7);
    let mut particles = lattice(DVec3::splat(-0.01), [4, 4, 4], 2.3 * R, R, 0.1 * R, 3);
    for p in &mut particles {
        p.velocity = DVec3::new(rng.signed(), rng.signed(), rng.signed()) * 0.5;
        p.angular_velocity = DVec3::new(rng.signed(), rng.signed(), rng.signed()) * 50.0;
    }
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-5;
    bed.ore_ore = interaction(0.5, 0.5, 0.1);
    let mut world = bed.world(&ctx);
    let s0 = world.read_particles().unwrap();
    let (p0, e0) = momentum_energy(&s0);
    let scale: f64 = s0.iter().map(|s| s.mass * s.velocity.length()).sum();
    let mut e_prev = e0;
    for _ in 0..10 {
        world.advance(100).unwrap();
        let (_, e) = momentum_energy(&world.read_particles().unwrap());
        assert!(
            e <= e_prev * (1.0 + 1e-6),
            "kinetic energy grew from {e_prev} to {e}"
        );
        e_prev = e;
    }
    let (p1, e1) = momentum_energy(&world.read_particles().unwrap());
    eprintln!(
        "momentum drift {:.3e} of scale {scale:.3e}; energy {e0:.4e} -> {e1:.4e}",
        (p1 - p0).length()
    );
    assert!(
        (p1 - p0).length() < 1e-5 * scale,
        "momentum drift {:?} (scale {scale})",
        p1 - p0
    );
    assert!(
        e1 < 0.9 * e0,
        "the cluster should have lost energy in collisions: {e0} -> {e1}"
    );
}

/// Two materials in one contact (the multi-material pipeline, which looks
/// the pair up by the partner's material from both sides): an ore sphere
/// and a steel sphere rebound with the ore-steel restitution, not the
/// ore-ore one, and their momentum is conserved although their masses differ.
#[test]
fn an_ore_and_a_steel_sphere_rebound_with_their_pairs_restitution() {
    let ctx = context();
    let v = 0.5;
    let m_ore = sphere_mass(R, ORE.density);
    let m_steel = sphere_mass(R, STEEL.density);
    let m_eff = m_ore * m_steel / (m_ore + m_steel);
    let h = hertz_impact(m_eff, R / 2.0, effective_youngs(&ORE, &STEEL), v);
    let gap = 0.05 * v * h.duration;
    for steel_first in [false, true] {
        let ore = sphere(
            DVec3::new(-R - gap, 0.0, 0.0),
            DVec3::new(v / 2.0, 0.0, 0.0),
            R,
        );
        let mut steel = sphere(
            DVec3::new(R + gap, 0.0, 0.0),
            DVec3::new(-v / 2.0, 0.0, 0.0),
            R,
        );
        steel.material = 1;
        let (a, b) = if steel_first { (1, 0) } else { (0, 1) };
        let mut particles = vec![ore, steel];
        if steel_first {
            particles.swap(0, 1);
        }
        let mut bed = Bed::new(particles);
        bed.gravity = DVec3::ZERO;
        bed.dt = h.duration / 200.0;
        bed.ore_ore = interaction(0.8, 0.5, 0.0);
        bed.ore_steel = interaction(0.3, 0.5, 0.0);
        let mut world = bed.world(&ctx);
        world.advance(400).unwrap();
        let s = world.read_particles().unwrap();
        let (u_ore, u_steel) = (s[a].velocity.x, s[b].velocity.x);
        let ratio = (u_steel - u_ore) / v;
        eprintln!("ore on steel (steel listed first: {steel_first}): rebound ratio {ratio:.5}");
        assert!(
            (ratio - 0.3).abs() < 0.005,
            "rebound ratio {ratio}, expected the ore-steel 0.3"
        );
        let p_before = (m_ore - m_steel) * v / 2.0;
        let p_after = m_ore * u_ore + m_steel * u_steel;
        assert!(
            (p_after - p_before).abs() < 1e-6 * m_steel * v,
            "momentum {p_before} -> {p_after}"
        );
    }
}
