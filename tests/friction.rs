//! Tangential contact against closed forms: sphere–sphere friction in a
//! glancing impact (the pair kernel), friction on a moving mesh (the mesh's
//! own velocity and spin at the contact point, the torque on the mesh), and
//! the stick and slip regimes on a slope, and constant-torque rolling
//! friction against the partner's spin. Each tolerance is stated; the
//! physics reference's cases 3-4 (sliding to rolling, rolling resistance) are
//! in tests/physics.rs.

mod common;
use common::*;
use glam::{DQuat, DVec3};
use scoop::engine::{Linear, RigidPose, RollingModel};
use scoop::physics::material::sphere_mass;

const R: f64 = 0.003;
const G: f64 = 9.81;

/// Two identical spheres meet head-on along x at a closing speed v_n while
/// sliding past each other along y at v_t, gravity off. With mu = 0.1 the
/// contact slides throughout (stopping the slip would take a change of 7
/// times each sphere's tangential change, 0.33 m/s, against 0.5), so each
/// tangential impulse is mu times the normal impulse: each sphere's change of
/// y-velocity is mu |change of x-velocity| (within 2%: the Coulomb limit
/// follows the total normal force, which is slightly negative, unclamped, at
/// the very end), and its spin about z changes by 2.5 dv_y / R (solid
/// sphere, lever arm R - overlap/2: within 2%). Angular momentum about the
/// origin (orbital + spin) is kept to 1e-4 of its scale.
#[test]
fn a_glancing_impact_slides_at_mu_times_the_normal_impulse() {
    let ctx = context();
    let (v_n, v_t, mu) = (0.5, 0.5, 0.1);
    // Hertz contact of this pair lasts about 3.1e-4 s: start 0.01 R apart and
    // offset in y so that the centres pass each other mid-contact, which keeps
    // the normal within 0.0125 rad of x.
    let gap = 0.01 * R;
    let t_mid = gap / v_n + 1.5e-4;
    let y0 = 0.5 * v_t * t_mid;
    let a = sphere(
        DVec3::new(-R - gap / 2.0, -y0, 0.0),
        DVec3::new(v_n / 2.0, v_t / 2.0, 0.0),
        R,
    );
    let b = sphere(
        DVec3::new(R + gap / 2.0, y0, 0.0),
        DVec3::new(-v_n / 2.0, -v_t / 2.0, 0.0),
        R,
    );
    let mut bed = Bed::new(vec![a, b]);
    bed.gravity = DVec3::ZERO;
    bed.dt = 2e-6;
    bed.ore_ore = interaction(0.9, mu, 0.0);
    bed.domain = (DVec3::splat(-0.05), DVec3::splat(0.05));
    let mut world = bed.world(&ctx);
    let angular = |s: &[scoop::engine::ParticleState]| {
        s.iter()
            .map(|p| {
                p.position.cross(p.mass * p.velocity)
                    + 0.4 * p.mass * p.radius * p.radius * p.angular_velocity
            })
            .sum::<DVec3>()
    };
    let before = world.read_particles().unwrap();
    let l0 = angular(&before);
    world.advance(1_000).unwrap(); // 2 ms: the impact is over
    let after = world.read_particles().unwrap();
    let (pa, pb) = (after[0], after[1]);
    assert!(
        pa.position.x + R < pb.position.x - R,
        "the spheres must have separated"
    );
    for (p, q) in [(before[0], pa), (before[1], pb)] {
        let dvx = (q.velocity.x - p.velocity.x).abs();
        let dvy = (q.velocity.y - p.velocity.y).abs();
        let spin = q.angular_velocity.z.abs();
        eprintln!(
            "glancing: |dv_x| {dvx:.5}, |dv_y| {dvy:.5} (mu |dv_x| {:.5}), spin {spin:.3} (2.5 dv_y / R {:.3}) rad/s",
            mu * dvx,
            2.5 * dvy / R
        );
        assert!(
            dvx > 0.8 * v_n,
            "the normal impulse must reverse the approach: {dvx}"
        );
        assert!(
            (dvy - mu * dvx).abs() / (mu * dvx) < 0.02,
            "tangential change {dvy} against mu x normal change {}",
            mu * dvx
        );
        assert!(
            (spin - 2.5 * dvy / R).abs() / (2.5 * dvy / R) < 0.02,
            "spin {spin} against 2.5 dv_y / R {}",
            2.5 * dvy / R
        );
        // the friction opposes the sliding: both spins turn the same way, -z
        assert!(
            q.angular_velocity.z < 0.0,
            "spin about z {}",
            q.angular_velocity.z
        );
    }
    let l1 = angular(&after);
    let scale = before
        .iter()
        .map(|p| {
            (p.position.cross(p.mass * p.velocity)).length() + p.mass * p.velocity.length() * R
        })
        .sum::<f64>();
    assert!(
        (l1 - l0).length() < 1e-4 * scale,
        "angular momentum drifted by {:?} (scale {scale})",
        l1 - l0
    );
}

