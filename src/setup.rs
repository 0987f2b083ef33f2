//! From a validated scene to the engine's input: material tables, particles,
//! walls with their motion, the time step (checked) and the run's length.

use crate::engine::{
    Clock, ClumpSetup, Fixed, Linear, MeshWall, Particle, PlaneWall, RigidPose, RollingModel,
    WorldSetup,
};
use crate::error::ScoopError;
use crate::physics::material::{ContactParams, pair_table};
use crate::physics::timestep::{StepCheck, check_time_step, refuse_time_step};
use crate::physics::{Interaction, Material};
use crate::scene::{LoadedScene, MotionSpec, SceneError};
use glam::DVec3;

/// The most steps one run may take: 1e11 is weeks on a GPU, and a scene
/// that asks for more has a step or a duration off by orders of magnitude
/// (a modulus in the wrong unit, say).
pub const MAX_STEPS: u64 = 100_000_000_000;

/// A scene made ready to run.
pub struct Prepared {
    pub setup: WorldSetup,
    pub dt: f64,
    /// total steps of the scene's duration
    pub steps: u64,
    /// steps per output interval
    pub output_steps: u64,
    /// the fastest impact the time step was checked for, m/s
    pub impact_speed_m_s: f64,
}

impl Prepared {
    /// The run's clock: its time step, and seconds to steps at it.
    pub fn clock(&self) -> Clock {
        Clock::new(self.dt)
    }

    /// Checks the time step again for impacts at `speed` m/s (a scoop's
    /// bucket on top of the scene's own speeds): the refusals of
    /// [`check_time_step`], without its warning, which the scene's own check
    /// has given. The runaway speed that stops a diverging run follows.
    pub fn recheck_time_step(&mut self, speed: f64) -> Result<(), ScoopError> {
        let mut smallest: Vec<(usize, f64)> = Vec::new();
        for p in &self.setup.particles {
            let m = p.material as usize;
            match smallest.iter_mut().find(|(k, _)| *k == m) {
                Some((_, r)) => *r = r.min(p.radius),
                None => smallest.push((m, p.radius)),
            }
        }
        refuse_time_step(
            self.dt,
            &StepCheck {
                materials: &self.setup.materials,
                particle_materials: &smallest,
                pairs: &self.setup.pairs,
                impact_speed: speed,
            },
        )?;
        self.impact_speed_m_s = self.impact_speed_m_s.max(speed);
        self.setup.runaway_speed = self.setup.runaway_speed.max(20.0 * speed);
        Ok(())
    }
}

