//! `cargo bench`: the cases of `scoop bench` on the benchmark bed, one
//! key=value line each (see docs/performance.md).
//!
//! Environment: SCOOP_BENCH_PARTICLES (comma-separated counts, default
//! 10000,50000,200000), SCOOP_BENCH_STEPS (timed steps, default 500),
//! SCOOP_BENCH_SETTLE (settling steps, default 3000), SCOOP_BENCH_LAYERS
//! (beds of this many lattice layers, as `scoop bench --layers`; default:
//! as high as half the width), SCOOP_BENCH_CLUMP (a clump shape for every
//! particle), SCOOP_BENCH_ROLLING (a rolling model other than
//! constant_torque), SCOOP_ADAPTER (auto|hardware|software).

use scoop::bench::{BedHeight, BenchCase, DEFAULT_SETTLE_STEPS, DEFAULT_STEPS, run_bench};
use scoop::gpu::{AdapterChoice, GpuContext};

fn env_list(name: &str, default: &str) -> Result<Vec<u32>, String> {
    let text = std::env::var(name).unwrap_or_else(|_| default.to_string());
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| match s.parse::<u32>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!(
                "{name}: '{s}' is not a particle count (expected e.g. 10000,50000)"
            )),
        })
        .collect()
}

fn env_u64(name: &str, default: u64) -> Result<u64, String> {
    match std::env::var(name) {
        Ok(s) => s
            .trim()
            .parse()
            .map_err(|_| format!("{name}: '{s}' is not a whole number")),
        Err(_) => Ok(default),
    }
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    if let Err(e) = bench() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn bench() -> Result<(), String> {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let particles = env_list("SCOOP_BENCH_PARTICLES", "10000,50000,200000")?;
    let steps = env_u64("SCOOP_BENCH_STEPS", DEFAULT_STEPS)?;
    let settle = env_u64("SCOOP_BENCH_SETTLE", DEFAULT_SETTLE_STEPS)?;
    let choice = AdapterChoice::from_env().map_err(|e| e.to_string())?;
    let ctx = GpuContext::new(choice).map_err(|e| e.to_string())?;
    let height = match std::env::var("SCOOP_BENCH_LAYERS") {
        Ok(text) => match text.trim().parse::<u32>() {
            Ok(layers) if layers > 0 => BedHeight::Layers(layers),
            _ => {
                return Err(format!(
                    "SCOOP_BENCH_LAYERS: '{text}' is not a layer count (expected e.g. 16)"
                ));
            }
        },
        Err(_) => BedHeight::HalfWidth,
    };
    let case = BenchCase {
        settle_steps: settle,
        steps,
        // SCOOP_BENCH_CLUMP=pair (or another library shape): clumps instead of spheres
        clump: std::env::var("SCOOP_BENCH_CLUMP").ok(),
        height,
        // SCOOP_BENCH_ROLLING=constant_torque_own_spin (or epsd): another rolling model
        rolling: match std::env::var("SCOOP_BENCH_ROLLING") {
            Ok(name) => scoop::engine::RollingModel::from_name(&name)
                .ok_or_else(|| format!("SCOOP_BENCH_ROLLING={name}: not a rolling model"))?,
            Err(_) => Default::default(),
        },
    };
    for n in particles {
        let r = run_bench(&ctx, n, &case).map_err(|e| format!("{n} particles: {e}"))?;
        println!("{r}");
        if let Some(line) = r.profile_line() {
            println!("{line}");
        }
    }
    Ok(())
}
