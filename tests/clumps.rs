//! Clumps on the GPU (`shaders/clump_step.wgsl`): rigid-body dynamics
//! against closed forms and against the CPU twin (`scoop::clump::RigidBody`),
//! contacts between components, and a pile of clumps.

mod common;
use common::*;
use glam::{DQuat, DVec3};
use scoop::clump::{ClumpBody, ClumpTemplate, ComponentSphere, RigidBody, RigidState};
use scoop::engine::{ClumpSetup, Particle, World};
use std::path::Path;

const DENSITY: f64 = 3940.0;

/// An asymmetric three-sphere clump (distinct principal moments), about 12 mm across.
fn asymmetric() -> ClumpBody {
    let t = ClumpTemplate {
        name: "asym".into(),
        spheres: vec![
            ComponentSphere {
                offset_m: [0.0, 0.0, 0.0],
                radius_m: 0.004,
            },
            ComponentSphere {
                offset_m: [0.005, 0.0, 0.0],
                radius_m: 0.003,
            },
            ComponentSphere {
                offset_m: [0.001, 0.0035, 0.0],
                radius_m: 0.0025,
            },
        ],
    };
    ClumpBody::from_template(&t, 256).unwrap()
}

/// One clump of `body` at `state` as particles and a clump setup (ore).
fn one_clump(body: &ClumpBody, moments: DVec3, state: RigidState) -> (Vec<Particle>, ClumpSetup) {
    let mass = body.mass_properties.mass_kg(DENSITY).unwrap();
    let particles = body
        .component_offsets_body_m
        .iter()
        .zip(&body.component_radii_m)
        .map(|(o, r)| sphere(state.body_to_world(*o), state.velocity, *r))
        .collect();
    let clump = ClumpSetup {
        first: 0,
        offsets_body: body.component_offsets_body_m.clone(),
        mass,
        principal_moments: moments,
        state,
    };
    (particles, clump)
}

fn free_world(
    ctx: &scoop::gpu::GpuContext,
    body: &ClumpBody,
    moments: DVec3,
    w_body: DVec3,
    dt: f64,
) -> World {
    let state = RigidState {
        angular_velocity_body: w_body,
        ..RigidState::at_rest(DVec3::ZERO)
    };
    let (particles, clump) = one_clump(body, moments, state);
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    bed.dt = dt;
    bed.clumps = vec![clump];
    bed.world(ctx)
}

fn moments(body: &ClumpBody) -> DVec3 {
    body.mass_properties
        .principal_moments_kg_m2(DENSITY)
        .unwrap()
}

/// A free asymmetric clump spinning near its major axis, gravity off, for
/// 20 rotations: kinetic energy and world angular momentum stay put, and the
/// pose follows the f64 CPU twin.
#[test]
fn a_free_clump_conserves_energy_and_angular_momentum_and_follows_the_cpu_twin() {
    let ctx = context();
    let body = asymmetric();
    let i = moments(&body);
    assert!(i.x < i.y && i.y < i.z, "distinct moments {i}");
    let w0 = DVec3::new(1.0, 0.7, 30.0);
    let dt = 1e-4;
    let mut world = free_world(&ctx, &body, i, w0, dt);
    let rigid = RigidBody::new(body.mass_properties.mass_kg(DENSITY).unwrap(), i).unwrap();
    let mut cpu = RigidState {
        angular_velocity_body: w0,
        ..RigidState::at_rest(DVec3::ZERO)
    };
    let e0 = rigid.kinetic_energy(&cpu);
    let l0 = rigid.angular_momentum_world(&cpu);
    // 20 rotations at 30 rad/s: 4.19 s
    let steps = (20.0 * std::f64::consts::TAU / 30.0 / dt).round() as u64;
    let (mut de, mut dl) = (0.0f64, 0.0f64);
    for _ in 0..10 {
        world.advance(steps / 10).unwrap();
        for _ in 0..steps / 10 {
            rigid.step(&mut cpu, DVec3::ZERO, DVec3::ZERO, dt).unwrap();
        }
        let gpu = world.read_clumps().unwrap()[0];
        de = de.max((rigid.kinetic_energy(&gpu) - e0).abs() / e0);
        dl = dl.max((rigid.angular_momentum_world(&gpu) - l0).length() / l0.length());
    }
    let gpu = world.read_clumps().unwrap()[0];
    let angle = (gpu.orientation.inverse() * cpu.orientation).normalize();
    let turn = 2.0 * angle.w.abs().min(1.0).acos();
    eprintln!(
        "free clump, {steps} steps (f32): energy within {de:.2e}, angular momentum within {dl:.2e}, \
         pose {turn:.2e} rad from the f64 twin, |q| - 1 = {:.1e}",
        gpu.orientation.length() - 1.0
    );
    // measured on lavapipe: 3.0e-6, 7.5e-6 and 6.2e-5 rad
    assert!(de < 3e-5, "energy drift {de}");
    assert!(dl < 5e-5, "angular momentum drift {dl}");
    assert!(turn < 1e-3, "pose differs from the CPU twin by {turn} rad");
    assert!((gpu.orientation.length() - 1.0).abs() < 1e-6);
    assert!(gpu.position.length() < 1e-9, "it does not drift off");
    // the components ride on the clump: their spin is the clump's, and
    // they stay at their body offsets
    let particles = world.read_particles().unwrap();
    for (p, o) in particles.iter().zip(&body.component_offsets_body_m) {
        let expected = gpu.body_to_world(*o);
        assert!(
            (p.position - expected).length() < 1e-6,
            "{:?} vs {expected}",
            p.position
        );
        assert!((p.angular_velocity - gpu.angular_velocity_world()).length() < 1e-3);
    }
    // the components' mass shares add up to the clump's mass
    let total: f64 = particles.iter().map(|p| p.mass).sum();
    assert!((total - rigid.mass_kg()).abs() < 1e-6 * rigid.mass_kg());
}

