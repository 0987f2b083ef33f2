//! Mass properties of the union of the component spheres (column
//! integration) and the principal frame of an inertia tensor.

#[cfg(doc)]
use super::DEFAULT_RESOLUTION;
use super::template::check_scale;
use super::{ClumpError, ClumpTemplate, ComponentSphere, MIN_RESOLUTION, Result};
use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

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

impl ClumpTemplate {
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
