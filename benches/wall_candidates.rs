//! What finding the wall candidates costs against a mesh's triangle count:
//! a bed of 1,682 spheres (3 mm, two layers) resting on a floor 0.2 m square meshed as
//! 2 x n^2 triangles, from 10^2 to 10^5, and the time of one list build's
//! kernels (the triangles binned into the grid, the candidate search) from
//! timestamp queries (a build asked for after the first, whose kernels
//! the software adapter compiles as they first run), with the mean step
//! over 200 steps that follow. One
//! key=value line a case. `cargo bench --bench wall_candidates`;
//! SCOOP_ADAPTER chooses.
#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use glam::DVec3;
use scoop::engine::MeshWall;
use std::time::Instant;

/// A square floor of half-width `h` at z = 0 as `n` x `n` squares of two
/// triangles each.
fn floor(n: u32, h: f64) -> MeshWall {
    let step = 2.0 * h / n as f64;
    grid_mesh("floor", n, n, |i, j| {
        DVec3::new(-h + step * i as f64, -h + step * j as f64, 0.0)
    })
}

fn main() {
    let ctx = context();
    let adapter = ctx.info.name.replace(' ', "_");
    let (r, h) = (0.003, 0.1);
    for n in [7u32, 22, 71, 224] {
        // a layer of spheres just above the floor, one more layer above it
        let mut particles = Vec::new();
        let pitch = 2.2 * r;
        let side = (2.0 * h / pitch) as i32 - 1;
        'fill: for layer in 0..2 {
            for j in 0..side {
                for i in 0..side {
                    if particles.len() == 2000 {
                        break 'fill;
                    }
                    let p = DVec3::new(
                        -h + pitch * (i as f64 + 0.5),
                        -h + pitch * (j as f64 + 0.5),
                        1.02 * r + pitch * layer as f64,
                    );
                    particles.push(sphere(p, DVec3::ZERO, r));
                }
            }
        }
        let count = particles.len();
        let mut bed = Bed::new(particles);
        bed.meshes.push(floor(n, h));
        bed.domain = (DVec3::new(-h, -h, -0.01), DVec3::new(h, h, 0.06));
        let triangles = 2 * n * n;
        let built = Instant::now();
        let mut world = bed.world(&ctx);
        let setup_s = built.elapsed().as_secs_f64();
        // the first step builds the lists (and the software adapter compiles
        // each kernel on its first dispatch): time a second build
        world.profile(1).expect("timestamp queries");
        world.advance(10).expect("steps");
        world.request_rebuild();
        let kernels = world.profile(1).expect("timestamp queries");
        let ms = |name: &str| {
            kernels
                .iter()
                .filter(|(k, _)| k == name)
                .map(|(_, t)| t)
                .sum::<f64>()
        };
        let binning: f64 = [
            "tri_bin_clear",
            "tri_bin_count",
            "tri_bin_scan",
            "tri_bin_scatter",
            "tri_bin_sort",
        ]
        .iter()
        .map(|k| ms(k))
        .sum();
        let search = ms("wall_candidates");
        let parts = ["count", "scatter", "sort"]
            .map(|k| format!("{k}_ms={:.3}", ms(&format!("tri_bin_{k}"))))
            .join(" ");
        let started = Instant::now();
        world.advance(200).expect("steps");
        let step_ms = started.elapsed().as_secs_f64() * 1e3 / 200.0;
        println!(
            "bench=wall_candidates adapter={adapter} particles={count} triangles={triangles} \
             candidates_kept={} binning_ms={binning:.3} ({parts}) search_ms={search:.3} \
             step_ms={step_ms:.3} world_setup_s={setup_s:.2}",
            world.wall_candidates()
        );
    }
}
