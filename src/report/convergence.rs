//! `scoop convergence`: the particle-size study. The same sweep (the same
//! run names) run on piles of different particle sizes, one results folder
//! a size; each run's measures against the bucket's width over the particle
//! diameter, with the replicas' standard errors, and at which size each
//! measure stops moving by more than its error.

use super::runs::{RunGroup, energy_per_kg, read_groups};
use super::save_plot_stack;
use crate::error::ScoopError;
use crate::output::plot::{PALETTE, Plot, Series};
use crate::scooping::summary::measure;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A change between two sizes is within the error when it is at most this
/// many combined standard errors (`sqrt(e1^2 + e2^2)`): about 95% for
/// normal scatter.
pub const WITHIN_ERRORS: f64 = 2.0;

/// One particle size: its results folder and what its runs recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceSize {
    pub dir: String,
    /// the mean particle diameter of the pile, m
    pub particle_diameter_m: f64,
    /// the bucket's inner width, m
    pub bucket_width_m: f64,
    pub width_over_diameter: f64,
    /// finished runs read (replicas included)
    pub runs: usize,
    /// the pile's slope as its runs' paths saw it (their first run's), deg:
    /// the angle of repose moves with the size too, and the fill with it
    #[serde(default)]
    pub pile_repose_deg: Option<f64>,
    /// the pile's bulk density (their first run's), kg/m3
    #[serde(default)]
    pub pile_bulk_density_kg_m3: Option<f64>,
}

/// A measure of one run (its replicas) at one size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeValue {
    pub mean: f64,
    /// standard error of the mean (None for one replica)
    pub error: Option<f64>,
    pub replicas: usize,
}

/// A measure's change from one size to the next finer one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeChange {
    pub from_width_over_diameter: f64,
    pub to_width_over_diameter: f64,
    pub change: f64,
    /// the combined standard error of the two means (None: a size without replicas)
    pub error: Option<f64>,
    /// |change| <= WITHIN_ERRORS x error (None: no error to compare with)
    pub within_error: Option<bool>,
}

/// One measure of one run over the sizes, coarsest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceSeries {
    pub run: String,
    pub measure: String,
    /// None where the size's folder has no finished run of that name
    pub values: Vec<Option<SizeValue>>,
    pub changes: Vec<SizeChange>,
    /// The coarsest size (as bucket width over diameter) from which every
    /// change to a finer size is within the error; None when the finest
    /// two sizes still differ by more (or there is one size, or no error).
    pub converged_from_width_over_diameter: Option<f64>,
}

/// `convergence.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// coarsest first
    pub sizes: Vec<ConvergenceSize>,
    pub series: Vec<ConvergenceSeries>,
    /// per size: the optimised path's depth of least energy, mm, and
    /// whether it lies inside the depths run (energy falls, then rises)
    pub least_energy_depth: Vec<Option<LeastEnergy>>,
    /// per size: at each insertion depth, the methods in order of their
    /// energy per kg held
    #[serde(default)]
    pub method_order: Vec<Vec<MethodOrder>>,
}

/// The methods run at one insertion depth at one size, in order of their
/// energy per kg held (least first): the paper's question of which path
/// loads with the least work.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodOrder {
    pub depth_mm: f64,
    /// the methods, least energy per kg held first
    pub methods: Vec<String>,
    /// for each neighbouring pair in `methods`: whether the two differ by
    /// more than WITHIN_ERRORS combined standard errors (None: a run
    /// without replicas)
    pub resolved: Vec<Option<bool>>,
}

/// Where the optimised path's energy is least over the depths run at one size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeastEnergy {
    pub depth_mm: f64,
    /// the least energy lies between the shallowest and the deepest depth,
    /// lower than both ends by more than WITHIN_ERRORS errors
    pub falls_then_rises: bool,
}

