//! `scoop theory`: the paper's Coulomb energy model evaluated and written out.

use super::{
    StationaryKind, TableRow, TheoryParams, admissible_range, l_opt, omega_eq13, omega_eq14,
    stationary_points, table,
};
use crate::error::ScoopError;
use serde::{Deserialize, Serialize};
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

/// A stationary point of `E_s(l)` as `theory.json` gives it (in mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StationaryRecord {
    pub l_mm: f64,
    pub kind: StationaryKind,
    #[serde(rename = "energy_J")]
    pub energy_j: f64,
    #[serde(rename = "d2E_dl2_J_per_m2")]
    pub d2e_dl2_j_per_m2: f64,
}

/// `theory.json`: the model's angle omega (Eq. 13, and Eq. 14 beside it),
/// the stationary points of E_s(l) and the paper's, the optimum, the
/// admissible depths, the table of E_s and the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TheoryRecord {
    pub omega_deg: f64,
    pub omega_eq14_deg: f64,
    pub stationary_points_mm: Vec<StationaryRecord>,
    pub paper_stationary_points_mm: [f64; 2],
    pub l_opt_mm: f64,
    pub admissible_range_mm: [f64; 2],
    pub table: Vec<TableRow>,
    pub params: TheoryParams,
}

/// Evaluate the model and write DIR/theory.json (and return it).
pub fn write_theory(p: &TheoryParams, out: &Path) -> Result<TheoryRecord, ScoopError> {
    let theory = |e: crate::theory::TheoryError| ScoopError::Invalid(format!("theory: {e}"));
    let omega13 = omega_eq13(p).map_err(theory)?;
    let omega14 = omega_eq14(p);
    let stationary = stationary_points(p, SEARCH_RANGE_M).map_err(theory)?;
    let range = admissible_range(p).map_err(theory)?;
    let best = l_opt(p).map_err(theory)?;
    let ls: Vec<f64> = (1..=30).map(|k| 0.005 * f64::from(k)).collect();
    let rows = table(p, &ls);
    let record = TheoryRecord {
        omega_deg: omega13.to_degrees(),
        omega_eq14_deg: omega14.to_degrees(),
        stationary_points_mm: stationary
            .iter()
            .map(|s| StationaryRecord {
                l_mm: s.l_m * 1e3,
                kind: s.kind,
                energy_j: s.energy_j,
                d2e_dl2_j_per_m2: s.d2_j_per_m2,
            })
            .collect(),
        paper_stationary_points_mm: [28.1, 115.0],
        l_opt_mm: best * 1e3,
        admissible_range_mm: [range.0 * 1e3, range.1 * 1e3],
        table: rows.clone(),
        params: *p,
    };
    crate::output::write_record_atomic(&out.join("theory.json"), &record)?;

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
    Ok(record)
}