fn v(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// The fastest impact to expect: particles' initial speeds, a fall through
/// the domain's extent along gravity, and the meshes' speeds.
fn impact_speed(loaded: &LoadedScene, particles: &[Particle]) -> f64 {
    let s = &loaded.scene;
    let extent = v(s.domain.max_m) - v(s.domain.min_m);
    let gravity = v(s.gravity_m_s2);
    let height = if gravity.length() > 0.0 {
        (extent * gravity.normalize()).abs().element_sum()
    } else {
        0.0
    };
    let fall = (2.0 * gravity.length() * height).sqrt();
    let p = particles
        .iter()
        .map(|p| p.velocity.length())
        .fold(0.0, f64::max);
    let m = s
        .meshes
        .iter()
        .map(|m| match &m.motion {
            MotionSpec::Fixed => 0.0,
            MotionSpec::Linear { velocity_m_s, .. } => v(*velocity_m_s).length(),
        })
        .fold(0.0, f64::max);
    fall + p + m
}

/// A mesh wall from a scene triangle mesh (vertices in the mesh frame).
pub fn mesh_wall(
    name: &str,
    material: u32,
    mesh: crate::scene::TriMesh,
    torque_reference: DVec3,
    motion: Box<dyn crate::engine::MeshMotion>,
) -> MeshWall {
    MeshWall {
        name: name.into(),
        material,
        vertices: mesh.vertices.iter().map(|&p| v(p)).collect(),
        triangles: mesh.triangles,
        torque_reference,
        motion,
    }
}

/// The engine's setup of a loaded scene: materials and pair table, the
/// particles in the order they enter, clumps, walls, and the time step
/// checked against the contact stiffness and the steps it makes.
pub fn prepare(loaded: &LoadedScene) -> Result<Prepared, ScoopError> {
    prepare_at(loaded, 1.0)
}

/// [`prepare`] at `time_step_factor` times the scene's own time step (a
/// time-step check of a scoop on a pile formed at the scene's step): the
/// step is checked, and warned of, at the step the run takes.
pub fn prepare_at(loaded: &LoadedScene, time_step_factor: f64) -> Result<Prepared, ScoopError> {
    let s = &loaded.scene;
    let materials: Vec<Material> = s
        .materials
        .iter()
        .map(|m| Material {
            density: m.density_kg_m3,
            shear_modulus: m.shear_modulus_pa,
            poisson_ratio: m.poisson_ratio,
        })
        .collect();
    let pairs = pair_table(&materials, |a, b| {
        s.interaction(a, b).map(|i| Interaction {
            restitution: i.restitution,
            static_friction: i.static_friction,
            rolling_friction: i.rolling_friction,
        })
    });
    let bodies = particles_in_release_order(loaded)?;
    let planes = plane_walls(s);
    // (a mesh too fine to bound is warned of when the world is built)
    let meshes = mesh_walls(loaded)?;
    let dt = s
        .time_step_s()
        .ok_or_else(|| ScoopError::Invalid("the scene has no particles".into()))?
        * time_step_factor;
    let speed = impact_speed(loaded, &bodies.particles);
    let dt_path = checked_time_step(loaded, dt, &materials, &pairs, &bodies.particles, speed)?;
    let (steps, output_steps) = step_counts(loaded, dt, dt_path)?;
    let setup = WorldSetup {
        materials,
        pairs,
        particles: bodies.particles,
        release_s: bodies.release_s,
        clumps: bodies.clumps,
        planes,
        meshes,
        gravity: v(s.gravity_m_s2),
        dt,
        domain_min: v(s.domain.min_m),
        domain_max: v(s.domain.max_m),
        periodic: s.domain.periodic,
        skin: s.skin_m(),
        max_neighbours: s.neighbour.max_neighbours,
        rolling: engine_rolling(s.rolling_model),
        runaway_speed: (20.0 * speed).max(10.0),
    };
    Ok(Prepared {
        setup,
        dt,
        steps,
        output_steps,
        impact_speed_m_s: speed,
    })
}

/// The scene's particles and clumps as the engine numbers them, and their
/// release times (empty when all are there from the start).
struct Bodies {
    particles: Vec<Particle>,
    release_s: Vec<f64>,
    clumps: Vec<ClumpSetup>,
}

/// Particles are numbered in the order they enter: a stable sort by
/// release time keeps the scene's order for all that are there from the
/// start, and lets the engine hold the ones still to come at the end. A
/// clump's components share a release time, so they stay together.
fn particles_in_release_order(loaded: &LoadedScene) -> Result<Bodies, ScoopError> {
    let generated = loaded.generate()?;
    let mut order: Vec<usize> = (0..generated.particles.len()).collect();
    order.sort_by(|&a, &b| {
        generated.particles[a]
            .release_s
            .total_cmp(&generated.particles[b].release_s)
    });
    let mut new_index = vec![0usize; order.len()];
    for (k, &i) in order.iter().enumerate() {
        new_index[i] = k;
    }
    let sorted: Vec<&crate::scene::ParticleInit> =
        order.iter().map(|&i| &generated.particles[i]).collect();
    let release_s: Vec<f64> = if sorted.iter().any(|p| p.release_s > 0.0) {
        sorted.iter().map(|p| p.release_s).collect()
    } else {
        Vec::new()
    };
    let mut clumps: Vec<ClumpSetup> = generated
        .clumps
        .iter()
        .map(|c| ClumpSetup {
            first: new_index[c.first] as u32,
            offsets_body: c.offsets_body_m.iter().map(|&o| v(o)).collect(),
            mass: c.mass_kg,
            principal_moments: v(c.principal_moments_kg_m2),
            state: crate::clump::RigidState {
                position: v(c.position),
                velocity: v(c.velocity),
                orientation: glam::DQuat::from_array(c.orientation_xyzw),
                angular_velocity_body: DVec3::ZERO,
            },
        })
        .collect();
    clumps.sort_by_key(|c| c.first);
    let particles: Vec<Particle> = sorted
        .iter()
        .map(|p| Particle {
            position: v(p.position),
            velocity: v(p.velocity),
            angular_velocity: v(p.angular_velocity),
            radius: p.radius,
            material: p.material,
        })
        .collect();
    Ok(Bodies {
        particles,
        release_s,
        clumps,
    })
}

/// The index of a validated material name (0 for one that validation
/// would have refused).
fn material_of(s: &crate::scene::Scene, name: &str) -> u32 {
    s.material_index(name).map(|i| i as u32).unwrap_or(0)
}

fn plane_walls(s: &crate::scene::Scene) -> Vec<PlaneWall> {
    s.planes
        .iter()
        .map(|p| PlaneWall {
            point: v(p.point_m),
            // validated non-zero; unit() at any scale
            normal: v(crate::scene::mesh::unit(p.normal).unwrap_or([0.0, 0.0, 1.0])),
            material: material_of(s, &p.material),
        })
        .collect()
}

/// The scene's meshes, built, each with its motion.
fn mesh_walls(loaded: &LoadedScene) -> Result<Vec<MeshWall>, ScoopError> {
    let s = &loaded.scene;
    let built = loaded.build_meshes()?;
    Ok(s.meshes
        .iter()
        .zip(built)
        .map(|(spec, mesh)| {
            let motion: Box<dyn crate::engine::MeshMotion> = match &spec.motion {
                MotionSpec::Fixed => Box::new(Fixed(RigidPose::IDENTITY)),
                MotionSpec::Linear {
                    velocity_m_s,
                    start_s,
                    end_s,
                } => Box::new(Linear {
                    origin: DVec3::ZERO,
                    velocity: v(*velocity_m_s),
                    start: *start_s,
                    end: end_s.unwrap_or(f64::INFINITY),
                }),
            };
            mesh_wall(
                &spec.name,
                material_of(s, &spec.material),
                mesh,
                spec.torque_reference_m.map(v).unwrap_or(DVec3::ZERO),
                motion,
            )
        })
        .collect())
}

/// The scene's time step checked against each material's smallest
/// particle and the fastest impact; the scene field that set it.
fn checked_time_step(
    loaded: &LoadedScene,
    dt: f64,
    materials: &[Material],
    pairs: &[ContactParams],
    particles: &[Particle],
    speed: f64,
) -> Result<&'static str, ScoopError> {
    let s = &loaded.scene;
    let mut smallest: Vec<(usize, f64)> = Vec::new();
    for g in &s.particles {
        let m = g.material();
        if let Some(mi) = s.material_index(m) {
            let r = particles
                .iter()
                .filter(|p| p.material as usize == mi)
                .map(|p| p.radius)
                .fold(f64::INFINITY, f64::min);
            if r.is_finite() {
                smallest.push((mi, r));
            }
        }
    }
    // The scene's time step is either given or a fraction of the Rayleigh time.
    let dt_path = if s.time.dt_s.is_some() {
        "$.time.dt_s"
    } else {
        "$.time.rayleigh_fraction"
    };
    check_time_step(
        dt,
        &StepCheck {
            materials,
            particle_materials: &smallest,
            pairs,
            impact_speed: speed,
        },
    )
    .map_err(|e| SceneError::invalid(dt_path, e.to_string()).with_origin(&loaded.origin))?;
    Ok(dt_path)
}