/// The measures followed, with their titles and how to read each from a run.
type Read = fn(&RunGroup) -> (f64, Option<f64>);
const MEASURES: [(&str, &str, Read); 4] = [
    ("f_max_N", "peak resistance f_max (N)", |g| {
        g.stat(measure::F_MAX)
    }),
    ("energy_J", "energy (J)", |g| g.stat(measure::ENERGY)),
    ("full_bucket_rate", "full bucket rate zeta", |g| {
        g.stat(measure::ZETA)
    }),
    ("energy_per_kg_J_kg", "energy per kg held (J/kg)", |g| {
        g.stat_of(energy_per_kg)
    }),
];

/// The size of the runs under `dir`: every run must say its particle
/// diameter and bucket width (summaries of this version do), and all alike.
fn size_of(dir: &Path, groups: &[RunGroup]) -> Result<ConvergenceSize, ScoopError> {
    let runs: Vec<_> = groups.iter().flat_map(|g| &g.runs).collect();
    let first = runs.first().ok_or_else(|| {
        ScoopError::Invalid(format!(
            "{}: no finished run; run the size's sweep first (e.g. scoop sweep \
             scenes/convergence/sweep_r6.json --out {})",
            dir.display(),
            dir.display()
        ))
    })?;
    let missing = |what: &str, run: &str| {
        ScoopError::Invalid(format!(
            "{}: run '{run}' does not record its {what} (a summary.json written before Scoop \
             recorded it); run it again with this version",
            dir.display()
        ))
    };
    let d = first
        .summary
        .particle_diameter_m
        .ok_or_else(|| missing("particle diameter", &first.name))?;
    let w = first
        .summary
        .bucket_width_m
        .ok_or_else(|| missing("bucket width", &first.name))?;
    for r in &runs {
        let rd = r
            .summary
            .particle_diameter_m
            .ok_or_else(|| missing("particle diameter", &r.name))?;
        if (rd - d).abs() > 1e-9 * d {
            return Err(ScoopError::Invalid(format!(
                "{}: runs on piles of different particle sizes ({} has {rd} m, {} {d} m): one \
                 folder a size",
                dir.display(),
                r.name,
                first.name
            )));
        }
    }
    Ok(ConvergenceSize {
        dir: dir.display().to_string(),
        particle_diameter_m: d,
        bucket_width_m: w,
        width_over_diameter: w / d,
        runs: runs.len(),
        pile_repose_deg: Some(first.summary.pile.geometry.repose_deg),
        pile_bulk_density_kg_m3: Some(first.summary.bulk_density_kg_m3),
    })
}

/// The changes of a series from size to size, and from which size on they
/// stay within the error.
pub fn changes(values: &[Option<SizeValue>], w_d: &[f64]) -> (Vec<SizeChange>, Option<f64>) {
    let mut out = Vec::new();
    for k in 0..values.len().saturating_sub(1) {
        if let (Some(a), Some(b)) = (values[k], values[k + 1]) {
            let error = a.error.zip(b.error).map(|(x, y)| x.hypot(y));
            out.push(SizeChange {
                from_width_over_diameter: w_d[k],
                to_width_over_diameter: w_d[k + 1],
                change: b.mean - a.mean,
                error,
                within_error: error.map(|e| (b.mean - a.mean).abs() <= WITHIN_ERRORS * e),
            });
        }
    }
    // the first change of the trailing run of changes within the error
    let mut from = None;
    for c in out.iter().rev() {
        if c.within_error == Some(true) {
            from = Some(c.from_width_over_diameter);
        } else {
            break;
        }
    }
    (out, from)
}

