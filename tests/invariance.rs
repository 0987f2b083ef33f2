//! Repeatability and invariance: the same run twice is bit-identical on one
//! adapter; permuting the initial particle order changes nothing but
//! round-off; a diverging run stops with a diagnosis.

mod common;
use common::*;
use glam::DVec3;
use scoop::engine::{ParticleState, RollingModel};

const R: f64 = 0.003;

/// A small collision cluster falling onto a floor plate and a plane.
fn cluster() -> Vec<scoop::engine::Particle> {
    let mut rng = Lcg(21);
    let mut p = lattice(
        DVec3::new(-0.008, -0.008, 0.004),
        [4, 4, 4],
        2.25 * R,
        R,
        0.1 * R,
        4,
    );
    for s in &mut p {
        s.velocity = DVec3::new(rng.signed(), rng.signed(), rng.signed()) * 0.3;
        s.radius *= 1.0 + 0.05 * rng.signed();
    }
    p
}

fn run(
    particles: Vec<scoop::engine::Particle>,
    steps: u64,
) -> (Vec<ParticleState>, Vec<scoop::engine::Wrench>) {
    let ctx = context();
    let mut bed = Bed::new(particles);
    bed.meshes.push(floor_plate(0.05, 0.0));
    bed.planes
        .push(plane(DVec3::new(-0.02, 0.0, 0.0), DVec3::X, 1));
    bed.ore_ore = interaction(0.5, 0.9, 0.15);
    bed.ore_steel = interaction(0.5, 0.4, 0.05);
    let mut world = bed.world(&ctx);
    let a = world.advance(steps).unwrap();
    (world.read_particles().unwrap(), a.wrenches[0].clone())
}

#[test]
fn the_same_run_twice_is_bit_identical() {
    let (a, wa) = run(cluster(), 600);
    let (b, wb) = run(cluster(), 600);
    assert_eq!(a, b, "particle states differ between two identical runs");
    assert_eq!(
        wa, wb,
        "mesh wrench series differ between two identical runs"
    );
}

/// Tolerance: 1e-6 m in position and 1e-4 m/s in velocity after 300 steps
/// (summation order changes with the ids; the cluster's chaos amplifies
/// round-off only slowly over so few steps).
#[test]
fn permuting_the_initial_order_changes_only_round_off() {
    let base = cluster();
    let n = base.len();
    let perm: Vec<usize> = (0..n).map(|i| (i * 37 + 11) % n).collect(); // 37 is coprime with 64
    let permuted: Vec<_> = perm.iter().map(|&i| base[i]).collect();
    let (a, _) = run(base, 300);
    let (b, _) = run(permuted, 300);
    let mut max_dx = 0.0f64;
    let mut max_dv = 0.0f64;
    for (k, &i) in perm.iter().enumerate() {
        max_dx = max_dx.max(a[i].position.distance(b[k].position));
        max_dv = max_dv.max(a[i].velocity.distance(b[k].velocity));
    }
    eprintln!("permutation: max position difference {max_dx:.3e} m, velocity {max_dv:.3e} m/s");
    assert!(max_dx < 1e-6, "positions differ by {max_dx} m");
    assert!(max_dv < 1e-4, "velocities differ by {max_dv} m/s");
    // and the run did something: particles collided and moved
    let moved = a.iter().map(|s| s.velocity.length()).fold(0.0, f64::max);
    assert!(moved > 0.05);
}

#[test]
fn a_particle_leaving_the_domain_stops_the_run_with_a_diagnosis() {
    let ctx = context();
    let mut bed = Bed::new(vec![sphere(
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        R,
    )]);
    bed.gravity = DVec3::ZERO;
    bed.domain = (DVec3::splat(-0.01), DVec3::splat(0.01));
    let mut world = bed.world(&ctx);
    let err = world.advance(1_000).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("particle 0") && text.contains("left the domain"),
        "{text}"
    );
    let scoop::dem::EngineError::Diverged(d) = err else {
        panic!("expected a divergence, got {text}")
    };
    // 0.01 m at 2 m/s with dt 2e-5: step 250
    assert!((249..=251).contains(&d.step), "step {}", d.step);
    // the world's clock stops at the failure, not at the end of the batch
    assert_eq!(world.steps_done(), d.step + 1);
}

#[test]
fn deeply_overlapping_particles_are_diagnosed_as_runaways() {
    let ctx = context();
    let mut bed = Bed::new(vec![
        sphere(DVec3::new(-0.0005, 0.0, 0.0), DVec3::ZERO, R),
        sphere(DVec3::new(0.0005, 0.0, 0.0), DVec3::ZERO, R),
    ]);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-4;
    let mut world = bed.world(&ctx);
    let err = world.advance(100).unwrap_err().to_string();
    assert!(err.contains("runaway") || err.contains("NaN"), "{err}");
    assert!(
        err.contains("time step") || err.contains("overlap"),
        "the diagnosis names a likely cause: {err}"
    );
}

