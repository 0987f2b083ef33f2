//! The `scoop` command: run a scene, check a scene, benchmark the engine,
//! list the GPU adapters.

use anyhow::{Context as _, Result};
use clap::{CommandFactory as _, Parser, Subcommand};
use scoop::bench::{BedHeight, BenchCase, DEFAULT_SETTLE_STEPS, DEFAULT_STEPS, run_bench};
use scoop::gpu::{AdapterChoice, GpuContext};
use scoop::output::write_atomic;
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "scoop",
    version,
    about = "GPU discrete-element simulator for planning LHD bucket trajectories",
    long_about = "GPU discrete-element simulator for planning LHD bucket trajectories.\n\n\
                  Logging: RUST_LOG (default info). Adapter: --adapter, else SCOOP_ADAPTER \
                  (auto|hardware|software); WGPU_BACKEND (vulkan, gl) and WGPU_ADAPTER_NAME \
                  (a substring of the name) narrow the choice."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write DIR/timeseries.csv and DIR/summary.json
    Run {
        /// scene file (JSON, see docs/scenes.md)
        scene: PathBuf,
        /// folder for the results (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
        /// also write DIR/vtk/step_NNNNNNNN_{particles,walls}.vtk (ParaView) at every output interval
        #[arg(long)]
        vtk: bool,
        /// also write a cross-section DIR/snapshots/t_NNNNNNNN.png at every output interval
        #[arg(long)]
        snapshots: bool,
    },
    /// Form the scene's pile until it settles; write DIR/pile.ckpt (the checkpoint scoops start from) and DIR/pile.json
    Pile {
        /// scene file (JSON, see docs/scenes.md)
        scene: PathBuf,
        /// folder for the results (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
    },
    /// The paper's Coulomb energy model: omega, E_s(l), its stationary points; writes DIR/theory.json and DIR/theory.png
    Theory {
        /// scene whose `theory` section gives the parameters (default: the paper's Appendix A)
        scene: Option<PathBuf>,
        /// folder for the results (created if missing)
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw a scoop scene's bucket path on its pile without running it: DIR/preview.png (the bucket at every keyframe, the lip's path) and DIR/path.json
    Preview {
        /// scoop scene file (JSON, see docs/scoop.md)
        scene: PathBuf,
        /// folder for the preview (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// form the pile first where its checkpoint is missing (minutes); without it a missing
        /// checkpoint is an error
        #[arg(long)]
        form_pile: bool,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
    },
    /// Load and check a scene without running it
    Check {
        /// scene file (JSON, see docs/scenes.md)
        scene: PathBuf,
    },
    /// Time the engine on the benchmark bed (one key=value line per case)
    Bench {
        /// particle counts, comma-separated
        #[arg(long, value_delimiter = ',', default_value = "10000,50000,200000",
              value_parser = clap::value_parser!(u32).range(1..))]
        particles: Vec<u32>,
        /// timed steps per case
        #[arg(long, default_value_t = DEFAULT_STEPS, value_parser = clap::value_parser!(u64).range(1..))]
        steps: u64,
        /// steps to settle the bed before timing
        #[arg(long, default_value_t = DEFAULT_SETTLE_STEPS)]
        settle: u64,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
        /// also write the results to this JSON file
        #[arg(long)]
        out: Option<PathBuf>,
        /// make every particle a clump of this library shape (pair, triangle, tetra, elongated, sphere)
        #[arg(long)]
        clump: Option<String>,
        /// build every bed in this many lattice layers on a base as wide as the count needs, so that
        /// beds of every size settle alike (for a scaling study); default: as high as half the width
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        layers: Option<u32>,
        /// the rolling model: constant_torque (the default), constant_torque_own_spin or epsd
        #[arg(long, default_value = "constant_torque", value_parser = parse_rolling)]
        rolling: scoop::engine::RollingModel,
    },
    /// Write the benchmark bed as LIGGGHTS input (DIR/bed.data, DIR/params.in) for benches/liggghts/in.bed
    BenchExport {
        /// particle count (at most 100 million, as a scene)
        #[arg(long, default_value_t = 30000,
              value_parser = clap::value_parser!(u32).range(1..=scoop::scene::MAX_PARTICLES as i64))]
        particles: u32,
        /// the bed in this many lattice layers (as `scoop bench --layers`)
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        layers: Option<u32>,
        /// folder for the files (created if missing)
        #[arg(long)]
        out: PathBuf,
    },
    /// List the GPU adapters wgpu sees, and the one Scoop would choose
    Adapters,
    /// Run a sweep file's scoops into DIR/runs/<name>/ (resumable), then merge them into DIR/sweep.json and DIR/sweep.csv
    Sweep {
        /// sweep file (JSON, see docs/sweeps.md)
        sweep: PathBuf,
        /// folder for the results (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// run only shard i of n (1-based): the runs whose index k has k % n == i - 1; merge the shards with `scoop merge`
        #[arg(long, value_parser = parse_shard)]
        shard: Option<scoop::sweep::Shard>,
        /// run the sweep as N shards side by side (child processes, the
        /// software adapter on one thread each unless LP_NUM_THREADS is set), after
        /// forming any missing pile here, then merge; logs in DIR/jobs/
        #[arg(long, default_value_t = 1, value_parser = at_least::<1>)]
        jobs: usize,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
    },
    /// The paper's results from Scoop's runs: DIR/report.md, report.json, Table 3, Fig. 21-23, the methods' cross-sections
    Report {
        /// results folder of the methods (a `scoop sweep` of scenes/sweeps/methods.json, or runs/<name>/ folders of `scoop run`)
        #[arg(long)]
        methods: PathBuf,
        /// results folder of the optimised trajectory over insertion depths (scenes/sweeps/depths.json)
        #[arg(long)]
        depths: Option<PathBuf>,
        /// scene whose `theory` section gives the model's parameters (default: the paper's Appendix A)
        #[arg(long)]
        theory: Option<PathBuf>,
        /// folder for the report (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// only the runs named <run>_LABEL (a sweep with `labels`, e.g. cdt of scenes/sweeps/rolling_methods.json), read as <run>
        #[arg(long, conflicts_with = "labels")]
        label: Option<String>,
        /// one report a label into DIR/<label>/, and DIR/sensitivity.{md,json,png}: how Table 3 and the conclusions move from label to label
        #[arg(long, value_delimiter = ',')]
        labels: Option<Vec<String>>,
    },
    /// Find the insertion depth (and optionally the forward speed) that minimises the simulated energy per kg loaded
    Optimise {
        /// an optimised-trajectory scoop scene (e.g. scenes/optimised.json)
        scene: PathBuf,
        /// folder for the evaluations and DIR/optimise.json (finished evaluations are reused)
        #[arg(long)]
        out: PathBuf,
        /// insertion depth range in mm, e.g. 45,90 (default: the sweep range 50,90)
        #[arg(long, value_delimiter = ',', default_values_t = [50.0, 90.0])]
        l_mm: Vec<f64>,
        /// stop when the bracket is this narrow, mm
        #[arg(long, default_value_t = 4.0, value_parser = positive)]
        l_tol_mm: f64,
        /// minimise energy subject to a minimum full bucket rate (e.g. 0.5) instead of energy per kg
        #[arg(long, value_parser = fill_rate)]
        min_fill: Option<f64>,
        /// also search the forward speed over this range, m/s (e.g. 0.05,0.2), by coordinate descent
        #[arg(long, value_delimiter = ',')]
        speed: Option<Vec<f64>>,
        /// most evaluations per line search (at least 2: the search starts from two)
        #[arg(long, default_value_t = 8, value_parser = at_least::<2>)]
        max_evals: usize,
        /// with --speed: most rounds of coordinate descent (a depth line search, then a speed one)
        #[arg(long, default_value_t = 3, value_parser = at_least::<1>)]
        rounds: usize,
        /// with --speed: stop when the speed bracket is this narrow, m/s
        #[arg(long, default_value_t = 0.01, value_parser = positive)]
        speed_tol: f64,
        /// scoops per evaluation, the bucket moved across the pile by a fraction of a particle each; the objective is their mean (1 to 9)
        #[arg(long, default_value_t = 1, value_parser = replica_count)]
        replicas: usize,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
    },
    /// Find the friction coefficient at which small test piles of a pile scene's material stand at a target angle of repose (the paper's image method); writes DIR/calibration.json and DIR/calibration.png (finished piles are reused)
    Calibrate {
        /// a pile scene: its first particle group's material and sizes, its interactions, rolling model and time step
        scene: PathBuf,
        /// folder for the test piles (DIR/trials/) and the results
        #[arg(long)]
        out: PathBuf,
        /// the angle of repose to reach, deg (the paper's ore: 36.9)
        #[arg(long, value_parser = repose_angle)]
        target_repose_deg: f64,
        /// how the test piles are formed: pour (from an inlet at a back wall) or gate (a column released by lifting a gate)
        #[arg(long, default_value = "pour", value_parser = parse_test_method)]
        method: scoop::calibrate::TestMethod,
        /// the coefficient searched, of the material with itself: rolling_friction or static_friction
        #[arg(long, default_value = "rolling_friction", value_parser = parse_parameter)]
        parameter: scoop::calibrate::Parameter,
        /// the range searched, LOW,HIGH (default 0,0.5 for rolling friction, 0.2,1.2 for static)
        #[arg(long, value_delimiter = ',')]
        range: Option<Vec<f64>>,
        /// stop when a trial's mean angle is this close to the target, deg
        #[arg(long, default_value_t = 1.0, value_parser = positive)]
        tolerance_deg: f64,
        /// stop when the bracket of the coefficient is this narrow
        #[arg(long, default_value_t = 0.01, value_parser = positive)]
        resolution: f64,
        /// test piles a trial, each with its own random seed; the angle is their mean (1 to 9)
        #[arg(long, default_value_t = 2, value_parser = replica_count)]
        seeds: usize,
        /// most trials, the range's two ends included
        #[arg(long, default_value_t = 8, value_parser = at_least::<2>)]
        max_trials: usize,
        /// particles in each test pile
        #[arg(long, default_value_t = 1200, value_parser = test_pile_particles)]
        particles: u64,
        /// auto | hardware | software (default: SCOOP_ADAPTER, else auto)
        #[arg(long, value_parser = parse_adapter)]
        adapter: Option<AdapterChoice>,
    },
    /// Merge a sweep's runs (from DIR and the --from folders of other shards) into DIR/sweep.json and DIR/sweep.csv
    Merge {
        /// sweep file (JSON, see docs/sweeps.md)
        sweep: PathBuf,
        /// the results folder to merge into (runs found only in --from folders are copied here)
        #[arg(long)]
        out: PathBuf,
        /// other results folders (other shards'), searched after DIR
        #[arg(long)]
        from: Vec<PathBuf>,
    },
}

