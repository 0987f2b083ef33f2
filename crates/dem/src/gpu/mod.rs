//! Everything that talks to wgpu: the device, the shaders, pipelines and buffers.

pub mod buffers;
pub mod context;
pub mod kernel;
pub mod scan;
pub mod shaders;
pub mod types;

pub use context::{AdapterChoice, GpuContext};
