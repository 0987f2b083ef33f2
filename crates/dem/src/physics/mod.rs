//! The physics that is independent of the GPU: materials and pair constants,
//! closed forms, the time step, and an f64 mirror of the contact law.

pub mod contact;
pub mod material;
pub mod periodic;
pub mod timestep;

pub use material::{ContactParams, Interaction, Material};
