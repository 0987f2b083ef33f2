//! Worlds side by side (`World::new_batch`): each world's particles and
//! mesh wrenches are, bit for bit, those it has when stepped alone, while
//! its neighbour lists are rebuilt at its own steps.

mod common;

use common::*;
use glam::DVec3;
use scoop::engine::World;

/// World `w` of the test: 216 spheres dropped from a height of the world's
/// own onto a floor, jittered by its own seed, with the plate pushed at
/// its own speed.
fn bed(w: usize) -> Bed {
    let r = 0.003;
    let lift = [0.0, 0.004, 0.011][w];
    let mut bed = Bed::new(lattice(
        DVec3::new(-0.02, -0.02, r + 0.001 + lift),
        [6, 6, 6],
        2.2 * r,
        r,
        0.05 * r,
        7 + w as u64,
    ));
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    bed.planes
        .push(plane(DVec3::new(0.0, -0.045, 0.0), DVec3::Y, 1));
    bed.planes
        .push(plane(DVec3::new(0.0, 0.045, 0.0), -DVec3::Y, 1));
    bed.planes
        .push(plane(DVec3::new(0.05, 0.0, 0.0), -DVec3::X, 1));
    bed.meshes
        .push(pusher(0.05, 0.08, -0.027, [0.2, 0.35, 0.12][w]));
    bed.domain = (DVec3::new(-0.06, -0.06, -0.01), DVec3::new(0.06, 0.06, 0.2));
    bed
}

#[test]
fn worlds_side_by_side_step_as_each_alone() {
    let ctx = context();
    let steps = 2_500;
    let alone: Vec<_> = (0..3)
        .map(|w| {
            let mut world = bed(w).world(&ctx);
            let advance = world.advance(steps).unwrap();
            (
                world.read_particles().unwrap(),
                advance,
                world.stats().rebuilds,
            )
        })
        .collect();
    // the worlds rebuild at steps of their own
    let rebuilds: Vec<u32> = alone.iter().map(|a| a.2).collect();
    assert!(
        rebuilds[0] != rebuilds[1] || rebuilds[1] != rebuilds[2],
        "the test's worlds should rebuild apart: {rebuilds:?}"
    );
    let mut batch = World::new_batch(&ctx, (0..3).map(|w| bed(w).setup()).collect()).unwrap();
    assert_eq!(batch.worlds(), 3);
    let advance = batch.advance(steps).unwrap();
    let particles = batch.read_particles().unwrap();
    let n = alone[0].0.len();
    assert_eq!(particles.len(), 3 * n);
    for (w, (own, own_advance, _)) in alone.iter().enumerate() {
        for (k, p) in own.iter().enumerate() {
            let q = &particles[w * n + k];
            assert_eq!(q.id as usize, w * n + k);
            assert_eq!(
                (q.position, q.velocity, q.angular_velocity),
                (p.position, p.velocity, p.angular_velocity),
                "world {w}, particle {k}"
            );
        }
        assert_eq!(
            advance.wrenches[w], own_advance.wrenches[0],
            "world {w}: the plate's wrench at every step"
        );
        assert!(
            own_advance.peak_force(0) > 0.0,
            "world {w}'s plate should meet the spheres"
        );
    }
    eprintln!(
        "{steps} steps, rebuilds alone {rebuilds:?}, {} in the batch at most",
        batch.stats().rebuilds
    );
}

