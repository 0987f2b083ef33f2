//! Periodic boundaries on the host: the CPU twin of
//! `shaders/shared/periodic.wgsl` (positions kept in `[min, min + period)`
//! along each periodic axis, separations taken to the nearest image), for
//! the tests and for host code that measures distances between particles.

use glam::DVec3;

/// A domain and the axes along which it is periodic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    pub min: DVec3,
    pub max: DVec3,
    /// x, y, z
    pub axes: [bool; 3],
}

impl PeriodicBox {
    /// The period along each axis (the domain's extent).
    pub fn period(&self) -> DVec3 {
        self.max - self.min
    }

    /// The separation `d` of two positions inside the domain at its nearest
    /// image: each periodic component within half a period.
    pub fn nearest_image(&self, d: DVec3) -> DVec3 {
        let l = self.period();
        let mut e = d;
        for a in (0..3).filter(|&a| self.axes[a]) {
            if e[a] > 0.5 * l[a] {
                e[a] -= l[a];
            } else if e[a] < -0.5 * l[a] {
                e[a] += l[a];
            }
        }
        e
    }

    /// A position moved back into `[min, min + period)` along each periodic
    /// axis (from less than one period outside, as after one step).
    pub fn wrap(&self, x: DVec3) -> DVec3 {
        let l = self.period();
        let mut y = x;
        for a in (0..3).filter(|&a| self.axes[a]) {
            if y[a] >= self.min[a] + l[a] {
                y[a] -= l[a];
            } else if y[a] < self.min[a] {
                y[a] += l[a];
            }
        }
        y
    }

    /// The image of `p` nearest, along each periodic axis, to the span
    /// `[lo, hi]` of a mesh triangle (`p` itself when within it): the one
    /// image of a particle a mesh meets.
    pub fn image_near(&self, p: DVec3, lo: DVec3, hi: DVec3) -> DVec3 {
        let l = self.period();
        let mut y = p;
        for a in (0..3).filter(|&a| self.axes[a]) {
            let (below, above) = (lo[a] - p[a], p[a] - hi[a]);
            let here = below.max(above).max(0.0);
            let back = (below + l[a]).max(above - l[a]).max(0.0);
            let on = (below - l[a]).max(above + l[a]).max(0.0);
            if back < here && back <= on {
                y[a] = p[a] - l[a];
            } else if on < here {
                y[a] = p[a] + l[a];
            }
        }
        y
    }

    /// The distance between two positions inside the domain, through the
    /// nearest image.
    pub fn distance(&self, a: DVec3, b: DVec3) -> f64 {
        self.nearest_image(a - b).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slab() -> PeriodicBox {
        PeriodicBox {
            min: DVec3::new(0.0, -0.1, 0.0),
            max: DVec3::new(1.0, 0.1, 1.0),
            axes: [false, true, false],
        }
    }

    /// Two points 0.02 m apart across the faces y = -0.1 and y = 0.1 are
    /// 0.02 m apart, not 0.18; along a non-periodic axis nothing changes.
    #[test]
    fn the_nearest_image_is_across_the_boundary() {
        let b = slab();
        let p = DVec3::new(0.5, 0.09, 0.5);
        let q = DVec3::new(0.5, -0.09, 0.5);
        assert!((b.distance(p, q) - 0.02).abs() < 1e-12);
        assert!((b.nearest_image(p - q).y + 0.02).abs() < 1e-12);
        assert_eq!(
            b.nearest_image(DVec3::new(0.9, 0.0, -0.9)),
            DVec3::new(0.9, 0.0, -0.9)
        );
        // within half a period: left as it is
        assert_eq!(
            b.nearest_image(DVec3::new(0.0, 0.07, 0.0)),
            DVec3::new(0.0, 0.07, 0.0)
        );
    }

    /// A position past a periodic face comes back through the other by one
    /// period; inside, and along other axes, it is left to the bit.
    #[test]
    fn wrapping_moves_by_one_period() {
        let b = slab();
        let w = b.wrap(DVec3::new(0.5, 0.105, 2.0));
        assert!((w.y - (-0.095)).abs() < 1e-12);
        assert_eq!(w.x, 0.5);
        assert_eq!(w.z, 2.0);
        assert!((b.wrap(DVec3::new(0.0, -0.1001, 0.0)).y - 0.0999).abs() < 1e-12);
        let inside = DVec3::new(0.3, 0.0999, 0.2);
        assert_eq!(b.wrap(inside), inside);
        // the lower face belongs to the domain, the upper one to its image
        assert_eq!(b.wrap(DVec3::new(0.0, -0.1, 0.0)).y, -0.1);
        assert!((b.wrap(DVec3::new(0.0, 0.1, 0.0)).y + 0.1).abs() < 1e-12);
    }

    /// A mesh meets the image nearest its span: a particle just inside the
    /// face y = -0.1 meets a plate reaching past y = 0.1 one period up; a
    /// particle over the plate, or over a plate spanning the whole period,
    /// meets it where it is.
    #[test]
    fn a_mesh_meets_the_image_nearest_its_span() {
        let b = slab();
        let p = DVec3::new(0.5, -0.095, 0.5);
        let (lo, hi) = (DVec3::new(0.4, 0.08, 0.5), DVec3::new(0.6, 0.12, 0.5));
        assert!((b.image_near(p, lo, hi).y - 0.105).abs() < 1e-12);
        let over = DVec3::new(0.5, 0.09, 0.5);
        assert_eq!(b.image_near(over, lo, hi), over);
        let (flo, fhi) = (DVec3::new(0.0, -0.1, 0.0), DVec3::new(1.0, 0.1, 0.0));
        for y in [-0.1, -0.0999, 0.0, 0.0999] {
            let q = DVec3::new(0.5, y, 0.5);
            assert_eq!(b.image_near(q, flo, fhi), q);
        }
        // a seam: the half of a full-period floor from y = -0.1 to 0 meets a
        // particle just below y = 0.1 through its image just below y = -0.1
        let seam = b.image_near(
            DVec3::new(0.5, 0.099, 0.5),
            DVec3::new(0.0, -0.1, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
        );
        assert!((seam.y + 0.101).abs() < 1e-12);
    }
}