fn parse_rolling(s: &str) -> Result<scoop::engine::RollingModel, String> {
    scoop::engine::RollingModel::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = scoop::engine::RollingModel::NAMED
            .iter()
            .map(|(n, _)| *n)
            .collect();
        format!(
            "unknown rolling model {s:?}; use one of {}",
            names.join(", ")
        )
    })
}

fn parse_adapter(s: &str) -> Result<AdapterChoice, String> {
    s.parse()
        .map_err(|e: scoop::dem::EngineError| e.to_string())
}

/// A whole number of at least `MIN`.
fn at_least<const MIN: usize>(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= MIN => Ok(n),
        Ok(n) => Err(format!("{n} is below {MIN}: give at least {MIN}")),
        Err(e) => Err(format!("{e}: give a whole number of at least {MIN}")),
    }
}

/// `--replicas`: 1 to `MAX_REPLICAS` scoops an evaluation.
fn replica_count(s: &str) -> Result<usize, String> {
    let max = scoop::optimise::MAX_REPLICAS;
    match at_least::<1>(s)? {
        n if n <= max => Ok(n),
        n => Err(format!(
            "{n} is above {max}: each replica is a whole scoop; give 1 to {max} (3 halves the noise of 1 by a factor of 1.7)"
        )),
    }
}

/// `--target-repose-deg`: an angle strictly between 0 and 90 deg.
fn repose_angle(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(a) if a > 0.0 && a < 90.0 => Ok(a),
        Ok(a) => Err(format!(
            "{a}: give an angle of repose between 0 and 90 deg, e.g. 36.9"
        )),
        Err(e) => Err(format!("{e}: give an angle in degrees, e.g. 36.9")),
    }
}

fn parse_test_method(s: &str) -> Result<scoop::calibrate::TestMethod, String> {
    match s {
        "pour" => Ok(scoop::calibrate::TestMethod::Pour),
        "gate" => Ok(scoop::calibrate::TestMethod::Gate),
        _ => Err(format!("'{s}': give pour or gate")),
    }
}

fn parse_parameter(s: &str) -> Result<scoop::calibrate::Parameter, String> {
    match s {
        "rolling_friction" => Ok(scoop::calibrate::Parameter::RollingFriction),
        "static_friction" => Ok(scoop::calibrate::Parameter::StaticFriction),
        _ => Err(format!("'{s}': give rolling_friction or static_friction")),
    }
}

/// `--particles` of a test pile: enough for a face the image method can
/// fit, few enough to stay a small test.
fn test_pile_particles(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if (100..=1_000_000).contains(&n) => Ok(n),
        Ok(n) => Err(format!(
            "{n}: give 100 to 1000000 particles a test pile (default 1200)"
        )),
        Err(e) => Err(format!("{e}: give a whole number of particles, e.g. 1200")),
    }
}

/// A finite number above 0.
fn positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("{x}: give a number above 0")),
        Err(e) => Err(format!("{e}: give a number above 0")),
    }
}

/// A full bucket rate for --min-fill: in (0, 1.5] (zeta is V_w over the
/// struck capacity; a heaped load holds more than 1).
fn fill_rate(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(z) if z > 0.0 && z <= 1.5 => Ok(z),
        Ok(z) => Err(format!(
            "{z}: give a full bucket rate in (0, 1.5] (e.g. 0.5; 1 is the struck capacity)"
        )),
        Err(e) => Err(format!(
            "{e}: give a full bucket rate in (0, 1.5], e.g. 0.5"
        )),
    }
}

