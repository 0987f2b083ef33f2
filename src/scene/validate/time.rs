//! The run's clock and what it leaves behind: the duration, the output
//! interval (against the time step too), and the pile's settling test, its
//! section plane, its checkpoint file and its cut.

use super::{R, bad, check_finite, check_positive};
use crate::scene::spec::Scene;

pub(super) fn time(scene: &Scene) -> R {
    let t = &scene.time;
    check_positive("$.time.duration_s", t.duration_s, "duration_s (s)")?;
    check_positive(
        "$.time.output_interval_s",
        t.output_interval_s,
        "output_interval_s (s)",
    )?;
    if t.output_interval_s > t.duration_s {
        return Err(bad(
            "$.time.output_interval_s",
            format!(
                "output_interval_s ({}) must not exceed duration_s ({}); shorten the interval",
                crate::scene::show_number(t.output_interval_s),
                crate::scene::show_number(t.duration_s)
            ),
        ));
    }
    if let Some(dt) = t.dt_s {
        check_positive("$.time.dt_s", dt, "dt_s (s)")?;
    }
    let f = t.rayleigh_fraction;
    if !(f.is_finite() && f > 0.0 && f <= 1.0) {
        return Err(bad(
            "$.time.rayleigh_fraction",
            format!("rayleigh_fraction must be in (0, 1], got {f}; 0.1 to 0.3 is usual"),
        ));
    }
    Ok(())
}

/// An output interval below the time step would write (and sync) the
/// output every step; the step is known once the particles are.
pub(super) fn output_interval(scene: &Scene) -> R {
    let every = scene.time.output_interval_s;
    match scene.time_step_s() {
        Some(dt) if every < dt => Err(bad(
            "$.time.output_interval_s",
            format!(
                "output_interval_s = {every:e} s is below the time step ({dt:.4e} s{}); give at \
                 least one time step",
                if scene.time.dt_s.is_some() {
                    ", $.time.dt_s"
                } else {
                    ", from $.time.rayleigh_fraction"
                }
            ),
        )),
        _ => Ok(()),
    }
}

pub(super) fn pile(scene: &Scene) -> R {
    let p = &scene.pile;
    check_positive(
        "$.pile.settle_kinetic_energy_j",
        p.settle_kinetic_energy_j,
        "the settling threshold",
    )?;
    check_finite("$.pile.settle_after_s", p.settle_after_s)?;
    if p.settle_after_s < 0.0 || p.settle_after_s >= scene.time.duration_s {
        return Err(bad(
            "$.pile.settle_after_s",
            format!(
                "settle_after_s must be in [0, time.duration_s = {}) s, got {}",
                scene.time.duration_s, p.settle_after_s
            ),
        ));
    }
    check_positive(
        "$.pile.check_interval_s",
        p.check_interval_s,
        "the check interval",
    )?;
    if let Some(y) = p.section_y_m {
        check_finite("$.pile.section_y_m", y)?;
        if y < scene.domain.min_m[1] || y > scene.domain.max_m[1] {
            return Err(bad(
                "$.pile.section_y_m",
                format!("the section plane y = {y} m lies outside the domain"),
            ));
        }
    }
    if let Some(h) = p.section_half_thickness_m {
        check_positive(
            "$.pile.section_half_thickness_m",
            h,
            "the section half-thickness",
        )?;
    }
    if p.checkpoint.trim().is_empty() || p.checkpoint.contains('/') || p.checkpoint.contains('\\') {
        return Err(bad(
            "$.pile.checkpoint",
            "give a plain file name (it is written into the output folder)",
        ));
    }
    if let Some(c) = &p.cut {
        check_finite("$.pile.cut.toe_x_m", c.toe_x_m)?;
        if !(c.angle_deg.is_finite() && c.angle_deg > 0.0 && c.angle_deg < 90.0) {
            return Err(bad(
                "$.pile.cut.angle_deg",
                format!(
                    "the cut slope must lie in (0, 90) degrees, got {}",
                    c.angle_deg
                ),
            ));
        }
        if let Some(h) = c.crest_height_m {
            check_positive("$.pile.cut.crest_height_m", h, "the crest height")?;
        }
        check_positive("$.pile.cut.relax_max_s", c.relax_max_s, "the relaxing time")?;
    }
    Ok(())
}