/// The optimised runs' depth of least energy at one size (runs named
/// `optimised_l_<mm>mm`); None below two depths, where there is no
/// least to name.
fn least_energy(groups: &[RunGroup]) -> Option<LeastEnergy> {
    let mut by_depth: Vec<(f64, (f64, Option<f64>))> = groups
        .iter()
        .filter(|g| g.method() == "optimised")
        .filter_map(|g| Some((g.insertion_depth_m()? * 1e3, g.stat(measure::ENERGY))))
        .filter(|(_, (e, _))| e.is_finite())
        .collect();
    if by_depth.len() < 2 {
        return None;
    }
    by_depth.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (k, &(depth_mm, best)) = by_depth
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1).1.0.total_cmp(&(b.1).1.0))?;
    let below = |end: &(f64, Option<f64>)| match (best.1, end.1) {
        (Some(a), Some(b)) => end.0 - best.0 > WITHIN_ERRORS * a.hypot(b),
        _ => false,
    };
    let inside = k > 0 && k + 1 < by_depth.len();
    Some(LeastEnergy {
        depth_mm,
        falls_then_rises: inside && below(&by_depth[0].1) && below(&by_depth[by_depth.len() - 1].1),
    })
}

/// The insertion depth of a run named as the convergence sweeps name them,
/// `<method>_l_<mm>mm` (scenes/convergence/sweep_*.json), in mm.
fn depth_in_name(name: &str, method: &str) -> Option<f64> {
    name.strip_prefix(method)?
        .strip_prefix("_l_")?
        .strip_suffix("mm")?
        .parse()
        .ok()
}

/// A run's insertion depth (mm), method and energy per kg held with its error.
type AtDepth<'a> = (f64, &'a str, (f64, Option<f64>));

/// At each insertion depth of one size's runs, the methods in order of
/// their energy per kg held.
fn method_order(groups: &[RunGroup]) -> Vec<MethodOrder> {
    let mut at: Vec<AtDepth> = groups
        .iter()
        .filter_map(|g| {
            let depth = depth_in_name(&g.name, g.method())?;
            let per_kg = g.stat_of(energy_per_kg);
            per_kg.0.is_finite().then_some((depth, g.method(), per_kg))
        })
        .collect();
    at.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.0.total_cmp(&b.2.0)));
    let mut orders: Vec<MethodOrder> = Vec::new();
    for (k, &(depth_mm, method, _)) in at.iter().enumerate() {
        if k > 0 && at[k - 1].0 == depth_mm {
            let (a, b) = (at[k - 1].2, at[k].2);
            let order = orders
                .last_mut()
                .expect("a depth's first method came before");
            order.methods.push(method.to_string());
            order.resolved.push(
                a.1.zip(b.1)
                    .map(|(x, y)| b.0 - a.0 > WITHIN_ERRORS * x.hypot(y)),
            );
        } else {
            orders.push(MethodOrder {
                depth_mm,
                methods: vec![method.to_string()],
                resolved: Vec::new(),
            });
        }
    }
    orders
}

/// An order in words: `a < b ~ c` (`~`: within the error, `?`: no error).
fn order_text(o: &MethodOrder) -> String {
    let mut text = o.methods[0].clone();
    for (m, r) in o.methods[1..].iter().zip(&o.resolved) {
        let sign = match r {
            Some(true) => "<",
            Some(false) => "~",
            None => "?",
        };
        let _ = write!(text, " {sign} {m}");
    }
    text
}