/// The mistakes on the command line that clap's parsers cannot see (a range
/// given HIGH,LOW, two flags that exclude each other): the subcommand's
/// name and the message.
fn check_options(command: &Command) -> Result<(), (&'static str, String)> {
    let range = |flag: &str, unit: &str, v: &[f64]| -> Result<(), String> {
        match v {
            [lo, hi] if lo.is_finite() && hi.is_finite() && *lo > 0.0 && hi > lo => Ok(()),
            [lo, hi] => Err(format!(
                "{flag} {lo},{hi}: give the range as LOW,HIGH in {unit} with 0 < LOW < HIGH"
            )),
            _ => Err(format!(
                "{flag} takes two values, LOW,HIGH in {unit} (got {})",
                v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
            )),
        }
    };
    match command {
        Command::Optimise { l_mm, speed, .. } => {
            range("--l-mm", "mm", l_mm).map_err(|m| ("optimise", m))?;
            if let Some(v) = speed {
                range("--speed", "m/s", v).map_err(|m| ("optimise", m))?;
            }
        }
        Command::Calibrate { range: Some(v), .. } => match v.as_slice() {
            [lo, hi] if lo.is_finite() && hi.is_finite() && *lo >= 0.0 && hi > lo => {}
            _ => {
                return Err((
                    "calibrate",
                    format!(
                        "--range {}: give LOW,HIGH with 0 <= LOW < HIGH, e.g. 0,0.5",
                        v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
                    ),
                ));
            }
        },
        Command::Sweep { shard, jobs, .. } if shard.is_some() && *jobs > 1 => {
            return Err((
                "sweep",
                "--jobs and --shard together: use --jobs N to run the whole sweep as N shards \
                 here, or --shard i/n to run one shard"
                    .into(),
            ));
        }
        Command::Bench {
            particles, clump, ..
        } => {
            if particles.is_empty() {
                return Err((
                    "bench",
                    "--particles needs at least one count, e.g. --particles 10000,50000".into(),
                ));
            }
            if let Some(c) = clump
                && scoop::clump::library(c).is_none()
            {
                return Err((
                    "bench",
                    format!(
                        "--clump {c}: unknown shape; the library has {}",
                        scoop::clump::library_names().join(", ")
                    ),
                ));
            }
        }
        _ => {}
    }
    Ok(())
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let cli = Cli::parse();
    // a command-line mistake exits with status 2, as clap's own do
    if let Err((name, message)) = check_options(&cli.command) {
        let mut cmd = Cli::command();
        let sub = cmd
            .find_subcommand_mut(name)
            .map(|c| c.clone().bin_name(format!("scoop {name}")));
        sub.unwrap_or(cmd)
            .error(clap::error::ErrorKind::ValueValidation, message)
            .exit();
    }
    // a bad environment variable is an error before any work
    if let Err(e) = scoop::pile::build::autosave_every() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    let result = match cli.command {
        Command::Run {
            scene,
            out,
            adapter,
            vtk,
            snapshots,
        } => {
            if is_scoop_file(&scene) {
                if vtk || snapshots {
                    log::warn!(
                        "--vtk and --snapshots apply to plain scenes; a scoop writes its snapshots at every phase change (and every snapshot_every_s)"
                    );
                }
                run_scoop(&scene, &out, adapter)
            } else {
                run(&scene, &out, adapter, vtk, snapshots)
            }
        }
        Command::Pile {
            scene,
            out,
            adapter,
        } => pile(&scene, &out, adapter),
        Command::Theory { scene, out } => theory(scene.as_deref(), &out),
        Command::Preview {
            scene,
            out,
            form_pile,
            adapter,
        } => preview_scoop(&scene, &out, form_pile, adapter),
        Command::Check { scene } => {
            if is_scoop_file(&scene) {
                check_scoop(&scene)
            } else {
                check(&scene)
            }
        }
        Command::Bench {
            particles,
            steps,
            settle,
            adapter,
            out,
            clump,
            layers,
            rolling,
        } => bench(
            &particles,
            &BenchCase {
                settle_steps: settle,
                steps,
                clump,
                height: bed_height(layers),
                rolling,
            },
            adapter,
            out.as_deref(),
        ),
        Command::BenchExport {
            particles,
            layers,
            out,
        } => bench_export(particles, bed_height(layers), &out),
        Command::Adapters => adapters(),
        Command::Sweep {
            sweep,
            out,
            shard,
            jobs,
            adapter,
        } => {
            if jobs > 1 {
                sweep_jobs_command(&sweep, &out, jobs, adapter)
            } else {
                sweep_command(&sweep, &out, shard, adapter)
            }
        }
        Command::Merge { sweep, out, from } => merge_command(&sweep, &out, &from),
        Command::Report {
            methods,
            depths,
            theory,
            out,
            label,
            labels,
        } => match labels {
            Some(labels) => sensitivity_command(
                &methods,
                depths.as_deref(),
                theory.as_deref(),
                &out,
                &labels,
            ),
            None => report_command(
                &methods,
                depths.as_deref(),
                theory.as_deref(),
                &out,
                label.as_deref(),
            )
            .map(|_| ()),
        },
        Command::Optimise {
            scene,
            out,
            l_mm,
            l_tol_mm,
            min_fill,
            speed,
            max_evals,
            rounds,
            speed_tol,
            replicas,
            adapter,
        } => optimise_command(
            &scene,
            &out,
            &l_mm,
            l_tol_mm,
            min_fill,
            (speed.as_deref(), speed_tol, rounds),
            (max_evals, replicas),
            adapter,
        ),
        Command::Calibrate {
            scene,
            out,
            target_repose_deg,
            method,
            parameter,
            range,
            tolerance_deg,
            resolution,
            seeds,
            max_trials,
            particles,
            adapter,
        } => calibrate_command(
            &scene,
            &out,
            scoop::calibrate::CalibrationOptions {
                method,
                parameter,
                target_deg: target_repose_deg,
                tolerance_deg,
                range: range.map_or(parameter.default_range(), |v| (v[0], v[1])),
                resolution,
                seeds,
                max_trials,
                particles,
            },
            adapter,
        ),
    };
    if let Err(e) = result {
        eprintln!("error: {}", render_error(&e));
        std::process::exit(1);
    }
}

/// The error and its causes, like `{e:#}`, but a cause whose text the
/// message already holds (the library's errors quote their sources) is left out.
fn render_error(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn choose_adapter(flag: Option<AdapterChoice>) -> Result<AdapterChoice> {
    match flag {
        Some(a) => Ok(a),
        None => AdapterChoice::from_env().context("SCOOP_ADAPTER"),
    }
}

fn load(path: &Path) -> Result<(scoop::scene::LoadedScene, scoop::setup::Prepared)> {
    let loaded = scoop::scene::load_scene(path)?;
    let prepared = scoop::setup::prepare(&loaded)?;
    Ok((loaded, prepared))
}

/// Whether the file is a scoop scene (a JSON object with a `trajectory`);
/// anything unreadable goes to the plain-scene loader, which explains it.
fn is_scoop_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| scoop::scooping::is_scoop_scene(&v))
}

// ---------------------------------------------------------------- scoop