/// A sphere at rest on a steel plate that moves at u along x (a belt): the
/// plate drags it at mu g until its contact point moves with the plate, at
/// t* = 2u / (7 mu g); then it rolls at v = 2u/7 with spin -5u/(7R) about y.
/// Speed and spin within 1%, t* within 5%. While it slides, the plate feels
/// -mu m g along x and -m g along z (2%), and a torque about its reference
/// point (1 cm below the surface, moving with the plate) of r x F with the
/// contact point on the surface (2%): a lever taken from the sphere's centre
/// instead would be 1.3 times as long.
#[test]
fn a_plate_moving_under_a_sphere_carries_it_at_two_sevenths() {
    let ctx = context();
    let (u, mu) = (0.1, 0.3);
    let mut plate = floor_plate(0.1, 0.0);
    plate.torque_reference = DVec3::new(0.0, 0.0, -0.01);
    plate.motion = Box::new(Linear {
        origin: DVec3::ZERO,
        velocity: DVec3::new(u, 0.0, 0.0),
        start: 0.0,
        end: f64::INFINITY,
    });
    let z = R - static_overlap(R, &STEEL, G);
    let mut bed = Bed::new(vec![sphere(DVec3::new(0.0, 0.0, z), DVec3::ZERO, R)]);
    bed.meshes.push(plate);
    bed.ore_steel = interaction(0.5, mu, 0.0);
    bed.dt = 1e-5;
    bed.domain = (DVec3::new(-0.1, -0.05, -0.05), DVec3::new(0.1, 0.05, 0.05));
    let mut world = bed.world(&ctx);
    let m = sphere_mass(R, ORE.density);

    // the wrench while sliding, 2 ms in
    let adv = world.advance(200).unwrap();
    let w = adv.last(0);
    let s = world.read_particles().unwrap()[0];
    let f_expected = DVec3::new(-mu * m * G, 0.0, -m * G);
    let contact = DVec3::new(s.position.x, s.position.y, 0.0);
    let reference = DVec3::new(u * world.time(), 0.0, -0.01);
    let tau_expected = (contact - reference).cross(f_expected);
    eprintln!(
        "belt: force {:?} (expected {f_expected:?}), torque_y {:.4e} (expected {:.4e})",
        w.force, w.torque.y, tau_expected.y
    );
    assert!(
        (w.force.x - f_expected.x).abs() < 0.02 * f_expected.x.abs(),
        "{:?}",
        w.force
    );
    assert!(
        (w.force.z - f_expected.z).abs() < 0.02 * f_expected.z.abs(),
        "{:?}",
        w.force
    );
    assert!(
        (w.torque.y - tau_expected.y).abs() < 0.02 * tau_expected.y.abs(),
        "torque {:?} against {tau_expected:?}",
        w.torque
    );

    let t_star = 2.0 * u / (7.0 * mu * G);
    let mut t_stick = None;
    while world.time() < 3.0 * t_star {
        world.advance(10).unwrap();
        let s = world.read_particles().unwrap()[0];
        let slip = s.velocity.x - s.angular_velocity.y * R - u;
        if t_stick.is_none() && slip.abs() < 1e-3 * u {
            t_stick = Some(world.time());
        }
    }
    let s = world.read_particles().unwrap()[0];
    let (v, spin) = (2.0 * u / 7.0, -5.0 * u / (7.0 * R));
    eprintln!(
        "belt: v {:.5} (theory {v:.5}), spin {:.3} (theory {spin:.3}), stuck at {t_stick:?} (theory {t_star:.5})",
        s.velocity.x, s.angular_velocity.y
    );
    assert!(
        (s.velocity.x - v).abs() < 0.01 * v,
        "speed {} against {v}",
        s.velocity.x
    );
    assert!(
        (s.angular_velocity.y - spin).abs() < 0.01 * spin.abs(),
        "spin {} against {spin}",
        s.angular_velocity.y
    );
    let t = t_stick.expect("the contact never stopped slipping");
    assert!(
        (t - t_star).abs() < 0.05 * t_star,
        "stuck at {t}, expected {t_star}"
    );
}