/// A run saved mid-way and restored into a fresh world continues bit for bit
/// like the uninterrupted run; a state from another set-up is refused.
#[test]
fn a_restored_state_continues_bit_identically() {
    let ctx = context();
    let make = || {
        let mut bed = Bed::new(cluster());
        bed.meshes.push(floor_plate(0.05, 0.0));
        bed.planes
            .push(plane(DVec3::new(-0.02, 0.0, 0.0), DVec3::X, 1));
        bed.ore_ore = interaction(0.5, 0.9, 0.15);
        bed.ore_steel = interaction(0.5, 0.4, 0.05);
        bed.world(&ctx)
    };
    let mut straight = make();
    // long enough for the cluster to be resting on the floor mesh and plane
    straight.advance(1500).unwrap();
    let (_, walls) = straight.contact_counts().unwrap();
    assert!(walls > 0, "the saved state should hold wall contacts");
    let bytes = straight
        .save_state()
        .unwrap()
        .to_bytes(&serde_json::json!({"note": "test"}));
    let tail_a = straight.advance(300).unwrap();

    let (state, extra) = scoop::engine::EngineState::from_bytes(&bytes, "memory").unwrap();
    assert_eq!(extra["note"], "test");
    let mut resumed = make();
    resumed.restore_state(&state).unwrap();
    assert_eq!(resumed.steps_done(), 1500);
    let tail_b = resumed.advance(300).unwrap();
    assert_eq!(
        straight.read_particles().unwrap(),
        resumed.read_particles().unwrap()
    );
    assert_eq!(tail_a.wrenches, tail_b.wrenches);

    let mut other = Bed::new(cluster()[..10].to_vec()).world(&ctx);
    let err = other.restore_state(&state).unwrap_err().to_string();
    assert!(err.contains("does not fit"), "{err}");
    // one byte of a buffer changed (a NaN written into a position, say):
    // refused as damaged rather than simulated
    let mut damaged = bytes.clone();
    let last = damaged.len() - 1;
    damaged[last] ^= 0x40;
    let err = scoop::engine::EngineState::from_bytes(&damaged, "pile.ckpt")
        .expect_err("a damaged state is refused")
        .to_string();
    assert!(
        err.contains("pile.ckpt") && err.contains("damaged"),
        "{err}"
    );
    let mut newer = bytes.clone();
    newer[8] = 99;
    let err = scoop::engine::EngineState::from_bytes(&newer, "pile.ckpt")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("format 99") && err.contains("newer Scoop"),
        "{err}"
    );
}

/// A sphere of radius 0.01 m at the origin (first) and `n` spheres of radius
/// R spread over it on a golden spiral, each pressed 20 um into it.
fn pressed_onto_a_large_sphere(n: usize) -> Vec<scoop::engine::Particle> {
    let big = 0.01;
    let mut particles = vec![sphere(DVec3::ZERO, DVec3::ZERO, big)];
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for k in 0..n {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
        let ring = (1.0 - z * z).sqrt();
        let dir = DVec3::new(
            ring * (golden * k as f64).cos(),
            ring * (golden * k as f64).sin(),
            z,
        );
        particles.push(sphere(dir * (big + R - 2e-5), DVec3::ZERO, R));
    }
    particles
}

#[test]
fn a_sphere_with_more_contacts_than_slots_keeps_every_normal_force() {
    let ore_ore = interaction(0.5, 0.5, 0.0);
    let ctx = context();
    // 24 small spheres pressed onto a large one (3.3 times their radius): more
    // contacts at once than the 16 history slots a particle keeps
    let n = 24;
    let mut bed = Bed::new(pressed_onto_a_large_sphere(n));
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-6;
    bed.ore_ore = ore_ore;
    let mut world = bed.world(&ctx);
    world.advance(20).unwrap();
    assert_eq!(
        world.stats().contact_slot_overflow,
        n as u32,
        "{:?}",
        world.stats()
    );
    let s = world.read_particles().unwrap();
    // each small sphere's speed is that of one Hertz contact with the large
    // one (which the others' symmetric pushes keep at rest), integrated by the
    // f64 twin of the contact law with the engine's step (v then x), within
    // 1%; and the 24 agree within 1e-3 of each other
    let expected = {
        let pp = materials(ore_ore, ore_ore, ore_ore).1[0];
        let (big, m_s) = (0.01, s[1].mass);
        let m_eff = m_s * s[0].mass / (m_s + s[0].mass);
        let r_eff = big * R / (big + R);
        let (mut overlap, mut v) = (2e-5, 0.0);
        for _ in 0..20 {
            // v_rel of the small sphere's contact point toward the large one
            let c = scoop::physics::contact::hertz_mindlin(
                &pp,
                DVec3::X,
                overlap,
                r_eff,
                m_eff,
                DVec3::new(v, 0.0, 0.0),
                DVec3::ZERO,
                1e-6,
            );
            v += c.normal_force / m_s * 1e-6;
            overlap -= v * 1e-6;
        }
        v
    };
    let speeds: Vec<f64> = s[1..].iter().map(|p| p.velocity.length()).collect();
    let mean = speeds.iter().sum::<f64>() / n as f64;
    let spread = speeds.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
    eprintln!(
        "pressed spheres: mean speed {mean:.5} m/s (twin {expected:.5}), spread {spread:.2e}"
    );
    assert!(
        (mean - expected).abs() < 0.01 * expected,
        "mean speed {mean} against {expected}"
    );
    assert!(
        spread < 1e-3 * mean,
        "speeds differ by {spread}: {speeds:?}"
    );
    // every small sphere is pushed straight out, the large one stays put
    for p in &s[1..] {
        let out = p.position.normalize();
        let v = p.velocity;
        assert!(v.dot(out) > 0.0, "sphere at {:?} moves {:?}", p.position, v);
        assert!(
            v.reject_from(out).length() < 1e-3 * v.length(),
            "{v:?} not along {out:?}"
        );
    }
    assert!(
        s[0].velocity.length() < 1e-2 * s[1].velocity.length(),
        "{:?}",
        s[0].velocity
    );
    let (momentum, _) = momentum_energy(&s);
    assert!(
        momentum.length() < 1e-6 * s[1].mass * s[1].velocity.length() * n as f64,
        "{momentum:?}"
    );
}

