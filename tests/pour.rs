//! Pile formation by pouring from an inlet at a set mass rate against a back
//! wall: particles enter in waves on schedule, a run restarted mid-pour
//! continues bit-identically, and the poured heap settles and is measured.

mod common;
use common::*;
use std::path::Path;

use common::SMALL_POUR as POUR;

fn loaded() -> scoop::scene::LoadedScene {
    scoop::scene::parse_scene(POUR, "small_pour.json", Path::new(".")).unwrap()
}

#[test]
fn particles_enter_at_the_mass_rate_and_a_restart_mid_pour_is_bit_identical() {
    let ctx = context();
    let loaded = loaded();
    let setup = scoop::setup::prepare(&loaded).unwrap().setup;
    let release = setup.release_s.clone();
    let masses: Vec<f64> = setup
        .particles
        .iter()
        .map(|p| scoop::physics::material::sphere_mass(p.radius, 3940.0))
        .collect();
    let dt = setup.dt;
    assert_eq!(release.len(), 300);
    let mut world = scoop::engine::World::new(&ctx, setup).unwrap();
    assert_eq!(world.n_particles(), 300);
    assert_eq!(world.n_released(), 9, "the first wave is there at t = 0");
    assert!(!world.all_released());

    // 0.26 s: the waves released by then (one every ~33 ms) are there
    let steps = 13_000u64;
    world.advance(steps).unwrap();
    let t = world.time();
    let expected = release.iter().filter(|&&r| r <= t + 0.5 * dt).count();
    assert_eq!(world.n_released() as usize, expected);
    let mass: f64 = masses[..expected].iter().sum();
    let wave_mass: f64 = masses[..9].iter().sum();
    eprintln!(
        "at {t:.3} s: {expected} particles released, {mass:.5} kg (0.12 kg/s x t = {:.5} kg, one wave {wave_mass:.5} kg)",
        0.12 * t
    );
    assert!(mass >= 0.12 * t && mass <= 0.12 * t + 1.05 * wave_mass);
    let particles = world.read_particles().unwrap();
    assert_eq!(
        particles.len(),
        expected,
        "particles still to come are not read back"
    );
    assert!(particles.iter().all(|p| p.position.z < 0.11));
    // the first wave has long left the inlet; the last one has only just entered
    assert!(particles[..9].iter().all(|p| p.position.z < 0.1 - 0.01));
    assert!(
        particles[expected - 9..]
            .iter()
            .all(|p| p.position.z > 0.08)
    );

    // save mid-pour, restore into a fresh world, continue across more releases
    let state = world.save_state().unwrap();
    let mut restarted =
        scoop::engine::World::new(&ctx, scoop::setup::prepare(&loaded).unwrap().setup).unwrap();
    restarted.restore_state(&state).unwrap();
    assert_eq!(restarted.n_released(), world.n_released());
    let a = world.advance(6_000).unwrap();
    let b = restarted.advance(6_000).unwrap();
    assert_eq!(a.steps, b.steps);
    assert!(world.n_released() as usize > expected + 9);
    assert_eq!(world.n_released(), restarted.n_released());
    assert_eq!(
        world.read_particles().unwrap(),
        restarted.read_particles().unwrap()
    );
}

#[test]
fn a_poured_heap_settles_against_the_back_wall_and_is_measured() {
    let ctx = context();
    let dir = std::env::temp_dir().join(format!("scoop_pour_test_{}", std::process::id()));
    let loaded = loaded();
    let started = std::time::Instant::now();
    let report = scoop::pile::build::form_pile(&ctx, &loaded, &dir, |_, _| {}).unwrap();
    let f = &report.formation;
    eprintln!(
        "poured heap: {} particles, settled {} at {:.3} s, ke {:.3e} J, angle (profile) {:?}, (image) {:?}, {:.1} s wall",
        f.particles.len(),
        f.settled,
        f.time_s,
        f.mean_kinetic_energy_j,
        report.angle_profile_deg,
        report.angle_image_deg,
        started.elapsed().as_secs_f64()
    );
    assert_eq!(f.particles.len(), 300, "all of the pour is in the pile");
    assert!(f.settled);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pile.json")).unwrap()).unwrap();
    let pour = &summary["pour"];
    assert_eq!(pour["all_released"], true, "{pour}");
    assert_eq!(pour["released_particles"], 300);
    let last = pour["last_release_s"].as_f64().unwrap();
    // 300 spheres of about 0.446 g at 0.12 kg/s: the last wave at about 1.08 s
    assert!((1.0..1.15).contains(&last), "last release {last}");
    assert!(f.time_s > last, "settled only after the last wave");
    // the heap leans on the back wall: the ore is deeper there than at the front
    let depth = |x0: f64, x1: f64| {
        f.particles
            .iter()
            .filter(|p| p.position.x >= x0 && p.position.x < x1)
            .map(|p| p.position.z + p.radius)
            .fold(0.0, f64::max)
    };
    let (back, front) = (depth(0.1, 0.12), depth(0.0, 0.02));
    eprintln!("heap top: {back:.4} m at the back wall, {front:.4} m at the front");
    assert!(back > front + 0.02);
    let angle = report.angle_profile_deg.expect("a profile angle");
    assert!((10.0..50.0).contains(&angle), "angle of repose {angle}");
    // the paper's image method agrees with the surface profile on this real
    // settled heap (measured: 25.2 and 26.9 deg; 30.8 and 31.5 with the
    // own-spin rolling brake; before the profile's fit left out the bins
    // under its closing, one bin whose top sphere sat in a hole of the
    // surface pulled it to 10.9 deg)
    let image = report.angle_image_deg.expect("an image angle");
    assert!(
        (image - angle).abs() < 2.0,
        "image {image} vs profile {angle}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