/// A plate turning about z at omega (a turntable) under a sphere at rest 2 cm
/// from the axis: the plate's surface there moves at omega x r = 0.1 m/s
/// along y, so the sphere is dragged along y at mu g (its speed after 2 ms
/// within 2% of mu g t), not along x (under 5% of that). A contact that
/// ignored the mesh's spin would leave it at rest.
#[test]
fn a_turning_plate_drags_a_sphere_along_its_surface_velocity() {
    let ctx = context();
    let (omega, mu) = (5.0, 0.3);
    let mut plate = floor_plate(0.1, 0.0);
    plate.motion = Box::new(move |t: f64| RigidPose {
        position: DVec3::ZERO,
        orientation: DQuat::from_rotation_z(omega * t),
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::new(0.0, 0.0, omega),
    });
    let z = R - static_overlap(R, &STEEL, G);
    let mut bed = Bed::new(vec![sphere(DVec3::new(0.02, 0.0, z), DVec3::ZERO, R)]);
    bed.meshes.push(plate);
    bed.ore_steel = interaction(0.5, mu, 0.0);
    bed.dt = 1e-5;
    bed.domain = (DVec3::new(-0.1, -0.1, -0.05), DVec3::new(0.1, 0.1, 0.05));
    let mut world = bed.world(&ctx);
    world.advance(200).unwrap();
    let s = world.read_particles().unwrap()[0];
    let expected = mu * G * world.time();
    eprintln!(
        "turntable: v {:?} after {:.4} s (mu g t = {expected:.5})",
        s.velocity,
        world.time()
    );
    assert!(
        (s.velocity.y - expected).abs() < 0.02 * expected,
        "v_y {} against {expected}",
        s.velocity.y
    );
    assert!(s.velocity.x.abs() < 0.05 * expected, "v_x {}", s.velocity.x);
}

/// A sphere at rest at x0 on a steel plane under gravity tilted by theta
/// (the slope is the plane, the tilt in g).
fn slope_world(
    theta_deg: f64,
    mu: f64,
    mu_r: f64,
    rolling: RollingModel,
    x0: f64,
) -> scoop::engine::World {
    let ctx = context();
    let th = theta_deg.to_radians();
    let z = R - static_overlap(R, &STEEL, G * th.cos());
    let mut bed = Bed::new(vec![sphere(DVec3::new(x0, 0.0, z), DVec3::ZERO, R)]);
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    bed.gravity = DVec3::new(G * th.sin(), 0.0, -G * th.cos());
    bed.ore_steel = interaction(0.5, mu, mu_r);
    bed.rolling = rolling;
    bed.dt = 1e-5;
    bed.domain = (DVec3::new(-0.2, -0.05, -0.05), DVec3::new(0.2, 0.05, 0.05));
    bed.world(&ctx)
}

/// The acceleration along the slope between 10 and 50 ms of a sphere
/// released at rest, and its slip (contact-point speed over speed) at the end.
fn slope_acceleration(theta_deg: f64, mu: f64, mu_r: f64, rolling: RollingModel) -> (f64, f64) {
    let mut world = slope_world(theta_deg, mu, mu_r, rolling, -0.1);
    world.advance(1_000).unwrap();
    let (v1, t1) = (world.read_particles().unwrap()[0].velocity.x, world.time());
    world.advance(4_000).unwrap();
    let s = world.read_particles().unwrap()[0];
    let a = (s.velocity.x - v1) / (world.time() - t1);
    let slip = s.velocity.x - s.angular_velocity.y * R;
    (a, slip / s.velocity.x)
}

