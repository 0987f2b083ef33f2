//! Clump templates: the component spheres, the user-facing description (JSON)
//! and its validation, and the library of normalised ore shapes.

use super::{ClumpError, Result};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One component sphere of a clump, in the template frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentSphere {
    /// Centre of the sphere in the template frame, metres.
    pub offset_m: [f64; 3],
    /// Radius, metres (> 0).
    pub radius_m: f64,
}

impl ComponentSphere {
    pub(super) fn centre(&self) -> DVec3 {
        DVec3::from_array(self.offset_m)
    }
}

/// A rigid multi-sphere particle shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClumpTemplate {
    pub name: String,
    pub spheres: Vec<ComponentSphere>,
}

impl ClumpTemplate {
    /// Parses a template from JSON and validates it.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let t: ClumpTemplate =
            serde_json::from_str(text).map_err(|e| ClumpError::Json(e.to_string()))?;
        t.validate()?;
        Ok(t)
    }

    /// Checks: at least one sphere, finite offsets, finite positive radii,
    /// and a connected union: every sphere must be reachable from sphere 0
    /// through spheres that overlap or touch. The error names the first sphere
    /// that is not reachable.
    pub fn validate(&self) -> Result<()> {
        let name = || self.name.clone();
        if self.spheres.is_empty() {
            return Err(ClumpError::NoSpheres { name: name() });
        }
        for (index, s) in self.spheres.iter().enumerate() {
            if !s.offset_m.iter().all(|c| c.is_finite()) {
                return Err(ClumpError::BadOffset {
                    name: name(),
                    index,
                    value: s.offset_m,
                });
            }
            if !(s.radius_m.is_finite() && s.radius_m > 0.0) {
                return Err(ClumpError::BadRadius {
                    name: name(),
                    index,
                    value: s.radius_m,
                });
            }
        }
        // Breadth-first search over the "overlaps or touches" graph.
        let n = self.spheres.len();
        let mut reached = vec![false; n];
        let mut queue = vec![0usize];
        reached[0] = true;
        while let Some(i) = queue.pop() {
            let si = &self.spheres[i];
            for (j, sj) in self.spheres.iter().enumerate() {
                if reached[j] {
                    continue;
                }
                let reach = si.radius_m + sj.radius_m;
                // Touching counts; allow for rounding of a given contact distance.
                if si.centre().distance(sj.centre()) <= reach * (1.0 + 1e-12) {
                    reached[j] = true;
                    queue.push(j);
                }
            }
        }
        if let Some(index) = reached.iter().position(|r| !r) {
            return Err(ClumpError::Disconnected {
                name: name(),
                index,
            });
        }
        Ok(())
    }

    /// The template with all lengths (offsets and radii) multiplied by `s`.
    pub fn scaled(&self, s: f64) -> Result<Self> {
        check_scale(s)?;
        Ok(Self {
            name: self.name.clone(),
            spheres: self
                .spheres
                .iter()
                .map(|c| ComponentSphere {
                    offset_m: (DVec3::from_array(c.offset_m) * s).to_array(),
                    radius_m: c.radius_m * s,
                })
                .collect(),
        })
    }
}

pub(super) fn check_scale(s: f64) -> Result<()> {
    if s.is_finite() && s > 0.0 {
        Ok(())
    } else {
        Err(ClumpError::BadScale { value: s })
    }
}

/// Volume of the lens (intersection) of two spheres of equal radius `r` whose
/// centres are `d` apart (0 when d >= 2r).
pub fn lens_volume(r: f64, d: f64) -> f64 {
    if d >= 2.0 * r {
        0.0
    } else {
        PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0
    }
}

/// Names accepted by [`library`].
pub fn library_names() -> &'static [&'static str] {
    &["sphere", "pair", "triangle", "tetra", "elongated"]
}

/// A normalised ore shape, or `None` for an unknown name (see
/// [`library_names`]). Every shape is built from equal spheres, centred on its
/// centre of mass (the origin), and scaled so that its union volume is
/// 4/3 pi: volume-equivalent radius 1. Multiply by a particle radius with
/// [`ClumpTemplate::scaled`]. Spacings are chosen so that no three spheres
/// share a point, which makes the volume exact by inclusion-exclusion of
/// pairwise lenses; in units of the component radius r:
///
/// - `sphere`: one sphere (r = 1); the reference round particle.
/// - `pair`: two spheres, centres 1.0 r apart along x (aspect ratio 1.5); a
///   "peanut", the simplest non-round fragment.
/// - `triangle`: three spheres at the corners of an equilateral triangle of side
///   1.8 r in the x-y plane; a flat, slabby fragment (oblate symmetric top).
/// - `tetra`: four spheres at the corners of a regular tetrahedron of edge
///   1.8 r; a blocky, angular fragment (isotropic inertia, but interlocking).
/// - `elongated`: three spheres in a row along x, 1.5 r apart (aspect ratio
///   2.5); a rod-like, prolate fragment.
pub fn library(name: &str) -> Option<ClumpTemplate> {
    // (unit-radius centres, pairwise centre distance, number of overlapping pairs)
    let (centres, d, pairs): (Vec<DVec3>, f64, f64) = match name {
        "sphere" => (vec![DVec3::ZERO], 0.0, 0.0),
        "pair" => (
            vec![DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)],
            1.0,
            1.0,
        ),
        "triangle" => {
            let d = 1.8;
            let rc = d / 3f64.sqrt(); // circumradius
            let c = (0..3)
                .map(|k| {
                    let a = 2.0 * PI * k as f64 / 3.0;
                    DVec3::new(rc * a.cos(), rc * a.sin(), 0.0)
                })
                .collect();
            (c, d, 3.0)
        }
        "tetra" => {
            let d = 1.8;
            // Alternate cube corners (+-1,+-1,+-1) form a regular tetrahedron of edge 2*sqrt(2).
            let k = d / (2.0 * 2f64.sqrt());
            let c = [
                [1.0, 1.0, 1.0],
                [1.0, -1.0, -1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, -1.0, 1.0],
            ]
            .iter()
            .map(|p| DVec3::from_array(*p) * k)
            .collect();
            (c, d, 6.0)
        }
        "elongated" => (
            vec![
                DVec3::new(-1.5, 0.0, 0.0),
                DVec3::ZERO,
                DVec3::new(1.5, 0.0, 0.0),
            ],
            1.5,
            2.0,
        ),
        _ => return None,
    };
    let n = centres.len() as f64;
    let unit_sphere = 4.0 / 3.0 * PI;
    let volume = n * unit_sphere - pairs * lens_volume(1.0, d);
    let s = (unit_sphere / volume).cbrt();
    Some(ClumpTemplate {
        name: name.to_string(),
        spheres: centres
            .iter()
            .map(|c| ComponentSphere {
                offset_m: (*c * s).to_array(),
                radius_m: s,
            })
            .collect(),
    })
}
