//! Integer kernels against CPU references, exactly: the prefix scan, the
//! counting sort by cell, and the neighbour search against all pairs.

mod common;
use common::*;
use glam::DVec3;
use scoop::gpu::kernel::Kernels;
use scoop::gpu::scan::scan_exclusive;

#[test]
fn prefix_scan_matches_the_cpu_at_awkward_sizes() {
    let ctx = context();
    let kernels = Kernels::new(&ctx.device, &[]).unwrap();
    let mut rng = Lcg(11);
    for n in [1usize, 255, 256, 257, 65_537, 100_003] {
        let values: Vec<u32> = (0..n).map(|_| (rng.next() * 1000.0) as u32).collect();
        let gpu = scan_exclusive(&ctx, &kernels, &values).unwrap();
        let mut acc = 0u32;
        let cpu: Vec<u32> = values
            .iter()
            .map(|v| {
                let out = acc;
                acc += v;
                out
            })
            .collect();
        assert_eq!(gpu, cpu, "scan of {n} values");
    }
}

/// Particles on a jittered lattice, listed in a shuffled order, not touching.
fn shuffled_cloud(n_side: u32, spacing: f64, seed: u64) -> Vec<scoop::engine::Particle> {
    let mut p = lattice(
        DVec3::splat(-0.03),
        [n_side, n_side, n_side],
        spacing,
        0.003,
        0.15 * 0.003,
        seed,
    );
    let mut rng = Lcg(seed + 1);
    for i in (1..p.len()).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        p.swap(i, j);
    }
    p
}

/// Particles at random non-overlapping places: a jittered lattice of
/// `n` sites (filled row by row), listed in a shuffled order.
fn shuffled_sites(n: usize, seed: u64) -> Vec<scoop::engine::Particle> {
    let side = (n as f64).cbrt().ceil() as u32;
    let mut p = lattice(
        DVec3::splat(-0.15),
        [side, side, side],
        0.0072,
        0.003,
        0.15 * 0.003,
        seed,
    );
    p.truncate(n);
    let mut rng = Lcg(seed + 1);
    for i in (1..p.len()).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        p.swap(i, j);
    }
    p
}

#[test]
fn sort_by_cell_matches_the_cpu_exactly_at_awkward_sizes() {
    let ctx = context();
    for n in [1usize, 255, 257, 4913, 100_003] {
        let particles = shuffled_sites(n, 5 + n as u64);
        let positions: Vec<[f32; 3]> = particles
            .iter()
            .map(|p| {
                [
                    p.position.x as f32,
                    p.position.y as f32,
                    p.position.z as f32,
                ]
            })
            .collect();
        let mut bed = Bed::new(particles);
        bed.gravity = DVec3::ZERO;
        bed.domain = (DVec3::splat(-0.2), DVec3::splat(0.5));
        let mut world = bed.world(&ctx);
        world.advance(1).unwrap();
        let params = *world.params();
        let gpu = world.memory_order().unwrap();
        // CPU: key = linear cell index of clamp(floor((p - origin) / cell)), order by (key, id).
        let o = params.grid_origin;
        let d = params.grid_dims;
        let key = |p: [f32; 3]| -> u32 {
            let c: Vec<u32> = (0..3)
                .map(|a| ((p[a] - o[a]) / o[3]).floor().clamp(0.0, (d[a] - 1) as f32) as u32)
                .collect();
            c[0] + d[0] * (c[1] + d[1] * c[2])
        };
        let mut cpu: Vec<u32> = (0..positions.len() as u32).collect();
        cpu.sort_by_key(|&i| (key(positions[i as usize]), i));
        assert_eq!(gpu, cpu, "sorted order of {n} particles");
    }
}

