//! Mesh walls: the wrench the particles exert on a mesh, read back from the
//! GPU reduction, against the weights and motions that must produce it; and
//! contacts across the triangles of one flat patch counted once.

mod common;
use common::*;
use glam::DVec3;
use scoop::engine::{BufferId, Linear, MeshWall};
use scoop::physics::material::sphere_mass;

const R: f64 = 0.003;
const G: f64 = 9.81;

fn weight(world: &scoop::engine::World) -> f64 {
    world
        .read_particles()
        .unwrap()
        .iter()
        .map(|p| p.mass * G)
        .sum()
}

/// A 6 x 6 x `layers` jittered lattice of spheres inside [-h, h]^2 above z = 0.
fn bed_in_box(h: f64, layers: u32, seed: u64) -> Vec<scoop::engine::Particle> {
    lattice(
        DVec3::new(-h + 1.1 * R, -h + 1.1 * R, 1.1 * R),
        [6, 6, layers],
        2.2 * R,
        R,
        0.05 * R,
        seed,
    )
}

/// Four frictionless side planes around [-h, h]^2.
fn side_planes(h: f64) -> Vec<scoop::engine::PlaneWall> {
    vec![
        plane(DVec3::new(-h, 0.0, 0.0), DVec3::X, 2),
        plane(DVec3::new(h, 0.0, 0.0), -DVec3::X, 2),
        plane(DVec3::new(0.0, -h, 0.0), DVec3::Y, 2),
        plane(DVec3::new(0.0, h, 0.0), -DVec3::Y, 2),
    ]
}

/// A settled bed on a mesh floor puts its weight on the floor within 1%
/// (interval mean over the last 0.02 s; the side walls are frictionless so
/// they carry none of it).
#[test]
fn a_settled_bed_puts_its_weight_on_the_mesh_floor() {
    let ctx = context();
    let h = 0.02;
    let particles = bed_in_box(h, 4, 1);
    let mut bed = Bed::new(particles);
    let mut floor = floor_plate(0.03, 0.0);
    // torque about a point off the bed: the weight's moment arm
    floor.torque_reference = DVec3::new(0.1, 0.0, 0.0);
    bed.meshes.push(floor);
    bed.planes = side_planes(h);
    bed.ore_ore = interaction(0.3, 0.5, 0.1);
    bed.ore_steel = interaction(0.3, 0.5, 0.1);
    bed.domain = (DVec3::new(-0.05, -0.05, -0.01), DVec3::new(0.05, 0.05, 0.1));
    let mut world = bed.world(&ctx);
    world.advance(10_000).unwrap();
    let a = world.advance(1_000).unwrap();
    let w = weight(&world);
    let fz = -a.mean(0).force.z;
    eprintln!(
        "bed of {} on the floor: mean floor force {fz:.5} N, weight {w:.5} N",
        world.n_particles()
    );
    assert!((fz - w).abs() / w < 0.01, "floor carries {fz} N of {w} N");
    // the floor is horizontal: no net horizontal force beyond noise
    let fxy = a.mean(0).force.truncate().length();
    assert!(fxy < 0.01 * w, "horizontal force {fxy}");
    // torque about (0.1, 0, 0) of the support under the bed: -sum m g (x - 0.1) about y
    let expected: f64 = world
        .read_particles()
        .unwrap()
        .iter()
        .map(|p| -p.mass * G * (0.1 - p.position.x))
        .sum();
    let ty = a.mean(0).torque.y;
    eprintln!("floor torque about y {ty:.6} N m, expected {expected:.6} N m");
    assert!(
        (ty - expected).abs() / expected.abs() < 0.02,
        "torque {ty} vs {expected}"
    );
}

