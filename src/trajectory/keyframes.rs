//! A user's `keyframes` path made into phases, the boom's sweep for a
//! given lift, and the check that a path stays below the pile's crest.

use super::*;

/// The phases of a `keyframes` trajectory, checked one by one (the first
/// fault names its phase and field), pushed in order after the approach.
pub(super) fn keyframe_phases(
    b: &mut Builder<'_>,
    phases: &[PhaseSpec],
    pivots: &BucketPivots,
) -> Result<(), TrajectoryError> {
    if phases.is_empty() {
        return Err(TrajectoryError::Phases {
            reason: "a keyframes trajectory needs at least one phase".into(),
        });
    }
    if phases.len() > MAX_KEYFRAME_PHASES {
        return Err(TrajectoryError::Phases {
            reason: format!(
                "{} phases, at most {MAX_KEYFRAME_PHASES}: script the moves, do not sample a path",
                phases.len()
            ),
        });
    }
    let mut names: Vec<String> = Vec::with_capacity(phases.len());
    let mut angle_deg = 0.0f64;
    for (index, p) in phases.iter().enumerate() {
        let fault = |field: Option<&'static str>, reason: String| TrajectoryError::Phase {
            index,
            field,
            reason,
        };
        let name = phase_name(p, index, &names, &fault)?;
        for (field, v) in [("dx_m", p.dx_m), ("dz_m", p.dz_m), ("turn_deg", p.turn_deg)] {
            if !v.is_finite() {
                return Err(fault(
                    Some(field),
                    format!("`{field}` = {v} must be finite"),
                ));
            }
        }
        check_boom_or_motion(p, &name, &fault)?;
        if p.combined.is_some() && p.duration_s.is_some() {
            return Err(fault(
                Some("combined"),
                format!(
                    "phase `{name}` has a `duration_s`, so its move and turn take exactly that long: \
                     give it no `combined`"
                ),
            ));
        }
        let (speed, cruise) = phase_timing(p, &name, b.speeds, &fault)?;
        angle_deg += p.turn_deg;
        if angle_deg.abs() > MAX_KEYFRAME_ANGLE_DEG + 1e-9 {
            return Err(fault(
                Some("turn_deg"),
                format!(
                    "phase `{name}` turns the bucket to {angle_deg} deg; the bucket angle must stay within \
                     +-{MAX_KEYFRAME_ANGLE_DEG} deg of level"
                ),
            ));
        }
        let pivot_b = pivots.point(p.pivot);
        let (dpivot, dangle) = (DVec2::new(p.dx_m, p.dz_m), p.turn_deg.to_radians());
        match (p.boom, cruise) {
            (None, Some(cruise)) => b.push_timed(&name, pivot_b, dpivot, dangle, cruise)?,
            (None, None) => {
                let combined = p.combined.unwrap_or(b.speeds.combined);
                b.push_as(&name, pivot_b, dpivot, dangle, speed, combined)?
            }
            (Some(boom), cruise) => {
                let (pin, sweep) = (DVec2::from_array(boom.pin_m), boom.turn_deg.to_radians());
                match cruise {
                    Some(cruise) => b.swing_timed(&name, pivot_b, pin, sweep, dangle, cruise)?,
                    None => {
                        let combined = p.combined.unwrap_or(b.speeds.combined);
                        b.swing(&name, pivot_b, pin, sweep, dangle, speed, combined)?
                    }
                }
            }
        }
        names.push(name);
    }
    Ok(())
}