/// Static friction holds the contact point: on a 20 deg slope with mu = 0.5
/// (above (2/7) tan theta = 0.104) the sphere rolls without slipping at
/// (5/7) g sin theta (1%), its contact point at rest (slip under 1% of v).
#[test]
fn on_a_gentle_slope_a_sphere_rolls_without_slipping() {
    let (a, slip) = slope_acceleration(20.0, 0.5, 0.0, RollingModel::ConstantTorque);
    let expected = 5.0 / 7.0 * G * 20f64.to_radians().sin();
    eprintln!("slope 20 deg: a {a:.4} (theory {expected:.4}), slip {slip:.2e} of v");
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a {a} against {expected}"
    );
    assert!(slip.abs() < 0.01, "the contact point slips at {slip} of v");
}

/// Below the rolling threshold: on a 30 deg slope with mu = 0.1 (under (2/7)
/// tan theta = 0.165) the sphere slides, at g (sin theta - mu cos theta)
/// (1%), and spins up more slowly than it would rolling (slip over 20% of v).
#[test]
fn on_a_steep_slippery_slope_a_sphere_slides() {
    let th = 30f64.to_radians();
    let (a, slip) = slope_acceleration(30.0, 0.1, 0.0, RollingModel::ConstantTorque);
    let expected = G * (th.sin() - 0.1 * th.cos());
    eprintln!("slope 30 deg: a {a:.4} (theory {expected:.4}), slip {slip:.3} of v");
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a {a} against {expected}"
    );
    assert!(
        slip > 0.2,
        "a sliding sphere's contact point moves: slip {slip} of v"
    );
}

/// Rolling friction on a slope: at 15 deg with mu_r = 0.05 (tan theta above
/// mu_r) the sphere rolls, braked: (5/7) g (sin theta - mu_r cos theta)
/// (3%), with either model.
#[test]
fn rolling_friction_brakes_a_sphere_rolling_down_a_slope() {
    let th = 15f64.to_radians();
    let expected = 5.0 / 7.0 * G * (th.sin() - 0.05 * th.cos());
    for model in [RollingModel::ConstantTorque, RollingModel::Epsd] {
        let (a, _) = slope_acceleration(15.0, 0.5, 0.05, model);
        eprintln!("slope 15 deg, mu_r 0.05, {model:?}: a {a:.4} (theory {expected:.4})");
        assert!(
            (a - expected).abs() < 0.03 * expected,
            "{model:?}: a {a} against {expected}"
        );
    }
}

/// Rolling friction holds a sphere still where tan theta < mu_r (5 deg,
/// mu_r = 0.15) with the elastic-plastic spring: it moves less than 5 um in
/// 0.5 s (0.75 um on lavapipe, a slow swing on the rolling spring; free
/// rolling would take it 0.27 m).
#[test]
fn rolling_friction_holds_a_sphere_on_a_slope_below_its_angle() {
    let mut world = slope_world(5.0, 0.5, 0.15, RollingModel::Epsd, 0.0);
    world.advance(2_000).unwrap(); // the rolling spring loads
    let x0 = world.read_particles().unwrap()[0].position.x;
    world.advance(50_000).unwrap();
    let s = world.read_particles().unwrap()[0];
    eprintln!(
        "hold at 5 deg: moved {:.3e} m in 0.5 s, v {:.2e}",
        s.position.x - x0,
        s.velocity.x
    );
    assert!(
        (s.position.x - x0).abs() < 5e-6,
        "crept {} m",
        s.position.x - x0
    );
}

