//! Forming a pile: run the scene (particles from their groups, walls, a gate
//! with prescribed motion) until the mean kinetic energy per particle falls
//! below the threshold, within the scene's duration.

use crate::engine::{ParticleState, World};
use crate::error::ScoopError;
use glam::DVec3;

/// When a pile counts as settled.
#[derive(Clone, Copy, Debug)]
pub struct SettleCriterion {
    /// mean kinetic energy per particle (translation + rotation), J
    pub kinetic_energy_j: f64,
    /// never settled before this time, s
    pub after_s: f64,
    /// the time limit, s
    pub max_time_s: f64,
    /// steps between checks
    pub check_steps: u64,
}

/// How the formation ended.
#[derive(Clone, Debug)]
pub struct Formation {
    pub settled: bool,
    /// simulated time at the end, s
    pub time_s: f64,
    pub mean_kinetic_energy_j: f64,
    pub particles: Vec<ParticleState>,
}

/// Mean kinetic energy per particle, translation and rotation (solid spheres).
pub fn mean_kinetic_energy(particles: &[ParticleState]) -> f64 {
    if particles.is_empty() {
        return 0.0;
    }
    let total: f64 = particles
        .iter()
        .map(|p| {
            0.5 * p.mass * p.velocity.length_squared()
                + 0.5 * 0.4 * p.mass * p.radius * p.radius * p.angular_velocity.length_squared()
        })
        .sum();
    total / particles.len() as f64
}

/// Saving a long formation's progress: `save` is called at the first check
/// after every `every` of wall time (not at the last check: the finished
/// pile is saved by its caller). Checks fall on the same steps however the
/// run was interrupted, and saving only reads the state back, so a run
/// continued from a save is the run that was not stopped.
pub struct Autosave<'a> {
    pub every: std::time::Duration,
    pub save: &'a mut dyn FnMut(&World) -> Result<(), ScoopError>,
}

/// Advance until settled or out of time; `on_check(t, ke)` is called at each
/// check, and `autosave`'s save as it says.
pub fn settle(
    world: &mut World,
    criterion: &SettleCriterion,
    mut on_check: impl FnMut(f64, f64),
    mut autosave: Option<&mut Autosave>,
) -> Result<Formation, ScoopError> {
    let mut last_save = std::time::Instant::now();
    let max_steps = (criterion.max_time_s / world.dt()).ceil() as u64;
    if world.last_release_s() > criterion.max_time_s {
        log::warn!(
            "the last particles are released at {:.3} s, after the time limit of {:.3} s: the pour will not finish",
            world.last_release_s(),
            criterion.max_time_s
        );
    }
    loop {
        let left = max_steps.saturating_sub(world.steps_done());
        if left > 0 {
            world.advance(criterion.check_steps.min(left))?;
        }
        let particles = world.read_particles()?;
        let ke = mean_kinetic_energy(&particles);
        let t = world.time();
        on_check(t, ke);
        // A pour still under way is never settled, however calm its heap.
        let settled =
            world.all_released() && t >= criterion.after_s && ke < criterion.kinetic_energy_j;
        if settled || world.steps_done() >= max_steps {
            if !settled {
                log::warn!(
                    "the pile did not settle within {:.3} s: mean kinetic energy {ke:.3e} J per particle, threshold {:.3e} J",
                    criterion.max_time_s,
                    criterion.kinetic_energy_j
                );
            }
            return Ok(Formation {
                settled,
                time_s: t,
                mean_kinetic_energy_j: ke,
                particles,
            });
        }
        if let Some(a) = autosave.as_deref_mut()
            && last_save.elapsed() >= a.every
        {
            (a.save)(world)?;
            last_save = std::time::Instant::now();
        }
    }
}

/// Bulk density of the settled material: the mass of the spheres whose
/// centres lie in a sampling box, over the box's volume. The box lies under
/// the highest part of the pile, where the surface (the top of the highest
/// sphere per x bin of one diameter) is at least 70% of its maximum, one
/// diameter in from the particles' x extent, over the middle half of their y
/// extent, and from one diameter above the lowest centre up to half the lowest
/// surface height over that x range: inside the pile, away from walls, floor
/// and slope. Returns the density and the box; None for a pile too thin to
/// hold such a box.
pub fn bulk_density(particles: &[ParticleState]) -> Option<(f64, DVec3, DVec3)> {
    if particles.is_empty() {
        return None;
    }
    let lo = particles
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |a, p| a.min(p.position));
    let hi = particles
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |a, p| a.max(p.position));
    let d = 2.0 * particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let span = hi - lo;
    let y0 = lo.y + 0.25 * span.y;
    let y1 = hi.y - 0.25 * span.y;
    let bins = ((span.x / d).ceil() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; bins];
    for p in particles {
        if p.position.y >= y0 && p.position.y < y1 {
            let b = (((p.position.x - lo.x) / d) as usize).min(bins - 1);
            top[b] = top[b].max(p.position.z + p.radius);
        }
    }
    let peak = top.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let high = |b: &usize| top[*b] >= lo.z + 0.7 * (peak - lo.z);
    let first = (0..bins).find(high)?;
    let last = (0..bins).rev().find(high)?;
    let x0 = (lo.x + first as f64 * d).max(lo.x + d);
    let x1 = (lo.x + (last + 1) as f64 * d).min(hi.x - d);
    let surface = (first..=last).map(|b| top[b]).fold(f64::INFINITY, f64::min);
    let z0 = lo.z + d;
    let z1 = lo.z + 0.5 * (surface - lo.z);
    if !(surface.is_finite() && z1 > z0 + d && x1 > x0 + d && y1 > y0 + d) {
        return None;
    }
    let (min, max) = (DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1));
    let mass: f64 = particles
        .iter()
        .filter(|p| p.position.cmpge(min).all() && p.position.cmplt(max).all())
        .map(|p| p.mass)
        .sum();
    Some((mass / (max - min).element_product(), min, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain(x: f64, y: f64, z: f64, r: f64, m: f64) -> ParticleState {
        ParticleState {
            id: 0,
            position: DVec3::new(x, y, z),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            radius: r,
            mass: m,
            material: 0,
        }
    }

    #[test]
    fn kinetic_energy_counts_rotation() {
        let mut p = grain(0.0, 0.0, 0.0, 0.01, 2.0);
        p.velocity = DVec3::X;
        p.angular_velocity = DVec3::Z * 10.0;
        // 0.5 * 2 * 1 + 0.5 * 0.4 * 2 * 1e-4 * 100
        assert!((mean_kinetic_energy(&[p]) - (1.0 + 0.004)).abs() < 1e-12);
    }

    #[test]
    fn bulk_density_of_a_uniform_block() {
        // 64,000 small spheres at random centres in a 0.08 m cube: the density
        // is their total mass over the cube (the sample box holds ~1/6 of
        // them, so the counting error is about 1%)
        let (r, m, side) = (0.0005f64, 1e-3, 0.08);
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * side
        };
        let ps: Vec<_> = (0..64_000)
            .map(|_| grain(next(), next(), next(), r, m))
            .collect();
        let (density, lo, hi) = bulk_density(&ps).unwrap();
        let expected = 64_000.0 * m / side.powi(3);
        assert!(
            (density - expected).abs() / expected < 0.04,
            "{density} vs {expected} in {lo:?}..{hi:?}"
        );
    }
}