/// Spun about its intermediate axis with a small perturbation, the clump
/// flips (the tennis-racket instability) after about the time the linear
/// growth rate predicts; the CPU twin flips at the same time.
#[test]
fn spin_about_the_intermediate_axis_is_unstable() {
    let ctx = context();
    let body = asymmetric();
    let i = moments(&body);
    let w = 20.0;
    let w0 = DVec3::new(0.01, w, 0.01);
    let dt = 1e-4;
    let mut world = free_world(&ctx, &body, i, w0, dt);
    // growth rate of a perturbation: w sqrt((I2 - I1)(I3 - I2) / (I1 I3))
    let rate = w * ((i.y - i.x) * (i.z - i.y) / (i.x * i.z)).sqrt();
    let t_flip = (w / 0.01).ln() / rate;
    let rigid = RigidBody::new(1.0, i).unwrap();
    let mut cpu = RigidState {
        angular_velocity_body: w0,
        ..RigidState::at_rest(DVec3::ZERO)
    };
    let chunk = 100u64;
    let (mut gpu_flip, mut cpu_flip) = (None, None);
    let mut t = 0.0;
    while t < 4.0 * t_flip && (gpu_flip.is_none() || cpu_flip.is_none()) {
        world.advance(chunk).unwrap();
        for _ in 0..chunk {
            rigid.step(&mut cpu, DVec3::ZERO, DVec3::ZERO, dt).unwrap();
        }
        t += chunk as f64 * dt;
        if gpu_flip.is_none() && world.read_clumps().unwrap()[0].angular_velocity_body.y < 0.0 {
            gpu_flip = Some(t);
        }
        if cpu_flip.is_none() && cpu.angular_velocity_body.y < 0.0 {
            cpu_flip = Some(t);
        }
    }
    eprintln!(
        "intermediate axis: flips at {gpu_flip:?} s (GPU), {cpu_flip:?} s (CPU twin); linear estimate {t_flip:.3} s"
    );
    let (g, c) = (
        gpu_flip.expect("the GPU clump flips"),
        cpu_flip.expect("the CPU clump flips"),
    );
    assert!((0.5 * t_flip..3.0 * t_flip).contains(&g));
    assert!(
        (g - c).abs() < 0.05 * c + 2.0 * chunk as f64 * dt,
        "GPU {g} vs CPU {c}"
    );
}