/// An open box lifted slowly with particles inside carries their weight
/// within 3% (force of the particles on the box is -W along z).
#[test]
fn a_box_lifted_slowly_carries_its_load() {
    let ctx = context();
    let h = 0.015;
    let particles = lattice(
        DVec3::new(-h + 1.2 * R, -h + 1.2 * R, 1.2 * R),
        [4, 4, 4],
        2.3 * R,
        R,
        0.05 * R,
        2,
    );
    let mut bed = Bed::new(particles);
    let spec = scoop::scene::GeometrySpec::Box {
        center_m: [0.0, 0.0, 0.02],
        size_m: [2.0 * h, 2.0 * h, 0.04],
        open_top: true,
    };
    let mesh = scoop::scene::build_mesh(&spec, std::path::Path::new("."), "$").unwrap();
    bed.meshes.push(scoop::setup::mesh_wall(
        "box",
        1,
        mesh,
        DVec3::ZERO,
        Box::new(Linear {
            origin: DVec3::ZERO,
            velocity: DVec3::new(0.0, 0.0, 0.02),
            start: 0.15,
            end: f64::INFINITY,
        }),
    ));
    bed.ore_ore = interaction(0.3, 0.5, 0.1);
    bed.ore_steel = interaction(0.3, 0.5, 0.1);
    bed.domain = (DVec3::new(-0.05, -0.05, -0.01), DVec3::new(0.05, 0.05, 0.1));
    let mut world = bed.world(&ctx);
    world.advance(10_000).unwrap(); // 0.2 s: settled, and lifting for 0.05 s
    let a = world.advance(1_500).unwrap();
    let z_box = 0.02 * (world.time() - 0.15);
    let lowest = world
        .read_particles()
        .unwrap()
        .iter()
        .map(|p| p.position.z)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > z_box,
        "the load must ride in the box (lowest particle {lowest}, floor {z_box})"
    );
    let w = weight(&world);
    let fz = -a.mean(0).force.z;
    eprintln!("lifted box: mean load force {fz:.5} N, weight {w:.5} N");
    assert!((fz - w).abs() / w < 0.03, "box carries {fz} N of {w} N");
}

/// A plate pushed through a bed reads back a force opposing its motion.
#[test]
fn a_plate_pushed_through_a_bed_meets_resistance() {
    let ctx = context();
    let h = 0.02;
    let particles = bed_in_box(h, 3, 3);
    let mut bed = Bed::new(particles);
    bed.planes = side_planes(h);
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    // a vertical plate across y, starting outside the bed at x = -h + 0.5 R (inside the walls), moving +x
    let plate = pushing_plate(h);
    bed.meshes.push(plate);
    bed.domain = (DVec3::new(-0.05, -0.05, -0.01), DVec3::new(0.05, 0.05, 0.1));
    let mut world = bed.world(&ctx);
    world.advance(5_000).unwrap(); // settle 0.1 s
    let a = world.advance(5_000).unwrap(); // push 1 cm
    let f = a.mean(0).force;
    eprintln!("plate: mean force {f:?}, peak {:.4} N", a.peak_force(0));
    assert!(
        f.x < -0.01,
        "the bed must push back against +x motion: {f:?}"
    );
    assert!(f.x.abs() > f.y.abs() * 3.0);
}

/// A sphere resting where six triangles of a flat floor meet (a shared
/// vertex) or on an edge shared by two is one contact: the floor carries
/// m g, not a multiple of it, within 1%.
#[test]
fn contacts_across_one_flat_patch_are_counted_once() {
    let ctx = context();
    // a 2 x 2 grid of squares, each split in two: the centre vertex has 6 triangles around it
    let mut vertices = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            vertices.push(DVec3::new(
                -0.01 + 0.01 * i as f64,
                -0.01 + 0.01 * j as f64,
                0.0,
            ));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..2u32 {
        for i in 0..2u32 {
            let a = j * 3 + i;
            triangles.push([a, a + 1, a + 4]);
            triangles.push([a, a + 4, a + 3]);
        }
    }
    let z = R - static_overlap(R, &STEEL, G);
    for (x, y, what) in [
        (0.0, 0.0, "vertex"),
        (0.005, 0.0, "edge"),
        (0.003, -0.002, "face"),
    ] {
        let mut bed = Bed::new(vec![sphere(DVec3::new(x, y, z), DVec3::ZERO, R)]);
        bed.meshes.push(MeshWall {
            name: "floor".into(),
            material: 1,
            vertices: vertices.clone(),
            triangles: triangles.clone(),
            torque_reference: DVec3::ZERO,
            motion: Box::new(scoop::engine::Fixed(scoop::engine::RigidPose::IDENTITY)),
        });
        let mut world = bed.world(&ctx);
        world.advance(2_000).unwrap();
        let a = world.advance(500).unwrap();
        let mg = sphere_mass(R, ORE.density) * G;
        let fz = -a.mean(0).force.z;
        let (_, walls) = world.contact_counts().unwrap();
        eprintln!(
            "sphere on a {what}: floor force {fz:.6} N (m g {mg:.6} N), {walls} wall contact(s)"
        );
        assert!(
            (fz - mg).abs() / mg < 0.01,
            "on a {what}: floor carries {fz} N, m g = {mg} N"
        );
        assert_eq!(walls, 1, "on a {what}");
    }
}

