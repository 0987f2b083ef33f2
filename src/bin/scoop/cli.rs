//! The command line: the commands, their arguments and the checks of
//! their values that clap cannot make.

use super::*;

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
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        /// also write ParaView files: a scoop's DIR/scoop.pvd with DIR/vtk/{particles,walls}_NNNNNN.vtp (binary VTK XML) every --vtk-every s; a plain scene's DIR/vtk/step_NNNNNNNN_{particles,walls}.vtk at every output interval
        #[arg(long)]
        vtk: bool,
        /// a scoop's ParaView frame interval, s (default: its output_interval_s)
        #[arg(long, requires = "vtk")]
        vtk_every: Option<f64>,
        /// also write a cross-section DIR/snapshots/t_NNNNNNNN.png at every output interval
        #[arg(long)]
        snapshots: bool,
        /// a scoop without its animated cross-section DIR/scoop.gif (made by default: the scene's `animation`)
        #[arg(long)]
        no_animation: bool,
        /// a scoop scene as a replica group: K scoops (2 to 9), the bucket moved across the pile between them, into DIR/runs/<name>/ with DIR/sweep.{json,csv} and each quantity's mean and standard error, as a sweep with "replicas": K writes them (resumable the same way)
        #[arg(long, value_name = "K", value_parser = group_size, conflicts_with_all = ["vtk", "snapshots"])]
        replicas: Option<usize>,
        /// with --replicas: the group's scoops side by side in one engine, K at a time (each run's files as alone; without K, a number chosen from the adapter)
        #[arg(long, value_name = "K", num_args = 0..=1, value_parser = world_count, requires = "replicas")]
        batch: Option<Option<usize>>,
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
    /// Load and check a scene, a scoop scene or a sweep file (every run) without running it
    Check {
        /// scene, scoop scene or sweep file (JSON: docs/scenes.md, docs/scoop.md, docs/sweeps.md)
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
        /// no run makes its animated cross-section (scoop.gif): a sweep's results are the same without
        #[arg(long)]
        no_animation: bool,
        /// run K scoops at once side by side in one engine, a finished one's world taking the next
        /// run (each run's files as alone); without K, a number chosen from the adapter (said in
        /// the log); with --jobs or --shard, in each shard
        #[arg(long, value_name = "K", num_args = 0..=1, value_parser = world_count)]
        batch: Option<Option<usize>>,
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
    /// The particle-size study: the same sweep run at several particle sizes (one results folder a size, e.g. of scenes/convergence/sweep_r6.json and sweep_r4p5.json); writes DIR/convergence.{json,md,png}: each run's f_max, energy, fill and energy per kg against bucket width over particle diameter, and from which size each stops moving beyond its error
    Convergence {
        /// the results folders, one a particle size (at least two)
        #[arg(required = true, num_args = 1..)]
        sizes: Vec<PathBuf>,
        /// folder for the summary (created if missing)
        #[arg(long)]
        out: PathBuf,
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
        /// most evaluations per line search (at least 2: the search starts from two), and the range's ends where the bracket has reached them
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
        /// an evaluation's replicas side by side in one engine (each as alone: docs/sweeps.md, `--batch`)
        #[arg(long)]
        batch: bool,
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
        /// the pour test's mass rate, kg/s (default: all the particles in 2 s, e.g. 2.1 kg/s for 1200 of the default ore; scenes/pour.json pours at 2)
        #[arg(long, value_name = "KG_S", value_parser = positive)]
        pour_rate: Option<f64>,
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

pub(crate) fn parse_rolling(s: &str) -> Result<scoop::engine::RollingModel, String> {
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

pub(crate) fn parse_adapter(s: &str) -> Result<AdapterChoice, String> {
    s.parse()
        .map_err(|e: scoop::dem::EngineError| e.to_string())
}

/// A whole number of at least `MIN`.
pub(crate) fn at_least<const MIN: usize>(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= MIN => Ok(n),
        Ok(n) => Err(format!("{n} is below {MIN}: give at least {MIN}")),
        Err(e) => Err(format!("{e}: give a whole number of at least {MIN}")),
    }
}

/// `--batch K`: 1 to `MAX_WORLDS` worlds side by side.
pub(crate) fn world_count(s: &str) -> Result<usize, String> {
    let max = scoop::engine::MAX_WORLDS;
    match at_least::<1>(s)? {
        n if n <= max => Ok(n),
        n => Err(format!("{n} worlds side by side: at most {max}")),
    }
}

/// `scoop run --replicas`: 2 to `MAX_REPLICAS` scoops (one is `scoop run`
/// without it).
pub(crate) fn group_size(s: &str) -> Result<usize, String> {
    let n = replica_count(s)?;
    if n < 2 {
        return Err(
            "a replica group has 2 or more scoops; for one scoop leave --replicas out".into(),
        );
    }
    Ok(n)
}

/// `--replicas`: 1 to `MAX_REPLICAS` scoops an evaluation.
pub(crate) fn replica_count(s: &str) -> Result<usize, String> {
    let max = scoop::optimise::MAX_REPLICAS;
    match at_least::<1>(s)? {
        n if n <= max => Ok(n),
        n => Err(format!(
            "{n} is above {max}: each replica is a whole scoop; give 1 to {max} (3 halves the noise of 1 by a factor of 1.7)"
        )),
    }
}

/// `--target-repose-deg`: an angle strictly between 0 and 90 deg.
pub(crate) fn repose_angle(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(a) if a > 0.0 && a < 90.0 => Ok(a),
        Ok(a) => Err(format!(
            "{a}: give an angle of repose between 0 and 90 deg, e.g. 36.9"
        )),
        Err(e) => Err(format!("{e}: give an angle in degrees, e.g. 36.9")),
    }
}

pub(crate) fn parse_test_method(s: &str) -> Result<scoop::calibrate::TestMethod, String> {
    match s {
        "pour" => Ok(scoop::calibrate::TestMethod::Pour),
        "gate" => Ok(scoop::calibrate::TestMethod::Gate),
        _ => Err(format!("'{s}': give pour or gate")),
    }
}

pub(crate) fn parse_parameter(s: &str) -> Result<scoop::calibrate::Parameter, String> {
    match s {
        "rolling_friction" => Ok(scoop::calibrate::Parameter::RollingFriction),
        "static_friction" => Ok(scoop::calibrate::Parameter::StaticFriction),
        _ => Err(format!("'{s}': give rolling_friction or static_friction")),
    }
}

/// `--particles` of a test pile: enough for a face the image method can
/// fit, few enough to stay a small test.
pub(crate) fn test_pile_particles(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if (100..=1_000_000).contains(&n) => Ok(n),
        Ok(n) => Err(format!(
            "{n}: give 100 to 1000000 particles a test pile (default 1200)"
        )),
        Err(e) => Err(format!("{e}: give a whole number of particles, e.g. 1200")),
    }
}

/// A finite number above 0.
pub(crate) fn positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("{x}: give a number above 0")),
        Err(e) => Err(format!("{e}: give a number above 0")),
    }
}

/// A full bucket rate for --min-fill: in (0, 1.5] (zeta is V_w over the
/// struck capacity; a heaped load holds more than 1).
pub(crate) fn fill_rate(s: &str) -> Result<f64, String> {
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
pub(crate) fn check_options(command: &Command) -> Result<(), (&'static str, String)> {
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