/// 100 spheres: a large one spinning with 24 small ones pressed onto it (more
/// contacts at once than its 16 history slots, so its upper slots are in
/// use) and 75 loose ones, no gravity.
fn crowded_sphere(rolling: RollingModel) -> Bed {
    let mut particles = pressed_onto_a_large_sphere(24);
    particles[0].angular_velocity = DVec3::new(0.0, 0.0, 20.0);
    for k in 0..75 {
        let (a, b) = ((k % 9) as f64, (k / 9) as f64);
        let at = DVec3::new(-0.036 + 3.0 * R * a, -0.036 + 3.0 * R * b, 0.04);
        particles.push(sphere(at, DVec3::ZERO, R));
    }
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-6;
    bed.domain = (DVec3::splat(-0.05), DVec3::splat(0.05));
    bed.ore_ore = interaction(0.5, 0.9, 0.15);
    bed.rolling = rolling;
    bed
}

/// Where one pair-history table would outgrow a storage binding (lavapipe's
/// 128 MiB past 524,288 spheres; here a binding limit lowered to just below
/// the table of 100 spheres), the slots are kept in two halves: the run is
/// bit-identical to the one with one table, under either rolling model,
/// and a state saved from either layout continues bit for bit in the other,
/// as does one saved before the halves existed (no `contact_hist_hi`).
#[test]
fn pair_histories_in_two_halves_change_nothing() {
    let ctx = context();
    let mut small = context();
    let table = 16 * 100 * 16; // bytes: 100 spheres, 16 slots of one vec4
    for rolling in [RollingModel::ConstantTorque, RollingModel::Epsd] {
        let hw = if rolling == RollingModel::Epsd { 2 } else { 1 };
        small.limits.max_storage_buffer_binding_size = table * hw - 16;
        let mut one = crowded_sphere(rolling).world(&ctx);
        let mut halves = crowded_sphere(rolling).world(&small);
        assert!(!one.pair_history_split() && halves.pair_history_split());
        let tail_one = one.advance(12).unwrap();
        let tail_halves = halves.advance(12).unwrap();
        assert_eq!(
            one.read_particles().unwrap(),
            halves.read_particles().unwrap(),
            "{rolling:?}"
        );
        assert_eq!(tail_one.wrenches, tail_halves.wrenches);
        let (held, entries) = one.pair_histories().unwrap();
        assert_eq!(
            (held.clone(), entries),
            halves.pair_histories().unwrap(),
            "{rolling:?}"
        );
        // the upper half is in use, with loaded springs
        assert!(
            held.iter().any(|h| h.2 >= 8 && h.3 != [0.0; 3]),
            "{rolling:?}: no loaded spring in slots 8-15: {held:?}"
        );

        // saved in halves, continued in one table; and the other way round
        let from_halves = halves.save_state().unwrap();
        let from_one = one.save_state().unwrap();
        let mut older = from_one.clone();
        older.buffers.retain(|(n, _)| n != "contact_hist_hi");
        let straight = one.advance(12).unwrap();
        let end = one.read_particles().unwrap();
        for (state, target, what) in [
            (&from_halves, &ctx, "halves into one"),
            (&from_one, &small, "one into halves"),
            (&older, &ctx, "older into one"),
            (&older, &small, "older into halves"),
        ] {
            let mut resumed = crowded_sphere(rolling).world(target);
            resumed.restore_state(state).unwrap();
            assert_eq!(
                resumed.pair_histories().unwrap().0,
                held,
                "{rolling:?}, {what}"
            );
            let tail = resumed.advance(12).unwrap();
            assert_eq!(
                resumed.read_particles().unwrap(),
                end,
                "{rolling:?}, {what}"
            );
            assert_eq!(tail.wrenches, straight.wrenches, "{rolling:?}, {what}");
        }
    }
}