/// A world that diverges side by side stops and is reported (the
/// particle, the failure), frozen where it failed; the others go on and
/// end as they do alone; once every world has failed the run ends.
#[test]
fn a_diverging_world_stops_alone() {
    let ctx = context();
    let steps = 1_500;
    let runaway = || {
        let mut b = bed(1);
        // far past the runaway speed (50 m/s)
        b.particles[5].velocity = DVec3::new(0.0, 0.0, 80.0);
        b
    };
    let mut alone = runaway().world(&ctx);
    let err = alone.advance(steps).unwrap_err().to_string();
    assert!(err.contains("runaway") || err.contains("speed"), "{err}");
    let alone_ok: Vec<_> = [0usize, 2]
        .iter()
        .map(|&w| {
            let mut world = bed(w).world(&ctx);
            let advance = world.advance(steps).unwrap();
            (world.read_particles().unwrap(), advance)
        })
        .collect();
    let setups = vec![bed(0).setup(), runaway().setup(), bed(2).setup()];
    let mut batch = World::new_batch(&ctx, setups).unwrap();
    let advance = batch.advance(steps).expect("the other worlds go on");
    assert_eq!(advance.steps, steps);
    let n = alone_ok[0].0.len();
    let failure = batch.world_failure(1).expect("world 1 is reported");
    assert_eq!(failure.particle as usize, n + 5, "{failure}");
    assert_eq!(
        failure.failure,
        scoop::engine::Failure::Runaway,
        "{failure}"
    );
    assert!(batch.world_failure(0).is_none() && batch.world_failure(2).is_none());
    let particles = batch.read_particles().unwrap();
    for (slot, &w) in [0usize, 2].iter().enumerate() {
        let (own, own_advance) = &alone_ok[slot];
        for (k, p) in own.iter().enumerate() {
            let q = &particles[w * n + k];
            assert_eq!(
                (q.position, q.velocity),
                (p.position, p.velocity),
                "world {w}, particle {k}"
            );
        }
        assert_eq!(advance.wrenches[w], own_advance.wrenches[0], "world {w}");
    }
    // world 1 froze where it failed: it no longer moves
    let frozen: Vec<DVec3> = particles[n..2 * n].iter().map(|p| p.position).collect();
    batch.advance(100).unwrap();
    let later = batch.read_particles().unwrap();
    assert!(
        later[n..2 * n]
            .iter()
            .zip(&frozen)
            .all(|(p, f)| p.position == *f)
    );
    // every world failed: the run ends
    let mut all = World::new_batch(&ctx, vec![runaway().setup(), runaway().setup()]).unwrap();
    assert!(all.advance(10).is_err());
}

#[test]
fn worlds_of_different_structure_are_refused_by_what_differs() {
    let ctx = context();
    let mut fewer = bed(1);
    fewer.particles.pop();
    let refused = |setups| match World::new_batch(&ctx, setups) {
        Ok(_) => panic!("worlds of different structure side by side"),
        Err(e) => e.to_string(),
    };
    let err = refused(vec![bed(0).setup(), fewer.setup()]);
    assert!(
        err.contains("world 1") && err.contains("particle count"),
        "{err}"
    );
    let mut more_planes = bed(1);
    more_planes
        .planes
        .push(plane(DVec3::new(0.05, 0.0, 0.0), -DVec3::X, 1));
    let err = refused(vec![bed(0).setup(), more_planes.setup()]);
    assert!(err.contains("planes"), "{err}");
    let err = refused(Vec::new());
    assert!(err.contains("worlds side by side"), "{err}");
}

