//! The GPU discrete-element engine under Scoop: spheres and multi-sphere
//! clumps stepped against planes and triangle meshes with prescribed
//! motion, by WGSL compute kernels through wgpu, with the wrench on each
//! mesh read back. It knows no scene file, bucket, trajectory or paper:
//! its input is a [`engine::WorldSetup`], its errors are [`EngineError`].
//!
//! Layers: `gpu` (the device, the shaders and their one include mechanism,
//! kernels, buffers, the prefix scan, host mirrors of the GPU structs),
//! `physics` (materials, pair constants, the time step, an f64 mirror of the
//! contact law), `clump` (mass properties and the rigid-body step's CPU
//! twin), `engine` (the World: setup, step, batches, state, diagnosis).

pub mod clump;
pub mod engine;
pub mod error;
pub mod gpu;
pub mod physics;

pub use error::EngineError;
