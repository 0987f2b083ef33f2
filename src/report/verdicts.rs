//! The paper's conclusions against the runs: how numbers with their
//! errors are written, which of two means leads when the scatter allows,
//! and each conclusion's verdict.

use super::*;

pub(super) fn fmt(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".into()
    }
}

/// `mean ± error` (the mean alone without an error), both times `scale`.
pub(super) fn fmt_pm((mean, error): (f64, Option<f64>), scale: f64, digits: usize) -> String {
    match error {
        Some(e) if mean.is_finite() => {
            format!("{} ± {}", fmt(scale * mean, digits), fmt(scale * e, digits))
        }
        _ => fmt(scale * mean, digits),
    }
}

/// [`fmt_pm`] in scientific notation, the error in the mean's exponent.
pub(super) fn fmt_pm_sci((mean, error): (f64, Option<f64>)) -> String {
    match error {
        Some(e) if mean.is_finite() && mean != 0.0 => {
            let exp = mean.abs().log10().floor() as i32;
            let k = 10f64.powi(exp);
            format!("({:.3} ± {:.3})e{exp}", mean / k, e / k)
        }
        _ => format!("{mean:.3e}"),
    }
}

/// Whether `a` is above `b` by more than twice the standard error of the
/// difference (None without errors on both).
pub(super) fn beats(a: (f64, Option<f64>), b: (f64, Option<f64>)) -> Option<bool> {
    let e = crate::optimise::difference_error(a.1, b.1)?;
    Some(a.0 - b.0 > crate::optimise::RESOLVED_SIGMAS * e)
}

/// The group with the largest (`largest`) or smallest mean of `key`, the
/// runner-up, and whether the leader stands out from it beyond twice the
/// standard error of their difference: (leader's method, evidence,
/// resolved).
pub(super) fn leader(
    groups: &[&RunGroup],
    key: Measure,
    largest: bool,
    scale: f64,
    digits: usize,
) -> (String, String, Option<bool>) {
    let (best, evidence, resolved) = leader_by(
        groups,
        &|g| g.stat(key),
        &|g| g.method().to_string(),
        largest,
        scale,
        digits,
    );
    (
        best.map(|g| g.method().to_string()).unwrap_or_default(),
        evidence,
        resolved,
    )
}

