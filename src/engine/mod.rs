//! The DEM engine: particles stepped against planes and meshes with
//! prescribed motion, with the wrench on each mesh read back. It knows
//! nothing of buckets or papers.

pub mod diagnosis;
pub mod motion;
pub mod world;

pub use diagnosis::{Diagnosis, Failure};
pub use motion::{Fixed, Linear, MeshMotion, RigidPose};
pub use world::{
    Advance, ClumpSetup, EngineState, MAX_ADVANCE_STEPS, MeshWall, NO_CLUMP, Particle,
    ParticleState, PlaneWall, RollingModel, STATE_FORMAT, Stats, World, WorldSetup, Wrench,
};