/// Every triangle of a mesh of many moves with it: a floor of 288 triangles
/// (more than one workgroup of `step_begin` places in one pass, on CPU
/// adapters and on GPUs) rises at 20 mm/s, and each of 36 spheres spread over
/// it, resting on triangles all over the list, rides on it at floor + r.
/// A triangle left where it was would leave its sphere 2 mm behind.
#[test]
fn every_triangle_of_a_large_rising_floor_carries_its_sphere() {
    let ctx = context();
    let h = 0.02;
    let cells = 12usize;
    let mut vertices = Vec::new();
    for j in 0..=cells {
        for i in 0..=cells {
            let step = 2.0 * h / cells as f64;
            vertices.push(DVec3::new(-h + i as f64 * step, -h + j as f64 * step, 0.0));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..cells {
        for i in 0..cells {
            let a = (j * (cells + 1) + i) as u32;
            let row = (cells + 1) as u32;
            triangles.push([a, a + 1, a + row + 1]);
            triangles.push([a, a + row + 1, a + row]);
        }
    }
    assert_eq!(triangles.len(), 288);
    let spacing = 2.0 * h / 6.0;
    let particles = lattice(
        DVec3::new(-h + 0.5 * spacing, -h + 0.5 * spacing, 1.1 * R),
        [6, 6, 1],
        spacing,
        R,
        0.0,
        5,
    );
    let mut bed = Bed::new(particles);
    let (start, speed) = (0.05, 0.02);
    bed.meshes.push(MeshWall {
        name: "floor".into(),
        material: 1,
        vertices,
        triangles,
        torque_reference: DVec3::ZERO,
        motion: Box::new(Linear {
            origin: DVec3::ZERO,
            velocity: DVec3::new(0.0, 0.0, speed),
            start,
            end: f64::INFINITY,
        }),
    });
    bed.domain = (DVec3::new(-0.05, -0.05, -0.01), DVec3::new(0.05, 0.05, 0.1));
    let mut world = bed.world(&ctx);
    world.advance(7_500).unwrap(); // 0.15 s: settled, then 0.1 s rising (2 mm)
    let floor_z = speed * (world.time() - start);
    assert!(floor_z > 0.0019, "the floor rose {floor_z} m");
    for p in world.read_particles().unwrap() {
        let gap = p.position.z - (floor_z + R);
        assert!(
            gap.abs() < 0.05 * R,
            "sphere at ({:.4}, {:.4}) sits {gap:.2e} m off the floor's height {floor_z:.4} + r",
            p.position.x,
            p.position.y
        );
    }
}

/// Each step places a moving mesh at that step's own pose: after N steps the
/// triangles stand where the motion puts them at the last step's time,
/// (N - 1) dt, inside a batch and across the batches of 256 steps (where the
/// start of a step moves from `step_turn` to `step_begin`). One step late
/// would be v dt = 2 um off.
#[test]
fn a_moving_mesh_is_placed_at_each_steps_own_pose() {
    let ctx = context();
    let speed = 0.1;
    let mut floor = floor_plate(0.02, 0.0);
    floor.motion = Box::new(Linear {
        origin: DVec3::ZERO,
        velocity: DVec3::new(0.0, 0.0, speed),
        start: 0.0,
        end: f64::INFINITY,
    });
    // one sphere, far from the plate: only the mesh's placement is looked at
    let mut bed = Bed::new(vec![sphere(DVec3::new(0.0, 0.0, 0.05), DVec3::ZERO, R)]);
    bed.gravity = DVec3::ZERO;
    bed.meshes.push(floor);
    let dt = bed.dt;
    let mut world = bed.world(&ctx);
    for advance in [1u64, 1, 100, 153, 1, 1, 300] {
        world.advance(advance).unwrap();
        let n = world.steps_done();
        let tri: Vec<[f32; 4]> = scoop::gpu::buffers::read_back(
            &ctx.device,
            &ctx.queue,
            world.buffer(BufferId::TriWorld),
            6,
        )
        .unwrap();
        let expected = (speed * (n - 1) as f64 * dt) as f32;
        for v in &tri {
            assert!(
                (v[2] - expected).abs() < 1e-9,
                "after {n} steps: vertex at z = {} m, the motion at step {} puts it at {expected} m",
                v[2],
                n - 1
            );
        }
    }
}

/// A mesh that moves through particles far beyond the skin between list
/// builds is still met by every one of them: a vertical plate sweeps at 0.5
/// m/s through a layer of 5 x 5 spheres at rest (gravity off), 8 cm in all,
/// about 65 skins. The wall lists must be rebuilt as the plate moves, or it
/// passes through spheres it was never listed against; at the end every
/// sphere is ahead of the plate by at least 0.95 r.
#[test]
fn a_plate_sweeping_far_beyond_the_skin_meets_every_sphere() {
    let ctx = context();
    let particles = lattice(DVec3::new(0.0, -0.018, 0.0), [5, 5, 1], 3.0 * R, R, 0.0, 1);
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    let plate = MeshWall {
        name: "plate".into(),
        material: 1,
        vertices: vec![
            DVec3::new(0.0, -0.03, -0.01),
            DVec3::new(0.0, 0.03, -0.01),
            DVec3::new(0.0, 0.03, 0.01),
            DVec3::new(0.0, -0.03, 0.01),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        torque_reference: DVec3::ZERO,
        motion: Box::new(Linear {
            origin: DVec3::new(-0.02, 0.0, 0.0),
            velocity: DVec3::new(0.5, 0.0, 0.0),
            start: 0.0,
            end: f64::INFINITY,
        }),
    };
    bed.meshes.push(plate);
    bed.domain = (
        DVec3::new(-0.05, -0.05, -0.05),
        DVec3::new(0.25, 0.05, 0.05),
    );
    let mut world = bed.world(&ctx);
    world.advance(8_000).unwrap(); // 0.16 s: the plate from x = -2 cm to 6 cm
    let plate_x = -0.02 + 0.5 * world.time();
    let s = world.read_particles().unwrap();
    let behind = s
        .iter()
        .map(|p| p.position.x - plate_x)
        .fold(f64::MAX, f64::min);
    eprintln!(
        "sweep: plate at {plate_x:.4} m, nearest sphere {behind:.4e} m ahead, {} rebuilds",
        world.stats().rebuilds
    );
    assert!(
        behind > 0.95 * R,
        "a sphere is {behind} m from the plate's front (r = {R}): the plate passed through it"
    );
    assert!(
        world.stats().rebuilds > 10,
        "rebuilds {}",
        world.stats().rebuilds
    );
}

/// A vertical plate across y, 3 cm high, starting just inside x = -h and
/// moving +x at 0.1 m/s from t = 0.1 s.
fn pushing_plate(h: f64) -> MeshWall {
    let mut plate = rectangle(
        "plate",
        DVec3::new(0.0, -h, 0.0),
        2.0 * h * DVec3::Y,
        0.03 * DVec3::Z,
    );
    plate.motion = Box::new(Linear {
        origin: DVec3::new(-h + 0.2 * R, 0.0, 0.0),
        velocity: DVec3::new(0.1, 0.0, 0.0),
        start: 0.1,
        end: f64::INFINITY,
    });
    plate
}

/// A steel rectangle (two triangles) through `corner` spanned by `a` and `b`.
fn rectangle(name: &str, corner: DVec3, a: DVec3, b: DVec3) -> MeshWall {
    MeshWall {
        name: name.into(),
        material: 1,
        vertices: vec![corner, corner + a, corner + a + b, corner + b],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        torque_reference: DVec3::ZERO,
        motion: Box::new(scoop::engine::Fixed(scoop::engine::RigidPose::IDENTITY)),
    }
}

/// Momentum balance over every mesh: a bed in a box made of meshes alone
/// (floor and four sides), a plate pushed through it. Over the push, the
/// impulse the particles exert on all the meshes together, sum of (mean force
/// x duration), equals M g T - dP, their weight's impulse less their own
/// change of momentum, within 1e-3 of M g T: every contact's force reaches
/// the reduction once, with the right sign, while the plate moves and the
/// bed flows.
#[test]
fn the_meshes_together_take_the_impulse_the_particles_lose() {
    let ctx = context();
    let h = 0.02;
    let particles = bed_in_box(h, 3, 3);
    let mut bed = Bed::new(particles);
    let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
    let top = 0.04;
    bed.meshes = vec![
        rectangle("floor", DVec3::new(-h, -h, 0.0), 2.0 * h * x, 2.0 * h * y),
        rectangle("x-", DVec3::new(-h, -h, 0.0), 2.0 * h * y, top * z),
        rectangle("x+", DVec3::new(h, -h, 0.0), 2.0 * h * y, top * z),
        rectangle("y-", DVec3::new(-h, -h, 0.0), 2.0 * h * x, top * z),
        rectangle("y+", DVec3::new(-h, h, 0.0), 2.0 * h * x, top * z),
    ];
    bed.meshes.push(pushing_plate(h));
    bed.domain = (DVec3::new(-0.05, -0.05, -0.01), DVec3::new(0.05, 0.05, 0.1));
    let mut world = bed.world(&ctx);
    world.advance(5_000).unwrap(); // settle 0.1 s
    let momentum = |w: &scoop::engine::World| {
        w.read_particles()
            .unwrap()
            .iter()
            .map(|p| p.mass * p.velocity)
            .sum::<DVec3>()
    };
    let p0 = momentum(&world);
    let push = world.advance(5_000).unwrap(); // push 1 cm
    let p1 = momentum(&world);
    let duration = push.steps as f64 * push.dt;
    let mass: f64 = world.read_particles().unwrap().iter().map(|p| p.mass).sum();
    let weight_impulse = mass * DVec3::new(0.0, 0.0, -G) * duration;
    let on_meshes: DVec3 = (0..6).map(|k| push.mean(k).force * duration).sum();

    let expected = weight_impulse - (p1 - p0);
    eprintln!(
        "impulse on the meshes {on_meshes:?} N s; weight's impulse less dP {expected:?} (M g T {:.4e}); plate alone {:?}",
        weight_impulse.length(),
        push.mean(5).force * duration
    );
    assert!(
        (on_meshes - expected).length() < 1e-3 * weight_impulse.length(),
        "impulse on the meshes {on_meshes:?} against {expected:?}"
    );
    assert!(push.mean(5).force.x < -0.01, "the plate meets resistance");
    assert_eq!(world.stats().mesh_share_overflow, 0, "{:?}", world.stats());
}

/// A sphere resting on `k` coincident floor plates, each its own mesh.
fn on_coincident_floors(k: usize) -> (scoop::engine::World, Vec<scoop::engine::Wrench>, f64) {
    let ctx = context();
    let mut bed = Bed::new(vec![sphere(DVec3::new(0.0, 0.0, R), DVec3::ZERO, R)]);
    for m in 0..k {
        let mut floor = floor_plate(0.02, 0.0);
        floor.name = format!("floor{m}");
        bed.meshes.push(floor);
    }
    bed.domain = (
        DVec3::new(-0.05, -0.05, -0.01),
        DVec3::new(0.05, 0.05, 0.05),
    );
    let mut world = bed.world(&ctx);
    world.advance(5_000).unwrap(); // 0.1 s: at rest
    let last = world.advance(1_000).unwrap();
    let means = (0..k).map(|m| last.mean(m)).collect();
    let weight = weight(&world);
    (world, means, weight)
}

/// The reaction of one particle on three meshes at once (the corner of a box
/// built of meshes) is read back on all three: a sphere at rest on three
/// coincident floors, each its own mesh, puts a third of its weight on each
/// (1%). On four, the fourth's share is left out of the readback, and the
/// world says so (`mesh_share_overflow`, and a warning).
#[test]
fn a_particle_on_three_meshes_at_once_loads_all_three_and_a_fourth_is_reported() {
    let (world, means, weight) = on_coincident_floors(3);
    eprintln!(
        "three floors: {:?} N (weight {weight:.4e} N)",
        means.iter().map(|w| w.force.z).collect::<Vec<_>>()
    );
    for (m, w) in means.iter().enumerate() {
        assert!(
            (-w.force.z - weight / 3.0).abs() < 0.01 * weight / 3.0,
            "floor {m} carries {} N, a third of the weight is {} N",
            -w.force.z,
            weight / 3.0
        );
    }
    assert_eq!(world.stats().mesh_share_overflow, 0);
    let (world, means, weight) = on_coincident_floors(4);
    let carried: f64 = means.iter().map(|w| -w.force.z).sum();
    eprintln!(
        "four floors: {carried:.4e} N read back of {weight:.4e} N; {:?}",
        world.stats()
    );
    assert_eq!(world.stats().mesh_share_overflow, 4, "{:?}", world.stats());
    assert!(
        (carried - 0.75 * weight).abs() < 0.01 * weight,
        "{carried} N read back"
    );
}

/// More wall contacts at once than a particle has history slots
/// (`WALL_SLOTS`): a sphere pressed by ten planes from symmetric directions
/// (gravity off) stays where it is, because the contacts beyond the slots
/// still push (without tangential history; with the two beyond the slots
/// left out, as before, it moved off at 1e-3 m/s in these 100 steps), and
/// the overflow is reported.
#[test]
fn contacts_beyond_the_wall_slots_still_push_and_are_reported() {
    let ctx = context();
    let d1 = DVec3::new(1.0, 1.0, 0.0).normalize();
    let d2 = DVec3::new(1.0, -1.0, 0.0).normalize();
    // the last two are not a pair, so leaving them out would not cancel
    let normals = [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
        d1,
        d2,
        -d1,
        -d2,
    ];
    let overlap = 1e-6;
    let mut bed = Bed::new(vec![sphere(DVec3::ZERO, DVec3::ZERO, R)]);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-6;
    bed.domain = (DVec3::splat(-0.01), DVec3::splat(0.01));
    bed.planes = normals
        .iter()
        .map(|&n| plane(-(R - overlap) * n, n, 1))
        .collect();
    let mut world = bed.world(&ctx);
    world.advance(100).unwrap();
    let s = world.read_particles().unwrap()[0];
    // one contact's push over the 100 steps, for scale
    let e_star = scoop::physics::material::effective_youngs(&ORE, &STEEL);
    let f_one = 4.0 / 3.0 * e_star * R.sqrt() * overlap.powf(1.5);
    let dv_one = f_one / s.mass * 100.0 * 1e-6;
    eprintln!(
        "ten planes: v {:?} (one contact's push {dv_one:.3e} m/s), {:?}",
        s.velocity,
        world.stats()
    );
    assert!(s.velocity.length() < 1e-3 * dv_one, "v {:?}", s.velocity);
    assert_eq!(world.stats().wall_slot_overflow, 10, "{:?}", world.stats());
}

/// With batches overlapped, a long `advance` keeps one batch in flight
/// while the next is encoded (two staging buffers in turn); it must give
/// the run that batches of any size give one at a time: a bed falling on a
/// rising mesh plate, 700 steps in one call (three batches, two
/// overlapping), in turn, in batches of 256 and 44, and in single steps:
/// the same particle states and the same mesh wrench every step, bit for
/// bit.
#[test]
fn overlapping_batches_give_the_run_of_batches_one_at_a_time() {
    let ctx = context();
    let run = |chunks: &[u64], overlap: bool| {
        let h = 0.02;
        let mut bed = Bed::new(bed_in_box(h, 2, 3));
        let mut floor = floor_plate(0.03, 0.0);
        floor.motion = Box::new(Linear {
            origin: DVec3::ZERO,
            velocity: DVec3::new(0.0, 0.0, 0.02),
            start: 0.0,
            end: f64::INFINITY,
        });
        bed.meshes.push(floor);
        bed.planes = side_planes(h);
        let mut world = bed.world(&ctx);
        world.set_overlap_batches(overlap);
        let mut wrenches = Vec::new();
        for &n in chunks {
            let a = world.advance(n).unwrap();
            wrenches.extend(a.wrenches[0].iter().map(|w| (w.force, w.torque)));
        }
        assert_eq!(world.steps_done(), 700);
        let state: Vec<_> = world
            .read_particles()
            .unwrap()
            .iter()
            .map(|p| (p.position, p.velocity, p.angular_velocity))
            .collect();
        (state, wrenches)
    };
    let one_call = run(&[700], true);
    assert!(
        one_call.1.iter().any(|(f, _)| f.z > 0.0),
        "the plate meets the bed"
    );
    assert_eq!(run(&[700], false), one_call, "the batches in turn");
    let by_batch = [256, 44, 256, 44, 100];
    assert_eq!(run(&by_batch, true), one_call, "batches of 256 and 44");
    assert_eq!(run(&[1; 700], true), one_call, "single steps");
}

/// A square floor 40 mm across as `n` x `n` squares of two triangles each.
fn square_floor(n: u32) -> MeshWall {
    let (h, step) = (0.02, 0.04 / n as f64);
    grid_mesh("floor", n, n, |i, j| {
        DVec3::new(-h + step * i as f64, -h + step * j as f64, 0.0)
    })
}

/// A sphere resting on a flat floor meshed as 2 triangles and as 20,000
/// (edges of 0.4 mm, a fifteenth of its diameter: hundreds of triangles
/// within its reach, where a row once held 16) gets the same force, to
/// 1e-6, and one contact, on a face and where six triangles meet; the
/// world keeps as many candidates a particle as the mesh needs.
#[test]
fn a_sphere_on_a_finely_meshed_floor_feels_the_coarse_floor_s_force() {
    let ctx = context();
    let z = R - static_overlap(R, &STEEL, G);
    let rest = |n: u32, x: f64, y: f64| {
        let mut bed = Bed::new(vec![sphere(DVec3::new(x, y, z), DVec3::ZERO, R)]);
        bed.meshes.push(square_floor(n));
        bed.domain = (
            DVec3::new(-0.03, -0.03, -0.01),
            DVec3::new(0.03, 0.03, 0.03),
        );
        let mut world = bed.world(&ctx);
        world.advance(1_000).unwrap();
        let a = world.advance(300).unwrap();
        let (_, walls) = world.contact_counts().unwrap();
        (-a.mean(0).force.z, walls, world.wall_candidates())
    };
    for (x, y, what) in [(0.00113, -0.00071, "face"), (0.0004, 0.0, "vertex")] {
        let (coarse, walls_coarse, kept_coarse) = rest(1, x, y);
        let (fine, walls_fine, kept_fine) = rest(100, x, y);
        eprintln!(
            "on a {what}: 2 triangles {coarse:.9} N ({kept_coarse} candidates kept), 20,000 {fine:.9} N \
             ({kept_fine} kept), {walls_fine} contact(s)"
        );
        assert_eq!((walls_coarse, walls_fine), (1, 1), "on a {what}");
        assert!(
            kept_fine > 100 && kept_coarse == 16,
            "{kept_fine} {kept_coarse}"
        );
        assert!(
            (fine - coarse).abs() <= 1e-6 * coarse,
            "on a {what}: {fine} N against {coarse} N"
        );
    }
}

/// A fillet: a quarter cylinder of radius `rf` about the y axis at (x, z) =
/// (rf, rf), from the floor (z = 0 at x = rf) round to a wall (x = 0 at z =
/// rf), `nu` strips round and `nv` along y over -h..h, in triangles.
fn fillet(rf: f64, h: f64, nu: u32, nv: u32) -> MeshWall {
    grid_mesh("fillet", nu, nv, |i, j| {
        let a = std::f64::consts::FRAC_PI_2 * i as f64 / nu as f64;
        let y = -h + 2.0 * h * j as f64 / nv as f64;
        DVec3::new(rf - rf * a.sin(), y, rf - rf * a.cos())
    })
}

/// The distance from `p` to triangle (a, b, c), on the CPU in f64.
fn distance_to_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    scoop::engine::point_triangle_distance(p, a, b, c)
}

/// The triangles binned into the grid give each particle the candidates a
/// search of every triangle gives: every triangle within r + skin of it, in
/// ascending order, and none farther (to the f32 rounding of the adapter),
/// for spheres scattered over a finely meshed floor and fillet (7,200
/// triangles, many per cell), and again in a domain periodic along the
/// fillet, where the meshes span the period and the particles near one face
/// must find the triangles at the other.
#[test]
fn binned_triangles_give_every_particle_the_candidates_within_its_reach() {
    let ctx = context();
    let (rf, h) = (0.012, 0.02);
    for periodic in [false, true] {
        // the floor from the fillet's foot on, so that the two meet
        let meshes = || {
            let mut f = square_floor(40);
            for v in &mut f.vertices {
                v.x = rf + (v.x + h) * (0.04 - rf) / (2.0 * h);
            }
            vec![fillet(rf, h, 40, 40), f]
        };
        let tris: Vec<[DVec3; 3]> = meshes()
            .iter()
            .flat_map(|m| {
                m.triangles
                    .iter()
                    .map(|t| t.map(|i| m.vertices[i as usize]))
                    .collect::<Vec<_>>()
            })
            .collect();
        let period = 2.0 * h;
        let near = |p: DVec3, t: [DVec3; 3]| {
            if periodic {
                [-period, 0.0, period]
                    .iter()
                    .map(|dy| distance_to_triangle(p + DVec3::new(0.0, *dy, 0.0), t))
                    .fold(f64::INFINITY, f64::min)
            } else {
                distance_to_triangle(p, t)
            }
        };
        // spheres on a lattice over the fillet and the floor, none touching
        // a wall or each other: some within r + skin of triangles, some not
        let mut particles = Vec::new();
        let spacing = 2.3 * R;
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    let p = DVec3::new(
                        0.001 + spacing * i as f64,
                        -h + 0.4 * R + spacing * j as f64 + 0.0003 * ((i + k) % 3) as f64,
                        0.0005 + spacing * k as f64,
                    );
                    let clear = tris.iter().all(|&t| near(p, t) > 1.05 * R);
                    if p.y < h && clear {
                        particles.push(sphere(p, DVec3::ZERO, R));
                    }
                }
            }
        }
        let starts: Vec<DVec3> = particles.iter().map(|p| p.position).collect();
        let mut bed = Bed::new(particles);
        bed.meshes = meshes();
        bed.gravity = DVec3::ZERO;
        bed.domain = (DVec3::new(-0.005, -h, -0.005), DVec3::new(0.045, h, 0.04));
        bed.periodic = [false, periodic, false];
        // a wide skin: many spheres near many triangles
        bed.skin_fraction = 0.6;
        let reach = R + bed.skin_fraction * 2.0 * R;
        let mut world = bed.world(&ctx);
        // the first step builds the lists from the starting positions
        world.advance(1).unwrap();
        let lists = world.wall_candidate_lists().unwrap();
        let (mut listed, mut boundary) = (0usize, 0usize);
        for (id, list) in lists.iter().enumerate() {
            let p = starts[id];
            assert!(
                list.windows(2).all(|w| w[0] < w[1]),
                "particle {id}: {list:?} not ascending"
            );
            for (t, tri) in tris.iter().enumerate() {
                let d = near(p, *tri);
                let has = list.binary_search(&(t as u32)).is_ok();
                if (d - reach).abs() < 1e-5 * reach {
                    boundary += 1;
                    continue;
                }
                assert_eq!(
                    has,
                    d < reach,
                    "periodic {periodic}: particle {id} at {p:?}, triangle {t} at {d} m (reach {reach} m)"
                );
            }
            listed += list.len();
        }
        eprintln!(
            "periodic {periodic}: {} spheres, {} triangles, {listed} candidates listed ({boundary} at the \
             reach's rounding left out of the comparison), {} kept a particle",
            starts.len(),
            tris.len(),
            world.wall_candidates()
        );
        assert!(
            listed > 5 * starts.len(),
            "{listed} candidates: the test should list many"
        );
    }
}

