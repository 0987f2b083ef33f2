//! Choosing and checking the time step (section 3 of the physics reference).

use super::material::{ContactParams, Material, hertz_impact, rayleigh_time, sphere_mass};
use crate::error::EngineError;

/// Fewest time steps a Hertz contact must span; below this the step is refused.
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;
/// Below this many steps per contact a warning is logged (the reference's ~20).
pub const GOOD_STEPS_PER_CONTACT: f64 = 20.0;

/// What the time step must resolve.
pub struct StepCheck<'a> {
    pub materials: &'a [Material],
    /// (material, smallest radius) of each particle material present
    pub particle_materials: &'a [(usize, f64)],
    /// n x n pair table (row-major)
    pub pairs: &'a [ContactParams],
    /// the fastest impact to expect, m/s
    pub impact_speed: f64,
}

/// The smallest Rayleigh time over the particle materials present.
pub fn min_rayleigh_time(check: &StepCheck) -> f64 {
    check
        .particle_materials
        .iter()
        .map(|&(m, r)| rayleigh_time(r, &check.materials[m]))
        .fold(f64::INFINITY, f64::min)
}

/// Refuse a step that is above the Rayleigh time or too coarse for the
/// shortest contact at the expected impact speed, and warn where it resolves
/// that contact in fewer than [`GOOD_STEPS_PER_CONTACT`] steps.
pub fn check_time_step(dt: f64, check: &StepCheck) -> Result<(), EngineError> {
    let shortest = refuse_time_step(dt, check)?;
    if shortest.is_finite() && shortest / dt < GOOD_STEPS_PER_CONTACT {
        log::warn!(
            "time step {dt:.3e} s resolves the shortest contact ({shortest:.3e} s at {:.2} m/s) in {:.1} steps; \
             {GOOD_STEPS_PER_CONTACT} or more is safer (time.dt_s <= {:.3e} s)",
            check.impact_speed,
            shortest / dt,
            shortest / GOOD_STEPS_PER_CONTACT
        );
    }
    Ok(())
}

/// [`check_time_step`]'s refusals alone, without the warning (for a second
/// check of a step already checked, at a higher impact speed): the
/// duration of the shortest contact, s (infinite where no pair touches).
pub fn refuse_time_step(dt: f64, check: &StepCheck) -> Result<f64, EngineError> {
    let t_r = min_rayleigh_time(check);
    let n = check.materials.len();
    let mut shortest = f64::INFINITY;
    let is_particle = |b: usize| check.particle_materials.iter().any(|&(m, _)| m == b);
    for &(a, r) in check.particle_materials {
        let mass = sphere_mass(r, check.materials[a].density);
        for b in 0..n {
            let pp = &check.pairs[a * n + b];
            if pp.e_star <= 0.0 {
                continue;
            }
            // the smallest particles: two of them meeting, or one on a wall
            let (m_eff, r_eff) = if is_particle(b) {
                let other = check
                    .particle_materials
                    .iter()
                    .find(|&&(m, _)| m == b)
                    .map_or(r, |&(_, r)| r);
                let m_other = sphere_mass(other, check.materials[b].density);
                (mass * m_other / (mass + m_other), r * other / (r + other))
            } else {
                (mass, r)
            };
            let t_c = hertz_impact(m_eff, r_eff, pp.e_star, check.impact_speed.max(1e-3)).duration;
            shortest = shortest.min(t_c);
        }
    }
    let suggested = (0.15 * t_r).min(shortest / GOOD_STEPS_PER_CONTACT);
    if dt.is_nan() || dt <= 0.0 || dt.is_infinite() {
        return Err(EngineError::TimeStep {
            dt_s: dt,
            reason: "the step must be positive".into(),
            suggested_s: suggested,
            suggested_fraction: suggested / t_r,
        });
    }
    if dt > t_r {
        return Err(EngineError::TimeStep {
            dt_s: dt,
            reason: format!("it exceeds the Rayleigh time {t_r:.3e} s of the smallest particle"),
            suggested_s: suggested,
            suggested_fraction: suggested / t_r,
        });
    }
    if shortest.is_finite() && shortest / dt < MIN_STEPS_PER_CONTACT {
        return Err(EngineError::TimeStep {
            dt_s: dt,
            reason: format!(
                "a contact at {:.2} m/s lasts {shortest:.3e} s, only {:.1} steps (at least {MIN_STEPS_PER_CONTACT} needed)",
                check.impact_speed,
                shortest / dt
            ),
            suggested_s: suggested,
            suggested_fraction: suggested / t_r,
        });
    }
    Ok(shortest)
}
