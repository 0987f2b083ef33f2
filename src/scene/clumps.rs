//! Clump shapes of particle groups: a library shape or a template of
//! component spheres, normalised to a volume-equivalent radius of 1, with
//! the mass properties of the union.

use super::SceneError;
use super::spec::ClumpShapeSpec;
use crate::clump::{ClumpBody, ClumpTemplate, MIN_RESOLUTION, library, library_names};

/// Most columns per axis for the mass-property integration.
pub const MAX_RESOLUTION: usize = 4096;

/// A group's clump shape at volume-equivalent radius 1.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ClumpShape {
    /// component offsets (body frame) and radii, mass properties (unit density)
    pub body: ClumpBody,
    /// largest distance from the centre of mass to a component's surface
    pub bound: f64,
    /// smallest and largest component radius
    pub radius_min: f64,
    pub radius_max: f64,
}

/// Checks and builds the shape of `path` (a group's `clump` field).
pub(crate) fn clump_shape(path: &str, spec: &ClumpShapeSpec) -> Result<ClumpShape, SceneError> {
    if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&spec.resolution) {
        return Err(SceneError::invalid(
            format!("{path}.resolution"),
            format!(
                "resolution must be in [{MIN_RESOLUTION}, {MAX_RESOLUTION}] columns per axis, got {}",
                spec.resolution
            ),
        ));
    }
    let template = match (&spec.library, &spec.spheres) {
        (Some(name), None) => library(name).ok_or_else(|| {
            SceneError::invalid(
                format!("{path}.library"),
                format!(
                    "unknown clump shape '{name}'; the library has {}",
                    library_names().join(", ")
                ),
            )
        })?,
        (None, Some(spheres)) => {
            let t = ClumpTemplate {
                name: "custom".into(),
                spheres: spheres.clone(),
            };
            let mp = t
                .mass_properties(spec.resolution)
                .map_err(|e| SceneError::invalid(format!("{path}.spheres"), e.to_string()))?;
            t.scaled(1.0 / mp.equivalent_radius())
                .map_err(|e| SceneError::invalid(format!("{path}.spheres"), e.to_string()))?
        }
        _ => {
            return Err(SceneError::invalid(
                path,
                "give exactly one of `library` (a shape name) and `spheres` (component spheres)",
            ));
        }
    };
    let body = ClumpBody::from_template(&template, spec.resolution)
        .map_err(|e| SceneError::invalid(path, e.to_string()))?;
    let bound = body
        .component_offsets_body_m
        .iter()
        .zip(&body.component_radii_m)
        .map(|(c, r)| c.length() + r)
        .fold(0.0, f64::max);
    let radius_min = body
        .component_radii_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let radius_max = body.component_radii_m.iter().copied().fold(0.0, f64::max);
    Ok(ClumpShape {
        body,
        bound,
        radius_min,
        radius_max,
    })
}
