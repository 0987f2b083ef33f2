//! The scoop's measures, as pure functions of the bucket, its pose and
//! what the engine read back: which particles the bucket holds, the drive
//! power, the resistance along the path. `docs/scoop.md` defines each.

use crate::bucket::Bucket;
use crate::engine::{ParticleState, Wrench};
use glam::{DQuat, DVec2, DVec3};

/// Slope of the heap above the strike line (rise over run), as ISO 7546's
/// heaped capacity uses: 1:2.
pub const HEAP_SLOPE: f64 = 0.5;

/// The bucket's pose in the world: lip position and bucket angle (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BucketPose {
    pub lip: DVec3,
    pub angle_rad: f64,
}

impl BucketPose {
    /// A world point in the bucket frame (inverse of `Bucket::to_world`).
    pub fn to_bucket(&self, p: DVec3) -> DVec3 {
        DQuat::from_rotation_y(-self.angle_rad).inverse() * (p - self.lip)
    }
}

/// The heap above the strike line in the bucket frame's x-z plane: the
/// strike line's ends (the lip and the top of the back plate), the unit
/// vector along it, its normal pointing away from the inside of the profile,
/// and its length. None for a degenerate profile.
pub fn strike_line(bucket: &Bucket) -> Option<(DVec2, DVec2, DVec2, f64)> {
    let pts = &bucket.profile.points;
    let (&a, &b) = (pts.first()?, pts.last()?);
    let len = (b - a).length();
    if len <= 0.0 {
        return None;
    }
    let u = (b - a) / len;
    let centroid = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
    let mut n = DVec2::new(-u.y, u.x);
    if (centroid - a).dot(n) > 0.0 {
        n = -n;
    }
    Some((a, u, n, len))
}

/// The heap's apex: above the middle of the strike line, at [`HEAP_SLOPE`]
/// times half its length.
pub fn heap_apex(bucket: &Bucket) -> Option<DVec2> {
    let (a, u, n, len) = strike_line(bucket)?;
    Some(a + u * (0.5 * len) + n * (HEAP_SLOPE * 0.5 * len))
}

/// Whether a bucket-frame point lies in the heap above the strike line: the
/// triangle on the strike line (from the lip to the top of the back plate)
/// whose sides rise at [`HEAP_SLOPE`] from its two ends, across the inner
/// width.
pub fn in_heap(bucket: &Bucket, p: DVec3) -> bool {
    if p.y.abs() > 0.5 * bucket.spec.inner_width_m {
        return false;
    }
    let Some((a, u, n, len)) = strike_line(bucket) else {
        return false;
    };
    let q = DVec2::new(p.x, p.z) - a;
    let s = q.dot(u);
    let d = q.dot(n);
    (0.0..=len).contains(&s) && d >= 0.0 && d <= HEAP_SLOPE * s.min(len - s)
}

/// Whether the bucket holds a particle: its centre is inside the struck
/// volume or in the heap above it.
pub fn holds(bucket: &Bucket, pose: &BucketPose, centre: DVec3) -> bool {
    let p = pose.to_bucket(centre);
    bucket.contains(p) || in_heap(bucket, p)
}

/// What the bucket holds at one moment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load {
    pub particles: usize,
    pub mass_kg: f64,
    /// sum of the held spheres' volumes
    pub solid_m3: f64,
    /// split into the struck volume and the heap
    pub heap_particles: usize,
    /// the mass of the particles inside the struck volume (the heap's left out)
    pub struck_mass_kg: f64,
}

impl Load {
    /// The bulk volume of the load at the pile's bulk density (the paper's V_w).
    pub fn bulk_m3(&self, bulk_density_kg_m3: f64) -> f64 {
        self.mass_kg / bulk_density_kg_m3
    }

    /// The bulk volume of the part of the load inside the struck volume.
    pub fn struck_bulk_m3(&self, bulk_density_kg_m3: f64) -> f64 {
        self.struck_mass_kg / bulk_density_kg_m3
    }
}

/// The peak of a signal's means over consecutive windows of `interval_s`
/// from tau = 0: a force as a post-processor reads it from results saved
/// every `interval_s` (EDEM Analyst's saved steps, 0.01 s or coarser),
/// beside the peak of every step. Fed one sample a step, in time order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowedPeak {
    pub interval_s: f64,
    /// the open window's index, its sum and sample count
    window: i64,
    sum: f64,
    count: u64,
    /// the largest mean of a closed window, and that window's middle (s)
    peak: f64,
    peak_at_s: f64,
}

