//! `scoop calibrate`: the friction coefficient of a pile scene's particle
//! material at which small test piles stand at a target angle of repose.
//!
//! Each trial forms test piles ([`test_scene`]: the scene's materials,
//! interactions, rolling model and particle sizes, in a standard pour or
//! gate test scaled to the particle diameter), one per seed, measures their
//! angles by the paper's image method and takes the mean. The search
//! ([`bisect_to_target`], generic and tested on synthetic objectives)
//! bisects the coefficient's range on that mean. Every pile is formed into
//! its own folder and read back when that folder already holds a pile of
//! the same test scene, so a stopped calibration resumes where it was; what
//! it has found is written to `calibration.json` after every trial.

use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::scene::{
    BoxRegion, DomainSpec, GeometrySpec, LoadedScene, MeshSpec, MotionSpec, ParticleGroupSpec,
    PileSpec, PlaneSpec, Scene,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How the test piles are formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestMethod {
    /// Poured from an inlet at a back wall, grain by grain (`scenes/pour.json`'s
    /// recipe): the static angle of a heap built slowly.
    Pour,
    /// A column behind a gate that is lifted (`scenes/gate.json`'s recipe):
    /// a collapse, which runs out further.
    Gate,
}

/// The coefficient the calibration searches, of the particle material with
/// itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    RollingFriction,
    StaticFriction,
}

impl Parameter {
    pub fn name(self) -> &'static str {
        match self {
            Parameter::RollingFriction => "rolling_friction",
            Parameter::StaticFriction => "static_friction",
        }
    }

    /// The range searched unless one is given.
    pub fn default_range(self) -> (f64, f64) {
        match self {
            Parameter::RollingFriction => (0.0, 0.5),
            Parameter::StaticFriction => (0.2, 1.2),
        }
    }
}

/// What to calibrate and how.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationOptions {
    pub method: TestMethod,
    pub parameter: Parameter,
    pub target_deg: f64,
    /// a trial whose mean angle is this close to the target ends the search
    pub tolerance_deg: f64,
    pub range: (f64, f64),
    /// the search also ends once the bracket is this narrow
    pub resolution: f64,
    /// test piles a trial (seeds 1, 2, ...)
    pub seeds: usize,
    /// most trials, the two ends of the range included
    pub max_trials: usize,
    /// particles in each test pile
    pub particles: u64,
    /// the pour test's mass rate, kg/s (none: all the particles in 2 s at
    /// the 12 mm recipe's scale, whatever their number)
    pub pour_rate_kg_s: Option<f64>,
}

/// The longest pour a test pile may take, s simulated: beyond it a trial
/// costs more than a scoop.
pub const MAX_POUR_S: f64 = 30.0;

/// One evaluation of the search: the coefficient, the mean angle and its
/// standard error (none from one pile).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    pub value: f64,
    pub mean_deg: f64,
    pub sem_deg: Option<f64>,
}

/// What the search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetSearch {
    /// every probe, in the order made
    pub probes: Vec<Probe>,
    /// the probe whose mean angle lies nearest the target
    pub chosen: Probe,
    /// where the straight line between the last bracket's ends meets the
    /// target (none when the target was not bracketed)
    pub interpolated_value: Option<f64>,
    /// the bracket at the end
    pub bracket: (f64, f64),
    /// a probe came within the tolerance
    pub converged: bool,
    /// why the search ended, in words
    pub reason: String,
}