/// A world started again part way from a saved state of a world alone
/// (a slot of a sweep refilled with its next run while the others go on)
/// steps, bit for bit, as that world alone from the same state: its
/// particles, its plate's wrench at every step and its plate's pose on the
/// world's own clock. The saved state has wall contacts with the plate, so
/// the triangle keys of its histories must move to the world's triangles.
#[test]
fn a_world_restarted_part_way_steps_as_alone_from_the_same_state() {
    let ctx = context();
    let (formed, steps) = (1_200, 1_300);
    // each world's "pile": its bed stepped alone, the plate already on it
    let saved: Vec<_> = (0..3)
        .map(|w| {
            let mut world = bed(w).world(&ctx);
            world.advance(formed).unwrap();
            world.save_state().unwrap()
        })
        .collect();
    let alone: Vec<_> = (0..3)
        .map(|w| {
            let mut world = bed(w).world(&ctx);
            world.restore_particles(&saved[w]).unwrap();
            let advance = world.advance(steps).unwrap();
            assert!(
                advance.peak_force(0) > 0.0,
                "world {w}: the plate should meet the spheres"
            );
            if w == 1 {
                assert!(
                    advance.wrenches[0][0].force.length() > 0.0,
                    "world 1: the plate should touch the spheres from the first step on"
                );
            }
            (
                world.read_particles().unwrap(),
                advance,
                world.mesh_triangles(0),
            )
        })
        .collect();
    let mut batch = World::new_batch(&ctx, (0..3).map(|w| bed(w).setup()).collect()).unwrap();
    let n = alone[0].0.len();
    let m = batch.meshes_per_world();
    // world 0 from the start, world 1 after 500 steps, world 2 after 900
    // (until then they step their own beds from rest)
    let starts = [0u64, 500, 900];
    let mut traces: Vec<Vec<scoop::engine::Wrench>> = vec![Vec::new(); 3];
    let mut done = [false; 3];
    let mut engine_step = 0u64;
    let events = {
        let mut e: Vec<u64> = starts.iter().flat_map(|s| [*s, s + steps]).collect();
        e.sort();
        e.dedup();
        e
    };
    for &at in &events {
        if at > engine_step {
            let advance = batch.advance(at - engine_step).unwrap();
            for w in 0..3 {
                if engine_step >= starts[w] && !done[w] {
                    traces[w].extend(&advance.wrenches[w * m]);
                }
            }
            engine_step = at;
        }
        for w in 0..3 {
            if at == starts[w] {
                batch.restore_world_particles(w, &saved[w]).unwrap();
                assert_eq!(batch.world_steps(w), formed);
            }
            if at == starts[w] + steps {
                done[w] = true;
                let (own, own_advance, own_plate) = &alone[w];
                assert_eq!(batch.world_steps(w), formed + steps, "world {w}'s clock");
                let particles = batch.read_particles().unwrap();
                for (k, p) in own.iter().enumerate() {
                    let q = &particles[w * n + k];
                    assert_eq!(
                        (q.position, q.velocity, q.angular_velocity),
                        (p.position, p.velocity, p.angular_velocity),
                        "world {w}, particle {k}"
                    );
                }
                assert_eq!(&traces[w], &own_advance.wrenches[0], "world {w}'s plate");
                assert_eq!(
                    &batch.mesh_triangles(w * m),
                    own_plate,
                    "world {w}'s plate pose"
                );
            }
        }
    }
    assert!(done.iter().all(|d| *d));
    // a state that does not fit a world is refused, naming the world
    let mut fewer = bed(0);
    fewer.particles.pop();
    let mut other = fewer.world(&ctx);
    other.advance(10).unwrap();
    let err = batch
        .restore_world_particles(1, &other.save_state().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("world 1") && err.contains("particles"),
        "{err}"
    );
    assert!(batch.restore_world_particles(3, &saved[0]).is_err());
}

/// What may share an engine (the structure) and what may take a world's
/// place part way (its meshes' shapes too), each difference by name; the
/// particles' states, the meshes' motions and the runaway speed are each
/// world's own.
#[test]
fn a_world_shape_says_what_may_share_an_engine_and_take_a_worlds_place() {
    use scoop::engine::WorldShape;
    let shape = |b: Bed| {
        let mut setup = b.setup();
        // the runaway speed is a world's own (it follows its fastest wall)
        setup.runaway_speed *= 1.0 + setup.particles[0].position.z;
        WorldShape::of(&setup)
    };
    // worlds 0 and 2: other drops, other plate speeds, one shape
    assert_eq!(shape(bed(0)).differs(&shape(bed(2))), None);
    let mut wider = bed(2);
    wider.meshes[0] = pusher(0.06, 0.08, -0.027, 0.12);
    assert_eq!(shape(bed(0)).structure_differs(&shape(wider)), None);
    let mut wider = bed(2);
    wider.meshes[0] = pusher(0.06, 0.08, -0.027, 0.12);
    assert_eq!(
        shape(bed(0)).differs(&shape(wider)),
        Some("meshes' shapes or materials")
    );
    let mut fewer = bed(0);
    fewer.particles.pop();
    assert_eq!(shape(bed(0)).differs(&shape(fewer)), Some("particle count"));
    let mut other_step = bed(0);
    other_step.dt *= 0.5;
    assert_eq!(
        shape(bed(0)).structure_differs(&shape(other_step)),
        Some("time step, skin, gravity or models")
    );
}

