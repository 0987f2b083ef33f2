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

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[cfg(test)]
mod tests;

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

// ---------------------------------------------------------------------------
// 1. Template
// ---------------------------------------------------------------------------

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
    fn centre(&self) -> DVec3 {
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

    /// Mass properties of the union of the spheres (unit density), by column
    /// integration with `resolution` x `resolution` columns over the (x, y)
    /// bounding rectangle of the union.
    ///
    /// Method: for each column (midpoint of an (x, y) cell) the union of the
    /// spheres is an exact union of z-intervals, so the z-integrals of 1, z and
    /// z^2 are exact; only the (x, y) integration is a midpoint rule (with the
    /// exact cell correction h^2/12 for x^2 and y^2). This is far more accurate
    /// than 3D voxel counting at the same cost: at [`DEFAULT_RESOLUTION`] the
    /// relative errors measured by the tests are below 1.3e-5 (volume) and
    /// 1.6e-5 (inertia, relative to the tensor norm); the tests assert 1e-4.
    /// A single sphere uses the exact closed form. Cost: resolution^2 x
    /// spheres square roots.
    pub fn mass_properties(&self, resolution: usize) -> Result<MassProperties> {
        self.validate()?;
        if resolution < MIN_RESOLUTION {
            return Err(ClumpError::BadResolution {
                value: resolution,
                min: MIN_RESOLUTION,
            });
        }
        let bounding = |com: DVec3| {
            self.spheres
                .iter()
                .map(|s| s.centre().distance(com) + s.radius_m)
                .fold(0.0, f64::max)
        };
        if let [s] = self.spheres.as_slice() {
            let r = s.radius_m;
            let volume = 4.0 / 3.0 * PI * r.powi(3);
            let i = 0.4 * volume * r * r;
            return Ok(MassProperties {
                volume_m3: volume,
                center_of_mass_m: s.centre(),
                inertia_m5: DMat3::from_diagonal(DVec3::splat(i)),
                principal_moments_m5: DVec3::splat(i),
                principal_axes: DQuat::IDENTITY,
                bounding_radius_m: r,
            });
        }
        let m = integrate_union(&self.spheres, resolution);
        let c = m.m1 / m.m0;
        let com = m.origin + c;
        // Second moment about the centre of mass, then inertia = tr(S) 1 - S.
        let s = m.m2 - m.m0 * outer(c, c);
        let inertia = DMat3::from_diagonal(DVec3::splat(trace(s))) - s;
        let (moments, axes) = principal_frame(inertia);
        log::debug!(
            "clump '{}': volume {:.6e} m^3, com {:?}, principal moments {:?} (resolution {})",
            self.name,
            m.m0,
            com,
            moments,
            resolution
        );
        Ok(MassProperties {
            volume_m3: m.m0,
            center_of_mass_m: com,
            inertia_m5: inertia,
            principal_moments_m5: moments,
            principal_axes: axes,
            bounding_radius_m: bounding(com),
        })
    }
}

fn check_scale(s: f64) -> Result<()> {
    if s.is_finite() && s > 0.0 {
        Ok(())
    } else {
        Err(ClumpError::BadScale { value: s })
    }
}

// ---------------------------------------------------------------------------
// 2. Library
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// 3. Mass properties
// ---------------------------------------------------------------------------

/// Mass properties of a clump for unit density (multiply volume and inertia
/// by the density; see [`MassProperties::mass_kg`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// Volume of the union, m^3 (= mass at unit density).
    pub volume_m3: f64,
    /// Centre of mass in the template frame, m.
    pub center_of_mass_m: DVec3,
    /// Inertia tensor about the centre of mass, template axes, unit density (m^5).
    pub inertia_m5: DMat3,
    /// Principal moments, ascending (m^5, unit density).
    pub principal_moments_m5: DVec3,
    /// Rotation from the body (principal) frame to the template frame; its
    /// columns are the principal axes, right-handed.
    pub principal_axes: DQuat,
    /// Radius of the smallest sphere about the centre of mass that holds the clump, m.
    pub bounding_radius_m: f64,
}

impl MassProperties {
    /// Radius of the sphere of the same volume, m.
    pub fn equivalent_radius(&self) -> f64 {
        (3.0 * self.volume_m3 / (4.0 * PI)).cbrt()
    }