/// Reads each size's folder (`scoop sweep` of the same sweep at that size),
/// writes `convergence.{json,md,png}` into `out`.
pub fn write_convergence(dirs: &[PathBuf], out: &Path) -> Result<Convergence, ScoopError> {
    if dirs.len() < 2 {
        return Err(ScoopError::Invalid(
            "give the results folders of at least two particle sizes (one `scoop sweep` folder a \
             size, e.g. out/convergence/r6 out/convergence/r4p5)"
                .into(),
        ));
    }
    let mut sized = Vec::new();
    for dir in dirs {
        let groups = read_groups(dir)?;
        let size = size_of(dir, &groups)?;
        sized.push((size, groups));
    }
    // coarsest (smallest width over diameter) first
    sized.sort_by(|a, b| a.0.width_over_diameter.total_cmp(&b.0.width_over_diameter));
    let w_d: Vec<f64> = sized.iter().map(|(s, _)| s.width_over_diameter).collect();
    let mut names: Vec<String> = Vec::new();
    for (_, groups) in &sized {
        for g in groups {
            if !names.contains(&g.name) {
                names.push(g.name.clone());
            }
        }
    }
    names.sort();
    let mut series = Vec::new();
    for name in &names {
        for (key, _, read) in MEASURES {
            let values: Vec<Option<SizeValue>> = sized
                .iter()
                .map(|(_, groups)| {
                    let g = groups.iter().find(|g| &g.name == name)?;
                    let (mean, error) = read(g);
                    mean.is_finite().then_some(SizeValue {
                        mean,
                        error,
                        replicas: g.replicas(),
                    })
                })
                .collect();
            let (changes, from) = changes(&values, &w_d);
            series.push(ConvergenceSeries {
                run: name.clone(),
                measure: key.to_string(),
                values,
                changes,
                converged_from_width_over_diameter: from,
            });
        }
    }
    let result = Convergence {
        least_energy_depth: sized.iter().map(|(_, g)| least_energy(g)).collect(),
        method_order: sized.iter().map(|(_, g)| method_order(g)).collect(),
        sizes: sized.into_iter().map(|(s, _)| s).collect(),
        series,
    };
    std::fs::create_dir_all(out).map_err(super::runs::io(out))?;
    crate::output::write_record_atomic(&out.join("convergence.json"), &result)?;
    crate::output::write_atomic(&out.join("convergence.md"), markdown(&result).as_bytes())?;
    save_plot_stack(&figure(&result), &out.join("convergence.png"))?;
    Ok(result)
}

fn cell(v: Option<SizeValue>) -> String {
    match v {
        Some(SizeValue {
            mean,
            error: Some(e),
            ..
        }) => format!("{mean:.4} ± {e:.4}"),
        Some(v) => format!("{:.4}", v.mean),
        None => "–".into(),
    }
}

fn markdown(c: &Convergence) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Convergence with particle size\n\nEach run's measures at each particle size (mean ± \
         standard error of its replicas), against the bucket's width over the particle diameter \
         W/d. A change between sizes is within the error when it is at most {WITHIN_ERRORS} \
         combined standard errors; a measure has converged from the coarsest size beyond which \
         every change is within the error.\n"
    );
    let _ = writeln!(
        md,
        "| size | folder | d (mm) | W/d | runs | pile's slope (deg) | bulk density (kg/m3) |"
    );
    let _ = writeln!(md, "| --- | --- | --- | --- | --- | --- | --- |");
    let or_dash =
        |v: Option<f64>, digits: usize| v.map_or("–".into(), |v| format!("{v:.digits$}"));
    for (k, s) in c.sizes.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.1} | {} | {} | {} |",
            k + 1,
            s.dir,
            s.particle_diameter_m * 1e3,
            s.width_over_diameter,
            s.runs,
            or_dash(s.pile_repose_deg, 1),
            or_dash(s.pile_bulk_density_kg_m3, 0)
        );
    }
    let heads: Vec<String> = c
        .sizes
        .iter()
        .map(|s| format!("W/d {:.1}", s.width_over_diameter))
        .collect();
    for (key, title, _) in MEASURES {
        let _ = writeln!(md, "\n## {title}\n");
        let _ = writeln!(md, "| run | {} | converged from W/d |", heads.join(" | "));
        let _ = writeln!(md, "| --- |{} --- |", " --- |".repeat(heads.len()));
        for s in c.series.iter().filter(|s| s.measure == key) {
            let cells: Vec<String> = s.values.iter().map(|v| cell(*v)).collect();
            let verdict = match s.converged_from_width_over_diameter {
                Some(w) => format!("{w:.1}"),
                None if s.changes.iter().any(|c| c.within_error.is_none()) => {
                    "no error to judge by (replicas needed)".into()
                }
                None => "not over these sizes".into(),
            };
            let _ = writeln!(md, "| {} | {} | {verdict} |", s.run, cells.join(" | "));
        }
    }
    let _ = writeln!(md, "\n## The optimised path's least energy over l\n");
    for (s, l) in c.sizes.iter().zip(&c.least_energy_depth) {
        let _ = match l {
            Some(l) => writeln!(
                md,
                "- W/d {:.1}: least energy at l = {:.0} mm; {}",
                s.width_over_diameter,
                l.depth_mm,
                if l.falls_then_rises {
                    "it falls, then rises with l beyond the error (the paper's shape)"
                } else {
                    "not a minimum inside the depths run beyond the error"
                }
            ),
            None => writeln!(
                md,
                "- W/d {:.1}: the optimised path not run at two depths or more",
                s.width_over_diameter
            ),
        };
    }
    method_order_markdown(&mut md, c);
    md
}

