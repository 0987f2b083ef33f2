//! `scoop report --labels a,b,...`: one report a label of a labelled sweep
//! (the rolling models of scenes/sweeps/rolling_methods.json, say), and
//! beside them how each of Table 3's measures and each of the paper's
//! conclusions moves from label to label: `sensitivity.md`,
//! `sensitivity.json` and `sensitivity.png`.

use crate::error::ScoopError;
use crate::output::plot::{PALETTE, Plot, Series};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// A row of a report's Table 3, as far as the comparison reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodRow {
    pub method: String,
    pub replicas: Option<usize>,
    pub full_bucket_rate: Option<f64>,
    pub full_bucket_rate_error: Option<f64>,
    pub full_bucket_rate_per_s: Option<f64>,
    pub full_bucket_rate_per_s_error: Option<f64>,
    #[serde(rename = "f_max_N")]
    pub f_max_n: Option<f64>,
    #[serde(rename = "f_max_N_error")]
    pub f_max_n_error: Option<f64>,
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "energy_J_error")]
    pub energy_j_error: Option<f64>,
    /// absent from reports written before Table 3 gave it
    #[serde(rename = "energy_per_kg_J_kg", default)]
    pub energy_per_kg_j_kg: Option<f64>,
    #[serde(rename = "energy_per_kg_J_kg_error", default)]
    pub energy_per_kg_j_kg_error: Option<f64>,
}

/// A conclusion of a report, as far as the comparison reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    pub claim: String,
    pub reproduced: Option<bool>,
    pub resolved: Option<bool>,
    pub evidence: String,
}

impl Verdict {
    /// The verdict in words.
    pub fn verdict(&self) -> &'static str {
        match self.reproduced {
            Some(true) => "reproduced",
            Some(false) => "NOT reproduced",
            None => "not tested",
        }
    }
}

/// A depth of the optimised path's insertion-depth runs, as far as the
/// comparison reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthPoint {
    pub l_mm: f64,
    pub replicas: usize,
    #[serde(rename = "energy_J")]
    pub energy_j: Option<f64>,
    #[serde(rename = "energy_J_error")]
    pub energy_j_error: Option<f64>,
    #[serde(rename = "energy_per_kg_J_kg")]
    pub energy_per_kg_j_kg: Option<f64>,
    #[serde(rename = "energy_per_kg_J_kg_error")]
    pub energy_per_kg_j_kg_error: Option<f64>,
    #[serde(rename = "f_max_N")]
    pub f_max_n: Option<f64>,
    #[serde(rename = "f_max_N_error")]
    pub f_max_n_error: Option<f64>,
}

/// The depth of the least energy per kg held, and whether the replicas
/// resolve it from the runner-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeastDepth {
    pub l_mm: Option<f64>,
    pub resolved: Option<bool>,
}

/// The parts of a report the comparison reads (`From<&Report>`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ReportParts {
    pub table3: Vec<MethodRow>,
    pub conclusions: Vec<Verdict>,
    /// empty without insertion-depth runs
    #[serde(default)]
    pub depths: Vec<DepthPoint>,
    #[serde(default)]
    pub least_energy_per_kg: Option<LeastDepth>,
}

/// `sensitivity.json`: each label's Table 3, conclusions and depths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    pub labels: Vec<String>,
    pub reports: Vec<ReportParts>,
}

/// A value and its standard error.
type WithError = (Option<f64>, Option<f64>);