    /// Radius about the centre of mass enclosing every component sphere, m.
    pub fn bounding_radius(&self) -> f64 {
        self.bounding_radius_m
    }

    /// Mass for the given density, kg.
    pub fn mass_kg(&self, density_kg_m3: f64) -> Result<f64> {
        check_density(density_kg_m3)?;
        Ok(self.volume_m3 * density_kg_m3)
    }

    /// Principal moments for the given density, kg m^2.
    pub fn principal_moments_kg_m2(&self, density_kg_m3: f64) -> Result<DVec3> {
        check_density(density_kg_m3)?;
        Ok(self.principal_moments_m5 * density_kg_m3)
    }

    /// Mass properties of the clump with all lengths multiplied by `s`:
    /// volume s^3, centre of mass and bounding radius s, inertia s^5, axes unchanged.
    pub fn scaled(&self, s: f64) -> Result<Self> {
        check_scale(s)?;
        let s5 = s.powi(5);
        Ok(Self {
            volume_m3: self.volume_m3 * s.powi(3),
            center_of_mass_m: self.center_of_mass_m * s,
            inertia_m5: self.inertia_m5 * s5,
            principal_moments_m5: self.principal_moments_m5 * s5,
            principal_axes: self.principal_axes,
            bounding_radius_m: self.bounding_radius_m * s,
        })
    }

    /// Template-frame point to body (principal, centred) frame.
    pub fn template_to_body(&self, p: DVec3) -> DVec3 {
        self.principal_axes.inverse() * (p - self.center_of_mass_m)
    }
}

fn check_density(d: f64) -> Result<()> {
    if d.is_finite() && d > 0.0 {
        Ok(())
    } else {
        Err(ClumpError::BadDensity { value: d })
    }
}

/// Raw moments about `origin`: m0 = int 1, m1 = int r, m2 = int r r^T.
struct RawMoments {
    origin: DVec3,
    m0: f64,
    m1: DVec3,
    m2: DMat3,
}