/// The steps of the scene's duration and of its output interval.
fn step_counts(loaded: &LoadedScene, dt: f64, dt_path: &str) -> Result<(u64, u64), ScoopError> {
    let s = &loaded.scene;
    let clock = Clock::new(dt);
    let steps_f = clock.steps_to_cover(s.time.duration_s);
    if steps_f > MAX_STEPS as f64 {
        return Err(SceneError::invalid(
            "$.time.duration_s",
            format!(
                "{} s at a time step of {dt:.3e} s ({dt_path}) is {steps_f:.3e} steps, more than the {MAX_STEPS:.0e} \
                 one run may take; shorten the duration, or check the materials and radii that set the step",
                crate::scene::show_number(s.time.duration_s)
            ),
        )
        .with_origin(&loaded.origin)
        .into());
    }
    Ok((
        steps_f as u64,
        clock.interval_steps(s.time.output_interval_s),
    ))
}

/// How fine a mesh is against the particles it meets: its triangles and
/// their shortest and longest edges.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshFineness {
    pub name: String,
    pub triangles: usize,
    pub min_edge_m: f64,
    pub max_edge_m: f64,
    /// The largest particle diameter it is compared with, m.
    pub particle_diameter_m: f64,
    /// The most triangles a particle can be within reach of at once (its
    /// radius and the skin): an upper bound, on cells of a quarter of the
    /// reach ([`crate::engine::most_triangles_in_reach`]).
    pub most_in_reach: Option<usize>,
}

