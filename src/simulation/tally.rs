//! What a plain run keeps between output intervals: each mesh wall's wrench
//! (last step, sum, peak) and the particles' kinetic energy.

use crate::engine::{Advance, ParticleState, Wrench};

/// Mean kinetic energy per particle (translation + rotation, J) and the
/// largest speed (m/s).
pub fn kinetic(particles: &[ParticleState]) -> (f64, f64) {
    let mut energy = 0.0;
    let mut max_speed: f64 = 0.0;
    for p in particles {
        let inertia = 0.4 * p.mass * p.radius * p.radius;
        energy += 0.5 * p.mass * p.velocity.length_squared()
            + 0.5 * inertia * p.angular_velocity.length_squared();
        max_speed = max_speed.max(p.velocity.length());
    }
    (energy / particles.len().max(1) as f64, max_speed)
}

/// Every mesh's wrench over a stretch of steps: the last step's, the sum
/// (for the mean, which keeps the work) and the peak force.
#[derive(Debug, Clone, PartialEq)]
pub struct WrenchTally {
    pub steps: u64,
    pub last: Vec<Wrench>,
    pub sum: Vec<Wrench>,
    pub peak_force: Vec<f64>,
}

impl WrenchTally {
    pub fn new(n_meshes: usize) -> Self {
        Self {
            steps: 0,
            last: vec![Wrench::default(); n_meshes],
            sum: vec![Wrench::default(); n_meshes],
            peak_force: vec![0.0; n_meshes],
        }
    }

    pub fn add(&mut self, adv: &Advance) {
        self.steps += adv.steps;
        for m in 0..self.last.len() {
            self.last[m] = adv.last(m);
            let mean = adv.mean(m);
            let n = adv.steps as f64;
            self.sum[m].force += mean.force * n;
            self.sum[m].torque += mean.torque * n;
            self.peak_force[m] = self.peak_force[m].max(adv.peak_force(m));
        }
    }

    pub fn mean(&self, m: usize) -> Wrench {
        let n = self.steps.max(1) as f64;
        Wrench {
            force: self.sum[m].force / n,
            torque: self.sum[m].torque / n,
        }
    }

    /// Every value as bit patterns, for a run's saved progress: the step
    /// count, then per mesh the last and summed force and torque and the
    /// peak force.
    pub fn to_bits(&self) -> Vec<u64> {
        let mut bits = vec![self.steps];
        for m in 0..self.last.len() {
            let w = [self.last[m], self.sum[m]];
            for v in w.iter().flat_map(|w| [w.force, w.torque]) {
                bits.extend(v.to_array().map(f64::to_bits));
            }
            bits.push(self.peak_force[m].to_bits());
        }
        bits
    }

    pub fn from_bits(bits: &[u64], n_meshes: usize) -> Option<Self> {
        if bits.len() != 1 + 13 * n_meshes {
            return None;
        }
        let f = |i: usize| f64::from_bits(bits[i]);
        let v = |i: usize| glam::DVec3::new(f(i), f(i + 1), f(i + 2));
        let mut t = Self::new(n_meshes);
        t.steps = bits[0];
        for m in 0..n_meshes {
            let b = 1 + 13 * m;
            t.last[m] = Wrench {
                force: v(b),
                torque: v(b + 3),
            };
            t.sum[m] = Wrench {
                force: v(b + 6),
                torque: v(b + 9),
            };
            t.peak_force[m] = f(b + 12);
        }
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_tally_survives_its_bit_patterns() {
        let mut t = WrenchTally::new(2);
        t.steps = 7;
        t.last[1].force = DVec3::new(0.1, -2.0, 1e-300);
        t.sum[0].torque = DVec3::new(f64::MIN_POSITIVE, 3.0, -0.0);
        t.peak_force[1] = 5.5;
        let back = WrenchTally::from_bits(&t.to_bits(), 2).unwrap();
        assert_eq!(back.to_bits(), t.to_bits());
        assert!(WrenchTally::from_bits(&t.to_bits(), 3).is_none());
    }

    #[test]
    fn kinetic_energy_of_a_spinning_moving_sphere() {
        let p = ParticleState {
            id: 0,
            position: DVec3::ZERO,
            velocity: DVec3::new(2.0, 0.0, 0.0),
            angular_velocity: DVec3::new(0.0, 0.0, 10.0),
            radius: 0.01,
            mass: 0.5,
            material: 0,
        };
        let (e, v) = kinetic(&[p]);
        // 1/2 m v^2 + 1/2 (2/5 m r^2) w^2
        assert!((e - (1.0 + 0.5 * 0.4 * 0.5 * 1e-4 * 100.0)).abs() < 1e-12);
        assert_eq!(v, 2.0);
    }
}