/// The methods' order at each depth and size, and at which depths it is
/// the same at every size.
fn method_order_markdown(md: &mut String, c: &Convergence) {
    let mut depths: Vec<f64> = c
        .method_order
        .iter()
        .flatten()
        .map(|o| o.depth_mm)
        .collect();
    depths.sort_by(f64::total_cmp);
    depths.dedup();
    if depths.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## The methods in order of energy per kg held\n\nAt each insertion depth, least first; `<`: the next differs by more than {WITHIN_ERRORS} combined standard errors, `~`: within them, `?`: a run without replicas.\n"
    );
    let heads: Vec<String> = c
        .sizes
        .iter()
        .map(|s| format!("W/d {:.1}", s.width_over_diameter))
        .collect();
    let _ = writeln!(
        md,
        "| l (mm) | {} | the same at every size |",
        heads.join(" | ")
    );
    let _ = writeln!(md, "| --- |{} --- |", " --- |".repeat(heads.len()));
    for depth in depths {
        let at: Vec<Option<&MethodOrder>> = c
            .method_order
            .iter()
            .map(|orders| orders.iter().find(|o| o.depth_mm == depth))
            .collect();
        let cells: Vec<String> = at
            .iter()
            .map(|o| o.map_or("–".into(), order_text))
            .collect();
        let sorted = |o: &MethodOrder| {
            let mut m = o.methods.clone();
            m.sort();
            m
        };
        let same = match at.iter().copied().collect::<Option<Vec<_>>>() {
            Some(all) if all.windows(2).any(|w| sorted(w[0]) != sorted(w[1])) => {
                "not every method run at every size"
            }
            Some(all) if all.windows(2).all(|w| w[0].methods == w[1].methods) => {
                if all
                    .iter()
                    .all(|o| o.resolved.iter().all(|r| *r == Some(true)))
                {
                    "yes, each step beyond the error"
                } else {
                    "yes, on the means"
                }
            }
            Some(_) => "no",
            None => "not run at every size",
        };
        let _ = writeln!(md, "| {depth:.0} | {} | {same} |", cells.join(" | "));
    }
}

