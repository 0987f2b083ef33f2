//! The insertion-depth part of the report: Fig. 21, 22 and 23 and the
//! table over depths.

use super::*;

/// What the insertion-depth runs show: their groups by depth, the rows of
/// their table, the depth of the lowest mean energy (and that mean), the
/// pile's slope, the least energy per kg held and the theory's optimum.
pub(super) struct DepthResults<'a> {
    pub(super) sorted: Vec<&'a RunGroup>,
    pub(super) rows: Vec<DepthRow>,
    pub(super) sim_min: Option<(f64, (f64, Option<f64>))>,
    pub(super) sim_beta: Option<f64>,
    pub(super) least_per_kg: Option<LeastEnergyPerKg>,
    pub(super) theory_opt: Option<f64>,
}

/// Fig. 21, 22 and 23 and the table over insertion depths.
pub(super) fn depth_section<'a>(
    md: &mut String,
    depths: &'a [RunGroup],
    theory: &TheoryParams,
    out: &Path,
    with_replicas: bool,
) -> Result<DepthResults<'a>, ScoopError> {
    let mut depth_rows = Vec::new();
    let mut depth_sorted: Vec<&RunGroup> = depths
        .iter()
        .filter(|g| g.insertion_depth_m().is_some())
        .collect();
    depth_sorted.sort_by(|a, b| {
        a.insertion_depth_m()
            .partial_cmp(&b.insertion_depth_m())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // the depth of the lowest mean energy, and that mean with its error
    let mut sim_min: Option<(f64, (f64, Option<f64>))> = None;
    let theory_opt = crate::theory::l_opt(theory).ok();
    let mut sim_beta = None;
    let mut least_per_kg = None;
    if !depth_sorted.is_empty() {
        fig21(&depth_sorted, out)?;

        sim_beta = Some(depth_sorted[0].first().summary.pile.geometry.repose_deg);
        let mut at_sim_beta = *theory;
        if let Some(b) = sim_beta {
            at_sim_beta.beta_deg = b;
        }
        let ls: Vec<f64> = depth_sorted
            .iter()
            .filter_map(|g| g.insertion_depth_m())
            .collect();
        let (lo, hi) = (ls[0], ls[ls.len() - 1]);
        let grid: Vec<f64> = (0..=60).map(|i| lo + (hi - lo) * i as f64 / 60.0).collect();
        let theory_curve = |p: &TheoryParams| -> Vec<(f64, f64)> {
            grid.iter()
                .map(|&l| (1000.0 * l, crate::theory::energies(p, l).total))
                .filter(|(_, e)| e.is_finite())
                .collect()
        };
        for g in &depth_sorted {
            let e = g.stat(measure::ENERGY);
            if sim_min.is_none_or(|(_, m)| e.0 < m.0) {
                sim_min = Some((l_mm(g), e));
            }
        }
        fig22(
            &depth_sorted,
            theory,
            sim_beta.map(|_| &at_sim_beta),
            &theory_curve,
            with_replicas,
            out,
        )?;

        fig23(&depth_sorted, (lo, hi), out)?;

        let (rows, least) = depth_table(md, &depth_sorted, theory, &at_sim_beta);
        depth_rows = rows;
        least_per_kg = Some(least);
    }
    Ok(DepthResults {
        sorted: depth_sorted,
        rows: depth_rows,
        sim_min,
        sim_beta,
        least_per_kg,
        theory_opt,
    })
}

/// Fig. 21: the resistance against time at each insertion depth.
pub(super) fn fig21(depth_sorted: &[&RunGroup], out: &Path) -> Result<(), ScoopError> {
    let mut fig21 = Plot::new(
        "Fig. 21: resistance, optimised trajectory",
        "t (s)",
        "resistance (N)",
    );
    for (i, group) in depth_sorted.iter().enumerate() {
        fig21.add(Series::new(
            format!("l = {:.0} mm", l_mm(group)),
            series(group.first(), "resistance_N")?,
            PALETTE[i % PALETTE.len()],
        ));
    }
    save_plot(&fig21, &out.join("fig21_resistance.png"))?;
    Ok(())
}

/// Fig. 22: the simulated energy against the insertion depth, beside the
/// theory at the paper's slope and (`at_pile_beta`) at the pile's.
pub(super) fn fig22(
    depth_sorted: &[&RunGroup],
    theory: &TheoryParams,
    at_pile_beta: Option<&TheoryParams>,
    theory_curve: &dyn Fn(&TheoryParams) -> Vec<(f64, f64)>,
    with_replicas: bool,
    out: &Path,
) -> Result<(), ScoopError> {
    let mut fig22 = Plot::new(
        "Fig. 22: energy against insertion depth",
        "l (mm)",
        "energy (J)",
    );
    let mut s = Series::new(
        if with_replicas {
            "Scoop (simulated, mean +- standard error)"
        } else {
            "Scoop (simulated)"
        },
        depth_sorted
            .iter()
            .map(|g| (l_mm(g), g.mean(measure::ENERGY)))
            .collect(),
        PALETTE[0],
    )
    .with_errors(depth_sorted.iter().map(|g| g.stat(measure::ENERGY).1));
    s.markers = true;
    fig22.add(s);
    fig22.add(Series::new(
        "theory, beta 36.9 deg (paper)",
        theory_curve(theory),
        PALETTE[1],
    ));
    if let Some(at_sim_beta) = at_pile_beta {
        let mut t = Series::new(
            format!("theory, beta {:.1} deg (this pile)", at_sim_beta.beta_deg),
            theory_curve(at_sim_beta),
            PALETTE[2],
        );
        t.dashed = true;
        fig22.add(t);
    }
    save_plot(&fig22, &out.join("fig22_energy.png"))?;
    Ok(())
}

/// Fig. 23: the material held against the insertion depth, below the capacity.
pub(super) fn fig23(
    depth_sorted: &[&RunGroup],
    (lo, hi): (f64, f64),
    out: &Path,
) -> Result<(), ScoopError> {
    let mut fig23 = Plot::new("Fig. 23: material in the bucket", "l (mm)", "V_w (cm3)");
    let mut s = Series::new(
        "V_w (bulk)",
        depth_sorted
            .iter()
            .map(|g| (l_mm(g), 1e6 * g.mean(measure::V_W)))
            .collect(),
        PALETTE[0],
    )
    .with_errors(
        depth_sorted
            .iter()
            .map(|g| g.stat(measure::V_W).1.map(|e| 1e6 * e)),
    );
    s.markers = true;
    fig23.add(s);
    let cap = depth_sorted[0].first().summary.capacity_m3;
    let mut c = Series::new(
        "capacity V0",
        vec![(1000.0 * lo, 1e6 * cap), (1000.0 * hi, 1e6 * cap)],
        PALETTE[7],
    );
    c.dashed = true;
    fig23.add(c);
    save_plot(&fig23, &out.join("fig23_material.png"))?;
    Ok(())
}

/// The table over insertion depths (its rows for `report.json`) and the
/// depth of the least energy per kg held.
pub(super) fn depth_table(
    md: &mut String,
    depth_sorted: &[&RunGroup],
    theory: &TheoryParams,
    at_sim_beta: &TheoryParams,
) -> (Vec<DepthRow>, LeastEnergyPerKg) {
    let mut depth_rows = Vec::new();
    let _ = writeln!(md, "\n## The optimised trajectory over insertion depths\n");
    let _ = writeln!(
        md,
        "![Fig. 21](fig21_resistance.png)\n\n![Fig. 22](fig22_energy.png)\n\n![Fig. 23](fig23_material.png)\n"
    );
    let _ = writeln!(
        md,
        "| l (mm) | n | energy (J) | energy per kg held (J/kg) | theory E_s, beta 36.9 (J) | theory E_s, pile's beta (J) | V_w (m3) | zeta (%) | f_max (N) | t_w (s) |"
    );
    let _ = writeln!(
        md,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for group in depth_sorted {
        let l = group.insertion_depth_m().unwrap_or(f64::NAN);
        let e_paper = crate::theory::energies(theory, l).total;
        let e_pile = crate::theory::energies(at_sim_beta, l).total;
        let per_kg = group.stat_of(energy_per_kg);
        let _ = writeln!(
            md,
            "| {:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            1000.0 * l,
            group.replicas(),
            fmt_pm(group.stat(measure::ENERGY), 1.0, 3),
            fmt_pm(per_kg, 1.0, 3),
            fmt(e_paper, 3),
            fmt(e_pile, 3),
            fmt_pm_sci(group.stat(measure::V_W)),
            fmt_pm(group.stat(measure::ZETA), 100.0, 1),
            fmt_pm(group.stat(measure::F_MAX), 1.0, 1),
            fmt_pm(group.stat(measure::T_W), 1.0, 2)
        );
        depth_rows.push(DepthRow {
            run: group.name.clone(),
            l_m: l,
            replicas: group.replicas(),
            theory_energy_paper_beta_j: e_paper,
            theory_energy_pile_beta_j: e_pile,
            means: GroupMeans::of(group),
        });
    }
    let (best, evidence, resolved) = leader_by(
        depth_sorted,
        &|g| g.stat_of(energy_per_kg),
        &|g| format!("l = {:.0} mm", l_mm(g)),
        false,
        1.0,
        3,
    );
    let _ = writeln!(
        md,
        "\nLeast energy per kg held (`scoop optimise`'s objective, J/kg): {evidence}."
    );
    let least_per_kg = LeastEnergyPerKg {
        l_mm: best.map(l_mm),
        evidence,
        resolved,
    };
    (depth_rows, least_per_kg)
}
