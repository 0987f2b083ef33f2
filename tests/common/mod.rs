//! Shared test set-up: a device per test, materials, and small worlds.
#![allow(dead_code)]

use glam::DVec3;
use scoop::engine::{MeshWall, Particle, PlaneWall, RollingModel, World, WorldSetup};
use scoop::gpu::{AdapterChoice, GpuContext};
use scoop::physics::material::pair_table;
use scoop::physics::{Interaction, Material};

/// An empty folder `scoop_<tag>_<pid>` under the system's temporary folder
/// (emptied first if a run before left it).
pub fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("scoop_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `text` written to `dir/name` (its folders made); the file's path.
pub fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// A mesh of (nu + 1) x (nv + 1) grid points `point(i, j)`, each grid
/// square as two triangles, steel, fixed.
pub fn grid_mesh(name: &str, nu: u32, nv: u32, point: impl Fn(u32, u32) -> DVec3) -> MeshWall {
    let mut vertices = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            vertices.push(point(i, j));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let a = j * (nu + 1) + i;
            triangles.push([a, a + 1, a + nu + 2]);
            triangles.push([a, a + nu + 2, a + nu + 1]);
        }
    }
    MeshWall {
        name: name.into(),
        material: 1,
        vertices,
        triangles,
        torque_reference: DVec3::ZERO,
        motion: Box::new(scoop::engine::Fixed(scoop::engine::RigidPose::IDENTITY)),
    }
}

/// A device on the adapter chosen by SCOOP_ADAPTER (default auto). There must
/// be one: a test run without an adapter fails rather than passing empty.
pub fn context() -> GpuContext {
    let _ = env_logger::builder().is_test(true).try_init();
    let choice = AdapterChoice::from_env().expect("SCOOP_ADAPTER");
    match GpuContext::new(choice) {
        Ok(ctx) => ctx,
        Err(e) => panic!("no GPU adapter for the tests: {e}"),
    }
}

pub const ORE: Material = Material {
    density: 3940.0,
    shear_modulus: 5e7,
    poisson_ratio: 0.25,
};
pub const STEEL: Material = Material {
    density: 7850.0,
    shear_modulus: 1e10,
    poisson_ratio: 0.30,
};

/// Materials 0 = ore, 1 = steel, with one interaction for every pair.
/// Materials 0 = ore, 1 = steel, 2 = steel for side walls, with one interaction for every pair.
pub fn materials(
    ore_ore: Interaction,
    ore_steel: Interaction,
    ore_side: Interaction,
) -> (Vec<Material>, Vec<scoop::physics::ContactParams>) {
    let m = vec![ORE, STEEL, STEEL];
    let pairs = pair_table(&m, |a, b| {
        Some(match (a, b) {
            (0, 0) => ore_ore,
            (0, 2) => ore_side,
            _ => ore_steel,
        })
    });
    (m, pairs)
}

pub fn interaction(e: f64, mu: f64, mu_r: f64) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: mu,
        rolling_friction: mu_r,
    }
}

pub fn sphere(position: DVec3, velocity: DVec3, radius: f64) -> Particle {
    Particle {
        position,
        velocity,
        angular_velocity: DVec3::ZERO,
        radius,
        material: 0,
    }
}

pub struct Bed {
    pub particles: Vec<Particle>,
    pub planes: Vec<PlaneWall>,
    pub meshes: Vec<MeshWall>,
    pub gravity: DVec3,
    pub dt: f64,
    pub domain: (DVec3, DVec3),
    pub ore_ore: Interaction,
    pub ore_steel: Interaction,
    /// between ore and material 2 (side walls)
    pub ore_side: Interaction,
    pub rolling: RollingModel,
    pub skin_fraction: f64,
    /// clumps made of some of `particles`
    pub clumps: Vec<scoop::engine::ClumpSetup>,
    /// periodic axes of the domain
    pub periodic: [bool; 3],
}

impl Bed {
    pub fn new(particles: Vec<Particle>) -> Self {
        Self {
            particles,
            planes: Vec::new(),
            meshes: Vec::new(),
            gravity: DVec3::new(0.0, 0.0, -9.81),
            dt: 2e-5,
            domain: (DVec3::splat(-0.2), DVec3::splat(0.2)),
            ore_ore: interaction(0.5, 0.5, 0.0),
            ore_steel: interaction(0.5, 0.5, 0.0),
            ore_side: interaction(0.5, 0.0, 0.0),
            rolling: RollingModel::ConstantTorque,
            skin_fraction: 0.2,
            clumps: Vec::new(),
            periodic: [false; 3],
        }
    }

    pub fn world(self, ctx: &GpuContext) -> World {
        self.try_world(ctx).expect("world")
    }

    pub fn try_world(self, ctx: &GpuContext) -> Result<World, scoop::dem::EngineError> {
        World::new(ctx, self.setup())
    }