fn integrate_union(spheres: &[ComponentSphere], n: usize) -> RawMoments {
    let lo = spheres
        .iter()
        .map(|s| s.centre() - DVec3::splat(s.radius_m))
        .fold(DVec3::splat(f64::INFINITY), DVec3::min);
    let hi = spheres
        .iter()
        .map(|s| s.centre() + DVec3::splat(s.radius_m))
        .fold(DVec3::splat(f64::NEG_INFINITY), DVec3::max);
    // Integrate relative to the box centre to limit cancellation.
    let origin = 0.5 * (lo + hi);
    let local: Vec<(DVec3, f64)> = spheres
        .iter()
        .map(|s| (s.centre() - origin, s.radius_m * s.radius_m))
        .collect();
    let hx = (hi.x - lo.x) / n as f64;
    let hy = (hi.y - lo.y) / n as f64;
    let area = hx * hy;
    let (cx2, cy2) = (hx * hx / 12.0, hy * hy / 12.0);
    let (mut m0, mut mx, mut my, mut mz) = (0.0, 0.0, 0.0, 0.0);
    let (mut xx, mut yy, mut zz, mut xy, mut xz, mut yz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut intervals: Vec<(f64, f64)> = Vec::with_capacity(spheres.len());
    for i in 0..n {
        let x = lo.x - origin.x + (i as f64 + 0.5) * hx;
        for j in 0..n {
            let y = lo.y - origin.y + (j as f64 + 0.5) * hy;
            intervals.clear();
            for (c, r2) in &local {
                let q = r2 - (x - c.x).powi(2) - (y - c.y).powi(2);
                if q > 0.0 {
                    let h = q.sqrt();
                    intervals.push((c.z - h, c.z + h));
                }
            }
            if intervals.is_empty() {
                continue;
            }
            intervals.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            // Column integrals of 1, z, z^2 over the union of the intervals.
            let (mut l, mut z1, mut z2) = (0.0, 0.0, 0.0);
            let mut add = |a: f64, b: f64| {
                l += b - a;
                z1 += 0.5 * (b * b - a * a);
                z2 += (b * b * b - a * a * a) / 3.0;
            };
            let (mut a, mut b) = intervals[0];
            for &(s, e) in &intervals[1..] {
                if s > b {
                    add(a, b);
                    (a, b) = (s, e);
                } else {
                    b = b.max(e);
                }
            }
            add(a, b);
            m0 += l;
            mx += x * l;
            my += y * l;
            mz += z1;
            xx += (x * x + cx2) * l;
            yy += (y * y + cy2) * l;
            zz += z2;
            xy += x * y * l;
            xz += x * z1;
            yz += y * z1;
        }
    }
    let m2 = DMat3::from_cols(
        DVec3::new(xx, xy, xz),
        DVec3::new(xy, yy, yz),
        DVec3::new(xz, yz, zz),
    ) * area;
    RawMoments {
        origin,
        m0: m0 * area,
        m1: DVec3::new(mx, my, mz) * area,
        m2,
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

fn trace(m: DMat3) -> f64 {
    m.x_axis.x + m.y_axis.y + m.z_axis.z
}

/// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations.
/// Returns the eigenvalues ascending and the rotation whose columns are the
/// matching unit eigenvectors (right-handed).
pub fn principal_frame(m: DMat3) -> (DVec3, DQuat) {
    // Symmetrise against rounding; then a[col][row] = a[row][col].
    let mut a = ((m + m.transpose()) * 0.5).to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; // v[row][col], V <- V J
    let scale = a.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    for _sweep in 0..64 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off <= (1e-15 * scale).powi(2) || scale == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[p][q];
            if apq == 0.0 {
                continue;
            }
            // Rotation angle zeroing a[p][q] (Golub & Van Loan, sym. Schur 2x2).
            let tau = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let t = if tau == 0.0 { 1.0 } else { t };
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            // a <- J^T a J with J the (p, q) rotation [[c, s], [-s, c]].
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
            for vk in v.iter_mut() {
                let vp = vk[p];
                let vq = vk[q];
                vk[p] = c * vp - s * vq;
                vk[q] = s * vp + c * vq;
            }
        }
    }
    // v is stored as rows-of-components: v[row][k] is component `row` of eigenvector k.
    let mut pairs: Vec<(f64, DVec3)> = (0..3)
        .map(|k| (a[k][k], DVec3::new(v[0][k], v[1][k], v[2][k])))
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let e0 = pairs[0].1.normalize();
    let e1 = (pairs[1].1 - e0 * e0.dot(pairs[1].1)).normalize();
    let e2 = e0.cross(e1); // right-handed by construction
    let rot = DMat3::from_cols(e0, e1, e2);
    (
        DVec3::new(pairs[0].0, pairs[1].0, pairs[2].0),
        DQuat::from_mat3(&rot).normalize(),
    )
}

// ---------------------------------------------------------------------------
// 4. Rigid-body integration
// ---------------------------------------------------------------------------

/// A clump ready for simulation: mass properties plus the component spheres
/// in the body (principal, centred) frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClumpBody {
    pub name: String,
    pub mass_properties: MassProperties,
    /// Component sphere centres in the body frame, m.
    pub component_offsets_body_m: Vec<DVec3>,
    /// Component sphere radii, m.
    pub component_radii_m: Vec<f64>,
}

impl ClumpBody {
    /// Validates the template, integrates its mass properties at `resolution`
    /// and expresses the components in the body frame.
    pub fn from_template(template: &ClumpTemplate, resolution: usize) -> Result<Self> {
        let mp = template.mass_properties(resolution)?;
        Ok(Self {
            name: template.name.clone(),
            mass_properties: mp,
            component_offsets_body_m: template
                .spheres
                .iter()
                .map(|s| mp.template_to_body(s.centre()))
                .collect(),
            component_radii_m: template.spheres.iter().map(|s| s.radius_m).collect(),
        })
    }

    /// The rigid body (mass and principal moments) at the given density.
    pub fn rigid_body(&self, density_kg_m3: f64) -> Result<RigidBody> {
        RigidBody::new(
            self.mass_properties.mass_kg(density_kg_m3)?,
            self.mass_properties
                .principal_moments_kg_m2(density_kg_m3)?,
        )
    }
}

/// Dynamic state of one clump.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidState {
    /// Centre of mass, world frame, m.
    pub position: DVec3,
    /// Velocity of the centre of mass, world frame, m/s.
    pub velocity: DVec3,
    /// Rotation body -> world (unit quaternion).
    pub orientation: DQuat,
    /// Angular velocity in the body (principal) frame, rad/s.
    pub angular_velocity_body: DVec3,
}