/// Bisection for the value at which `f` (mean and standard error) reaches
/// `target`, on `[lo, hi]`, for an `f` that rises or falls monotonically
/// (up to its scatter). Both ends are probed first; a target outside their
/// angles ends the search there, the nearer end chosen. Then the bracket is
/// halved until a probe lies within `tolerance` of the target, the bracket
/// is narrower than `resolution`, or `max_probes` probes are spent.
pub fn bisect_to_target(
    mut f: impl FnMut(f64) -> Result<(f64, Option<f64>), ScoopError>,
    (lo, hi): (f64, f64),
    target: f64,
    tolerance: f64,
    resolution: f64,
    max_probes: usize,
) -> Result<TargetSearch, ScoopError> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(ScoopError::Invalid(format!(
            "the calibration range needs lo < hi (got [{lo}, {hi}])"
        )));
    }
    if !(tolerance > 0.0 && resolution > 0.0 && max_probes >= 2 && target.is_finite()) {
        return Err(ScoopError::Invalid(format!(
            "the calibration needs a finite target, tolerance > 0, resolution > 0 and at least 2 trials \
             (got target {target}, tolerance {tolerance}, resolution {resolution}, {max_probes} trials)"
        )));
    }
    let mut probes = Vec::new();
    let mut probe = |x: f64, probes: &mut Vec<Probe>| -> Result<Probe, ScoopError> {
        let (mean_deg, sem_deg) = f(x)?;
        let p = Probe {
            value: x,
            mean_deg,
            sem_deg,
        };
        probes.push(p);
        Ok(p)
    };
    let within = |p: &Probe| (p.mean_deg - target).abs() <= tolerance;
    let mut a = probe(lo, &mut probes)?;
    let mut b = probe(hi, &mut probes)?;
    let nearest = |probes: &[Probe]| {
        *probes
            .iter()
            .min_by(|p, q| {
                (p.mean_deg - target)
                    .abs()
                    .total_cmp(&(q.mean_deg - target).abs())
            })
            .expect("two probes at least")
    };
    let (low, high) = (a.mean_deg.min(b.mean_deg), a.mean_deg.max(b.mean_deg));
    if within(&a) || within(&b) {
        let chosen = nearest(&probes);
        return Ok(TargetSearch {
            chosen,
            interpolated_value: None,
            bracket: (lo, hi),
            converged: true,
            reason: "an end of the range is within the tolerance".into(),
            probes,
        });
    }
    if target < low || target > high {
        let chosen = nearest(&probes);
        return Ok(TargetSearch {
            chosen,
            interpolated_value: None,
            bracket: (lo, hi),
            converged: false,
            reason: format!(
                "the target {target:.2} deg lies outside the angles at the range's ends ({:.2} deg at {lo}, \
                 {:.2} deg at {hi}): widen the range, or calibrate the other coefficient",
                a.mean_deg, b.mean_deg
            ),
            probes,
        });
    }
    let rising = b.mean_deg > a.mean_deg;
    let reason = loop {
        if probes.len() >= max_probes {
            break format!("{max_probes} trials spent");
        }
        if b.value - a.value <= resolution {
            break format!("the bracket is narrower than the resolution {resolution}");
        }
        let m = probe(0.5 * (a.value + b.value), &mut probes)?;
        if within(&m) {
            break "a trial is within the tolerance".into();
        }
        if (m.mean_deg < target) == rising {
            a = m;
        } else {
            b = m;
        }
    };
    let chosen = nearest(&probes);
    let interpolated_value = (b.mean_deg != a.mean_deg)
        .then(|| a.value + (target - a.mean_deg) * (b.value - a.value) / (b.mean_deg - a.mean_deg));
    Ok(TargetSearch {
        converged: within(&chosen),
        chosen,
        interpolated_value,
        bracket: (a.value, b.value),
        reason,
        probes,
    })
}

/// The particles' material and size in a pile scene: its first particle
/// group's material, mean radius and spread.
fn particle_kind(scene: &Scene, origin: &str) -> Result<(String, f64, f64), ScoopError> {
    let refuse = |what: &str| {
        ScoopError::Invalid(format!(
            "{origin}: $.particles[0]: {what}; scoop calibrate takes the material and the sizes of the \
             scene's first particle group (a lattice or a pour group)"
        ))
    };
    match scene.particles.first() {
        Some(ParticleGroupSpec::Lattice {
            material,
            radius_m,
            radius_spread,
            ..
        })
        | Some(ParticleGroupSpec::Pour {
            material,
            radius_m,
            radius_spread,
            ..
        }) => Ok((material.clone(), *radius_m, *radius_spread)),
        Some(ParticleGroupSpec::List { .. }) => {
            Err(refuse("a list group has no size distribution"))
        }
        None => Err(refuse("the scene has no particle group")),
    }
}