/// A symmetric top (moments I0 < I1 = I2) spinning about its axis with a
/// small transverse spin: in the body frame the transverse spin turns at
/// the analytic rate (I1 - I0) w0 / I1, backwards.
#[test]
fn a_symmetric_clump_precesses_at_the_analytic_rate() {
    let ctx = context();
    let pair = ClumpBody::from_template(
        &scoop::clump::library("pair")
            .unwrap()
            .scaled(0.005)
            .unwrap(),
        256,
    )
    .unwrap();
    let i = moments(&pair);
    let i_t = 0.5 * (i.y + i.z);
    let sym = DVec3::new(i.x, i_t, i_t);
    let w0 = 25.0;
    let dt = 1e-4;
    let mut world = free_world(&ctx, &pair, sym, DVec3::new(w0, 1.0, 0.0), dt);
    let omega = (i_t - i.x) * w0 / i_t;
    // four precession periods, read every 1/40 of one
    let period = std::f64::consts::TAU / omega;
    let chunk = ((period / 40.0) / dt).round() as u64;
    let mut angle = 0.0f64;
    let mut last = 0.0f64;
    let mut t = 0.0;
    for _ in 0..160 {
        world.advance(chunk).unwrap();
        t += chunk as f64 * dt;
        let w = world.read_clumps().unwrap()[0].angular_velocity_body;
        let a = w.z.atan2(w.y);
        let mut d = a - last;
        while d > std::f64::consts::PI {
            d -= std::f64::consts::TAU;
        }
        while d < -std::f64::consts::PI {
            d += std::f64::consts::TAU;
        }
        angle += d;
        last = a;
    }
    let measured = -angle / t;
    eprintln!(
        "symmetric top: precession {measured:.5} rad/s, analytic {omega:.5} rad/s over {t:.3} s"
    );
    // measured on lavapipe: within 7.5e-6
    assert!(
        (measured - omega).abs() < 2e-4 * omega,
        "{measured} vs {omega}"
    );
}

/// A two-sphere clump dropped flat onto the floor: both spheres land at once,
/// it rebounds straight up and does not start to spin.
#[test]
fn a_pair_dropped_flat_rebounds_without_spin() {
    let ctx = context();
    let pair = ClumpBody::from_template(
        &scoop::clump::library("pair")
            .unwrap()
            .scaled(0.005)
            .unwrap(),
        256,
    )
    .unwrap();
    let i = moments(&pair);
    // the pair's axis (body x) horizontal along world x; lowest point 5 mm up
    let r = pair.component_radii_m[0];
    let state = RigidState {
        orientation: DQuat::IDENTITY,
        ..RigidState::at_rest(DVec3::new(0.0, 0.0, r + 0.005))
    };
    let (particles, clump) = one_clump(&pair, i, state);
    let mut bed = Bed::new(particles);
    bed.clumps = vec![clump];
    bed.dt = 1e-5;
    bed.planes.push(scoop::engine::PlaneWall {
        point: DVec3::ZERO,
        normal: DVec3::Z,
        material: 1,
    });
    let mut world = bed.world(&ctx);
    let (mut v_up, mut spin, mut v_down) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..60 {
        world.advance(100).unwrap();
        let c = world.read_clumps().unwrap()[0];
        v_down = v_down.min(c.velocity.z);
        if v_down < 0.0 {
            v_up = v_up.max(c.velocity.z);
        }
        spin = spin.max(c.angular_velocity_body.length());
        assert!(
            c.velocity.x.abs() < 1e-4 && c.velocity.y.abs() < 1e-4,
            "{:?}",
            c.velocity
        );
    }
    eprintln!(
        "pair dropped flat: impact {v_down:.4} m/s, rebound {v_up:.4} m/s, largest spin {spin:.2e} rad/s"
    );
    assert!(v_down < -0.25, "it fell");
    assert!(v_up > 0.2 * -v_down, "it rebounds");
    // a spin of 0.05 rad/s would tilt it by less than 0.01 deg over the test
    assert!(spin < 0.05, "it spins at {spin} rad/s");
}