/// A sphere sliding along a fillet (gravity into its curve at 46 deg, no
/// friction) across the triangles of a fine mesh (80 rows along the
/// fillet: 50 transverse and 50 diagonal edges crossed on the way) feels
/// its weight at every step, to four times what f32 positions resolve
/// (about 1e-3 of the weight at this overlap): no bump where it crosses an
/// edge inside a facet's plane. (Across the curve the facets are flat
/// strips of 2.25 deg, as any mesh of a curve is: the surface, not a bump
/// of the contacts.) The same holds on the same fillet as one row of
/// facets 40 mm long and 0.47 mm wide, whose face distance a barycentric
/// closest point lost in f32 (19 % of the weight off; the kernels now take
/// the face's normal times the height, docs/scenes.md).
#[test]
fn a_sphere_sliding_across_a_finely_meshed_fillet_feels_no_bumps() {
    let ctx = context();
    let (rf, h) = (0.012, 0.02);
    let g = 9.81;
    // the middle of the facet from 45 to 47.25 deg, its inward normal, and
    // the point of its plane under the sphere (a chord's depth inside the arc)
    let a = 46.125f64.to_radians();
    let normal = DVec3::new(a.sin(), 0.0, a.cos());
    let axis = DVec3::new(rf, -0.015, rf);
    let on_facet = axis - normal * rf * (1.125f64.to_radians()).cos();
    let overlap = static_overlap(R, &STEEL, g);
    let slide = |nv: u32| {
        let start = on_facet + normal * (R - overlap);
        let mut bed = Bed::new(vec![sphere(start, DVec3::new(0.0, 0.5, 0.0), R)]);
        bed.meshes.push(fillet(rf, h, 40, nv));
        bed.gravity = -g * normal;
        bed.ore_steel = interaction(0.5, 0.0, 0.0);
        bed.domain = (DVec3::new(-0.005, -h, -0.005), DVec3::new(0.03, h, 0.03));
        let mut world = bed.world(&ctx);
        let a = world.advance(2_500).unwrap();
        let end = world.read_particles().unwrap()[0].position;
        (
            a.wrenches[0].iter().map(|w| w.force).collect::<Vec<_>>(),
            end,
        )
    };
    let weight = sphere_mass(R, ORE.density) * g;
    let worst = |forces: &[DVec3]| {
        forces
            .iter()
            .map(|f| (f.length() - weight).abs())
            .fold(0.0, f64::max)
            / weight
    };
    // Positions are f32 on the adapter: a contact point is resolved to about
    // an ulp of its coordinates (2^-24 x 2 cm), and the Hertz force goes as
    // the overlap^1.5, so the force is resolved to about 1.5 ulp / overlap.
    let resolution = 1.5 * (0.02 * f64::powi(2.0, -24)) / overlap;
    let (fine, end) = slide(80);
    let (slender, _) = slide(1);
    let travelled = end.y - axis.y;
    eprintln!(
        "slid {:.1} mm across the fine rows (overlap {overlap:.3e} m, f32 resolution {resolution:.2e} of the \
         force): worst step {:.2e} of the weight off it; on one row of slender facets {:.2e}",
        1e3 * travelled,
        worst(&fine),
        worst(&slender)
    );
    assert!(
        travelled > 0.02,
        "the sphere should cross many rows: {travelled} m"
    );
    assert!(
        worst(&fine) <= 4.0 * resolution,
        "{} of the weight at worst (resolution {resolution})",
        worst(&fine)
    );
    assert!(
        worst(&slender) <= 4.0 * resolution,
        "one row of slender facets: {} of the weight at worst (resolution {resolution})",
        worst(&slender)
    );
}