/// The clump shape of the first group, carried into the test.
fn particle_clump(scene: &Scene) -> Option<crate::scene::ClumpShapeSpec> {
    match scene.particles.first() {
        Some(ParticleGroupSpec::Lattice { clump, .. } | ParticleGroupSpec::Pour { clump, .. }) => {
            clump.clone()
        }
        _ => None,
    }
}

/// The test pile of one trial: `base`'s materials, interactions (the
/// particle material's own with `parameter` set to `value`), rolling model,
/// gravity, time step and neighbour settings, and particles of its first
/// group's material and sizes, in the pour or gate test of `scenes/pour.json`
/// or `scenes/gate.json` scaled by the particle diameter (lengths by d / 12
/// mm, times and speeds by its square root, the settling threshold by its
/// fourth power), with `particles` particles and random seed `seed`. The
/// walls are of the material of `base`'s first plane (or mesh). The scene
/// is checked as a scene file is.
pub fn test_scene(
    base: &LoadedScene,
    options: &CalibrationOptions,
    value: f64,
    seed: u64,
) -> Result<LoadedScene, ScoopError> {
    let origin = &base.origin;
    let (material, radius, spread) = particle_kind(&base.scene, origin)?;
    let wall = wall_material(&base.scene, origin)?;
    let mut scene = base.scene.clone();
    set_calibrated_coefficient(&mut scene, &material, options.parameter, value, origin)?;
    let scale = TestScale::of_radius(radius);
    let TestScale { k, tk } = scale;
    let (l, w, h) = (0.45 * k, 0.16 * k, 0.45 * k);
    let plane = |name: &str, point: [f64; 3], normal: [f64; 3]| PlaneSpec {
        name: name.into(),
        point_m: point,
        normal,
        material: wall.clone(),
    };
    scene.name = format!(
        "calibration {} {} = {value} seed {seed}",
        match options.method {
            TestMethod::Pour => "pour",
            TestMethod::Gate => "gate",
        },
        options.parameter.name()
    );
    scene.description = format!(
        "scoop calibrate's test pile from {origin}: {} particles of '{material}' (r {radius} m +- {spread})",
        options.particles
    );
    scene.domain = DomainSpec::new([0.0; 3], [l, w, h]);
    scene.planes = vec![
        plane("floor", [0.0; 3], [0.0, 0.0, 1.0]),
        plane("front", [0.0; 3], [1.0, 0.0, 0.0]),
        plane("back", [l, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        plane("side_left", [0.0; 3], [0.0, 1.0, 0.0]),
        plane("side_right", [0.0, w, 0.0], [0.0, -1.0, 0.0]),
    ];
    let grains = TestGrains {
        material,
        radius,
        spread,
        count: options.particles,
        seed,
        clump: particle_clump(&base.scene),
    };
    match (options.method, options.pour_rate_kg_s) {
        (TestMethod::Pour, rate) => pour_test(&mut scene, grains, scale, rate, origin)?,
        (TestMethod::Gate, None) => gate_test(&mut scene, grains, scale, &wall),
        (TestMethod::Gate, Some(_)) => {
            return Err(ScoopError::Invalid(
                "pour_rate_kg_s (--pour-rate) sets the pour test's rate; the gate test releases a \
                 column at once: leave it out, or use the pour method"
                    .into(),
            ));
        }
    }
    scene.time.output_interval_s = 0.05 * tk;
    scene.theory = None;
    let text = serde_json::to_string_pretty(&scene)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode the test scene: {e}")))?;
    Ok(crate::scene::parse_scene(
        &text,
        &format!("{origin} (calibration test pile)"),
        &base.base_dir,
    )?)
}

/// The material of the test box's walls: that of `scene`'s first plane,
/// or of its first mesh, so the particles meet walls as in the scene.
fn wall_material(scene: &Scene, origin: &str) -> Result<String, ScoopError> {
    scene
        .planes
        .first()
        .map(|p| p.material.clone())
        .or_else(|| scene.meshes.first().map(|m| m.material.clone()))
        .ok_or_else(|| {
            ScoopError::Invalid(format!(
                "{origin}: $.planes: the scene has no wall to take the test box's material from; give it a plane"
            ))
        })
}

/// The trial's coefficient set on the particle material's interaction
/// with itself, the contact the angle of repose depends on; a scene with
/// no such interaction has nothing to calibrate.
fn set_calibrated_coefficient(
    scene: &mut Scene,
    material: &str,
    parameter: Parameter,
    value: f64,
    origin: &str,
) -> Result<(), ScoopError> {
    let pair = scene
        .interactions
        .iter_mut()
        .find(|i| i.materials[0] == material && i.materials[1] == material)
        .ok_or_else(|| {
            ScoopError::Invalid(format!(
                "{origin}: $.interactions: no interaction of '{material}' with itself to calibrate; add \
                 {{\"materials\": [\"{material}\", \"{material}\"], ...}}"
            ))
        })?;
    match parameter {
        Parameter::RollingFriction => pair.rolling_friction = value,
        Parameter::StaticFriction => pair.static_friction = value,
    }
    Ok(())
}

/// The scale of the test to the particle size: the pour and gate recipes
/// are for particles of 12 mm diameter, so lengths go by `k` = d / 12 mm
/// and times and speeds by `tk` = sqrt(k), which keeps the flow under
/// gravity similar (Froude scaling).
#[derive(Clone, Copy)]
struct TestScale {
    k: f64,
    tk: f64,
}

impl TestScale {
    /// The scale of the test for particles of mean radius `radius`, m.
    fn of_radius(radius: f64) -> Self {
        let k = 2.0 * radius / 0.012;
        Self { k, tk: k.sqrt() }
    }

    /// The settling threshold on the mean kinetic energy: a particle's
    /// kinetic energy goes by its mass (k^3) times its speed squared (k),
    /// so the 12 mm recipe's 1e-7 J by k^4.
    fn settle_threshold_j(self) -> f64 {
        1e-7 * self.k.powi(4)
    }
}

/// The test pile's particles: the material and sizes of the base scene's
/// first group (its clump shape too), how many, and the random seed.
struct TestGrains {
    material: String,
    radius: f64,
    spread: f64,
    count: u64,
    seed: u64,
    clump: Option<crate::scene::ClumpShapeSpec>,
}

/// `scenes/pour.json`'s recipe: the particles poured from an inlet at the
/// back wall, at `rate` kg/s or else at the mass rate that pours them all
/// in 2 tk s, and settled for up to 3 tk s more: the static angle of a
/// heap built slowly.
fn pour_test(
    scene: &mut Scene,
    grains: TestGrains,
    scale: TestScale,
    rate: Option<f64>,
    origin: &str,
) -> Result<(), ScoopError> {
    let TestScale { k, tk } = scale;
    let threshold = scale.settle_threshold_j();
    let TestGrains {
        material,
        radius,
        spread,
        count,
        seed,
        clump,
    } = grains;
    let mass = scene
        .materials
        .iter()
        .find(|m| m.name == material)
        .map(|m| m.density_kg_m3)
        .unwrap_or(0.0)
        * 4.0
        / 3.0
        * std::f64::consts::PI
        * radius.powi(3)
        * count as f64;
    let pour_s = match rate {
        None => 2.0 * tk,
        Some(r) if !(r.is_finite() && r > 0.0) => {
            return Err(ScoopError::Invalid(format!(
                "pour_rate_kg_s (--pour-rate) {r}: give a mass rate in kg/s above 0"
            )));
        }
        Some(r) => {
            let pour_s = mass / r;
            if pour_s > MAX_POUR_S {
                return Err(ScoopError::Invalid(format!(
                    "pour_rate_kg_s (--pour-rate) {r} kg/s pours the {count} particles of {origin}'s \
                     test ({mass:.3} kg) in {pour_s:.1} s simulated, more than {MAX_POUR_S} s a pile: \
                     give a rate of at least {:.3} kg/s, or fewer --particles",
                    mass / MAX_POUR_S
                )));
            }
            pour_s
        }
    };
    scene.meshes = Vec::new();
    scene.particles = vec![ParticleGroupSpec::Pour {
        material,
        inlet: BoxRegion {
            min_m: [0.38 * k, 0.002 * k, 0.3 * k],
            max_m: [0.448 * k, 0.158 * k, (0.3 + 0.018) * k],
        },
        radius_m: radius,
        radius_spread: spread,
        count: Some(count),
        mass_kg: None,
        mass_rate_kg_s: mass / pour_s,
        velocity_m_s: [0.0, 0.0, -0.5 * tk],
        start_s: 0.0,
        seed,
        jitter: 0.25,
        clump,
    }];
    scene.time.duration_s = pour_s + 3.0 * tk;
    scene.pile = PileSpec {
        settle_kinetic_energy_j: threshold,
        settle_after_s: pour_s + 0.5 * tk,
        check_interval_s: 0.02 * tk,
        ..PileSpec::default()
    };
    Ok(())
}

/// `scenes/gate.json`'s recipe: a lattice column behind a gate of the
/// walls' material, lifted from 0.3 tk s to 0.75 tk s: a collapse, which
/// runs out further than a pour.
fn gate_test(scene: &mut Scene, grains: TestGrains, scale: TestScale, wall: &str) {
    let TestScale { k, tk } = scale;
    let threshold = scale.settle_threshold_j();
    let TestGrains {
        material,
        radius,
        spread,
        count,
        seed,
        clump,
    } = grains;
    scene.meshes = vec![MeshSpec {
        name: "gate".into(),
        material: wall.to_string(),
        geometry: GeometrySpec::Plate {
            center_m: [0.298 * k, 0.08 * k, 0.16 * k],
            size_m: [0.17 * k, 0.32 * k],
            normal: [1.0, 0.0, 0.0],
        },
        motion: MotionSpec::Linear {
            velocity_m_s: [0.0, 0.0, tk],
            start_s: 0.3 * tk,
            end_s: Some(0.75 * tk),
        },
        torque_reference_m: None,
    }];
    scene.particles = vec![ParticleGroupSpec::Lattice {
        material,
        region: BoxRegion {
            min_m: [0.3 * k, 0.001 * k, 0.001 * k],
            max_m: [0.449 * k, 0.159 * k, 0.3 * k],
        },
        radius_m: radius,
        radius_spread: spread,
        count: Some(count),
        mass_kg: None,
        seed,
        jitter: 0.25,
        velocity_m_s: [0.0; 3],
        clump,
        below_slope: None,
    }];
    scene.time.duration_s = 3.0 * tk;
    scene.pile = PileSpec {
        settle_kinetic_energy_j: threshold,
        settle_after_s: 0.8 * tk,
        check_interval_s: 0.02 * tk,
        ..PileSpec::default()
    };
}

/// One test pile of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestPile {
    pub seed: u64,
    pub angle_image_deg: f64,
    pub settled: bool,
    /// the pile's folder (its pile.json, pile.png, repose.png)
    pub folder: PathBuf,
    pub wall_s: f64,
    /// read back from an earlier run of the same test scene
    pub reused: bool,
}

/// One trial: a coefficient and its test piles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    pub value: f64,
    pub mean_deg: f64,
    pub sem_deg: Option<f64>,
    pub piles: Vec<TestPile>,
}

