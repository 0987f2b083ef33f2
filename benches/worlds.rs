//! Worlds side by side against the same worlds one after the other: K beds
//! of 1,728 spheres (3 mm, dropped in a box onto a floor while a plate is
//! pushed through them, each world its own seed and plate speed; about the
//! default pile's count), stepped 1,000 steps after 200 to settle the
//! software adapter's first compiles. One key=value line a K: the wall
//! time of the K worlds in turn and side by side, and the particle-steps a
//! second of each. `cargo bench --bench worlds`; SCOOP_ADAPTER chooses.
#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use glam::DVec3;
use scoop::engine::World;
use std::time::Instant;

fn bed(w: usize) -> Bed {
    let r = 0.003;
    let mut bed = Bed::new(lattice(
        DVec3::new(-0.04, -0.04, r + 0.001),
        [12, 12, 12],
        2.2 * r,
        r,
        0.05 * r,
        11 + w as u64,
    ));
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    bed.planes
        .push(plane(DVec3::new(0.0, -0.055, 0.0), DVec3::Y, 1));
    bed.planes
        .push(plane(DVec3::new(0.0, 0.055, 0.0), -DVec3::Y, 1));
    bed.planes
        .push(plane(DVec3::new(0.07, 0.0, 0.0), -DVec3::X, 1));
    bed.meshes
        .push(pusher(0.06, 0.1, -0.05, 0.1 + 0.02 * w as f64));
    bed.domain = (DVec3::new(-0.08, -0.08, -0.01), DVec3::new(0.08, 0.08, 0.2));
    bed
}

fn main() {
    let ctx = context();
    let adapter = ctx.info.name.replace(' ', "_");
    let (warm, steps) = (200u64, 1_000u64);
    for k in [1usize, 2, 4, 8] {
        let mut in_turn = 0.0;
        let mut n = 0;
        for w in 0..k {
            let mut world = bed(w).world(&ctx);
            n = world.n_particles() as u64;
            world.advance(warm).unwrap();
            let t = Instant::now();
            world.advance(steps).unwrap();
            in_turn += t.elapsed().as_secs_f64();
        }
        let mut batch = World::new_batch(&ctx, (0..k).map(|w| bed(w).setup()).collect()).unwrap();
        batch.advance(warm).unwrap();
        let t = Instant::now();
        batch.advance(steps).unwrap();
        let side_by_side = t.elapsed().as_secs_f64();
        if std::env::var("SCOOP_PROFILE_WORLDS").is_ok() {
            for (kernel, ms) in batch.profile(16).unwrap() {
                println!("profile worlds={k} kernel={kernel} ms_per_step={ms:.4}");
            }
        }
        let work = (k as u64 * n * steps) as f64;
        println!(
            "bench=worlds adapter={adapter} worlds={k} particles_per_world={n} steps={steps} \
             in_turn_s={in_turn:.3} side_by_side_s={side_by_side:.3} ratio={:.2} \
             in_turn_particle_steps_per_s={:.3e} side_by_side_particle_steps_per_s={:.3e}",
            in_turn / side_by_side,
            work / in_turn,
            work / side_by_side
        );
    }
}