/// The pair kernel against its f64 twin (`scoop::physics::contact`), one
/// step of a new contact between two spheres of different radii along an
/// oblique line of centres, with their own velocities and spins, gravity
/// off: each sphere's change of velocity is F dt / m and of spin
/// tau dt / I, with F and the lever arm R_i - overlap/2 as the twin computes
/// them (within 1e-3 of the change: f32 against f64). Once with the
/// tangential spring below the Coulomb limit (sticking) and once on it
/// (sliding), which the twin's force also confirms.
#[test]
fn the_pair_kernel_matches_its_f64_twin_for_one_step() {
    use scoop::physics::contact::hertz_mindlin;
    let ctx = context();
    let (ra, rb, overlap, dt) = (0.003, 0.0028, 2e-5, 1e-5);
    let n = DVec3::new(1.0, 0.4, -0.3).normalize(); // from b to a
    for (v_t, sliding) in [(0.01, false), (1.0, true)] {
        let tangent = n.cross(DVec3::Z).normalize();
        let mut a = sphere(
            DVec3::ZERO,
            DVec3::new(-0.05, 0.02, 0.01) + 0.5 * v_t * tangent,
            ra,
        );
        a.angular_velocity = DVec3::new(3.0, -2.0, 5.0);
        let mut b = sphere(
            -(ra + rb - overlap) * n,
            DVec3::new(0.03, -0.01, 0.0) - 0.5 * v_t * tangent,
            rb,
        );
        b.angular_velocity = DVec3::new(-4.0, 1.0, 2.0);
        let mut bed = Bed::new(vec![a, b]);
        bed.gravity = DVec3::ZERO;
        bed.dt = dt;
        bed.ore_ore = interaction(0.5, 0.5, 0.0);
        bed.domain = (DVec3::splat(-0.05), DVec3::splat(0.05));
        let pp = materials(bed.ore_ore, bed.ore_steel, bed.ore_side).1[0];
        let mut world = bed.world(&ctx);
        world.advance(1).unwrap();
        let after = world.read_particles().unwrap();

        let (ma, mb) = (sphere_mass(ra, ORE.density), sphere_mass(rb, ORE.density));
        let lever_a = -(ra - 0.5 * overlap) * n;
        let lever_b = (rb - 0.5 * overlap) * n;
        let v_rel = (a.velocity + a.angular_velocity.cross(lever_a))
            - (b.velocity + b.angular_velocity.cross(lever_b));
        let r_eff = ra * rb / (ra + rb);
        let m_eff = ma * mb / (ma + mb);
        let c = hertz_mindlin(&pp, n, overlap, r_eff, m_eff, v_rel, DVec3::ZERO, dt);
        let f_t = c.force - c.force.dot(n) * n;
        let on_limit = (f_t.length() - 0.5 * c.normal_force).abs() < 1e-9 * c.normal_force;
        assert_eq!(
            on_limit,
            sliding,
            "the case must {} the Coulomb limit",
            if sliding { "reach" } else { "stay under" }
        );
        // on b: the opposite force, at b's own lever arm
        let expected = [
            (a, after[0], c.force, lever_a.cross(c.force), ma, ra),
            (b, after[1], -c.force, lever_b.cross(-c.force), mb, rb),
        ];
        for (k, (p, q, f, tau, m, r)) in expected.into_iter().enumerate() {
            let dv = q.velocity - p.velocity;
            let dw = q.angular_velocity - p.angular_velocity;
            let dv_twin = f * dt / m;
            let dw_twin = tau * dt / (0.4 * m * r * r);
            eprintln!(
                "twin (sliding {sliding}) sphere {k}: dv {dv:?} twin {dv_twin:?}; dw {dw:?} twin {dw_twin:?}"
            );
            assert!(
                (dv - dv_twin).length() < 1e-3 * dv_twin.length(),
                "sphere {k}: dv {dv:?} against the twin's {dv_twin:?}"
            );
            assert!(
                (dw - dw_twin).length() < 1e-3 * dw_twin.length(),
                "sphere {k}: dw {dw:?} against the twin's {dw_twin:?}"
            );
        }
    }
}