fn check_scoop(path: &Path) -> Result<()> {
    let loaded = scoop::scooping::load_scoop_scene(path)?;
    let s = &loaded.scoop;
    println!(
        "scoop scene {} ({}): method {}, bucket capacity {:.4e} m3, mass {} kg, material {}",
        s.name,
        loaded.origin,
        s.trajectory.method(),
        loaded.bucket.struck_capacity_m3(),
        loaded.bucket.spec.mass_kg,
        s.bucket_material
    );
    let speeds = loaded.speeds();
    println!(
        "speeds: forward {} m/s, tilt {:.4} rad/s, lift {} m/s, ramps {} s; hold {} s after the trajectory",
        speeds.forward_m_s, speeds.tilt_rad_s, speeds.lift_m_s, speeds.ramp_s, s.hold_s
    );
    // what `scoop run` would refuse before its first step is an error here too
    let path = scoop::scooping::check_scoop_path(&loaded)?;
    match &path {
        None => println!(
            "pile scene {} (hash {}); checkpoint {} missing: `scoop run` forms the pile first (into {}), \
             and checks the path on it then",
            loaded.pile.origin,
            loaded.pile.source_hash,
            loaded.checkpoint.display(),
            scoop::scooping::formation_dir(&loaded.checkpoint).display()
        ),
        Some(p) => {
            println!(
                "pile scene {} (hash {}); checkpoint {}: {} particles at t = {:.4} s",
                loaded.pile.origin,
                loaded.pile.source_hash,
                loaded.checkpoint.display(),
                p.pile_particles,
                p.pile_time_s
            );
            let g = &p.pile_geometry;
            println!(
                "path on it: {} phases, {:.3} s; pile toe at x = {:.4} m, slope {:.1} deg, crest {:.3} m; \
                 bucket top speed {:.3} m/s",
                p.phases,
                p.duration_s,
                g.toe_x_m,
                g.repose_deg,
                g.crest_height_m,
                p.bucket_top_speed_m_s
            );
            println!(
                "plough check: the plates drive through {:.2} cm2 of ore the lip has not cut{}",
                p.plough.area_m2 * 1e4,
                p.plough
                    .worst_phase
                    .as_ref()
                    .map_or(String::new(), |w| format!(" (most in phase {w})"))
            );
        }
    }
    println!("ok");
    Ok(())
}

fn run_scoop(scene: &Path, out: &Path, adapter: Option<AdapterChoice>) -> Result<()> {
    let loaded = scoop::scooping::load_scoop_scene(scene)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    log::info!(
        "scoop '{}' ({}) on {}, into {}",
        loaded.scoop.name,
        loaded.scoop.trajectory.method(),
        ctx.describe(),
        out.display()
    );
    let pile_bar: std::cell::RefCell<Option<Reporter>> = std::cell::RefCell::new(None);
    let mut bar: Option<Reporter> = None;
    let pile_total = (loaded.pile.scene.time.duration_s
        + loaded
            .pile
            .scene
            .pile
            .cut
            .as_ref()
            .map_or(0.0, |c| c.relax_max_s))
        / loaded.pile.scene.time_step_s().unwrap_or(1.0);
    let pile_dt = loaded.pile.scene.time_step_s().unwrap_or(1.0);
    let summary = scoop::scooping::run_scoop(
        &ctx,
        &loaded,
        out,
        |t, ke| {
            pile_bar
                .borrow_mut()
                .get_or_insert_with(|| Reporter::new(pile_total.ceil() as u64))
                .update((t / pile_dt).round() as u64, t, ke);
        },
        |p| {
            if let Some(b) = pile_bar.borrow_mut().take() {
                b.finish();
            }
            bar.get_or_insert_with(|| Reporter::new(p.total_steps))
                .update_phase(p.done_steps, p.t_s, p.phase);
        },
    );
    if let Some(b) = bar {
        b.finish();
    }
    let summary = summary?;
    println!(
        "{}: V_w = {:.3e} m3, zeta = {:.1} %, t_w = {:.2} s, f_max = {:.2} N, zeta_bar = {:.2} %/s, energy = {:.3} J; \
         {} particles, {} steps in {:.0} s on {}; wrote {}",
        summary.method,
        summary.v_w_m3,
        100.0 * summary.full_bucket_rate,
        summary.t_w_s,
        summary.f_max_n,
        100.0 * summary.full_bucket_rate_per_s,
        summary.energy_j,
        summary.particles,
        summary.steps,
        summary.wall_s,
        ctx.describe(),
        out.join("summary.json").display()
    );
    Ok(())
}