impl RigidState {
    pub fn at_rest(position: DVec3) -> Self {
        Self {
            position,
            velocity: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
            angular_velocity_body: DVec3::ZERO,
        }
    }

    /// World point to body frame.
    pub fn world_to_body(&self, p_world: DVec3) -> DVec3 {
        self.orientation.inverse() * (p_world - self.position)
    }

    /// Body point to world frame.
    pub fn body_to_world(&self, p_body: DVec3) -> DVec3 {
        self.position + self.orientation * p_body
    }

    /// Angular velocity in the world frame, rad/s.
    pub fn angular_velocity_world(&self) -> DVec3 {
        self.orientation * self.angular_velocity_body
    }
}

/// Mass and principal moments of a clump (body principal frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidBody {
    mass_kg: f64,
    principal_moments_kg_m2: DVec3,
}

impl RigidBody {
    /// Validates mass > 0 and principal moments > 0 that satisfy the triangle
    /// inequality I_a <= I_b + I_c (to a relative 1e-9).
    pub fn new(mass_kg: f64, principal_moments_kg_m2: DVec3) -> Result<Self> {
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(ClumpError::BadMass { value: mass_kg });
        }
        let i = principal_moments_kg_m2;
        let ok = i.is_finite()
            && i.min_element() > 0.0
            && (0..3).all(|k| i[k] <= (i[(k + 1) % 3] + i[(k + 2) % 3]) * (1.0 + 1e-9));
        if !ok {
            return Err(ClumpError::BadInertia {
                value: i.to_array(),
            });
        }
        Ok(Self {
            mass_kg,
            principal_moments_kg_m2: i,
        })
    }

    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    pub fn principal_moments_kg_m2(&self) -> DVec3 {
        self.principal_moments_kg_m2
    }

    /// Kinetic energy (translation + rotation), J.
    pub fn kinetic_energy(&self, s: &RigidState) -> f64 {
        let w = s.angular_velocity_body;
        0.5 * self.mass_kg * s.velocity.length_squared()
            + 0.5 * (self.principal_moments_kg_m2 * w * w).element_sum()
    }

    /// Angular momentum about the centre of mass, world frame, kg m^2/s.
    pub fn angular_momentum_world(&self, s: &RigidState) -> DVec3 {
        s.orientation * (self.principal_moments_kg_m2 * s.angular_velocity_body)
    }

    /// Advances `state` by `dt_s` under a world-frame force (at the centre of
    /// mass) and a world-frame torque about the centre of mass.
    ///
    /// Translation is symplectic Euler, as the sphere kernels of the engine:
    /// `v += F/m dt; x += v dt`.
    ///
    /// Rotation uses the same kick-then-drift order: the torque impulse is
    /// added to the angular momentum (`L += tau dt`), then the free rigid
    /// rotor is advanced by dt with the NO_SQUISH symplectic splitting
    /// (Miller, Eleftheriou, Pattnaik, Ndirango, Newns, Martyna, J. Chem. Phys.
    /// 116, 8649 (2002); equivalently Dullweber, Leimkuhler, McLachlan 1997):
    /// the kinetic energy `sum_k Pi_k^2 / 2 I_k` is split into its three
    /// principal-axis terms, each of which is a rotation about one body axis at
    /// constant rate that is integrated *exactly*, composed symmetrically
    /// (Strang) as `R3(dt/2) R2(dt/2) R1(dt) R2(dt/2) R3(dt/2)`.
    ///
    /// Why: every sub-step is an exact rotation, so the quaternion stays unit
    /// (up to rounding; it is renormalised each step), the world angular
    /// momentum is conserved to rounding, and the scheme is symplectic and
    /// time-reversible, so the energy error stays bounded (O((w dt)^2), no
    /// drift) over arbitrarily long torque-free runs; the body-frame dynamics
    /// (precession, intermediate-axis flip) are second-order accurate. Explicit
    /// Euler on Euler's equations, by contrast, drifts in energy and needs
    /// renormalisation that distorts the motion. The torque kick makes the
    /// forced motion first order, matching the translation.
    ///
    /// Measured by the tests (torque-free, w dt = 3.1e-3 rad, i.e. 2000 steps
    /// per rotation, 60 rotations, asymmetric clump spinning near its major or
    /// minor axis): kinetic energy within 2.0e-8 relative, world angular
    /// momentum within 1.2e-11, |q| - 1 within 2.2e-16; symmetric-top
    /// precession rate within 1.1e-5 of (I3 - I1)/I1 w3; a tumbling body
    /// matches an RK4 reference to 1e-5 (body angular velocity and orientation)
    /// after 3 s at dt = 1 ms.
    pub fn step(
        &self,
        state: &mut RigidState,
        force_world: DVec3,
        torque_world: DVec3,
        dt_s: f64,
    ) -> Result<()> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ClumpError::BadTimeStep { value: dt_s });
        }
        // Translation: symplectic Euler.
        state.velocity += force_world / self.mass_kg * dt_s;
        state.position += state.velocity * dt_s;
        // Rotation: kick with the torque impulse (world -> body), then free drift.
        let inertia = self.principal_moments_kg_m2;
        let mut pi = inertia * state.angular_velocity_body
            + state.orientation.inverse() * (torque_world * dt_s);
        let mut q = state.orientation;
        let inv_i = inertia.recip();
        let h = 0.5 * dt_s;
        free_rotation_about(2, h, &mut q, &mut pi, inv_i);
        free_rotation_about(1, h, &mut q, &mut pi, inv_i);
        free_rotation_about(0, dt_s, &mut q, &mut pi, inv_i);
        free_rotation_about(1, h, &mut q, &mut pi, inv_i);
        free_rotation_about(2, h, &mut q, &mut pi, inv_i);
        state.orientation = q.normalize();
        state.angular_velocity_body = pi * inv_i;
        Ok(())
    }
}