impl MeshFineness {
    /// The fineness of `mesh` against particles up to `max_radius_m`
    /// that find the triangles within `skin_m` of their surface.
    pub fn of(mesh: &MeshWall, max_radius_m: f64, skin_m: f64) -> Self {
        Self::of_triangles(
            &mesh.name,
            &mesh.vertices,
            &mesh.triangles,
            max_radius_m,
            skin_m,
        )
    }

    /// The same of a mesh given by its vertices and triangles.
    pub fn of_triangles(
        name: &str,
        vertices: &[DVec3],
        triangles: &[[u32; 3]],
        max_radius_m: f64,
        skin_m: f64,
    ) -> Self {
        let d = 2.0 * max_radius_m;
        let reach = max_radius_m + skin_m;
        let most_in_reach =
            crate::engine::most_triangles_in_reach(vertices, triangles, reach, reach / 4.0);
        let (min_edge_m, max_edge_m) =
            crate::engine::edge_range(vertices, triangles).unwrap_or((f64::NAN, f64::NAN));
        Self {
            name: name.to_string(),
            triangles: triangles.len(),
            min_edge_m,
            max_edge_m,
            particle_diameter_m: d,
            most_in_reach,
        }
    }

    /// One line for `scoop check`: the triangles, their edges in mm and in
    /// particle diameters, and the most a particle can be near (as many
    /// wall candidates as the engine then keeps a particle for this mesh).
    pub fn describe(&self) -> String {
        let d = self.particle_diameter_m;
        format!(
            "mesh {} ({} triangles, edges {:.1} to {:.1} mm = {:.2} to {:.2} particle diameters; \
             at most {} near one particle, kept as its wall candidates)",
            self.name,
            self.triangles,
            1e3 * self.min_edge_m,
            1e3 * self.max_edge_m,
            self.min_edge_m / d,
            self.max_edge_m / d,
            self.most_in_reach
                .map_or("? (too fine to bound: 256 kept)".to_string(), |n| n
                    .to_string()),
        )
    }

    /// A warning when the mesh is too fine over too large a span for the
    /// bound: the engine then keeps 256 candidates a particle for it, and a
    /// run stops with a wall candidate overflow where a particle is near
    /// more.
    pub fn warning(&self) -> Option<String> {
        self.most_in_reach.is_none().then(|| {
            format!(
                "mesh {}: too fine (edges down to {:.2} mm, a particle {:.2} mm across) over too large a span \
                 to bound how many of its triangles one particle can be near; the engine keeps 256 a particle, \
                 and a run stops with a wall candidate overflow where a particle is near more; remesh with \
                 edges of about a particle diameter where the surface is flat",
                self.name,
                1e3 * self.min_edge_m,
                1e3 * self.particle_diameter_m,
            )
        })
    }
}

