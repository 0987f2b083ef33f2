//! Shared test set-up: a device per test, materials, and small worlds.
#![allow(dead_code)]

use glam::DVec3;
use scoop::engine::{MeshWall, Particle, PlaneWall, RollingModel, World, WorldSetup};
use scoop::gpu::{AdapterChoice, GpuContext};
use scoop::physics::material::pair_table;
use scoop::physics::{Interaction, Material};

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
pub fn materials(
    ore_ore: Interaction,
    ore_steel: Interaction,
) -> (Vec<Material>, Vec<scoop::physics::ContactParams>) {
    let m = vec![ORE, STEEL];
    let pairs = pair_table(&m, |a, b| {
        Some(if a == 0 && b == 0 { ore_ore } else { ore_steel })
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
    pub rolling: RollingModel,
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
            rolling: RollingModel::ConstantTorque,
        }
    }

    pub fn world(self, ctx: &GpuContext) -> World {
        let (materials, pairs) = materials(self.ore_ore, self.ore_steel);
        let r_max = self.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        World::new(
            ctx,
            WorldSetup {
                materials,
                pairs,
                particles: self.particles,
                planes: self.planes,
                meshes: self.meshes,
                gravity: self.gravity,
                dt: self.dt,
                domain_min: self.domain.0,
                domain_max: self.domain.1,
                skin: 0.4 * r_max,
                max_neighbours: 32,
                rolling: self.rolling,
                runaway_speed: 50.0,
            },
        )
        .expect("world")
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

pub fn plane(point: DVec3, normal: DVec3, material: u32) -> PlaneWall {
    PlaneWall {
        point,
        normal,
        material,
    }
}