fn figure(c: &Convergence) -> Vec<Plot> {
    let w_d: Vec<f64> = c.sizes.iter().map(|s| s.width_over_diameter).collect();
    let runs: Vec<&str> = {
        let mut r: Vec<&str> = c.series.iter().map(|s| s.run.as_str()).collect();
        r.dedup();
        r
    };
    // the key (a line a run) stands at the top right: the axis runs on
    // past the finest size so that it covers no point
    let (lo, hi) = w_d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let span = (hi - lo).max(1.0);
    let x_range = ((lo - 0.05 * span).floor(), (hi + 0.6 * span).ceil());
    MEASURES
        .iter()
        .map(|(key, title, _)| {
            let mut plot = Plot::new(
                format!("{title} against particle size"),
                "bucket width / particle diameter",
                *title,
            );
            plot.height_px = 420;
            plot.x_range = Some(x_range);
            for (i, run) in runs.iter().enumerate() {
                let Some(s) = c.series.iter().find(|s| s.run == *run && s.measure == *key) else {
                    continue;
                };
                let points = w_d
                    .iter()
                    .zip(&s.values)
                    .map(|(&x, v)| (x, v.map_or(f64::NAN, |v| v.mean)))
                    .collect();
                let mut line = Series::new(*run, points, PALETTE[i % PALETTE.len()])
                    .with_errors(s.values.iter().map(|v| v.and_then(|v| v.error)));
                line.markers = true;
                line.dashed = i >= PALETTE.len();
                plot.add(line);
            }
            plot
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(mean: f64, error: f64) -> Option<SizeValue> {
        Some(SizeValue {
            mean,
            error: Some(error),
            replicas: 3,
        })
    }

    /// A measure that moves by far more than its error between the two
    /// coarsest sizes and by less between the two finest has converged
    /// from the middle size; one still moving at the finest has not.
    #[test]
    fn a_measure_converges_where_its_changes_fall_within_the_error() {
        let w_d = [8.6, 11.4, 17.2];
        let (c, from) = changes(&[v(10.0, 0.2), v(12.0, 0.2), v(12.3, 0.2)], &w_d);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].within_error, Some(false));
        assert_eq!(c[1].within_error, Some(true));
        assert!((c[1].change - 0.3).abs() < 1e-12);
        assert!((c[1].error.unwrap() - 0.2f64.hypot(0.2)).abs() < 1e-12);
        assert_eq!(from, Some(11.4));
        let (_, still) = changes(&[v(10.0, 0.2), v(10.1, 0.2), v(12.0, 0.2)], &w_d);
        assert_eq!(still, None);
        let (_, all) = changes(&[v(10.0, 0.2), v(10.1, 0.2), v(10.2, 0.2)], &w_d);
        assert_eq!(all, Some(8.6));
        // without replicas there is no error to judge by
        let one = |m| {
            Some(SizeValue {
                mean: m,
                error: None,
                replicas: 1,
            })
        };
        let (c, none) = changes(&[one(1.0), one(1.0)], &w_d[..2]);
        assert_eq!((c[0].within_error, none), (None, None));
        // a size that lacks the run breaks the comparison there
        let (c, _) = changes(&[v(1.0, 0.1), None, v(1.0, 0.1)], &w_d);
        assert!(c.is_empty());
    }

    /// At each depth the methods come least energy per kg first, each
    /// step marked resolved or not by the replicas' errors; a run not named
    /// `<method>_l_<mm>mm` is left out; the markdown says whether the order
    /// is the same at every size.
    #[test]
    fn the_methods_are_ordered_by_energy_per_kg_at_each_depth() {
        use super::super::runs::RunRecord;
        use crate::scooping::summary::tests::example;
        let group = |method: &str, name: &str, per_kg: &[f64]| RunGroup {
            name: name.to_string(),
            runs: per_kg
                .iter()
                .enumerate()
                .map(|(k, &e)| {
                    let mut s = example(method);
                    s.energy_j = e;
                    s.m_w_kg = 1.0;
                    RunRecord {
                        name: format!("{name}_{k}"),
                        dir: PathBuf::new(),
                        summary: s,
                    }
                })
                .collect(),
        };
        let groups = [
            group("one_step", "one_step_l_30mm", &[9.0, 9.2, 9.1]),
            group("coordinated", "coordinated_l_30mm", &[5.0, 5.1, 5.2]),
            group("optimised", "optimised_l_30mm", &[5.1, 5.2, 5.3]),
            group("optimised", "optimised_l_60mm", &[3.0]),
            group("one_step", "one_step_l_60mm", &[4.0]),
            group("one_step", "one_step_fast", &[1.0]),
        ];
        let orders = method_order(&groups);
        assert_eq!(orders.len(), 2);
        assert_eq!(orders[0].depth_mm, 30.0);
        assert_eq!(orders[0].methods, ["coordinated", "optimised", "one_step"]);
        // 5.1 +- 0.058 against 5.2 +- 0.058: within; 5.2 against 9.1: beyond
        assert_eq!(orders[0].resolved, [Some(false), Some(true)]);
        assert_eq!(order_text(&orders[0]), "coordinated ~ optimised < one_step");
        assert_eq!(orders[1].methods, ["optimised", "one_step"]);
        assert_eq!(order_text(&orders[1]), "optimised ? one_step");
        let size = |w: f64| ConvergenceSize {
            dir: "d".into(),
            particle_diameter_m: 0.103 / w,
            bucket_width_m: 0.103,
            width_over_diameter: w,
            runs: 8,
            pile_repose_deg: Some(36.0),
            pile_bulk_density_kg_m3: None,
        };
        let mut swapped = orders.clone();
        swapped[1].methods.reverse();
        let c = Convergence {
            sizes: vec![size(8.6), size(11.4)],
            series: Vec::new(),
            least_energy_depth: vec![None, None],
            method_order: vec![orders.clone(), swapped],
        };
        let md = markdown(&c);
        assert!(
            md.contains("| 30 | coordinated ~ optimised < one_step | coordinated ~ optimised < one_step | yes, on the means |"),
            "{md}"
        );
        assert!(
            md.contains("| 60 | optimised ? one_step | one_step ? optimised | no |"),
            "{md}"
        );
    }

    /// The least energy is named over two depths or more, never over one.
    #[test]
    fn one_depth_names_no_least_energy() {
        use super::super::runs::RunRecord;
        use crate::scooping::summary::tests::{at_depth, example};
        let group = |l_mm: f64, energy: f64| {
            let name = format!("optimised_l_{l_mm:.0}mm");
            let mut s = at_depth(example("optimised"), l_mm * 1e-3);
            s.energy_j = energy;
            RunGroup {
                name: name.clone(),
                runs: vec![RunRecord {
                    name,
                    dir: PathBuf::new(),
                    summary: s,
                }],
            }
        };
        assert_eq!(least_energy(&[group(60.0, 3.0)]), None);
        assert_eq!(
            least_energy(&[group(60.0, 3.0), group(90.0, 2.5)]),
            Some(LeastEnergy {
                depth_mm: 90.0,
                falls_then_rises: false
            })
        );
    }

    /// Two sizes of made-up runs (three replicas of the optimised path at
    /// 30, 60 and 90 mm each) read back from their folders: the sizes
    /// ordered coarse to fine by W/d, the energies' means and errors, a
    /// measure that moved beyond its error not converged, one that did not
    /// converged from the coarse size, the least energy at 60 mm with the
    /// paper's fall-then-rise, and the three files written; a folder of
    /// summaries without a particle diameter is refused naming the run.
    #[test]
    fn the_sizes_folders_are_summarised() {
        use crate::scooping::summary::tests::{at_depth, example};
        let root = std::env::temp_dir().join(format!("scoop_convergence_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let size = |tag: &str, d: f64, energy: [f64; 3], f_max_shift: f64| {
            let dir = root.join(tag);
            let mut records = Vec::new();
            for (k, l) in [30.0, 60.0, 90.0].into_iter().enumerate() {
                let base = format!("optimised_l_{l:.0}mm");
                for r in 0..3 {
                    let name = if r == 0 {
                        base.clone()
                    } else {
                        format!("{base}_r{r}")
                    };
                    let mut s = at_depth(example("optimised"), l * 1e-3);
                    s.particle_diameter_m = Some(d);
                    s.energy_j = energy[k] + 0.01 * r as f64;
                    s.f_max_n = 30.0 + f_max_shift + 0.1 * r as f64;
                    let run = dir.join("runs").join(&name);
                    std::fs::create_dir_all(&run).unwrap();
                    std::fs::write(run.join("summary.json"), serde_json::to_string(&s).unwrap())
                        .unwrap();
                    records.push(serde_json::json!({
                        "name": name,
                        "replica_of": (r > 0).then(|| base.clone()),
                    }));
                }
            }
            std::fs::write(
                dir.join("sweep.json"),
                serde_json::json!({ "records": records }).to_string(),
            )
            .unwrap();
            dir
        };
        let fine = size("fine", 0.006, [3.0, 2.5, 2.8], 5.0);
        let coarse = size("coarse", 0.012, [3.0, 2.5, 2.8], 0.0);
        let out = root.join("out");
        let c = write_convergence(&[fine, coarse], &out).unwrap();
        let w: Vec<f64> = c.sizes.iter().map(|s| s.width_over_diameter).collect();
        assert!((w[0] - 0.103 / 0.012).abs() < 1e-9 && (w[1] - 0.103 / 0.006).abs() < 1e-9);
        // every size on the axis, the right third left to the key
        for plot in figure(&c) {
            let (a, b) = plot.x_range.unwrap();
            assert!(a <= w[0] && w[1] < a + 0.7 * (b - a), "{a} .. {b}");
        }
        let example_pile = at_depth(example("optimised"), 0.03);
        for s in &c.sizes {
            assert_eq!(
                (s.pile_repose_deg, s.pile_bulk_density_kg_m3),
                (
                    Some(example_pile.pile.geometry.repose_deg),
                    Some(example_pile.bulk_density_kg_m3)
                )
            );
        }
        let series = |run: &str, m: &str| {
            c.series
                .iter()
                .find(|s| s.run == run && s.measure == m)
                .unwrap()
        };
        let e = series("optimised_l_60mm", "energy_J");
        let v = e.values[0].unwrap();
        assert!((v.mean - 2.51).abs() < 1e-12 && v.replicas == 3);
        assert!((v.error.unwrap() - 0.01 / 3f64.sqrt()).abs() < 1e-9);
        assert_eq!(e.converged_from_width_over_diameter, Some(w[0]));
        let f = series("optimised_l_60mm", "f_max_N");
        assert_eq!(f.changes[0].within_error, Some(false));
        assert_eq!(f.converged_from_width_over_diameter, None);
        for l in &c.least_energy_depth {
            assert_eq!(
                *l,
                Some(LeastEnergy {
                    depth_mm: 60.0,
                    falls_then_rises: true
                })
            );
        }
        for file in ["convergence.json", "convergence.md", "convergence.png"] {
            assert!(out.join(file).exists(), "{file}");
        }
        let back: Convergence = crate::output::read_record(&out.join("convergence.json")).unwrap();
        // read back by the same types (floats to serde_json's parsing)
        assert_eq!(
            (back.sizes, back.least_energy_depth),
            (c.sizes.clone(), c.least_energy_depth.clone())
        );
        assert_eq!(back.series.len(), c.series.len());
        let md = std::fs::read_to_string(out.join("convergence.md")).unwrap();
        assert!(md.contains("not over these sizes") && md.contains("falls, then rises"));

        let old = size("old", 0.009, [1.0, 1.0, 1.0], 0.0);
        for entry in std::fs::read_dir(old.join("runs")).unwrap() {
            let p = entry.unwrap().path().join("summary.json");
            let mut s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            s.as_object_mut().unwrap().remove("particle_diameter_m");
            std::fs::write(&p, s.to_string()).unwrap();
        }
        let err = write_convergence(&[old, root.join("coarse")], &root.join("out2"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("does not record its particle diameter"),
            "{err}"
        );
        assert!(write_convergence(&[root.join("coarse")], &out).is_err());
        let _ = std::fs::remove_dir_all(&root);
    }
}