impl WindowedPeak {
    pub fn new(interval_s: f64) -> Self {
        Self {
            interval_s,
            window: i64::MIN,
            sum: 0.0,
            count: 0,
            peak: f64::NEG_INFINITY,
            peak_at_s: f64::NAN,
        }
    }

    /// One sample of the signal at `tau` (s).
    pub fn push(&mut self, tau: f64, value: f64) {
        let w = (tau / self.interval_s).floor() as i64;
        if w != self.window {
            self.close();
            self.window = w;
        }
        self.sum += value;
        self.count += 1;
    }

    fn close(&mut self) {
        if self.count > 0 {
            let mean = self.sum / self.count as f64;
            if mean > self.peak {
                self.peak = mean;
                self.peak_at_s = (self.window as f64 + 0.5) * self.interval_s;
            }
        }
        self.sum = 0.0;
        self.count = 0;
    }

    /// The peak window mean and the window's middle, the open window
    /// counted; None before any sample.
    pub fn peak(&self) -> Option<(f64, f64)> {
        let mut all = *self;
        all.close();
        all.peak_at_s
            .is_finite()
            .then_some((all.peak, all.peak_at_s))
    }

    /// Every field as bits, for a run's saved progress.
    pub fn to_bits(&self) -> [u64; 7] {
        [
            self.interval_s.to_bits(),
            self.window as u64,
            self.sum.to_bits(),
            self.count,
            self.peak.to_bits(),
            self.peak_at_s.to_bits(),
            0,
        ]
    }

    pub fn from_bits(b: &[u64]) -> Option<Self> {
        let b: &[u64; 7] = b.try_into().ok()?;
        Some(Self {
            interval_s: f64::from_bits(b[0]),
            window: b[1] as i64,
            sum: f64::from_bits(b[2]),
            count: b[3],
            peak: f64::from_bits(b[4]),
            peak_at_s: f64::from_bits(b[5]),
        })
    }
}

/// The particles the bucket holds at `pose`.
pub fn load(bucket: &Bucket, pose: &BucketPose, particles: &[ParticleState]) -> Load {
    let mut l = Load::default();
    for p in particles {
        let b = pose.to_bucket(p.position);
        let struck = bucket.contains(b);
        if struck || in_heap(bucket, b) {
            l.particles += 1;
            l.mass_kg += p.mass;
            l.solid_m3 += 4.0 / 3.0 * std::f64::consts::PI * p.radius.powi(3);
            if struck {
                l.struck_mass_kg += p.mass;
            } else {
                l.heap_particles += 1;
            }
        }
    }
    l
}

/// The bucket's centre of mass in its frame: the area centroid of its mesh
/// (plates of uniform thickness).
pub fn mesh_centroid(vertices: &[DVec3], triangles: &[[u32; 3]]) -> DVec3 {
    let mut area = 0.0;
    let mut moment = DVec3::ZERO;
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let da = 0.5 * (b - a).cross(c - a).length();
        area += da;
        moment += da * (a + b + c) / 3.0;
    }
    if area > 0.0 {
        moment / area
    } else {
        DVec3::ZERO
    }
}

/// The bucket's rigid motion at one instant: the velocity of the torque
/// reference point (the hinge), of the centre of mass and of the lip, and
/// the angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BucketRates {
    pub hinge_velocity: DVec3,
    pub com_velocity: DVec3,
    pub lip_velocity: DVec3,
    pub angular_velocity: DVec3,
}

/// The drive's power: against the particles (minus the power of the force
/// and torque the particles exert on the bucket, the torque taken about the
/// hinge, which moves with it) and against the bucket's own weight.
/// Returns (against particles, against weight), W.
pub fn drive_power(w: &Wrench, rates: &BucketRates, mass_kg: f64, gravity: DVec3) -> (f64, f64) {
    let particles = -(w.force.dot(rates.hinge_velocity) + w.torque.dot(rates.angular_velocity));
    let weight = -mass_kg * gravity.dot(rates.com_velocity);
    (particles, weight)
}

/// The resistance along the path: the component of the particles' force on
/// the bucket that opposes the lip's direction of motion `direction` (a unit
/// vector, or zero when the bucket has not moved yet: then 0).
pub fn resistance(force: DVec3, direction: DVec3) -> f64 {
    -force.dot(direction)
}

