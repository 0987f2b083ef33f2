//! Multi-sphere "clump" particles: the rigid-cluster model of blasted ore used
//! by EDEM, LIGGGHTS `multisphere` and Chrono DEM-Engine.
//!
//! A clump is a rigid union of (usually overlapping) component spheres. The
//! contact model sees only the spheres; the dynamics see one rigid body with
//! the mass, centre of mass and inertia tensor of the *union* (overlaps counted
//! once, unlike the naive sum of sphere masses).
//!
//! The module has four parts:
//!
//! 1. [`ClumpTemplate`]: the user-facing description (JSON), and its validation.
//! 2. [`library`]: normalised ore shapes (`sphere`, `pair`, `triangle`, `tetra`,
//!    `elongated`), all of volume-equivalent radius 1.
//! 3. [`MassProperties`]: volume, centre of mass, inertia tensor, principal
//!    moments and axes of the union, by column integration
//!    ([`ClumpTemplate::mass_properties`]), exact for a single sphere.
//! 4. [`RigidBody`] / [`RigidState`]: the CPU twin of the clump integration
//!    kernel (symplectic Euler translation, NO_SQUISH rotation), and the
//!    gathering of component-sphere forces into a clump force and torque.
//!
//! Frames: the *template frame* is the frame in which `offset_m` is given. The
//! *body frame* has its origin at the centre of mass and its axes along the
//! principal axes (ascending moments, right-handed);
//! [`MassProperties::principal_axes`] rotates body to template, and
//! [`RigidState::orientation`] rotates body to world.

mod forces;
mod mass;
mod rigid;
mod template;

#[cfg(test)]
mod tests;

pub use forces::{ComponentForce, component_positions_world, gather_component_forces};
pub use mass::{MassProperties, principal_frame};
pub use rigid::{ClumpBody, RigidBody, RigidState};
pub use template::{ClumpTemplate, ComponentSphere, lens_volume, library, library_names};

/// Default number of integration columns per axis of the (x, y) bounding
/// rectangle for [`ClumpTemplate::mass_properties`] (512 x 512 columns; about
/// 3 ms for a four-sphere clump in a release build).
///
/// Accuracy measured by the tests at this resolution (relative errors against
/// closed forms, see `tests.rs`):
/// - two equal overlapping spheres (r = 1, centre distance 1.2, axis along x and
///   two oblique axes): volume <= 8.6e-6, inertia tensor <= 1.6e-5 (Frobenius
///   norm of the error over that of the tensor), centre of mass exact by symmetry;
/// - library shapes: volume <= 1.3e-5 (equivalent radius <= 4.2e-6);
/// - principal moments of a rotated and translated template agree to 6.7e-6.
///
/// The tests assert 1e-4 (`MP_TOL`), well inside the 0.5 % target. For
/// reference, resolution 256 gives 1.2e-5 / 4.8e-5 and resolution 32 gives
/// 2.7e-4 / 2.4e-3 (volume / inertia) on the two-sphere case; the error falls
/// roughly as resolution^-1.5 (the integrand has a square-root edge at the
/// silhouette of the union).
pub const DEFAULT_RESOLUTION: usize = 512;

/// Smallest accepted resolution for [`ClumpTemplate::mass_properties`].
pub const MIN_RESOLUTION: usize = 8;

/// Errors of the clump module. Each message names the offending field and
/// says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClumpError {
    #[error("clump template '{name}': `spheres` is empty; add at least one component sphere")]
    NoSpheres { name: String },
    #[error(
        "clump template '{name}': spheres[{index}].radius_m = {value} is invalid; it must be finite and > 0"
    )]
    BadRadius {
        name: String,
        index: usize,
        value: f64,
    },
    #[error(
        "clump template '{name}': spheres[{index}].offset_m = {value:?} is invalid; all three components must be finite"
    )]
    BadOffset {
        name: String,
        index: usize,
        value: [f64; 3],
    },
    #[error(
        "clump template '{name}': spheres[{index}] neither overlaps nor touches the rest of the clump \
         (the union is not connected); move it closer or enlarge its radius_m"
    )]
    Disconnected { name: String, index: usize },
    #[error("mass-property resolution = {value} is too small; use at least {min}")]
    BadResolution { value: usize, min: usize },
    #[error("scale factor = {value} is invalid; it must be finite and > 0")]
    BadScale { value: f64 },
    #[error("density_kg_m3 = {value} is invalid; it must be finite and > 0")]
    BadDensity { value: f64 },
    #[error("mass_kg = {value} is invalid; it must be finite and > 0")]
    BadMass { value: f64 },
    #[error(
        "principal_moments_kg_m2 = {value:?} is invalid; each must be finite and > 0, and each must not \
         exceed the sum of the other two (triangle inequality of a rigid body)"
    )]
    BadInertia { value: [f64; 3] },
    #[error("dt_s = {value} is invalid; the time step must be finite and > 0")]
    BadTimeStep { value: f64 },
    #[error(
        "component_forces[{index}].component = {component} is out of range; the clump '{name}' has {count} \
         component spheres (indices 0..{count})"
    )]
    BadComponent {
        name: String,
        index: usize,
        component: usize,
        count: usize,
    },
    #[error("invalid clump template JSON: {0}")]
    Json(String),
}

pub type Result<T> = std::result::Result<T, ClumpError>;