#[test]
fn the_grid_finds_exactly_the_pairs_all_pairs_finds() {
    let ctx = context();
    // spacing 2.05 r with jitter: many pairs within the skin, some touching
    let particles = shuffled_cloud(14, 2.05 * 0.003, 9);
    let r = 0.003;
    let skin = 0.2 * 2.0 * r * (1.0 + 0.0);
    let pos: Vec<DVec3> = particles
        .iter()
        .map(|p| p.position.as_vec3().as_dvec3())
        .collect();
    let mut bed = Bed::new(particles);
    bed.gravity = DVec3::ZERO;
    bed.dt = 1e-6;
    let mut world = bed.world(&ctx);
    world.advance(1).unwrap();
    let near = world.neighbour_pairs(false).unwrap();
    let touching = world.neighbour_pairs(true).unwrap();
    let mut cpu_near = Vec::new();
    let mut cpu_touch = Vec::new();
    let mut borderline = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d = pos[i].distance(pos[j]);
            for (limit, out) in [(2.0 * r + skin, &mut cpu_near), (2.0 * r, &mut cpu_touch)] {
                if (d - limit).abs() < 1e-9 {
                    borderline.push((i as u32, j as u32));
                } else if d < limit {
                    out.push((i as u32, j as u32));
                }
            }
        }
    }
    let strip = |v: &[(u32, u32)]| -> Vec<(u32, u32)> {
        v.iter()
            .copied()
            .filter(|p| !borderline.contains(p))
            .collect()
    };
    assert!(
        cpu_touch.len() > 50,
        "the cloud should have touching pairs ({})",
        cpu_touch.len()
    );
    assert!(cpu_near.len() > cpu_touch.len());
    assert_eq!(strip(&near), strip(&cpu_near), "pairs within the skin");
    assert_eq!(strip(&touching), strip(&cpu_touch), "touching pairs");
}

#[test]
fn contact_histories_follow_their_pairs_through_rebuilds() {
    let ctx = context();
    // a jittered block dropped on a floor: contacts open and close, the lists
    // are rebuilt and the particles re-sorted many times
    let r = 0.003;
    let mut bed = Bed::new(lattice(
        DVec3::new(-0.012, -0.012, 0.0),
        [8, 8, 8],
        2.1 * r,
        r,
        0.02 * r,
        5,
    ));
    bed.planes = vec![plane(DVec3::new(0.0, 0.0, -r), DVec3::Z, 1)];
    bed.ore_ore = interaction(0.5, 0.5, 0.1);
    // gravity tilted by 20 degrees: the simple-cubic block shears and collapses
    bed.gravity = 9.81 * DVec3::new(20f64.to_radians().sin(), 0.0, -20f64.to_radians().cos());
    let mut world = bed.world(&ctx);
    world.advance(8000).unwrap();
    assert!(
        world.stats().rebuilds > 5,
        "rebuilds {}",
        world.stats().rebuilds
    );
    let (held, entries) = world.pair_histories().unwrap();
    // every touching entry names a held slot of its particle with its partner,
    // and every held slot is named by exactly one entry
    let held_keys: Vec<(u32, u32, u32)> = held.iter().map(|h| (h.0, h.1, h.2)).collect();
    let mut entry_keys = entries.clone();
    entry_keys.sort_by_key(|e| (e.0, e.1, e.2));
    assert_eq!(
        held_keys, entry_keys,
        "history slots and list entries disagree"
    );
    assert!(
        entries.len() > 100,
        "only {} touching entries",
        entries.len()
    );
    // the pair is held from both sides, with opposite springs
    let find = |a: u32, b: u32| held.iter().find(|h| h.0 == a && h.1 == b).map(|h| h.3);
    let mut sliding = 0;
    for h in &held {
        let other = find(h.1, h.0).expect("the partner's side of a held contact");
        for k in 0..3 {
            assert!(
                (h.3[k] + other[k]).abs() <= 1e-6 * h.3[k].abs().max(1e-12),
                "{h:?} vs {other:?}"
            );
        }
        if h.3.iter().any(|v| *v != 0.0) {
            sliding += 1;
        }
    }
    assert!(
        sliding > held.len() / 2,
        "{sliding} of {} springs stretched",
        held.len()
    );
}

