//! `scoop theory`: the paper's Coulomb energy model evaluated and written out.

use crate::error::ScoopError;
use crate::theory::{
    TheoryParams, admissible_range, l_opt, omega_eq13, omega_eq14, stationary_points, table,
};
use std::path::Path;

/// Range searched for stationary points of E_s(l), m.
pub const SEARCH_RANGE_M: (f64, f64) = (0.005, 0.2);

/// The model's parameters from a scene's `theory` section (absent: Appendix A),
/// with the JSON path of a bad field in the error.
pub fn params_from_scene(
    theory: Option<&serde_json::Value>,
    origin: &str,
) -> Result<TheoryParams, ScoopError> {
    let p: TheoryParams = match theory {
        None => TheoryParams::default(),
        Some(v) => serde_path_to_error::deserialize(v).map_err(|e| {
            ScoopError::Invalid(format!("{origin}: $.theory.{}: {}", e.path(), e.inner()))
        })?,
    };
    p.validate()
        .map_err(|e| ScoopError::Invalid(format!("{origin}: $.theory: {e}")))?;
    Ok(p)
}

/// Evaluate the model and write DIR/theory.json (and return it).
pub fn write_theory(p: &TheoryParams, out: &Path) -> Result<serde_json::Value, ScoopError> {
    let theory = |e: crate::theory::TheoryError| ScoopError::Invalid(format!("theory: {e}"));
    let omega13 = omega_eq13(p).map_err(theory)?;
    let omega14 = omega_eq14(p);
    let stationary = stationary_points(p, SEARCH_RANGE_M).map_err(theory)?;
    let range = admissible_range(p).map_err(theory)?;
    let best = l_opt(p).map_err(theory)?;
    let ls: Vec<f64> = (1..=30).map(|k| 0.005 * f64::from(k)).collect();
    let rows = table(p, &ls);
    let json = serde_json::json!({
        "omega_deg": omega13.to_degrees(),
        "omega_eq14_deg": omega14.to_degrees(),
        "stationary_points_mm": stationary.iter().map(|s| serde_json::json!({
            "l_mm": s.l_m * 1e3, "kind": s.kind, "energy_J": s.energy_j, "d2E_dl2_J_per_m2": s.d2_j_per_m2,
        })).collect::<Vec<_>>(),
        "paper_stationary_points_mm": [28.1, 115.0],
        "l_opt_mm": best * 1e3,
        "admissible_range_mm": [range.0 * 1e3, range.1 * 1e3],
        "table": rows,
        "params": p,
    });
    crate::output::write_json_atomic(&out.join("theory.json"), &json)?;

    // theory.png: E_s and its phases against l, over the rows the formulas cover (L > 0)
    let ok: Vec<_> = rows.iter().filter(|r| r.big_l_m > 0.0).collect();
    let pts = |f: &dyn Fn(&crate::theory::TableRow) -> f64| -> Vec<(f64, f64)> {
        ok.iter().map(|r| (r.l_m * 1e3, f(r))).collect()
    };
    use crate::output::plot::{PALETTE, Plot, Series};
    let mut plot = Plot::new(
        "Theory: energy against insertion depth",
        "insertion depth l (mm)",
        "energy (J)",
    );
    let mut total = Series::new("Es = E1 + E2 + E3", pts(&|r| r.total_j), PALETTE[0]);
    total.markers = true;
    plot.add(total);
    plot.add(Series::new(
        "E1 horizontal insertion",
        pts(&|r| r.e1_j),
        PALETTE[1],
    ));
    plot.add(Series::new(
        "E2 along the slope",
        pts(&|r| r.e2_j),
        PALETTE[2],
    ));
    plot.add(Series::new("E3 lift", pts(&|r| r.e3_j), PALETTE[3]));
    let png = plot
        .render_png()
        .map_err(|e| ScoopError::Invalid(format!("theory.png: {e}")))?;
    crate::output::write_atomic(&out.join("theory.png"), &png)?;
    Ok(json)
}