/// Exact flow of H_k = Pi_k^2 / (2 I_k) for time `tau`: the body turns by
/// phi = tau Pi_k / I_k about its axis k (q <- q R_k(phi)), and the body-frame
/// angular momentum turns the other way (Pi <- R_k(-phi) Pi), which keeps the
/// world angular momentum q Pi fixed.
fn free_rotation_about(k: usize, tau: f64, q: &mut DQuat, pi: &mut DVec3, inv_i: DVec3) {
    let phi = tau * pi[k] * inv_i[k];
    let (s, c) = phi.sin_cos();
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let (pi_i, pi_j) = (pi[i], pi[j]);
    // R_k(-phi) acting on the (i, j) components.
    pi[i] = c * pi_i + s * pi_j;
    pi[j] = -s * pi_i + c * pi_j;
    let (sh, ch) = (0.5 * phi).sin_cos();
    let mut axis = DVec3::ZERO;
    axis[k] = sh;
    *q *= DQuat::from_xyzw(axis.x, axis.y, axis.z, ch);
}

/// Centres of the component spheres in the world frame.
pub fn component_positions_world(body: &ClumpBody, state: &RigidState) -> Vec<DVec3> {
    body.component_offsets_body_m
        .iter()
        .map(|p| state.body_to_world(*p))
        .collect()
}

/// A contact force on one component sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComponentForce {
    /// Index of the component sphere in the template.
    pub component: usize,
    /// Point of application relative to that sphere's centre, world frame, m
    /// (e.g. `-radius * normal` for a contact with normal pointing out of the other body).
    pub contact_offset_world_m: DVec3,
    /// Force, world frame, N.
    pub force_world_n: DVec3,
}

/// Sum of component forces (N) and their torque about the centre of mass (N m),
/// world frame: F = sum F_i, tau = sum (c_i + delta_i - x) x F_i.
pub fn gather_component_forces(
    body: &ClumpBody,
    state: &RigidState,
    forces: &[ComponentForce],
) -> Result<(DVec3, DVec3)> {
    let count = body.component_offsets_body_m.len();
    let mut f = DVec3::ZERO;
    let mut tau = DVec3::ZERO;
    for (index, cf) in forces.iter().enumerate() {
        let Some(offset) = body.component_offsets_body_m.get(cf.component) else {
            return Err(ClumpError::BadComponent {
                name: body.name.clone(),
                index,
                component: cf.component,
                count,
            });
        };
        let lever = state.orientation * *offset + cf.contact_offset_world_m;
        f += cf.force_world_n;
        tau += lever.cross(cf.force_world_n);
    }
    Ok((f, tau))
}