/// [`leader`] of any statistic of the groups, each named by `label`.
pub(super) fn leader_by<'a>(
    groups: &[&'a RunGroup],
    stat: &dyn Fn(&RunGroup) -> (f64, Option<f64>),
    label: &dyn Fn(&RunGroup) -> String,
    largest: bool,
    scale: f64,
    digits: usize,
) -> (Option<&'a RunGroup>, String, Option<bool>) {
    let sign = if largest { 1.0 } else { -1.0 };
    let mut ranked: Vec<(&'a RunGroup, (f64, Option<f64>))> =
        groups.iter().map(|g| (*g, stat(g))).collect();
    // NaN last either way
    let key = |m: f64| {
        if m.is_finite() {
            -sign * m
        } else {
            f64::INFINITY
        }
    };
    ranked.sort_by(|a, b| key(a.1.0).total_cmp(&key(b.1.0)));
    let Some(&(first, a)) = ranked.first() else {
        return (None, String::new(), None);
    };
    let mut evidence = format!("{} {}", label(first), fmt_pm(a, scale, digits));
    let mut resolved = None;
    if let Some(&(second, b)) = ranked.get(1) {
        let flip = |(m, e): (f64, Option<f64>)| (sign * m, e);
        resolved = beats(flip(a), flip(b));
        let _ = write!(
            evidence,
            " against {} {}{}",
            label(second),
            fmt_pm(b, scale, digits),
            match resolved {
                Some(true) => ": apart by more than twice the error of the difference",
                Some(false) => ": within twice the error of the difference, not resolved",
                None => "",
            }
        );
    }
    (Some(first), evidence, resolved)
}

/// The paper's conclusions, each reproduced or not by the runs, and whether
/// the replicas' scatter resolves the comparison it rests on.
pub(super) fn conclusions(methods: &[&RunGroup], d: &DepthResults<'_>) -> Vec<Verdict> {
    let depth_sorted = &d.sorted;
    let (sim_min, theory_opt) = (d.sim_min, d.theory_opt);
    let by = |m: &str| methods.iter().copied().find(|g| g.method() == m);
    let four: Vec<&RunGroup> = METHODS.iter().filter_map(|m| by(m)).collect();
    let mut conclusions = Vec::new();
    if four.len() == 4 {
        let (best_rate, evidence, resolved) = leader(&four, measure::ZETA_PER_S, true, 100.0, 2);
        conclusions.push(conclusion(
            "the coordinated method has the highest full bucket rate per unit time",
            Some(best_rate == "coordinated"),
            format!("highest zeta_bar (%/s): {evidence}"),
            resolved,
        ));
        let (best_fill, evidence, resolved) = leader(&four, measure::ZETA, true, 100.0, 1);
        conclusions.push(conclusion(
            "step-by-step fills the bucket most, coordinated second",
            Some(best_fill == "step_by_step"),
            format!("highest zeta (%): {evidence}"),
            resolved,
        ));
        let (least, evidence, resolved) = leader(&four, measure::ZETA, false, 100.0, 1);
        conclusions.push(conclusion(
            "excavation fills the bucket least",
            Some(least == "excavation"),
            format!("lowest zeta (%): {evidence}"),
            resolved,
        ));
        let (peak, evidence, resolved) = leader(&four, measure::F_MAX, true, 1.0, 1);
        conclusions.push(conclusion(
            "step-by-step meets the highest peak resistance",
            Some(peak == "step_by_step"),
            format!("highest f_max (N): {evidence}"),
            resolved,
        ));
    } else {
        conclusions.push(conclusion(
            "the coordinated method has the highest full bucket rate per unit time",
            None,
            format!("needs runs of all four methods; found {}", four.len()),
            None,
        ));
    }
    if depth_sorted.len() >= 3 {
        let (l_min, e_min) = sim_min.unwrap_or((f64::NAN, (f64::NAN, None)));
        let (first, last) = (depth_sorted[0], depth_sorted[depth_sorted.len() - 1]);
        let interior = l_min > l_mm(first) && l_min < l_mm(last);
        // resolved: both ends lie above the minimum beyond twice the error
        let resolved = match (
            beats(first.stat(measure::ENERGY), e_min),
            beats(last.stat(measure::ENERGY), e_min),
        ) {
            (Some(a), Some(b)) if interior => Some(a && b),
            _ => None,
        };
        conclusions.push(conclusion(
            "the simulated energy falls then rises with the insertion depth",
            Some(interior),
            format!(
                "simulated minimum at l = {l_min:.0} mm ({} J) over {:.0}..{:.0} mm ({} and {} J at the ends){}",
                fmt_pm(e_min, 1.0, 3),
                l_mm(first),
                l_mm(last),
                fmt_pm(first.stat(measure::ENERGY), 1.0, 3),
                fmt_pm(last.stat(measure::ENERGY), 1.0, 3),
                match resolved {
                    Some(true) => "; both ends above it beyond twice the error".to_string(),
                    Some(false) => "; an end within twice the error of it, not resolved".to_string(),
                    None if !interior => monotone_evidence(first, last),
                    None => String::new(),
                }
            ),
            resolved,
        ));
        if let Some(l_t) = theory_opt {
            conclusions.push(conclusion(
                "the simulated optimum lies to the right of the theoretical one",
                Some(l_min > 1000.0 * l_t),
                format!(
                    "simulated {l_min:.0} mm, theoretical (paper's parameters) {:.1} mm",
                    1000.0 * l_t
                ),
                None,
            ));
        }
    } else {
        conclusions.push(conclusion(
            "the simulated energy falls then rises with the insertion depth",
            None,
            format!(
                "needs at least three insertion-depth runs; found {}",
                depth_sorted.len()
            ),
            None,
        ));
    }
    conclusions
}

/// The conclusions in words, and what the runs are.
pub(super) fn write_conclusions(md: &mut String, conclusions: &[Verdict], sim_beta: Option<f64>) {
    let _ = writeln!(md, "\n## The paper's conclusions\n");
    for c in conclusions {
        let _ = writeln!(md, "- {}: **{}** ({}).", c.claim, c.verdict(), c.evidence);
    }
    let _ = writeln!(
        md,
        "\nThe runs are Scoop's scenes as given (particle size, pile and kinematics in docs/scoop.md): spheres, not the \
         paper's multi-sphere ore, a pile whose slope is{}, the paper's bucket, speeds and materials. Differences from the \
         paper's numbers come first from the particle model, the pile's size and the trajectories' pivots.",
        sim_beta.map_or(" measured from the particles".to_string(), |b| format!(
            " {b:.1} deg (the paper's: 36.9)"
        ))
    );
}
