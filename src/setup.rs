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
    let meshes = mesh_walls(loaded)?;
    let dt = s
        .time_step_s()
        .ok_or_else(|| ScoopError::Invalid("the scene has no particles".into()))?;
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

/// The engine's rolling model for a scene's `rolling_model`.
pub fn engine_rolling(model: crate::scene::RollingModel) -> RollingModel {
    match model {
        crate::scene::RollingModel::ConstantTorque => RollingModel::ConstantTorque,
        crate::scene::RollingModel::ConstantTorqueOwnSpin => RollingModel::ConstantTorqueOwnSpin,
        crate::scene::RollingModel::Epsd => RollingModel::Epsd,
        crate::scene::RollingModel::Cdt => RollingModel::Cdt,
    }
}