fn preview_scoop(
    scene: &Path,
    out: &Path,
    form_pile: bool,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    let loaded = scoop::scooping::load_scoop_scene(scene)?;
    if !form_pile {
        // before any adapter: a missing or unusable checkpoint is refused
        scoop::scooping::check_scoop_path(&loaded)?.ok_or_else(|| {
            anyhow::anyhow!(
                "no pile checkpoint at {}: form it first (`scoop pile {} --out DIR`, with pile.checkpoint set to \
                 DIR/{}; or `scoop run` of this scene), or pass --form-pile to form it now (minutes)",
                loaded.checkpoint.display(),
                loaded.pile.origin,
                loaded.pile.scene.pile.checkpoint
            )
        })?;
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let doc = scoop::scooping::preview_scoop(&ctx, &loaded, out, form_pile, |_, _| {})?;
    let phases = doc.trajectory.phases.len();
    println!(
        "{}: {} phases, {:.3} s, bucket top speed {:.3} m/s, start lip at ({:.4}, {:.4}) m, ploughs {:.2} cm2; wrote {} and {}",
        doc.method,
        phases,
        doc.trajectory.duration_s,
        doc.bucket_top_speed_m_s,
        doc.start_lip_m[0],
        doc.start_lip_m[1],
        doc.plough_area_m2 * 1e4,
        out.join("preview.png").display(),
        out.join("path.json").display()
    );
    Ok(())
}

// ---------------------------------------------------------------- check

fn check(path: &Path) -> Result<()> {
    let (loaded, prepared) = load(path)?;
    // as `scoop theory` reads it
    let theory =
        scoop::output::theory::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?;
    let s = &loaded.scene;
    let setup = &prepared.setup;
    let intervals = prepared.steps.div_ceil(prepared.output_steps);
    println!(
        "scene {} ({}), hash {}",
        s.name,
        path.display(),
        loaded.source_hash
    );
    println!(
        "particles {} (radius {:.3e} to {:.3e} m)",
        setup.particles.len(),
        setup
            .particles
            .iter()
            .map(|p| p.radius)
            .fold(f64::INFINITY, f64::min),
        setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max)
    );
    if !setup.clumps.is_empty() {
        println!(
            "clumps {} (their components are the particles above)",
            setup.clumps.len()
        );
    }
    if let Some(last) = setup.release_s.last() {
        let later = setup.release_s.iter().filter(|&&t| t > 0.0).count();
        let mut waves: Vec<f64> = setup.release_s.clone();
        waves.dedup();
        println!(
            "poured: {later} of them enter after t = 0, in {} waves, the last at {last:.3} s",
            waves.len()
        );
    }
    let rayleigh = s.rayleigh_time_s().unwrap_or(f64::NAN);
    println!(
        "dt {:.3e} s ({:.3} of the Rayleigh time {:.3e} s), {} steps = {} s, output every {} steps ({} intervals)",
        prepared.dt,
        prepared.dt / rayleigh,
        rayleigh,
        prepared.steps,
        s.time.duration_s,
        prepared.output_steps,
        intervals
    );
    println!(
        "materials: {}",
        s.materials
            .iter()
            .map(|m| format!(
                "{} (rho {} kg/m3, G {:.3e} Pa, nu {})",
                m.name, m.density_kg_m3, m.shear_modulus_pa, m.poisson_ratio
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut walls: Vec<String> = s
        .planes
        .iter()
        .map(|p| format!("plane {} ({})", p.name, p.material))
        .collect();
    walls.extend(
        setup
            .meshes
            .iter()
            .map(|m| format!("mesh {} ({} triangles)", m.name, m.triangles.len())),
    );
    println!(
        "walls: {}",
        if walls.is_empty() {
            "none".to_string()
        } else {
            walls.join(", ")
        }
    );
    println!(
        "domain {:?} to {:?} m, skin {:.3e} m, max_neighbours {}, rolling {:?}",
        s.domain.min_m, s.domain.max_m, setup.skin, setup.max_neighbours, setup.rolling
    );
    println!(
        "theory: {} (beta {} deg, width {} m, capacity {:.3e} m3, K0 {})",
        if s.theory.is_some() {
            "the scene's parameters"
        } else {
            "the paper's Appendix A"
        },
        theory.beta_deg,
        theory.width_m,
        theory.capacity_m3,
        theory.k0
    );
    println!("ok");
    Ok(())
}

// ---------------------------------------------------------------- run

/// An interval reporter: a progress bar on a terminal, log lines otherwise.
enum Reporter {
    Bar(indicatif::ProgressBar),
    Log { total: u64, next_tenth: u64 },
}

impl Reporter {
    fn new(total: u64) -> Self {
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:24}] {pos}/{len} steps, eta {eta}, {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            Reporter::Bar(bar)
        } else {
            Reporter::Log {
                total,
                next_tenth: 1,
            }
        }
    }

    fn update(&mut self, done: u64, t: f64, energy: f64) {
        self.report(
            done,
            &format!("t = {t:.4} s"),
            &format!("mean kinetic energy {energy:.3e} J"),
        );
    }

    /// Like `update`, with the scoop's phase in place of the kinetic energy.
    fn update_phase(&mut self, done: u64, t: f64, phase: &str) {
        self.report(done, &format!("t = {t:.3} s, {phase}"), "");
    }

    /// The bar's position and message; on a log, a line every tenth of the
    /// run with the message and `extra`.
    fn report(&mut self, done: u64, message: &str, extra: &str) {
        match self {
            Reporter::Bar(bar) => {
                bar.set_message(message.to_string());
                bar.set_position(done);
            }
            Reporter::Log { total, next_tenth } => {
                if done * 10 >= *next_tenth * *total {
                    let sep = if extra.is_empty() { "" } else { ", " };
                    log::info!(
                        "{:3.0} %: step {done}/{total}, {message}{sep}{extra}",
                        100.0 * done as f64 / *total as f64
                    );
                    *next_tenth = (done * 10 / *total) + 1;
                }
            }
        }
    }

    fn finish(&self) {
        if let Reporter::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}

fn theory(scene: Option<&Path>, out: &Path) -> Result<()> {
    let params = match scene {
        Some(path) => {
            let loaded = scoop::scene::load_scene(path)?;
            scoop::output::theory::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?
        }
        None => scoop::theory::TheoryParams::default(),
    };
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder '{}'", out.display()))?;
    let record = scoop::output::theory::write_theory(&params, out)?;
    let kind = |k: scoop::theory::StationaryKind| match k {
        scoop::theory::StationaryKind::Min => "min",
        scoop::theory::StationaryKind::Max => "max",
        scoop::theory::StationaryKind::Inflection => "inflection",
    };
    println!(
        "omega = {:.4} deg; stationary points (mm): {}; l_opt = {:.1} mm (paper: 28.1 and 115.0 mm); wrote {}",
        record.omega_deg,
        record
            .stationary_points_mm
            .iter()
            .map(|s| format!("{:.1} ({})", s.l_mm, kind(s.kind)))
            .collect::<Vec<_>>()
            .join(", "),
        record.l_opt_mm,
        out.join("theory.json").display()
    );
    Ok(())
}

fn pile(scene: &Path, out: &Path, adapter: Option<AdapterChoice>) -> Result<()> {
    let (loaded, prepared) = load(scene)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let total = prepared.steps;
    let dt = prepared.dt;
    drop(prepared);
    log::info!(
        "forming pile '{}' on {} (at most {:.2} s, {total} steps), into {}",
        loaded.scene.name,
        ctx.describe(),
        loaded.scene.time.duration_s,
        out.display()
    );
    let mut reporter = Reporter::new(total);
    let report = scoop::pile::build::form_pile(&ctx, &loaded, out, |t, ke| {
        reporter.update(((t / dt).round() as u64).min(total), t, ke)
    });
    reporter.finish();
    let report = report?;
    let f = &report.formation;
    log::info!(
        "{} at t = {:.3} s: {} particles, mean kinetic energy {:.3e} J, angle of repose (profile) {}, bulk density {}; wrote {} and {}",
        if f.settled { "settled" } else { "NOT settled" },
        f.time_s,
        f.particles.len(),
        f.mean_kinetic_energy_j,
        report
            .angle_profile_deg
            .map_or("n/a".into(), |a| format!("{a:.1} deg")),
        report
            .bulk_density_kg_m3
            .map_or("n/a".into(), |d| format!("{d:.0} kg/m3")),
        report.checkpoint.display(),
        out.join("pile.json").display()
    );
    if !f.settled {
        anyhow::bail!(
            "the pile did not settle within time.duration_s = {} s (mean kinetic energy {:.3e} J per particle, threshold {:.3e} J); \
             the checkpoint holds the state reached: lengthen time.duration_s or raise pile.settle_kinetic_energy_j",
            loaded.scene.time.duration_s,
            f.mean_kinetic_energy_j,
            loaded.scene.pile.settle_kinetic_energy_j
        );
    }
    Ok(())
}

fn run(
    scene: &Path,
    out: &Path,
    adapter: Option<AdapterChoice>,
    vtk: bool,
    snapshots: bool,
) -> Result<()> {
    let (loaded, prepared) = load(scene)?;
    let choice = choose_adapter(adapter)?;
    // the adapter first: a refusal there leaves no folder behind
    let ctx = GpuContext::new(choice)?;
    let mut reporter = Reporter::new(prepared.steps);
    let result = scoop::simulation::run_scene(
        &ctx,
        &loaded,
        prepared,
        out,
        scoop::simulation::IntervalExtras { vtk, snapshots },
        |p| reporter.update(p.done_steps, p.t_s, p.mean_kinetic_energy_j),
    );
    reporter.finish();
    result?;
    Ok(())
}

// ---------------------------------------------------------------- bench

fn bed_height(layers: Option<u32>) -> BedHeight {
    layers.map_or(BedHeight::HalfWidth, BedHeight::Layers)
}

fn bench(
    particles: &[u32],
    case: &BenchCase,
    adapter: Option<AdapterChoice>,
    out: Option<&Path>,
) -> Result<()> {
    // the adapter first: one that cannot be had leaves no folder behind
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    if let Some(parent) = out.and_then(Path::parent)
        && !parent.as_os_str().is_empty()
    {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create the folder '{}'", parent.display()))?;
    }
    let mut results = Vec::new();
    for &n in particles {
        let r = run_bench(&ctx, n, case).with_context(|| format!("benchmark of {n} particles"))?;
        let lines = [Some(r.to_string()), r.profile_line()];
        results.push(r);
        // The file first: a reader that closes stdout early (`| head -1`)
        // must not cost the case its record.
        if let Some(path) = out {
            let doc = scoop::bench::BenchFile {
                scoop_version: env!("CARGO_PKG_VERSION"),
                adapter: ctx.describe(),
                results: &results,
            };
            scoop::output::write_record_atomic(path, &doc)?;
        }
        for line in lines.into_iter().flatten() {
            println!("{line}");
        }
    }
    Ok(())
}

fn bench_export(particles: u32, height: BedHeight, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder '{}'", out.display()))?;
    let setup = scoop::bench::bed_setup_with(particles, 1, height);
    let (data, params) = scoop::bench::liggghts_files(&setup);
    write_atomic(&out.join("bed.data"), data.as_bytes())?;
    write_atomic(&out.join("params.in"), params.as_bytes())?;
    log::info!(
        "wrote the {particles}-sphere bed (dt {:.4e} s, skin {:.3e} m) to {}/bed.data and params.in",
        setup.dt,
        setup.skin,
        out.display()
    );
    Ok(())
}

// ---------------------------------------------------------------- adapters

fn adapters() -> Result<()> {
    let instance = scoop::gpu::context::instance(wgpu::InstanceFlags::default())?;
    let found = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if found.is_empty() {
        return Err(scoop::gpu::context::no_adapter_error("usable", &found).into());
    }
    for a in &found {
        let i = a.get_info();
        println!(
            "{} ({:?}, {:?}), driver {} {}",
            i.name, i.backend, i.device_type, i.driver, i.driver_info
        );
    }
    let choice = choose_adapter(None)?;
    let ctx = GpuContext::new(choice)?;
    println!("chosen ({choice:?}): {}", ctx.describe());
    Ok(())
}

// ---------------------------------------------------------------- sweep

fn parse_shard(s: &str) -> Result<scoop::sweep::Shard, String> {
    scoop::sweep::Shard::parse(s).map_err(|e| e.to_string())
}

/// A step bar for one run under the sweep's bar (terminal only).
fn sweep_step_bar(multi: &indicatif::MultiProgress, total: u64) -> Reporter {
    let bar = multi.add(indicatif::ProgressBar::new(total));
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:24}] {pos}/{len} steps, eta {eta}, {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    Reporter::Bar(bar)
}

/// The one-line account of a merged record.
fn sweep_record_line(r: &scoop::sweep::SweepRecord) -> String {
    use scoop::sweep::RunStatus;
    let num = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let value = match &r.varied_path {
        Some(path) if !r.value.is_null() => format!(" ({path} = {})", r.value),
        _ => String::new(),
    };
    match r.status {
        RunStatus::Done => format!(
            "{}{value}: {}, V_w = {:.3e} m3, zeta = {:.1} %, t_w = {:.2} s, f_max = {:.2} N, zeta_bar = {:.2} %/s, energy = {:.3} J, {:.0} s",
            r.name,
            r.method.as_deref().unwrap_or("?"),
            num(r.v_w_m3),
            100.0 * num(r.full_bucket_rate),
            num(r.t_w_s),
            num(r.f_max_n),
            100.0 * num(r.full_bucket_rate_per_s),
            num(r.energy_j),
            num(r.wall_s)
        ),
        RunStatus::Failed => format!(
            "{}{value}: FAILED: {}",
            r.name,
            r.error.as_deref().unwrap_or("?")
        ),
        RunStatus::Missing => format!("{}{value}: missing (not run yet)", r.name),
    }
}

/// A named run's replicas: `mean +- standard error` of the key numbers.
fn sweep_group_line(g: &scoop::sweep::GroupRecord) -> String {
    let pm = |m: scoop::sweep::GroupMean, scale: f64, digits: usize| match (m.mean, m.error) {
        (Some(m), Some(e)) => format!("{:.digits$} +- {:.digits$}", scale * m, scale * e),
        (Some(m), None) => format!("{:.digits$}", scale * m),
        _ => "n/a".into(),
    };
    let [v_w, zeta, t_w, f_max, zeta_bar, energy, ..] = g.measures().map(|(_, m)| m);
    format!(
        "{} ({} of {} replicas done): V_w = {} cm3, zeta = {} %, t_w = {} s, f_max = {} N, zeta_bar = {} %/s, energy = {} J",
        g.name,
        g.done,
        g.replicas,
        pm(v_w, 1e6, 1),
        pm(zeta, 100.0, 1),
        pm(t_w, 1.0, 2),
        pm(f_max, 1.0, 1),
        pm(zeta_bar, 100.0, 2),
        pm(energy, 1.0, 3),
    )
}

fn sweep_command(
    path: &Path,
    out: &Path,
    shard: Option<scoop::sweep::Shard>,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    use scoop::sweep::{RunAction, RunOutcome, RunProgress};
    let sweep = scoop::sweep::load_sweep(path)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let n_runs = sweep.shard_runs(shard).len();
    log::info!(
        "sweep '{}' on {}: {n_runs} runs{}, into {}",
        sweep.name,
        ctx.describe(),
        shard.map_or(String::new(), |s| format!(
            " (shard {s} of {} runs)",
            sweep.runs.len()
        )),
        out.display()
    );
    let multi = std::io::stderr()
        .is_terminal()
        .then(indicatif::MultiProgress::new);
    let runs_bar = multi.as_ref().map(|m| {
        let bar = m.add(indicatif::ProgressBar::new(n_runs as u64));
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:24}] {pos}/{len} runs, {msg}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    });
    // (the run's step reporter, the pile's) for the run in progress
    let bars: std::cell::RefCell<(Option<Reporter>, Option<Reporter>)> =
        std::cell::RefCell::new((None, None));
    let close = |slot: &mut Option<Reporter>| {
        if let Some(b) = slot.take() {
            b.finish();
        }
    };
    let current: std::cell::Cell<Option<(f64, f64)>> = std::cell::Cell::new(None);
    let result = scoop::sweep::run_sweep(
        &ctx,
        &sweep,
        out,
        shard,
        |start| {
            let mut b = bars.borrow_mut();
            close(&mut b.0);
            close(&mut b.1);
            let pile = &start.run.loaded.pile.scene;
            let dt = pile.time_step_s().unwrap_or(1.0);
            let total =
                pile.time.duration_s + pile.pile.cut.as_ref().map_or(0.0, |c| c.relax_max_s);
            current.set(Some((dt, total / dt)));
            let what = match start.action {
                RunAction::Skip => "done before, skipped",
                RunAction::Run => "running",
                RunAction::Rerun => "scene changed, running again",
            };
            match &runs_bar {
                Some(bar) => {
                    bar.set_position(start.position as u64 - 1);
                    bar.set_message(format!("{}: {what}", start.run.name));
                }
                None => log::info!(
                    "run {}/{}: {} ({what})",
                    start.position,
                    start.of,
                    start.run.name
                ),
            }
        },
        |p| {
            let mut b = bars.borrow_mut();
            let new = |total: u64| match &multi {
                Some(m) => sweep_step_bar(m, total),
                None => Reporter::new(total),
            };
            match p {
                RunProgress::Pile {
                    t_s,
                    mean_kinetic_energy_j,
                } => {
                    let (dt, total) = current.get().unwrap_or((1.0, 1.0));
                    b.1.get_or_insert_with(|| new(total.ceil() as u64)).update(
                        (t_s / dt).round() as u64,
                        *t_s,
                        *mean_kinetic_energy_j,
                    );
                }
                RunProgress::Scoop(s) => {
                    close(&mut b.1);
                    b.0.get_or_insert_with(|| new(s.total_steps)).update_phase(
                        s.done_steps,
                        s.t_s,
                        s.phase,
                    );
                }
            }
        },
    );
    {
        let mut b = bars.borrow_mut();
        close(&mut b.0);
        close(&mut b.1);
    }
    if let Some(bar) = &runs_bar {
        bar.finish_and_clear();
    }
    let result = result?;
    match &result.merged {
        Some(doc) => {
            for r in &doc.records {
                let skipped = result
                    .outcomes
                    .iter()
                    .any(|(name, o)| &r.name == name && matches!(o, RunOutcome::Skipped(_)));
                let mark = if skipped { " [done before]" } else { "" };
                println!("{}{mark}", sweep_record_line(r));
            }
            println!(
                "wrote {} and {}",
                out.join("sweep.json").display(),
                out.join("sweep.csv").display()
            );
        }
        None => {
            for (name, outcome) in &result.outcomes {
                match outcome {
                    RunOutcome::Done(s) | RunOutcome::Skipped(s) => {
                        let run = sweep.runs.iter().find(|r| &r.name == name);
                        let record = match run {
                            Some(run) => scoop::sweep::SweepRecord::of(
                                run,
                                scoop::sweep::RunStatus::Done,
                                Some(s),
                                None,
                            ),
                            None => continue,
                        };
                        let skipped = if matches!(outcome, RunOutcome::Skipped(_)) {
                            " [done before]"
                        } else {
                            ""
                        };
                        println!("{}{skipped}", sweep_record_line(&record));
                    }
                    RunOutcome::Failed(m) => println!("{name}: FAILED: {m}"),
                }
            }
            println!(
                "shard {} done: merge the shards with `scoop merge {} --out DIR --from OTHER_DIR ...`",
                result.shard.map_or("?".into(), |s| s.to_string()),
                path.display()
            );
        }
    }
    println!(
        "{} ran, {} skipped (done before), {} failed",
        result.ran(),
        result.skipped(),
        result.failed()
    );
    if let Some(e) = result.error() {
        return Err(e.into());
    }
    Ok(())
}