/// A world's complete state saved side by side (`save_world_state`, with
/// the plate on the spheres) goes on as the world uninterrupted does, bit
/// for bit: alone (`restore_state`) and in another world's place in an
/// engine that has gone on a while (`restore_world_state`), whose other
/// worlds go on as they do alone.
#[test]
fn a_world_saved_side_by_side_goes_on_alone_or_elsewhere_as_uninterrupted() {
    let ctx = context();
    let (before, after) = (1_200u64, 500u64);
    let uninterrupted = |w: usize, first: u64| {
        let mut world = bed(w).world(&ctx);
        world.advance(first).unwrap();
        let rest = world.advance(after).unwrap();
        (
            world.read_particles().unwrap(),
            rest,
            world.mesh_triangles(0),
        )
    };
    let (own, own_rest, own_plate) = uninterrupted(1, before);
    let same = |particles: &[scoop::engine::ParticleState], first: usize, what: &str| {
        for (k, p) in own.iter().enumerate() {
            let q = &particles[first + k];
            assert_eq!(
                (q.position, q.velocity, q.angular_velocity),
                (p.position, p.velocity, p.angular_velocity),
                "{what}, particle {k}"
            );
        }
    };
    let mut batch = World::new_batch(&ctx, (0..3).map(|w| bed(w).setup()).collect()).unwrap();
    batch.advance(before).unwrap();
    let saved = batch.save_world_state(1).unwrap();
    assert_eq!(saved.step, before);
    // alone
    let mut alone = bed(1).world(&ctx);
    alone.restore_state(&saved).unwrap();
    let rest = alone.advance(after).unwrap();
    assert!(
        rest.wrenches[0][0].force.length() > 0.0,
        "the plate should be on the spheres when the state is saved"
    );
    same(&alone.read_particles().unwrap(), 0, "alone");
    assert_eq!(
        rest.wrenches[0], own_rest.wrenches[0],
        "alone: the plate's wrench"
    );
    assert_eq!(
        alone.mesh_triangles(0),
        own_plate,
        "alone: the plate's pose"
    );
    // in world 2's place of an engine 300 steps on
    let mut other =
        World::new_batch(&ctx, vec![bed(2).setup(), bed(0).setup(), bed(2).setup()]).unwrap();
    let m = other.meshes_per_world();
    other.advance(300).unwrap();
    let setup = bed(1).setup();
    other.set_runaway_speed(2, setup.runaway_speed);
    for (j, mesh) in setup.meshes.into_iter().enumerate() {
        other.set_motion(2 * m + j, mesh.motion);
    }
    other.restore_world_state(2, &saved).unwrap();
    assert_eq!(other.world_steps(2), before);
    let rest = other.advance(after).unwrap();
    let n = own.len();
    let particles = other.read_particles().unwrap();
    same(&particles, 2 * n, "in world 2's place");
    assert_eq!(
        rest.wrenches[2 * m],
        own_rest.wrenches[0],
        "world 2: the plate's wrench"
    );
    assert_eq!(
        other.mesh_triangles(2 * m),
        own_plate,
        "world 2: the plate's pose"
    );
    // the worlds beside it go on as alone
    for (w, bed_of) in [(0usize, 2usize), (1, 0)] {
        let (alone, alone_rest, _) = uninterrupted(bed_of, 300);
        for (k, p) in alone.iter().enumerate() {
            let q = &particles[w * n + k];
            assert_eq!(
                (q.position, q.velocity),
                (p.position, p.velocity),
                "world {w}, particle {k}"
            );
        }
        assert_eq!(
            rest.wrenches[w * m],
            alone_rest.wrenches[0],
            "world {w}'s plate"
        );
    }
    // a state of another shape is refused, naming what differs
    let mut fewer = bed(1);
    fewer.particles.pop();
    let small = fewer.world(&ctx).save_state().unwrap();
    let e = other
        .restore_world_state(2, &small)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("does not fit world 2") && e.contains("particles"),
        "{e}"
    );
    assert!(other.restore_world_state(3, &saved).is_err());
}