/// `calibration.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    pub scene: String,
    pub scene_hash: String,
    pub material: String,
    pub rolling_model: crate::scene::RollingModel,
    pub options: CalibrationOptions,
    /// the pour test's mass rate, kg/s, given or the recipe's (none for
    /// the gate test)
    pub pour_rate_kg_s: Option<f64>,
    pub trials: Vec<Trial>,
    /// the search's outcome; none while it is under way
    pub result: Option<TargetSearch>,
    pub adapter: String,
}

/// The folder of one test pile.
/// A pour at a rate of its own is a pile of its own: the rate is in the
/// name, so that calibrations at several rates into one folder keep each
/// other's piles.
fn pile_folder(out: &Path, options: &CalibrationOptions, value: f64, seed: u64) -> PathBuf {
    let rate = options
        .pour_rate_kg_s
        .map_or(String::new(), |r| format!("_rate{r:.4}kg_s"));
    out.join("trials").join(format!(
        "{}_{value:.5}_seed{seed}{rate}",
        options.parameter.name()
    ))
}

/// Runs the calibration into `out` (see the module's notes);
/// `on_pile(value, seed)` is told of each pile before it is formed or read.
pub fn calibrate(
    ctx: &GpuContext,
    base: &LoadedScene,
    options: &CalibrationOptions,
    out: &Path,
    mut on_pile: impl FnMut(f64, u64),
) -> Result<Calibration, ScoopError> {
    // every test scene is built (and checked) before any pile is formed
    let first = test_scene(base, options, options.range.0, 1)?;
    let pour_rate_kg_s = match &first.scene.particles[..] {
        [ParticleGroupSpec::Pour { mass_rate_kg_s, .. }] => Some(*mass_rate_kg_s),
        _ => None,
    };
    let json_path = out.join("calibration.json");
    let png_path = out.join("calibration.png");
    crate::output::ownership::check_free(&[&json_path, &png_path])?;
    let (material, _, _) = particle_kind(&base.scene, &base.origin)?;
    let mut record = Calibration {
        scene: base.origin.clone(),
        scene_hash: base.source_hash.clone(),
        material,
        rolling_model: base.scene.rolling_model,
        options: options.clone(),
        pour_rate_kg_s,
        trials: Vec::new(),
        result: None,
        adapter: ctx.describe(),
    };
    let search = bisect_to_target(
        |value| {
            let mut piles = Vec::new();
            for seed in 1..=options.seeds as u64 {
                on_pile(value, seed);
                let test = test_scene(base, options, value, seed)?;
                let folder = pile_folder(out, options, value, seed);
                let earlier = crate::pile::summary::PileSummary::read(&folder.join("pile.json"))
                    .filter(|r| r.scene_hash == test.source_hash);
                let pile = match earlier {
                    Some(r) => TestPile {
                        seed,
                        angle_image_deg: r.angle_of_repose_image_deg.unwrap_or(f64::NAN),
                        settled: r.settled,
                        folder: folder.clone(),
                        wall_s: r.wall_s,
                        reused: true,
                    },
                    None => {
                        std::fs::create_dir_all(&folder).map_err(|e| ScoopError::Io {
                            path: folder.display().to_string(),
                            source: e,
                        })?;
                        let started = std::time::Instant::now();
                        let report = crate::pile::build::form_pile(ctx, &test, &folder, |_, _| {})
                            .map_err(|e| {
                                ScoopError::Invalid(format!(
                                    "the test pile at {} = {value} (seed {seed}, in '{}') failed: {e}; the \
                                     trials so far are in calibration.json (a heap that grows into the inlet \
                                     at a high coefficient: give a narrower --range)",
                                    options.parameter.name(),
                                    folder.display()
                                ))
                            })?;
                        TestPile {
                            seed,
                            angle_image_deg: report.angle_image_deg.unwrap_or(f64::NAN),
                            settled: report.formation.settled,
                            folder: folder.clone(),
                            wall_s: started.elapsed().as_secs_f64(),
                            reused: false,
                        }
                    }
                };
                if !pile.angle_image_deg.is_finite() {
                    return Err(ScoopError::Invalid(format!(
                        "the test pile in '{}' gave no angle by the image method (see its pile.json and \
                         the log); more particles (--particles) make a longer face",
                        folder.display()
                    )));
                }
                log::info!(
                    "{} = {value:.4}, seed {seed}: {:.2} deg{}{}",
                    options.parameter.name(),
                    pile.angle_image_deg,
                    if pile.settled { "" } else { " (not settled)" },
                    if pile.reused { " (read back)" } else { "" }
                );
                piles.push(pile);
            }
            let angles: Vec<f64> = piles.iter().map(|p| p.angle_image_deg).collect();
            let (mean_deg, sem_deg) = crate::optimise::mean_and_error(&angles);
            record.trials.push(Trial {
                value,
                mean_deg,
                sem_deg,
                piles,
            });
            // what is found so far is on disk after every trial
            write_record(&json_path, &record)?;
            Ok((mean_deg, sem_deg))
        },
        options.range,
        options.target_deg,
        options.tolerance_deg,
        options.resolution,
        options.max_trials,
    );
    record.result = Some(search?);
    write_record(&json_path, &record)?;
    let png = figure(&record)?;
    crate::output::write_atomic(&png_path, &png)?;
    Ok(record)
}