/// `scoop sweep --jobs N`: the piles first (in this process, all threads),
/// then N `scoop sweep --shard k/N` children side by side, then the merge.
/// On a CPU adapter one lavapipe thread per process does more work in all
/// than one process with every thread (docs/performance.md).
fn sweep_jobs_command(
    path: &Path,
    out: &Path,
    jobs: usize,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    if jobs > sweep.runs.len() {
        log::info!(
            "--jobs {jobs} for {} runs: {} shards",
            sweep.runs.len(),
            sweep.runs.len()
        );
    }
    let jobs = jobs.min(sweep.runs.len()).max(1);
    // Shards of an earlier `--jobs` still running (its parent killed): found
    // before their logs are reopened and their runs started a second time.
    for k in 1..=jobs {
        if let Some((pid, lock)) =
            scoop::sweep::lock::holder(out, Some(scoop::sweep::Shard::new(k, jobs)?))
        {
            anyhow::bail!(
                "runs of this sweep are already running into '{}' (process {pid}, lock {}): wait for \
                 it to end or stop it (kill {pid}), then run this again; finished runs are kept",
                out.display(),
                lock.display()
            );
        }
    }
    {
        let ctx = GpuContext::new(choose_adapter(adapter)?)?;
        let formed = scoop::sweep::ensure_piles(&ctx, &sweep, |t, ke| {
            log::info!("pile: t = {t:.3} s, mean kinetic energy {ke:.3e} J")
        })?;
        log::info!("sweep '{}': {formed} piles formed first", sweep.name);
    }
    let logs = out.join("jobs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating '{}'", logs.display()))?;
    let exe = std::env::current_exe().context("finding the scoop executable")?;
    let mut children = Vec::with_capacity(jobs);
    for k in 1..=jobs {
        let log_path = logs.join(format!("shard_{k}_of_{jobs}.log"));
        let log_file = std::fs::File::create(&log_path)
            .with_context(|| format!("creating '{}'", log_path.display()))?;
        let mut c = std::process::Command::new(&exe);
        c.arg("sweep")
            .arg(path)
            .arg("--out")
            .arg(out)
            .arg("--shard")
            .arg(format!("{k}/{jobs}"))
            .env(
                scoop::sweep::JOBS_PARENT_ENV,
                std::process::id().to_string(),
            )
            .stdout(log_file.try_clone()?)
            .stderr(log_file);
        if let Some(a) = adapter {
            c.arg("--adapter").arg(a.to_string());
        }
        // 0: lavapipe runs each dispatch on its own queue thread, with no
        // hand-off to a worker (about 8 us a dispatch against 13 with one
        // worker: 4% of a scoop of the default pile).
        if std::env::var_os("LP_NUM_THREADS").is_none() {
            c.env("LP_NUM_THREADS", "0");
        }
        let child = c
            .spawn()
            .with_context(|| format!("starting shard {k}/{jobs} ({})", exe.display()))?;
        log::info!(
            "shard {k}/{jobs}: process {}, log {}",
            child.id(),
            log_path.display()
        );
        children.push((k, log_path, child));
    }
    let mut failed = Vec::new();
    for (k, log_path, mut child) in children {
        let status = child.wait()?;
        if !status.success() {
            log::error!(
                "shard {k}/{jobs} ended with {status}: see {}",
                log_path.display()
            );
            failed.push(k);
        }
    }
    // Whatever finished is merged (a failed run leaves its error.json).
    merge_command(path, out, &[])?;
    if !failed.is_empty() {
        anyhow::bail!(
            "shards {failed:?} of {jobs} ended with an error (a failed run, or the shard itself): \
             see their logs in '{}'; \
             run the same command again to finish the sweep (finished runs are kept)",
            logs.display()
        );
    }
    Ok(())
}