/// Two equal spheres meet head-on along x at 0.1 m/s each (e = 0.5, mu_r =
/// 0.15, gravity off), A spinning about x at 80 rad/s, B not. The line of
/// centres is the spin axis, so the contact does not slip and only rolling
/// friction acts: a torque mu_r F_n R along the relative spin, so over the
/// normal impulse J = m (1 + e) v each spin changes by mu_r J R / I =
/// 18.75 rad/s (5%; 19.32 on lavapipe: the brake follows the positive
/// normal force, whose impulse exceeds J by the force's short negative tail
/// at the end of the contact, and the lever is R - overlap/2). Relative (`constant_torque`): A slows by
/// that, B spins up by as much, their sum stays 80 (1e-5: one couple, two
/// opposite torques). Own spin (`constant_torque_own_spin`): A slows by the
/// same, B stays at rest. LIGGGHTS' `cdt` takes the torque's part along the
/// normal away, and this spin is all along it (a torsion, not a rolling):
/// both spins stay as they were, to the bit.
#[test]
fn rolling_friction_brakes_the_spin_relative_to_the_partner() {
    let ctx = context();
    let (v, w0, mu_r, e) = (0.1, 80.0, 0.15, 0.5);
    let dw = mu_r * (1.0 + e) * v / (0.4 * R);
    for model in [
        RollingModel::ConstantTorque,
        RollingModel::ConstantTorqueOwnSpin,
        RollingModel::Cdt,
    ] {
        let mut a = sphere(DVec3::new(-1.05 * R, 0.0, 0.0), DVec3::new(v, 0.0, 0.0), R);
        a.angular_velocity = DVec3::new(w0, 0.0, 0.0);
        let b = sphere(DVec3::new(1.05 * R, 0.0, 0.0), DVec3::new(-v, 0.0, 0.0), R);
        let mut bed = Bed::new(vec![a, b]);
        bed.gravity = DVec3::ZERO;
        bed.ore_ore = interaction(e, 0.5, mu_r);
        bed.rolling = model;
        // small steps keep the anti-chatter cap (a share of the relative
        // spin a step) well above the torque
        bed.dt = 2e-6;
        bed.domain = (DVec3::splat(-0.05), DVec3::splat(0.05));
        let mut world = bed.world(&ctx);
        world.advance(1_000).unwrap();
        let s = world.read_particles().unwrap();
        assert!(
            s[0].velocity.x < 0.0 && s[1].velocity.x > 0.0,
            "{model:?}: they did not part"
        );
        let (wa, wb) = (s[0].angular_velocity.x, s[1].angular_velocity.x);
        eprintln!(
            "{model:?}: spins {wa:.4} / {wb:.4} rad/s (A {:.4} expected), speeds {:.5} / {:.5}",
            w0 - dw,
            s[0].velocity.x,
            s[1].velocity.x
        );
        if model == RollingModel::Cdt {
            assert_eq!((wa, wb), (w0, 0.0), "cdt braked a torsion");
            continue;
        }
        assert!(
            ((w0 - wa) - dw).abs() < 0.05 * dw,
            "{model:?}: A slowed by {} against {dw}",
            w0 - wa
        );
        match model {
            RollingModel::ConstantTorque => {
                assert!(
                    (wb - dw).abs() < 0.05 * dw,
                    "B spun up to {wb} against {dw}"
                );
                assert!(
                    (wa + wb - w0).abs() < 1e-5 * w0,
                    "the pair's spin {} against {w0}",
                    wa + wb
                );
            }
            _ => assert_eq!(wb, 0.0, "own spin: B has none to brake"),
        }
        for p in &s {
            assert!(p.angular_velocity.y == 0.0 && p.angular_velocity.z == 0.0);
        }
    }
}