/// The engine's rolling model for a scene's `rolling_model`.
pub fn engine_rolling(model: crate::scene::RollingModel) -> RollingModel {
    match model {
        crate::scene::RollingModel::ConstantTorque => RollingModel::ConstantTorque,
        crate::scene::RollingModel::ConstantTorqueOwnSpin => RollingModel::ConstantTorqueOwnSpin,
        crate::scene::RollingModel::Epsd => RollingModel::Epsd,
        crate::scene::RollingModel::Cdt => RollingModel::Cdt,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::point_triangle_distance;

    fn plate(edge_m: f64, n: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        // an n x n grid of squares, each two right triangles
        let mut vertices = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                vertices.push(DVec3::new(
                    f64::from(i) * edge_m,
                    f64::from(j) * edge_m,
                    0.0,
                ));
            }
        }
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        (vertices, triangles)
    }

    #[test]
    fn a_plate_s_edges_are_its_sides_and_diagonals() {
        let (v, t) = plate(0.01, 3);
        let f = MeshFineness::of_triangles("plate", &v, &t, 0.003, 0.001);
        assert_eq!(f.triangles, 18);
        assert!((f.min_edge_m - 0.01).abs() < 1e-15);
        assert!((f.max_edge_m - 0.01 * 2f64.sqrt()).abs() < 1e-15);
        assert!(f.warning().is_none(), "10 mm edges against 6 mm spheres");
        // a sphere of reach 4 mm is near the triangles of the squares
        // around one grid node at most (4 x 2), and the bound on cells of
        // 1 mm adds at most the next row
        let n = f.most_in_reach.expect("binned");
        assert!((6..=14).contains(&n), "{n}");
        assert!(
            f.describe().starts_with(
                "mesh plate (18 triangles, edges 10.0 to 14.1 mm = 1.67 to 2.36 particle diameters; at most"
            ),
            "{}",
            f.describe()
        );
    }

    /// Triangles finer than a particle are bounded and kept (the engine
    /// sizes its candidate rows from the bound), so nothing is warned of.
    #[test]
    fn triangles_finer_than_a_particle_are_kept() {
        let (v, t) = plate(0.002, 10);
        let f = MeshFineness::of_triangles("lip", &v, &t, 0.003, 0.001);
        assert!(f.warning().is_none());
        let n = f.most_in_reach.expect("binned");
        assert!(n > 16, "{n}: more than the 16 a row held before");
        assert!(
            f.describe()
                .contains(&format!("at most {n} near one particle, kept")),
            "{}",
            f.describe()
        );
        let mesh = MeshWall {
            name: "lip".into(),
            material: 1,
            vertices: v,
            triangles: t,
            torque_reference: DVec3::ZERO,
            motion: Box::new(crate::engine::Fixed(crate::engine::RigidPose::IDENTITY)),
        };
        assert_eq!(
            crate::engine::wall_candidates_needed(std::slice::from_ref(&mesh), 0.004),
            n as u32
        );
    }

    /// The bound counts every triangle within reach of the worst point,
    /// checked against brute force over sample points.
    #[test]
    fn the_bound_holds_every_triangle_near_a_point() {
        let (v, t) = plate(0.0015, 12);
        let reach = 0.004;
        let bound =
            crate::engine::most_triangles_in_reach(&v, &t, reach, reach / 4.0).expect("binned");
        let near = |p: DVec3| {
            t.iter()
                .filter(|tri| {
                    let [a, b, c] = tri.map(|i| v[i as usize]);
                    point_triangle_distance(p, a, b, c) < reach
                })
                .count()
        };
        for k in 0..50 {
            let f = f64::from(k) / 50.0;
            let p = DVec3::new(0.018 * f, 0.018 * (1.0 - f), 0.002 * f);
            assert!(near(p) <= bound, "{} near at {p}, bound {bound}", near(p));
        }
    }

    #[test]
    fn the_distance_to_a_triangle_from_each_of_its_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let d = |p: DVec3| point_triangle_distance(p, a, b, c);
        assert!((d(DVec3::new(0.2, 0.2, 0.5)) - 0.5).abs() < 1e-15, "face");
        assert!(
            (d(DVec3::new(-1.0, -1.0, 0.0)) - 2f64.sqrt()).abs() < 1e-15,
            "vertex a"
        );
        assert!(
            (d(DVec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-15,
            "vertex b"
        );
        assert!(
            (d(DVec3::new(0.5, -0.3, 0.4)) - 0.5).abs() < 1e-15,
            "edge ab"
        );
        assert!(
            (d(DVec3::new(-0.3, 0.5, 0.4)) - 0.5).abs() < 1e-15,
            "edge ac"
        );
        let on_bc = DVec3::new(0.5, 0.5, 0.0) + DVec3::new(1.0, 1.0, 0.0).normalize() * 0.3;
        assert!((d(on_bc) - 0.3).abs() < 1e-15, "edge bc");
    }
}

#[cfg(test)]
mod time_step_tests {
    use super::*;
    use crate::test_log::{install_test_logger, warnings};

    /// A scoop stepped at a fraction of its pile's step is checked, and
    /// warned of, at the step it takes, not at the pile's.
    #[test]
    fn a_fraction_of_the_step_is_checked_at_that_step() {
        install_test_logger();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pile.json");
        let loaded = crate::scene::load_scene(&path).unwrap();
        let own = prepare(&loaded).unwrap();
        let (steps, output_steps) = (own.steps, own.output_steps);
        let warned_at = |dt: f64| {
            let head = format!("time step {dt:.3e} s resolves the shortest contact");
            warnings().iter().any(|w| w.starts_with(&head))
        };
        // the default pile's step resolves its fastest contact in 14 steps
        assert!(warned_at(own.dt), "{:?}", warnings());
        for factor in [0.9, 0.25] {
            let p = prepare_at(&loaded, factor).unwrap();
            assert_eq!(p.dt, own.dt * factor);
            assert_eq!(p.setup.dt, p.dt);
            assert!(p.steps > steps && p.output_steps > output_steps);
        }
        // 12.5 steps a contact at 0.9 of the step; 56 at a quarter
        assert!(warned_at(own.dt * 0.9), "{:?}", warnings());
        assert!(!warned_at(own.dt * 0.25), "{:?}", warnings());
        assert_eq!(prepare_at(&loaded, 1.0).unwrap().dt, own.dt);
    }
}