/// Components of one clump never touch each other (they overlap by design);
/// components of two clumps do: two pairs meeting end on rebound from each
/// other with the pair's restitution, conserving momentum.
#[test]
fn two_clumps_collide_and_their_own_components_do_not() {
    let ctx = context();
    let pair = ClumpBody::from_template(
        &scoop::clump::library("pair")
            .unwrap()
            .scaled(0.005)
            .unwrap(),
        256,
    )
    .unwrap();
    let i = moments(&pair);
    // two pairs along x, approaching head on at 0.2 m/s each
    let gap = 0.004;
    let half = pair
        .component_offsets_body_m
        .iter()
        .zip(&pair.component_radii_m)
        .map(|(o, r)| o.x.abs() + r)
        .fold(0.0, f64::max);
    let a = RigidState {
        velocity: DVec3::new(0.2, 0.0, 0.0),
        ..RigidState::at_rest(DVec3::new(-half - 0.5 * gap, 0.0, 0.0))
    };
    let b = RigidState {
        velocity: DVec3::new(-0.2, 0.0, 0.0),
        ..RigidState::at_rest(DVec3::new(half + 0.5 * gap, 0.0, 0.0))
    };
    let (mut particles, ca) = one_clump(&pair, i, a);
    let (pb, mut cb) = one_clump(&pair, i, b);
    cb.first = particles.len() as u32;
    particles.extend(pb);
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-5;
    bed.clumps = vec![ca, cb];
    let mut world = bed.world(&ctx);
    world.advance(4000).unwrap();
    let c = world.read_clumps().unwrap();
    eprintln!(
        "two pairs after the collision: {:?} / {:?} m/s",
        c[0].velocity, c[1].velocity
    );
    // they bounced end on, one component contact with the clumps' masses:
    // each moves away at e times its approach speed, 0.5 x 0.2 m/s (1%)
    for (k, sign) in [(0, -1.0), (1, 1.0)] {
        assert!(
            (c[k].velocity.x - sign * 0.1).abs() < 1e-3,
            "clump {k} leaves at {:?}, expected {} m/s along x",
            c[k].velocity,
            sign * 0.1
        );
    }
    // momentum (equal masses) is conserved
    assert!((c[0].velocity + c[1].velocity).length() < 1e-4);
    // head on and symmetric: no spin
    assert!(c[0].angular_velocity_body.length() < 1e-2);
}