fn merge_command(path: &Path, out: &Path, from: &[PathBuf]) -> Result<()> {
    let sweep = scoop::sweep::load_sweep(path)?;
    let report = scoop::sweep::merge(&sweep, out, from)?;
    for r in &report.document.records {
        println!("{}", sweep_record_line(r));
    }
    if sweep.replicas > 1 {
        println!("mean +- standard error of the mean over each run's replicas:");
        for g in &report.document.groups {
            println!("{}", sweep_group_line(g));
        }
    }
    println!(
        "{} runs: {} done, {} failed, {} missing ({} copied in); wrote {} and {}",
        report.document.records.len(),
        report.done,
        report.failed,
        report.missing,
        report.copied,
        out.join("sweep.json").display(),
        out.join("sweep.csv").display()
    );
    Ok(())
}

// ---------------------------------------------------------------- report

fn report_command(
    methods: &Path,
    depths: Option<&Path>,
    theory: Option<&Path>,
    out: &Path,
    label: Option<&str>,
) -> Result<serde_json::Value> {
    let params = match theory {
        Some(path) => {
            let loaded = scoop::scene::load_scene(path)?;
            scoop::output::theory::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?
        }
        None => scoop::theory::TheoryParams::default(),
    };
    let m = scoop::report::read_groups(methods).with_context(|| {
        format!(
            "reading the method runs under '{}' (the --out folder of `scoop sweep scenes/sweeps/methods.json`)",
            methods.display()
        )
    })?;
    let d = match depths {
        Some(p) => scoop::report::read_groups(p).with_context(|| {
            format!(
                "reading the insertion-depth runs under '{}' (the --out folder of `scoop sweep \
                 scenes/sweeps/depths.json`)",
                p.display()
            )
        })?,
        None => Vec::new(),
    };
    if m.is_empty() {
        anyhow::bail!(
            "no finished run under '{}' (a run is a folder with a summary.json): run `scoop sweep \
             scenes/sweeps/methods.json --out {}` first, or give the folder it wrote",
            methods.join("runs").display(),
            methods.display()
        );
    }
    let (m, d) = match label {
        Some(label) => (
            scoop::report::with_label(m, label, methods)?,
            match depths {
                Some(p) => scoop::report::with_label(d, label, p)?,
                None => d,
            },
        ),
        None => (m, d),
    };
    let report = scoop::report::write_report(&m, &d, &params, out)?;
    for c in scoop::report::sensitivity::ReportParts::from_report(&report)?.conclusions {
        println!("{}: {} ({})", c.claim, c.verdict(), c.evidence);
    }
    println!("wrote {}", out.join("report.md").display());
    Ok(report)
}