/// A sphere at rest on a turntable's axis (turning about z at 5 rad/s),
/// spinning with it. The contact point is on the axis, so nothing slips.
/// Against the relative spin (`constant_torque`) nothing brakes it: its spin
/// stays 5 rad/s (1e-4) for 50 ms. Against its own spin
/// (`constant_torque_own_spin`) it is braked at mu_r m g R / I = mu_r g /
/// (0.4 R) = 408.75 rad/s^2: 2.956 rad/s after 5 ms (2%), though it turns
/// with the table beneath it. LIGGGHTS' `cdt` brakes a particle's own spin
/// against a wall, but this spin is about the wall's normal (a torsion), so
/// it too leaves it at 5 rad/s.
#[test]
fn a_sphere_turning_with_a_turntable_is_not_braked() {
    let ctx = context();
    let (omega, mu_r) = (5.0, 0.05);
    for model in [
        RollingModel::ConstantTorque,
        RollingModel::ConstantTorqueOwnSpin,
        RollingModel::Cdt,
    ] {
        let z = R - static_overlap(R, &STEEL, G);
        let mut p = sphere(DVec3::new(0.0, 0.0, z), DVec3::ZERO, R);
        p.angular_velocity = DVec3::new(0.0, 0.0, omega);
        let mut world = turntable_bed(vec![p], omega, mu_r, model).world(&ctx);
        world.advance(500).unwrap();
        let w5 = world.read_particles().unwrap()[0].angular_velocity.z;
        world.advance(4_500).unwrap();
        let s = world.read_particles().unwrap()[0];
        eprintln!(
            "{model:?} on a turntable: spin {w5:.4} after 5 ms, {:.5} after 50 ms",
            s.angular_velocity.z
        );
        match model {
            RollingModel::ConstantTorque | RollingModel::Cdt => {
                for w in [w5, s.angular_velocity.z] {
                    assert!((w - omega).abs() < 1e-4 * omega, "braked to {w}");
                }
                assert!(s.velocity.length() < 1e-6, "it moved: {:?}", s.velocity);
            }
            _ => {
                let expected = omega - mu_r * G / (0.4 * R) * 0.005;
                assert!(
                    (w5 - expected).abs() < 0.02 * expected,
                    "{w5} against {expected}"
                );
                assert!(
                    s.angular_velocity.z.abs() < 1e-3,
                    "not stopped: {}",
                    s.angular_velocity.z
                );
            }
        }
    }
}

/// A sphere rolling on a plane at 0.05 m/s (mu_r = 0.05) stops after
/// v0 / ((5/7) mu_r g) = 0.1427 s (3%) and then stays at rest, with either
/// constant-torque model: no chatter about zero spin (under 1e-5 m/s and
/// 0.01 rad/s, and under 1 um of creep, over the next 0.1 s).
#[test]
fn a_rolling_sphere_stops_and_stays_stopped() {
    let ctx = context();
    let (v0, mu_r) = (0.05, 0.05);
    let t_stop = v0 / (5.0 / 7.0 * mu_r * G);
    for model in [
        RollingModel::ConstantTorque,
        RollingModel::ConstantTorqueOwnSpin,
    ] {
        let z = R - static_overlap(R, &STEEL, G);
        let mut p = sphere(DVec3::new(-0.05, 0.0, z), DVec3::new(v0, 0.0, 0.0), R);
        p.angular_velocity = DVec3::new(0.0, v0 / R, 0.0);
        let mut bed = Bed::new(vec![p]);
        bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
        bed.ore_steel = interaction(0.5, 0.5, mu_r);
        bed.rolling = model;
        bed.dt = 1e-5;
        bed.domain = (DVec3::new(-0.2, -0.05, -0.05), DVec3::new(0.2, 0.05, 0.05));
        let mut world = bed.world(&ctx);
        let mut stopped = None;
        while world.time() < 1.3 * t_stop {
            world.advance(100).unwrap();
            let s = world.read_particles().unwrap()[0];
            if stopped.is_none() && s.velocity.x < 1e-3 * v0 {
                stopped = Some(world.time());
            }
        }
        let t = stopped.unwrap_or_else(|| panic!("{model:?}: still rolling"));
        let x0 = world.read_particles().unwrap()[0].position.x;
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..10 {
            world.advance(1_000).unwrap();
            let s = world.read_particles().unwrap()[0];
            worst.0 = worst.0.max(s.velocity.length());
            worst.1 = worst.1.max(s.angular_velocity.length());
        }
        let crept = world.read_particles().unwrap()[0].position.x - x0;
        eprintln!(
            "{model:?}: stopped at {t:.4} s (theory {t_stop:.4}); then at most {:.2e} m/s, {:.2e} rad/s, crept {crept:.2e} m",
            worst.0, worst.1
        );
        assert!(
            (t - t_stop).abs() < 0.03 * t_stop,
            "{model:?}: stopped at {t}, expected {t_stop}"
        );
        assert!(
            worst.0 < 1e-5 && worst.1 < 0.01,
            "{model:?}: chatter {worst:?}"
        );
        assert!(crept.abs() < 1e-6, "{model:?}: crept {crept}");
    }
}