/// A phase's name (numbered when not given), checked: it names snapshot
/// files, so it is short and plain, not one of the run's own, not taken.
fn phase_name(
    p: &PhaseSpec,
    index: usize,
    names: &[String],
    fault: &dyn Fn(Option<&'static str>, String) -> TrajectoryError,
) -> Result<String, TrajectoryError> {
    let name = p
        .name
        .clone()
        .unwrap_or_else(|| format!("phase{}", index + 1));
    let name_ok = !name.is_empty()
        && name.len() <= 48
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !name_ok {
        return Err(fault(
            Some("name"),
            format!(
                "name {name:?} must be 1-48 letters, digits, '_' or '-' (it names snapshot files)"
            ),
        ));
    }
    if RESERVED_PHASE_NAMES.contains(&name.as_str()) {
        return Err(fault(
            Some("name"),
            format!(
                "name `{name}` is the run's own (reserved: {RESERVED_PHASE_NAMES:?}); choose another"
            ),
        ));
    }
    if names.contains(&name) {
        return Err(fault(
            Some("name"),
            format!("name `{name}` is taken by an earlier phase; phase names must differ"),
        ));
    }
    Ok(name)
}

/// A boom phase swings on its arc and nothing else; any other phase moves
/// or turns the bucket.
fn check_boom_or_motion(
    p: &PhaseSpec,
    name: &str,
    fault: &dyn Fn(Option<&'static str>, String) -> TrajectoryError,
) -> Result<(), TrajectoryError> {
    if let Some(boom) = &p.boom {
        if p.dx_m != 0.0 || p.dz_m != 0.0 {
            return Err(fault(
                Some("boom"),
                format!(
                    "phase `{name}` swings its pivot on the boom's arc: give it no `dx_m` or `dz_m`"
                ),
            ));
        }
        let pin = DVec2::from_array(boom.pin_m);
        if !(pin.is_finite() && pin.length() > 1e-6) {
            return Err(fault(
                Some("boom"),
                format!(
                    "`boom.pin_m` = {:?} must be finite and away from the pivot",
                    boom.pin_m
                ),
            ));
        }
        if !(boom.turn_deg.is_finite() && boom.turn_deg != 0.0 && boom.turn_deg.abs() <= 180.0) {
            return Err(fault(
                Some("boom"),
                format!(
                    "`boom.turn_deg` = {} must be finite, not 0, and within +-180",
                    boom.turn_deg
                ),
            ));
        }
    } else if p.dx_m == 0.0 && p.dz_m == 0.0 && p.turn_deg == 0.0 {
        return Err(fault(
            None,
            format!("phase `{name}` moves nothing: give it `dx_m`, `dz_m` or `turn_deg`"),
        ));
    }
    Ok(())
}

/// A phase's speed (its own, the lift's for a boom or a straight lift, the
/// forward speed otherwise) and, for a timed phase, its cruise: what the
/// ramp leaves of the time given, the ramp taking at most half (as for
/// every phase).
fn phase_timing(
    p: &PhaseSpec,
    name: &str,
    speeds: &Speeds,
    fault: &dyn Fn(Option<&'static str>, String) -> TrajectoryError,
) -> Result<(f64, Option<f64>), TrajectoryError> {
    let speed = match p.speed_m_s {
        Some(v) if v.is_finite() && v > 0.0 => v,
        Some(v) => {
            return Err(fault(
                Some("speed_m_s"),
                format!("`speed_m_s` = {v} must be positive and finite"),
            ));
        }
        None if p.boom.is_some() || (p.dx_m == 0.0 && p.dz_m != 0.0) => speeds.lift_m_s,
        None => speeds.forward_m_s,
    };
    // a given time: the cruise is what the ramp leaves of it, and the
    // ramp may take at most half (as for every phase)
    let cruise = match p.duration_s {
        None => None,
        Some(_) if p.speed_m_s.is_some() => {
            return Err(fault(
                Some("duration_s"),
                format!("phase `{name}` gives both `speed_m_s` and `duration_s`; give one"),
            ));
        }
        Some(d) if d.is_finite() && d >= 2.0 * speeds.ramp_s && d > 0.0 => Some(d - speeds.ramp_s),
        Some(d) => {
            return Err(fault(
                Some("duration_s"),
                format!(
                    "`duration_s` = {d} must be finite, positive and at least twice `speeds.ramp_s` ({} s)",
                    speeds.ramp_s
                ),
            ));
        }
    };
    Ok((speed, cruise))
}

/// The boom's turn (rad, counter-clockwise) that raises a pivot at
/// `-pin_rel` from the pin by `lift`: with `r0 = -pin_rel` at angle `alpha`,
/// `|r0| sin(phi + alpha) = lift + r0.z`.
pub(super) fn boom_sweep_for_lift(pin_rel: DVec2, lift: f64) -> Result<f64, TrajectoryError> {
    let r0 = -pin_rel;
    let bad = |reason: String| TrajectoryError::Invalid {
        name: "boom_pin_m",
        value: pin_rel.x,
        reason,
    };
    if !(r0.x.is_finite() && r0.y.is_finite()) {
        return Err(bad("must be finite".into()));
    }
    if r0.x <= 0.0 {
        return Err(bad(
            "the boom's pin must lie behind the hinge (x < 0), where a loader's is".into(),
        ));
    }
    let radius = r0.length();
    let sin = (lift + r0.y) / radius;
    if sin > 1.0 {
        return Err(bad(format!(
            "a boom of {radius:.3} m about this pin cannot raise the hinge by {lift} m (at most {:.3} m)",
            radius - r0.y
        )));
    }
    Ok(sin.asin() - r0.y.atan2(r0.x))
}

pub(super) fn check_crest(b: &Builder<'_>, pile: &PileGeometry) -> Result<(), TrajectoryError> {
    let crest = pile.crest_z();
    if b.lip.y > crest + GEOM_EPS_M {
        let phase = b
            .keyframes
            .last()
            .map_or("start".into(), |k| k.phase.clone());
        return Err(TrajectoryError::BeyondCrest {
            phase,
            z: b.lip.y,
            crest_z: crest,
        });
    }
    Ok(())
}