/// `scoop report --labels`: a report a label, then their comparison.
fn sensitivity_command(
    methods: &Path,
    depths: Option<&Path>,
    theory: Option<&Path>,
    out: &Path,
    labels: &[String],
) -> Result<()> {
    if labels.is_empty() || labels.iter().any(|l| l.trim().is_empty()) {
        anyhow::bail!("--labels needs names, e.g. --labels none,cdt");
    }
    let groups = scoop::report::read_groups(methods)?;
    let mut parts = Vec::new();
    for label in labels {
        // a label whose every run failed (no pile it can start on, say) is
        // a column of dashes, said so, not the end of the comparison
        if let Err(e) = scoop::report::with_label(groups.clone(), label, methods) {
            log::warn!("label {label}: {e}; its column stays empty");
            parts.push(scoop::report::sensitivity::ReportParts {
                table3: Vec::new(),
                conclusions: Vec::new(),
            });
            continue;
        }
        println!("label {label}:");
        let report = report_command(methods, depths, theory, &out.join(label), Some(label))?;
        parts.push(scoop::report::sensitivity::ReportParts::from_report(
            &report,
        )?);
    }
    scoop::report::sensitivity::write_sensitivity(labels, &parts, out)?;
    println!("wrote {}", out.join("sensitivity.md").display());
    Ok(())
}

// ---------------------------------------------------------------- optimise

#[allow(clippy::too_many_arguments)]
fn optimise_command(
    scene: &Path,
    out: &Path,
    l_mm: &[f64],
    l_tol_mm: f64,
    min_fill: Option<f64>,
    (speed, speed_tol, rounds): (Option<&[f64]>, f64, usize),
    (max_evals, replicas): (usize, usize),
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    // the options were checked by clap and check_options
    let loaded = scoop::scooping::load_scoop_scene(scene)?;
    let (lo, hi) = (l_mm[0] / 1000.0, l_mm[1] / 1000.0);
    let speed_range = speed.map(|v| (v[0], v[1]));
    let options = scoop::optimise::OptimiseOptions {
        objective: match min_fill {
            Some(min_fill) => scoop::optimise::Objective::EnergyWithMinFill { min_fill },
            None => scoop::optimise::Objective::EnergyPerMass,
        },
        l_range: (lo, hi),
        l_tol: l_tol_mm / 1000.0,
        speed_range,
        speed_tol,
        max_evals,
        rounds,
        replicas,
    };
    // refuse a scene of another method before opening the GPU
    scoop::optimise::variant(&loaded, lo, None)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let result = scoop::optimise::optimise_scoop(&ctx, &loaded, &options, out, |k, l, v| {
        log::info!(
            "evaluation {k}: l = {:.2} mm{}",
            1000.0 * l,
            v.map_or(String::new(), |v| format!(", forward speed {v:.3} m/s"))
        );
    })?;
    let optimum = result
        .optimum
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the search ended without an optimum"))?;
    println!(
        "optimum: l = {:.1} mm{} (objective {:.4}{}) after {} evaluations; the theory's optimum (paper's parameters) is {:.1} mm; wrote {}",
        1000.0 * optimum.l_opt_m,
        optimum
            .forward_m_s_opt
            .map_or(String::new(), |v| format!(", forward speed {v:.3} m/s")),
        optimum.objective_opt,
        optimum
            .objective_opt_error
            .map_or(String::new(), |e| format!(
                " +- {e:.4} over {replicas} replicas"
            )),
        result.evaluations.len(),
        1000.0 * optimum.theory_l_opt_m.unwrap_or(f64::NAN),
        out.join("optimise.json").display()
    );
    if let Some(r) = &optimum.optimum_resolution
        && let (Some(e), Some(resolved)) = (r.difference_error, r.resolved)
    {
        println!(
            "the runner-up, l = {:.1} mm, is worse by {:.4} +- {e:.4}: the optimum is {}",
            1000.0 * r.runner_up.l_m,
            r.difference,
            if resolved {
                "resolved (more than twice the error)"
            } else {
                "NOT resolved from it (within twice the error: more replicas, or finer particles)"
            }
        );
    }
    Ok(())
}

fn calibrate_command(
    scene: &Path,
    out: &Path,
    options: scoop::calibrate::CalibrationOptions,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    let loaded = scoop::scene::load_scene(scene)?;
    // every test scene the search can make is checked before the adapter
    // (built and prepared: the time step is checked against the test's fall)
    for value in [options.range.0, options.range.1] {
        let test = scoop::calibrate::test_scene(&loaded, &options, value, 1)?;
        scoop::setup::prepare(&test)?;
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder '{}'", out.display()))?;
    let record = scoop::calibrate::calibrate(&ctx, &loaded, &options, out, |value, seed| {
        log::info!(
            "test pile: {} = {value:.4}, seed {seed}",
            options.parameter.name()
        );
    })?;
    let r = record
        .result
        .as_ref()
        .expect("a finished calibration has a result");
    println!(
        "{}: {} = {:.4} gives {:.2}{} deg (target {:.1} +- {:.1}){}; {}; {} trials; wrote {}",
        if r.converged {
            "calibrated"
        } else {
            "NOT calibrated"
        },
        options.parameter.name(),
        r.chosen.value,
        r.chosen.mean_deg,
        r.chosen
            .sem_deg
            .map_or(String::new(), |e| format!(" +- {e:.2}")),
        options.target_deg,
        options.tolerance_deg,
        r.interpolated_value
            .map_or(String::new(), |x| format!(", interpolated {x:.4}")),
        r.reason,
        record.trials.len(),
        out.join("calibration.json").display()
    );
    if !r.converged {
        anyhow::bail!(
            "the calibration did not reach the target within the tolerance ({}); what it found is in {}",
            r.reason,
            out.join("calibration.json").display()
        );
    }
    Ok(())
}