/// The Verlet list stays complete between rebuilds: while a block collapses in a box
/// (the particles moving, the list rebuilt only when one has moved half the
/// skin), every pair touching at the end of a stretch of steps (by the CPU,
/// from the read-back positions, by more than the two particles can close in
/// a step) is in the list, checked every 80 steps over
/// 8000 steps in which the list is rebuilt many times.
#[test]
fn the_neighbour_list_holds_every_touching_pair_between_rebuilds() {
    let ctx = context();
    let r = 0.003;
    let mut bed = Bed::new(lattice(
        DVec3::new(-2.5 * 2.1 * r, -2.5 * 2.1 * r, 0.0),
        [6, 6, 6],
        2.1 * r,
        r,
        0.1 * r,
        8,
    ));
    // a box a little wider than the block: the jittered simple-cubic stack
    // falls in on itself and settles into a packing
    let h = 2.5 * 2.1 * r + 1.2 * r;
    bed.planes = vec![
        plane(DVec3::new(0.0, 0.0, -r), DVec3::Z, 1),
        plane(DVec3::new(-h, 0.0, 0.0), DVec3::X, 2),
        plane(DVec3::new(h, 0.0, 0.0), -DVec3::X, 2),
        plane(DVec3::new(0.0, -h, 0.0), DVec3::Y, 2),
        plane(DVec3::new(0.0, h, 0.0), -DVec3::Y, 2),
    ];
    let dt = bed.dt;
    let mut world = bed.world(&ctx);
    let mut checked = 0;
    for _ in 0..100 {
        world.advance(80).unwrap();
        let state = world.read_particles().unwrap();
        let list: std::collections::HashSet<(u32, u32)> =
            world.neighbour_pairs(false).unwrap().into_iter().collect();
        for i in 0..state.len() {
            for j in i + 1..state.len() {
                let d = state[i].position.distance(state[j].position);
                // what the pair may have closed in the step since the kernel saw it
                let margin = (state[i].velocity.length() + state[j].velocity.length()) * dt + 1e-8;
                if d < state[i].radius + state[j].radius - margin {
                    let key = (state[i].id.min(state[j].id), state[i].id.max(state[j].id));
                    assert!(
                        list.contains(&key),
                        "at step {}: touching pair {key:?} (gap {:.3e} m) is not in the list",
                        world.steps_done(),
                        d - state[i].radius - state[j].radius
                    );
                    checked += 1;
                }
            }
        }
    }
    let rebuilds = world.stats().rebuilds;
    eprintln!("list complete: {checked} touching pairs checked, {rebuilds} rebuilds");
    assert!(
        rebuilds > 3,
        "the block must move enough to rebuild: {rebuilds}"
    );
    assert!(checked > 10_000, "checked {checked}");
}

/// The compaction of the particles near a wall (wall_candidates' flags,
/// wall_list's scan) against the CPU: exactly the particles within r + skin
/// of the floor mesh or of the plane, each once, in ascending memory order.
#[test]
fn the_wall_list_holds_exactly_the_particles_near_a_wall_in_order() {
    let ctx = context();
    // 1000 spheres; the floor plate and the plane sit 3.5 mm (r + 0.5 mm) from
    // the lowest layer and the first column, within r + skin (4.2 mm) of them
    // and of nothing else.
    let particles = shuffled_cloud(10, 0.0066, 41);
    let mut bed = Bed::new(particles.clone());
    bed.meshes.push(floor_plate(0.05, -0.0335));
    bed.planes
        .push(plane(DVec3::new(-0.0335, 0.0, 0.0), DVec3::X, 1));
    let skin = bed.skin_fraction * 2.0 * 0.003;
    let mut world = bed.world(&ctx);
    world.advance(1).unwrap();
    let listed = world.wall_listed().unwrap();
    assert!(
        listed.windows(2).all(|w| w[0] < w[1]),
        "the list is ascending and has no repeats"
    );
    let order = world.memory_order().unwrap();
    let mut expected = Vec::new();
    let mut ambiguous = Vec::new();
    for (i, &id) in order.iter().enumerate() {
        let p = &particles[id as usize];
        let reach = p.radius + skin;
        // the plate spans the cloud, so its distance is the height above it
        let gap = (p.position.z + 0.0335).min(p.position.x + 0.0335);
        if (gap - reach).abs() < 1e-6 {
            ambiguous.push(i as u32);
        } else if gap < reach {
            expected.push(i as u32);
        }
    }
    let listed_clear: Vec<u32> = listed
        .iter()
        .copied()
        .filter(|i| !ambiguous.contains(i))
        .collect();
    assert_eq!(listed_clear, expected, "near-wall particles");
    assert!(
        expected.len() > 150 && expected.len() < 250,
        "the bottom layer and the first column: {}",
        expected.len()
    );
}