    /// The engine's setup of this bed.
    pub fn setup(self) -> WorldSetup {
        let (materials, pairs) = materials(self.ore_ore, self.ore_steel, self.ore_side);
        let r_max = self.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        {
            WorldSetup {
                materials,
                pairs,
                particles: self.particles,
                release_s: Vec::new(),
                clumps: self.clumps,
                planes: self.planes,
                meshes: self.meshes,
                gravity: self.gravity,
                dt: self.dt,
                domain_min: self.domain.0,
                domain_max: self.domain.1,
                periodic: self.periodic,
                skin: self.skin_fraction * 2.0 * r_max,
                max_neighbours: 32,
                rolling: self.rolling,
                runaway_speed: 50.0,
            }
        }
    }
}

/// A horizontal square plate (two triangles) of half-width `half` at height z, steel.
pub fn floor_plate(half: f64, z: f64) -> MeshWall {
    MeshWall {
        name: "floor".into(),
        material: 1,
        vertices: vec![
            DVec3::new(-half, -half, z),
            DVec3::new(half, -half, z),
            DVec3::new(half, half, z),
            DVec3::new(-half, half, z),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        torque_reference: DVec3::ZERO,
        motion: Box::new(scoop::engine::Fixed(scoop::engine::RigidPose::IDENTITY)),
    }
}

/// A vertical steel plate (two triangles) across y in [-half, half] and
/// z in [0, height], at x = `x0` at t = 0, pushed along +x at `speed` for
/// the first second.
pub fn pusher(half: f64, height: f64, x0: f64, speed: f64) -> MeshWall {
    MeshWall {
        name: "pusher".into(),
        material: 1,
        vertices: vec![
            DVec3::new(0.0, -half, 0.0),
            DVec3::new(0.0, half, 0.0),
            DVec3::new(0.0, half, height),
            DVec3::new(0.0, -half, height),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        torque_reference: DVec3::ZERO,
        motion: Box::new(scoop::engine::Linear {
            origin: DVec3::new(x0, 0.0, 0.0),
            velocity: DVec3::new(speed, 0.0, 0.0),
            start: 0.0,
            end: 1.0,
        }),
    }
}

/// A steel turntable at z = 0 turning about z at `omega`: one triangle
/// around the axis, so that no edge lies under a contact on the axis.
pub fn turntable(omega: f64) -> MeshWall {
    let mut table = floor_plate(0.1, 0.0);
    table.vertices = vec![
        DVec3::new(-0.1, -0.1, 0.0),
        DVec3::new(0.1, -0.1, 0.0),
        DVec3::new(0.0, 0.1, 0.0),
    ];
    table.triangles = vec![[0, 1, 2]];
    table.motion = Box::new(move |t: f64| scoop::engine::RigidPose {
        position: DVec3::ZERO,
        orientation: glam::DQuat::from_rotation_z(omega * t),
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::new(0.0, 0.0, omega),
    });
    table
}

/// `particles` on a [`turntable`] (ore on steel with rolling friction
/// `mu_r`, friction 0.5), dt 1e-5 s, in a 0.2 x 0.2 x 0.1 m domain.
pub fn turntable_bed(
    particles: Vec<Particle>,
    omega: f64,
    mu_r: f64,
    rolling: RollingModel,
) -> Bed {
    let mut bed = Bed::new(particles);
    bed.meshes.push(turntable(omega));
    bed.ore_steel = interaction(0.5, 0.5, mu_r);
    bed.rolling = rolling;
    bed.dt = 1e-5;
    bed.domain = (DVec3::new(-0.1, -0.1, -0.05), DVec3::new(0.1, 0.1, 0.05));
    bed
}

pub fn plane(point: DVec3, normal: DVec3, material: u32) -> PlaneWall {
    PlaneWall {
        point,
        normal,
        material,
    }
}

/// Total momentum and kinetic energy (translation + rotation) of a state.
pub fn momentum_energy(state: &[scoop::engine::ParticleState]) -> (DVec3, f64) {
    let mut p = DVec3::ZERO;
    let mut e = 0.0;
    for s in state {
        p += s.mass * s.velocity;
        e += 0.5 * s.mass * s.velocity.length_squared()
            + 0.5 * 0.4 * s.mass * s.radius * s.radius * s.angular_velocity.length_squared();
    }
    (p, e)
}

/// A small deterministic generator for test layouts.
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// uniform in [-1, 1)
    pub fn signed(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
}

/// Spheres of radius r on an nx x ny x nz lattice of spacing `spacing`,
/// starting at `origin` (the first centre), jittered by up to `jitter` per axis.
pub fn lattice(
    origin: DVec3,
    n: [u32; 3],
    spacing: f64,
    r: f64,
    jitter: f64,
    seed: u64,
) -> Vec<Particle> {
    let mut rng = Lcg(seed);
    let mut out = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let c = origin + spacing * DVec3::new(i as f64, j as f64, k as f64);
                let d = DVec3::new(rng.signed(), rng.signed(), rng.signed()) * jitter;
                out.push(sphere(c + d, DVec3::ZERO, r));
            }
        }
    }
    out
}