/// The measures compared: title (with unit), value and error of a row.
type Measure = (&'static str, fn(&MethodRow) -> WithError);

/// The depth measures compared: title (with unit), value and error.
type DepthMeasure = (&'static str, fn(&DepthPoint) -> WithError);

const DEPTH_MEASURES: [DepthMeasure; 3] = [
    ("energy (J)", |d| (d.energy_j, d.energy_j_error)),
    ("energy per kg held (J/kg)", |d| {
        (d.energy_per_kg_j_kg, d.energy_per_kg_j_kg_error)
    }),
    ("peak resistance f_max (N)", |d| {
        (d.f_max_n, d.f_max_n_error)
    }),
];

const MEASURES: [Measure; 5] = [
    ("full bucket rate zeta (per cent)", |r| {
        (
            r.full_bucket_rate.map(|v| 100.0 * v),
            r.full_bucket_rate_error.map(|v| 100.0 * v),
        )
    }),
    ("peak resistance f_max (N)", |r| {
        (r.f_max_n, r.f_max_n_error)
    }),
    ("energy (J)", |r| (r.energy_j, r.energy_j_error)),
    ("energy per kg held (J/kg)", |r| {
        (r.energy_per_kg_j_kg, r.energy_per_kg_j_kg_error)
    }),
    ("full bucket rate per time zeta_bar (per cent/s)", |r| {
        (
            r.full_bucket_rate_per_s.map(|v| 100.0 * v),
            r.full_bucket_rate_per_s_error.map(|v| 100.0 * v),
        )
    }),
];

fn cell(v: Option<f64>, e: Option<f64>) -> String {
    match (v, e) {
        (Some(v), Some(e)) if v.is_finite() && e.is_finite() => format!("{v:.2} ± {e:.2}"),
        (Some(v), _) if v.is_finite() => format!("{v:.2}"),
        _ => "–".into(),
    }
}

/// Writes the comparison of `reports` (one a label, in `labels`' order)
/// into `out`.
pub fn write_sensitivity(
    labels: &[String],
    reports: &[ReportParts],
    out: &Path,
) -> Result<Sensitivity, ScoopError> {
    let mut methods: Vec<String> = Vec::new();
    for r in reports {
        for row in &r.table3 {
            if !methods.contains(&row.method) {
                methods.push(row.method.clone());
            }
        }
    }
    let row = |k: usize, method: &str| reports[k].table3.iter().find(|r| r.method == method);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Table 3 under each label\n\nOne `scoop report --label` a column (its own report in `{}/<label>/`); \
         mean ± standard error where a run has replicas.\n",
        out.display()
    );
    for (title, measure) in MEASURES {
        let _ = writeln!(md, "## {title}\n");
        let _ = writeln!(md, "| method | {} |", labels.join(" | "));
        let _ = writeln!(md, "| --- |{}", " --- |".repeat(labels.len()));
        for m in &methods {
            let cells: Vec<String> = (0..labels.len())
                .map(|k| {
                    row(k, m).map_or("–".into(), |r| {
                        let (v, e) = measure(r);
                        cell(v, e)
                    })
                })
                .collect();
            let _ = writeln!(md, "| {m} | {} |", cells.join(" | "));
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## The paper's conclusions\n");
    let _ = writeln!(md, "| conclusion | {} |", labels.join(" | "));
    let _ = writeln!(md, "| --- |{}", " --- |".repeat(labels.len()));
    let mut claims: Vec<String> = Vec::new();
    for r in reports {
        for c in &r.conclusions {
            if !claims.contains(&c.claim) {
                claims.push(c.claim.clone());
            }
        }
    }
    for claim in &claims {
        let cells: Vec<String> = reports
            .iter()
            .map(|r| {
                r.conclusions
                    .iter()
                    .find(|c| &c.claim == claim)
                    .map_or("not tested".into(), verdict_cell)
            })
            .collect();
        let _ = writeln!(md, "| {claim} | {} |", cells.join(" | "));
    }
    write_depths(&mut md, labels, reports);
    let record = Sensitivity {
        labels: labels.to_vec(),
        reports: reports.to_vec(),
    };
    let value = serde_json::to_value(&record)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode sensitivity.json: {e}")))?;
    crate::output::write_json_atomic(&out.join("sensitivity.json"), &value)?;
    // one panel a measure: x is the label's number (sensitivity.md lists
    // them), a marker a method and label; no lines, the labels being kinds
    let _ = writeln!(
        md,
        "\nIn sensitivity.png the labels are numbered: {}.",
        labels
            .iter()
            .enumerate()
            .map(|(k, l)| format!("{k} {l}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    crate::output::write_atomic(&out.join("sensitivity.md"), md.as_bytes())?;
    let plots: Vec<Plot> = MEASURES
        .iter()
        .map(|(title, measure)| {
            let mut plot = Plot::new(
                *title,
                "label (numbered as in sensitivity.md)",
                title.split(" (").next().unwrap_or(title),
            );
            plot.x_range = Some((-0.5, labels.len() as f64 - 0.5));
            for (i, m) in methods.iter().enumerate() {
                // a point that is no number after each: markers without lines
                let values: Vec<(f64, WithError)> = (0..labels.len())
                    .filter_map(|k| row(k, m).map(|r| (k as f64, measure(r))))
                    .flat_map(|p| [p, (f64::NAN, (None, None))])
                    .collect();
                let mut s = Series::new(
                    m.clone(),
                    values
                        .iter()
                        .map(|(x, (v, _))| (*x, v.unwrap_or(f64::NAN)))
                        .collect(),
                    PALETTE[i % PALETTE.len()],
                )
                .with_errors(values.iter().map(|(_, (_, e))| *e));
                s.markers = true;
                plot.add(s);
            }
            plot
        })
        .collect();
    let refs: Vec<&Plot> = plots.iter().collect();
    let png = Plot::stacked_png(&refs)
        .map_err(|e| ScoopError::Invalid(format!("cannot draw sensitivity.png: {e}")))?;
    crate::output::write_atomic(&out.join("sensitivity.png"), &png)?;
    Ok(record)
}

/// A conclusion's cell: the verdict, and whether the replicas resolve it
/// (said only where the report could judge it).
fn verdict_cell(v: &Verdict) -> String {
    let verdict = match v.reproduced {
        Some(true) => "reproduced",
        Some(false) => "not reproduced",
        None => return "not tested".into(),
    };
    match v.resolved {
        Some(true) => format!("{verdict} (resolved)"),
        Some(false) => format!("{verdict} (not resolved)"),
        None => verdict.into(),
    }
}

/// The optimised path over the insertion depths under each label (where
/// any label has depth runs): each depth measure a table, a row a depth,
/// then the depth of the least energy per kg held.
fn write_depths(md: &mut String, labels: &[String], reports: &[ReportParts]) {
    let mut depths: Vec<f64> = reports
        .iter()
        .flat_map(|r| r.depths.iter().map(|d| d.l_mm))
        .collect();
    if depths.is_empty() {
        return;
    }
    depths.sort_by(f64::total_cmp);
    depths.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let _ = writeln!(md, "\n## The optimised path over insertion depths\n");
    for (title, measure) in DEPTH_MEASURES {
        let _ = writeln!(md, "### {title}\n");
        let _ = writeln!(md, "| l (mm) | {} |", labels.join(" | "));
        let _ = writeln!(md, "| --- |{}", " --- |".repeat(labels.len()));
        for l in &depths {
            let cells: Vec<String> = reports
                .iter()
                .map(|r| {
                    r.depths
                        .iter()
                        .find(|d| (d.l_mm - l).abs() < 1e-9)
                        .map_or("–".into(), |d| {
                            let (v, e) = measure(d);
                            cell(v, e)
                        })
                })
                .collect();
            let _ = writeln!(md, "| {l:.0} | {} |", cells.join(" | "));
        }
        let _ = writeln!(md);
    }
    let cells: Vec<String> = reports
        .iter()
        .map(|r| match &r.least_energy_per_kg {
            Some(LeastDepth {
                l_mm: Some(l),
                resolved,
            }) => match resolved {
                Some(true) => format!("{l:.0} mm (resolved)"),
                Some(false) => format!("{l:.0} mm (not resolved)"),
                None => format!("{l:.0} mm"),
            },
            _ => "–".into(),
        })
        .collect();
    let _ = writeln!(md, "| | {} |", labels.join(" | "));
    let _ = writeln!(md, "| --- |{}", " --- |".repeat(labels.len()));
    let _ = writeln!(
        md,
        "| least energy per kg held at | {} |",
        cells.join(" | ")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &str, zeta: f64, f: f64) -> MethodRow {
        MethodRow {
            method: method.into(),
            replicas: Some(1),
            full_bucket_rate: Some(zeta),
            full_bucket_rate_error: None,
            full_bucket_rate_per_s: Some(zeta / 3.0),
            full_bucket_rate_per_s_error: None,
            f_max_n: Some(f),
            f_max_n_error: Some(1.5),
            energy_j: Some(4.0),
            energy_j_error: None,
            energy_per_kg_j_kg: Some(4.0 / zeta),
            energy_per_kg_j_kg_error: Some(0.25),
        }
    }

    /// The tables hold every label's value for every method (a dash where a
    /// label lacks one) and every conclusion's verdict; the figure is drawn.
    #[test]
    fn the_comparison_tables_every_label() {
        let dir = std::env::temp_dir().join(format!("scoop_sensitivity_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let verdict = |reproduced| Verdict {
            claim: "excavation fills least".into(),
            reproduced,
            resolved: None,
            evidence: String::new(),
        };
        let reports = vec![
            ReportParts {
                table3: vec![row("one_step", 0.6, 30.0), row("excavation", 0.06, 9.0)],
                conclusions: vec![verdict(Some(true))],
                ..Default::default()
            },
            ReportParts {
                table3: vec![row("one_step", 0.5, 20.0)],
                conclusions: vec![verdict(Some(false))],
                ..Default::default()
            },
        ];
        let labels = vec!["a".to_string(), "b".to_string()];
        write_sensitivity(&labels, &reports, &dir).unwrap();
        let md = std::fs::read_to_string(dir.join("sensitivity.md")).unwrap();
        assert!(md.contains("| one_step | 60.00 | 50.00 |"), "{md}");
        assert!(md.contains("| excavation | 6.00 | – |"), "{md}");
        assert!(
            md.contains("| one_step | 30.00 ± 1.50 | 20.00 ± 1.50 |"),
            "{md}"
        );
        assert!(
            md.contains("| one_step | 6.67 ± 0.25 | 8.00 ± 0.25 |"),
            "energy per kg held: {md}"
        );
        assert!(
            md.contains("| excavation fills least | reproduced | not reproduced |"),
            "{md}"
        );
        assert!(dir.join("sensitivity.png").exists() && dir.join("sensitivity.json").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// With insertion-depth runs, a table a depth measure, a row a depth
    /// (a dash where a label lacks it), the depth of least energy per kg
    /// with its resolution; a conclusion says whether the replicas resolve it.
    #[test]
    fn the_comparison_tables_the_depths_and_resolution() {
        let dir = std::env::temp_dir().join(format!("scoop_sensitivity_d_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let point = |l_mm, e: f64| DepthPoint {
            l_mm,
            replicas: 3,
            energy_j: Some(e),
            energy_j_error: Some(0.1),
            energy_per_kg_j_kg: Some(2.0 * e),
            energy_per_kg_j_kg_error: Some(0.2),
            f_max_n: Some(40.0),
            f_max_n_error: None,
        };
        let verdict = |resolved| Verdict {
            claim: "energy falls then rises".into(),
            reproduced: Some(true),
            resolved,
            evidence: String::new(),
        };
        let reports = vec![
            ReportParts {
                table3: vec![row("optimised", 0.75, 50.0)],
                conclusions: vec![verdict(Some(false))],
                depths: vec![point(50.0, 4.0), point(90.0, 3.0)],
                least_energy_per_kg: Some(LeastDepth {
                    l_mm: Some(90.0),
                    resolved: Some(true),
                }),
            },
            ReportParts {
                table3: vec![row("optimised", 0.7, 45.0)],
                conclusions: vec![verdict(None)],
                depths: vec![point(90.0, 3.5)],
                least_energy_per_kg: Some(LeastDepth {
                    l_mm: Some(90.0),
                    resolved: None,
                }),
            },
        ];
        let labels = vec!["a".to_string(), "b".to_string()];
        write_sensitivity(&labels, &reports, &dir).unwrap();
        let md = std::fs::read_to_string(dir.join("sensitivity.md")).unwrap();
        assert!(
            md.contains("## The optimised path over insertion depths"),
            "{md}"
        );
        assert!(md.contains("| 50 | 4.00 ± 0.10 | – |"), "{md}");
        assert!(md.contains("| 90 | 3.00 ± 0.10 | 3.50 ± 0.10 |"), "{md}");
        assert!(md.contains("| 90 | 6.00 ± 0.20 | 7.00 ± 0.20 |"), "{md}");
        assert!(md.contains("| 90 | 40.00 | 40.00 |"), "{md}");
        assert!(
            md.contains("| least energy per kg held at | 90 mm (resolved) | 90 mm |"),
            "{md}"
        );
        assert!(
            md.contains("| energy falls then rises | reproduced (not resolved) | reproduced |"),
            "{md}"
        );
        let back: Sensitivity =
            serde_json::from_str(&std::fs::read_to_string(dir.join("sensitivity.json")).unwrap())
                .unwrap();
        assert_eq!(back.reports, reports);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