fn write_record(path: &Path, record: &Calibration) -> Result<(), ScoopError> {
    let value = serde_json::to_value(record)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode {}: {e}", path.display())))?;
    crate::output::write_json_atomic(path, &value)
}

/// The angle against the coefficient: each trial's mean with its standard
/// error, each pile, the target.
fn figure(record: &Calibration) -> Result<Vec<u8>, ScoopError> {
    use crate::output::plot::{Plot, Series};
    let o = &record.options;
    let mut plot = Plot::new(
        format!(
            "{} test piles",
            match o.method {
                TestMethod::Pour => "Pour",
                TestMethod::Gate => "Gate",
            }
        ),
        o.parameter.name(),
        "angle of repose, image method (deg)",
    );
    let mut trials = record.trials.clone();
    trials.sort_by(|a, b| a.value.total_cmp(&b.value));
    // room above the points for the legend
    let angles = trials
        .iter()
        .flat_map(|t| t.piles.iter().map(|p| p.angle_image_deg))
        .chain([o.target_deg])
        .filter(|a| a.is_finite());
    let (lo, hi) = angles.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
        (lo.min(a), hi.max(a))
    });
    plot.y_range = Some(((lo - 2.0).floor(), (hi + 0.6 * (hi - lo) + 4.0).ceil()));
    let mut means = Series::new(
        "mean over the seeds, +- standard error",
        trials.iter().map(|t| (t.value, t.mean_deg)).collect(),
        [31, 119, 180, 255],
    )
    .with_errors(trials.iter().map(|t| t.sem_deg));
    means.markers = true;
    plot.add(means);
    // markers alone: a point that is no number breaks the line between piles
    let mut piles = Series::new(
        "each test pile",
        trials
            .iter()
            .flat_map(|t| t.piles.iter().map(|p| (t.value, p.angle_image_deg)))
            .flat_map(|p| [p, (f64::NAN, f64::NAN)])
            .collect(),
        [150, 150, 150, 255],
    );
    piles.markers = true;
    plot.add(piles);
    let mut target = Series::new(
        format!("target {:.1} deg", o.target_deg),
        vec![(o.range.0, o.target_deg), (o.range.1, o.target_deg)],
        [214, 39, 40, 255],
    );
    target.dashed = true;
    plot.add(target);
    plot.render_png()
        .map_err(|e| ScoopError::Invalid(format!("cannot draw calibration.png: {e}")))
}

#[cfg(test)]
mod tests;