/// Clumps poured into the small channel of tests/pour.rs form a heap that
/// settles and is measured, through the same factory and pile paths as
/// spheres; its checkpoint restarts bit-identically.
#[test]
fn a_pile_of_clumps_settles_and_reports_its_angle_of_repose() {
    let ctx = context();
    let mut json: serde_json::Value = serde_json::from_str(SMALL_POUR).unwrap();
    let pour = &mut json["particles"][0]["pour"];
    pour["clump"] = serde_json::json!({"library": "pair"});
    pour["count"] = serde_json::json!(200);
    // six pairs a wave (against nine spheres): a lower rate lets each clear the inlet
    pour["mass_rate_kg_s"] = serde_json::json!(0.06);
    // a pair's bounding sphere is larger than its equivalent sphere: a
    // taller inlet; its components are smaller: a shorter step
    pour["inlet"]["max_m"][2] = serde_json::json!(0.112);
    json["time"]["dt_s"] = serde_json::json!(1.5e-5);
    json["name"] = serde_json::json!("small_clump_pour");
    let loaded =
        scoop::scene::parse_scene(&json.to_string(), "small_clump_pour.json", Path::new("."))
            .unwrap();
    let dir = std::env::temp_dir().join(format!("scoop_clump_pile_{}", std::process::id()));
    let started = std::time::Instant::now();
    let mut report = scoop::pile::build::form_pile(&ctx, &loaded, &dir, |_, _| {}).unwrap();
    let f = &report.formation;
    eprintln!(
        "clump heap: {} clumps ({} spheres), settled {} at {:.3} s, angle (profile) {:?}, (image) {:?}, {:.1} s wall",
        report.world.n_clumps(),
        f.particles.len(),
        f.settled,
        f.time_s,
        report.angle_profile_deg,
        report.angle_image_deg,
        started.elapsed().as_secs_f64()
    );
    assert_eq!(report.world.n_clumps(), 200);
    assert_eq!(f.particles.len(), 400);
    assert!(f.settled);
    let angle = report.angle_profile_deg.expect("a profile angle");
    assert!((10.0..60.0).contains(&angle), "angle of repose {angle}");
    // restart from the checkpoint: bit-identical, clumps included
    let ckpt =
        scoop::pile::checkpoint::load(&dir.join("pile.ckpt"), Some(&loaded.source_hash)).unwrap();
    let mut restarted = World::new(&ctx, scoop::setup::prepare(&loaded).unwrap().setup).unwrap();
    restarted.restore_state(&ckpt.state).unwrap();
    let at_rest = restarted.read_clumps().unwrap();
    report.world.advance(1000).unwrap();
    restarted.advance(1000).unwrap();
    let creep = at_rest
        .iter()
        .zip(&restarted.read_clumps().unwrap())
        .map(|(a, b)| (a.position - b.position).length())
        .fold(0.0, f64::max);
    assert_eq!(
        report.world.read_clumps().unwrap(),
        restarted.read_clumps().unwrap()
    );
    assert_eq!(
        report.world.read_particles().unwrap(),
        restarted.read_particles().unwrap()
    );

    // carried into a world with a bucket (a plate far from the heap), as a
    // scoop does: the clumps come from the checkpoint and stay at rest
    let mut setup = scoop::setup::prepare(&loaded).unwrap().setup;
    setup.clumps = ckpt.state.clumps().unwrap();
    setup.release_s = Vec::new();
    let mut plate = floor_plate(0.005, 0.11);
    plate.name = "bucket".into();
    setup.meshes.push(plate);
    let mut with_bucket = World::new(&ctx, setup).unwrap();
    with_bucket.restore_particles(&ckpt.state).unwrap();
    let before = with_bucket.read_clumps().unwrap();
    assert_eq!(before.len(), 200);
    for (a, b) in before.iter().zip(&ckpt.state.clumps().unwrap()) {
        assert_eq!(a.position, b.state.position);
    }
    with_bucket.advance(1000).unwrap();
    let after = with_bucket.read_clumps().unwrap();
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a.position - b.position).length())
        .fold(0.0, f64::max);
    eprintln!(
        "clump heap: largest clump displacement in 1000 steps {creep:.3e} m restarted, {moved:.3e} m with a bucket added"
    );
    // the same motion (the last creep of the settled heap) with the bucket far away
    assert!((moved - creep).abs() < 1e-6, "{moved} vs {creep}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-sphere clump at rest on a turntable's axis (turning about z at 5
/// rad/s), spinning with it: the contact point is on the axis, so nothing
/// slips. `clump_step` brakes the spin relative to the partners' (here the
/// table's) in the body frame, so under `constant_torque` the clump keeps
/// 5 rad/s (1e-4) for 50 ms while its body frame turns with it; under
/// `constant_torque_own_spin` it is braked at mu_r m g R / I (2%).
#[test]
fn a_clump_turning_with_a_turntable_is_not_braked() {
    let ctx = context();
    let (omega, mu_r) = (5.0, 0.05);
    let ball = ClumpBody::from_template(
        &scoop::clump::library("sphere")
            .unwrap()
            .scaled(0.003)
            .unwrap(),
        256,
    )
    .unwrap();
    let r = ball.component_radii_m[0];
    let i = moments(&ball);
    for model in [
        scoop::engine::RollingModel::ConstantTorque,
        scoop::engine::RollingModel::ConstantTorqueOwnSpin,
    ] {
        // tilted body axes, so that the spin about world z has three body
        // components and the braking reference turns in the body frame
        let orientation = DQuat::from_rotation_x(0.7) * DQuat::from_rotation_y(0.4);
        let state = RigidState {
            orientation,
            angular_velocity_body: orientation.inverse() * DVec3::new(0.0, 0.0, omega),
            ..RigidState::at_rest(DVec3::new(0.0, 0.0, r - static_overlap(r, &STEEL, 9.81)))
        };
        let (particles, clump) = one_clump(&ball, i, state);
        let mut bed = turntable_bed(particles, omega, mu_r, model);
        bed.clumps = vec![clump];
        let mut world = bed.world(&ctx);
        let spin_z = |world: &World| {
            let c = world.read_clumps().unwrap()[0];
            (c.orientation * c.angular_velocity_body).z
        };
        world.advance(500).unwrap();
        let w5 = spin_z(&world);
        world.advance(4_500).unwrap();
        let w50 = spin_z(&world);
        eprintln!("{model:?}: clump on a turntable, spin {w5:.4} after 5 ms, {w50:.5} after 50 ms");
        match model {
            scoop::engine::RollingModel::ConstantTorque => {
                for w in [w5, w50] {
                    assert!((w - omega).abs() < 1e-4 * omega, "braked to {w}");
                }
            }
            _ => {
                // a sphere: I = 0.4 m r^2, so the rate is mu_r g / (0.4 r)
                let expected = omega - mu_r * 9.81 / (0.4 * r) * 0.005;
                assert!(
                    (w5 - expected).abs() < 0.02 * expected,
                    "{w5} against {expected}"
                );
            }
        }
    }
}
