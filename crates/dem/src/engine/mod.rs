//! The DEM engine: particles stepped against planes and meshes with
//! prescribed motion, with the wrench on each mesh read back. It knows
//! nothing of buckets or papers.
//!
//! The `World` by concern: what it is built from (`setup`), its buffers'
//! one table (`buffers`), the world (`world`), the step encoder (`step`),
//! batches of steps and their readback (`batch`), its state in bytes
//! (`state`), reading it back (`inspect`), worlds side by side
//! (`worlds`) and one world's state among them (`world_state`).

mod batch;
mod buffers;
mod clock;
pub mod diagnosis;
mod inspect;
pub mod motion;
mod setup;
mod state;
mod step;
mod world;
mod world_state;
mod worlds;

pub use batch::{Advance, MAX_ADVANCE_STEPS, MAX_BATCH, Wrench, overlap_batches};
pub use buffers::BufferId;
pub use clock::Clock;
pub use diagnosis::{Diagnosis, Failure};
pub use motion::{Fixed, Linear, MeshMotion, RigidPose};
pub use setup::{
    ClumpSetup, MeshWall, NO_CLUMP, Particle, PlaneWall, RollingModel, WorldSetup, edge_range,
    most_triangles_in_reach, point_triangle_distance, triangle_bin_capacity,
    wall_candidates_needed,
};
pub use state::{EngineState, ParticleState, STATE_FORMAT};
pub use world::{Stats, World};
pub use worlds::{MAX_WORLDS, WorldShape};