/// The closest point to `p` on the triangle `abc` (Ericson, Real-Time
/// Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Particles that touch or overlap the bucket mesh (world vertices
/// `vertices`) or sit inside its struck volume: the ids, for the refusal of
/// a start inside the pile.
pub fn particles_in_the_way(
    bucket: &Bucket,
    pose: &BucketPose,
    vertices_world: &[DVec3],
    particles: &[ParticleState],
) -> Vec<u32> {
    let mut out = Vec::new();
    for p in particles {
        let inside = bucket.contains(pose.to_bucket(p.position));
        let touching = bucket.triangles.iter().any(|t| {
            let [a, b, c] = t.map(|i| vertices_world[i as usize]);
            closest_on_triangle(p.position, a, b, c).distance(p.position) < p.radius
        });
        if inside || touching {
            out.push(p.id);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bucket::BucketSpec;

    fn bucket() -> Bucket {
        Bucket::new(BucketSpec::default()).unwrap()
    }

    fn particle(id: u32, position: DVec3) -> ParticleState {
        ParticleState {
            id,
            position,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            radius: 0.005,
            mass: 2.0e-3,
            material: 0,
        }
    }

    #[test]
    fn pose_inverse_matches_bucket_to_world() {
        let pose = BucketPose {
            lip: DVec3::new(0.3, 0.08, 0.05),
            angle_rad: 0.6,
        };
        for p in [
            DVec3::new(-0.05, 0.01, 0.03),
            DVec3::new(-0.12, -0.04, 0.09),
        ] {
            let w = Bucket::to_world(p, pose.lip, pose.angle_rad);
            assert!(pose.to_bucket(w).distance(p) < 1e-14);
        }
    }

    #[test]
    fn the_heap_is_the_triangle_above_the_strike_line() {
        let b = bucket();
        let a = b.profile.points[0];
        let top = *b.profile.points.last().unwrap();
        let mid = 0.5 * (a + top);
        let u = (top - a).normalize();
        let mut n = DVec2::new(-u.y, u.x);
        if n.y < 0.0 {
            n = -n; // above the strike line is up for the default bucket
        }
        let half = 0.5 * (top - a).length();
        let at = |d: f64| {
            let q = mid + d * n;
            DVec3::new(q.x, 0.0, q.y)
        };
        // the apex is HEAP_SLOPE * half above the middle of the strike line
        assert!(in_heap(&b, at(0.99 * HEAP_SLOPE * half)));
        assert!(!in_heap(&b, at(1.01 * HEAP_SLOPE * half)));
        // below the strike line is the struck volume, not the heap
        assert!(!in_heap(&b, at(-0.01)));
        assert!(b.contains(at(-0.01)));
        // outside the side plates: neither
        let mut side = at(0.01);
        side.y = 0.06;
        assert!(!in_heap(&b, side));
    }

    #[test]
    fn load_counts_held_particles_once() {
        let b = bucket();
        let pose = BucketPose {
            lip: DVec3::new(0.2, 0.08, 0.01),
            angle_rad: 0.3,
        };
        let inside = Bucket::to_world(DVec3::new(-0.04, 0.0, 0.02), pose.lip, pose.angle_rad);
        let outside = DVec3::new(0.5, 0.08, 0.01);
        let ps = [particle(0, inside), particle(1, outside)];
        let l = load(&b, &pose, &ps);
        assert_eq!(l.particles, 1);
        assert!((l.mass_kg - 2.0e-3).abs() < 1e-15);
        let v = 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
        assert!((l.solid_m3 - v).abs() < 1e-18);
        assert!((l.bulk_m3(2000.0) - 1.0e-6).abs() < 1e-18);
        assert_eq!(l.struck_mass_kg, l.mass_kg, "inside the struck volume");
        // a particle in the heap counts in the load, not in the struck part
        let (a, u, n, len) = strike_line(&b).unwrap();
        let q = a + u * (0.5 * len) + n * (0.25 * HEAP_SLOPE * 0.5 * len);
        let heap = Bucket::to_world(DVec3::new(q.x, 0.0, q.y), pose.lip, pose.angle_rad);
        let l = load(&b, &pose, &[particle(0, inside), particle(1, heap)]);
        assert_eq!((l.particles, l.heap_particles), (2, 1));
        assert!((l.mass_kg - 4.0e-3).abs() < 1e-15);
        assert!((l.struck_mass_kg - 2.0e-3).abs() < 1e-15);
        assert!((l.struck_bulk_m3(2000.0) - 1.0e-6).abs() < 1e-18);
    }

    /// A triangular pulse of height A and half-width h inside one window of
    /// length T reads as the window mean A h / T; a constant reads as itself;
    /// a step's peak is the signal's.
    #[test]
    fn the_windowed_peak_is_the_largest_window_mean() {
        let (a, h, t, dt) = (30.0, 0.004, 0.01, 1e-6);
        let mut w = WindowedPeak::new(t);
        assert_eq!(w.peak(), None);
        let steps = (0.05 / dt) as usize;
        let mut step_peak: f64 = 0.0;
        for i in 0..steps {
            let tau = (i as f64 + 0.5) * dt;
            let f = 2.0 + (a * (1.0 - (tau - 0.025).abs() / h)).max(0.0);
            step_peak = step_peak.max(f);
            w.push(tau, f);
        }
        let (peak, at) = w.peak().unwrap();
        let expected = 2.0 + a * h / t;
        assert!(
            (peak - expected).abs() < 1e-3 * expected,
            "{peak} vs {expected}"
        );
        assert!((at - 0.025).abs() < 1e-12, "{at}");
        assert!((step_peak - 32.0).abs() < 1e-2, "{step_peak}");
        // saved and restored, it goes on the same
        let mut again = WindowedPeak::from_bits(&w.to_bits()).unwrap();
        w.push(0.0501, 100.0);
        again.push(0.0501, 100.0);
        assert_eq!(w.peak(), again.peak());
        assert_eq!(w.peak().unwrap(), (100.0, 0.055));
        // a constant
        let mut c = WindowedPeak::new(t);
        for i in 0..1000 {
            c.push(i as f64 * 1e-4, 7.5);
        }
        assert!((c.peak().unwrap().0 - 7.5).abs() < 1e-12);
    }

    #[test]
    fn drive_power_of_a_rigid_motion() {
        // a pure translation against a constant force: P = -F . v
        let w = Wrench {
            force: DVec3::new(-3.0, 0.0, 1.0),
            torque: DVec3::new(0.0, 2.0, 0.0),
        };
        let rates = BucketRates {
            hinge_velocity: DVec3::new(0.1, 0.0, 0.0),
            com_velocity: DVec3::new(0.1, 0.0, 0.2),
            lip_velocity: DVec3::new(0.1, 0.0, 0.0),
            angular_velocity: DVec3::new(0.0, -0.5, 0.0),
        };
        let g = DVec3::new(0.0, 0.0, -9.81);
        let (p, w_p) = drive_power(&w, &rates, 1.745, g);
        assert!((p - (0.3 + 1.0)).abs() < 1e-12);
        assert!((w_p - 1.745 * 9.81 * 0.2).abs() < 1e-12);
        assert!((resistance(w.force, DVec3::X) - 3.0).abs() < 1e-15);
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let q = closest_on_triangle(DVec3::new(0.2, 0.2, 1.0), a, b, c);
        assert!(q.distance(DVec3::new(0.2, 0.2, 0.0)) < 1e-15);
        assert_eq!(closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c), a);
        assert_eq!(
            closest_on_triangle(DVec3::new(0.5, -1.0, 0.0), a, b, c),
            DVec3::new(0.5, 0.0, 0.0)
        );
        let q = closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!(q.distance(DVec3::new(0.5, 0.5, 0.0)) < 1e-15);
    }

    #[test]
    fn a_particle_on_the_bottom_plate_is_in_the_way() {
        let b = bucket();
        let pose = BucketPose {
            lip: DVec3::new(0.2, 0.08, 0.002),
            angle_rad: 0.0,
        };
        let verts = b.vertices_world(pose.lip, 0.0);
        let touching = particle(0, DVec3::new(0.15, 0.08, 0.006));
        let clear = particle(1, DVec3::new(0.26, 0.08, 0.006));
        assert_eq!(
            particles_in_the_way(&b, &pose, &verts, &[touching, clear]),
            vec![0]
        );
    }

    #[test]
    fn mesh_centroid_of_a_square() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let c = mesh_centroid(&v, &[[0, 1, 2], [0, 2, 3]]);
        assert!(c.distance(DVec3::new(0.5, 0.5, 0.0)) < 1e-15);
    }
}