/// The static overlap of a sphere of radius r resting on a wall of `other`
/// under gravity g: m g = 4/3 E* sqrt(r) delta^1.5.
pub fn static_overlap(r: f64, other: &Material, g: f64) -> f64 {
    let m = scoop::physics::material::sphere_mass(r, ORE.density);
    let e = scoop::physics::material::effective_youngs(&ORE, other);
    (3.0 * m * g / (4.0 * e * r.sqrt())).powf(2.0 / 3.0)
}

/// `scoop ARGS` as a child process: progress saved every `autosave` s
/// (`SCOOP_AUTOSAVE_S`), its info log written to `log`.
pub fn scoop_logged(
    args: &[&std::ffi::OsStr],
    autosave: &str,
    log: &std::path::Path,
) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_scoop"));
    c.args(args)
        .env("RUST_LOG", "info")
        .env("SCOOP_AUTOSAVE_S", autosave)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(log).unwrap());
    c
}

/// The fields saved with a progress file (`scoop::pile::checkpoint::
/// save_progress`), once it is there and whole.
pub fn saved_progress(path: &std::path::Path) -> Option<serde_json::Value> {
    let bytes = std::fs::read(path).ok()?;
    scoop::engine::EngineState::from_bytes(&bytes, "progress")
        .ok()
        .map(|(_, fields)| fields)
}

/// Kills `child` (SIGKILL) as soon as `ready()` holds; fails the test when
/// the child ends first (`what` says what was awaited) or after 600 s.
pub fn kill_when(child: &mut std::process::Child, what: &str, mut ready: impl FnMut() -> bool) {
    let t0 = std::time::Instant::now();
    while !ready() {
        assert!(t0.elapsed().as_secs() < 600, "{what}: never came");
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the run ended ({s}) before {what}");
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// Two runs' folders `a` and `b` hold the same results: `timeseries.csv`
/// byte for byte and the summary values under `keys`. Returns `a`'s summary.
pub fn assert_same_results(
    a: &std::path::Path,
    b: &std::path::Path,
    keys: &[&str],
) -> serde_json::Value {
    let bytes = |d: &std::path::Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(bytes(a) == bytes(b), "time series differ");
    let summary = |d: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let (sa, sb) = (summary(a), summary(b));
    for key in keys {
        assert_eq!(sa[key], sb[key], "{key}");
    }
    sa
}

/// The paper's iron ore and the bucket's steel, and their interactions
/// (the parameters of shared/reference/dem-physics.md), as the
/// `materials` and `interactions` lines of a test scene (two-space indent,
/// trailing comma), for `concat!` into the scenes that use them.
#[macro_export]
macro_rules! paper_ore_and_steel {
    () => {
        r#"  "materials": [
    {"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25},
    {"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}
  ],
  "interactions": [
    {"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": 0.15},
    {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}
  ],
"#
    };
}

/// Spheres of 3 mm poured from a one-layer inlet (3 x 3 sites, 9 spheres,
/// about 4.0 g a wave) at the back wall of a narrow channel, at 0.12 kg/s:
/// a wave every 33 ms, each clear of the inlet (10 mm, entering at 0.3 m/s)
/// within 25 ms. (tests/pour.rs pours it; tests/clumps.rs pours clumps
/// the same way.)
pub const SMALL_POUR: &str = concat!(
    r#"{
  "name": "small_pour",
"#,
    crate::paper_ore_and_steel!(),
    r#"  "domain": {"min_m": [0, 0, 0], "max_m": [0.12, 0.036, 0.12]},
  "time": {"duration_s": 2.5, "output_interval_s": 0.05, "dt_s": 1.9e-5},
  "planes": [
    {"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"},
    {"name": "front", "point_m": [0, 0, 0], "normal": [1, 0, 0], "material": "steel"},
    {"name": "back", "point_m": [0.12, 0, 0], "normal": [-1, 0, 0], "material": "steel"},
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.036, 0], "normal": [0, -1, 0], "material": "steel"}
  ],
  "particles": [{"pour": {"material": "ore",
    "inlet": {"min_m": [0.088, 0.002, 0.1], "max_m": [0.118, 0.034, 0.11]},
    "radius_m": 0.003, "radius_spread": 0.05, "jitter": 0.3, "seed": 5,
    "count": 300, "mass_rate_kg_s": 0.12, "velocity_m_s": [0, 0, -0.3]}}],
  "pile": {"settle_kinetic_energy_j": 1e-8, "settle_after_s": 0.2, "check_interval_s": 0.02}
}"#
);
