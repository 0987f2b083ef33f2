//! `scoop optimise`: the insertion depth (and, optionally, the forward
//! speed) that minimises the simulated energy per unit of material loaded,
//! found by golden-section search over scoops from the same pile.
//!
//! The searches are generic ([`golden_section`], [`coordinate_descent`]) and
//! tested on synthetic objectives; [`optimise_scoop`] plugs in the scoop:
//! every evaluation is a `run_scoop` into its own folder, and an evaluation
//! whose folder already holds a finished run of the same scene is read back
//! instead of run again, so a killed optimisation resumes.

use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::scooping::LoadedScoop;
use crate::scooping::side_by_side::{ScoopJob, SideBySideHooks, run_side_by_side};
use crate::scooping::summary::ScoopSummary;
use crate::trajectory::TrajectorySpec;
use serde::{Deserialize, Serialize};
use std::path::Path;

mod record;
pub use record::{
    BestDepth, EvaluationRecord, OptimiseRecord, Optimum, OptimumResolution, ReplicaRun, RunnerUp,
};

/// 1 / golden ratio.
const INV_PHI: f64 = 0.618_033_988_749_894_9;

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    pub x: f64,
    pub f: f64,
}

/// The result of a one-dimensional search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Search {
    pub x_best: f64,
    pub f_best: f64,
    /// the bracket [a, b] at the end
    pub bracket: (f64, f64),
    pub evaluations: Vec<Evaluation>,
    /// whether the bracket shrank below the tolerance
    pub converged: bool,
}

/// Golden-section search for the minimum of `f` on `[lo, hi]`, until the
/// bracket is narrower than `tol` or `max_evals` evaluations are spent.
/// Exact for a unimodal `f`; otherwise it finds a local minimum. The ends
/// are evaluated too, so a minimum at an end is reported as such.
pub fn golden_section(
    mut f: impl FnMut(f64) -> Result<f64, ScoopError>,
    lo: f64,
    hi: f64,
    tol: f64,
    max_evals: usize,
) -> Result<Search, ScoopError> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi && tol > 0.0) {
        return Err(ScoopError::Invalid(format!(
            "golden-section search needs lo < hi and tol > 0 (got [{lo}, {hi}], tol {tol})"
        )));
    }
    let mut evals = Vec::new();
    let mut eval = |x: f64, evals: &mut Vec<Evaluation>| -> Result<f64, ScoopError> {
        let v = f(x)?;
        evals.push(Evaluation { x, f: v });
        Ok(v)
    };
    let (mut a, mut b) = (lo, hi);
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let mut fc = eval(c, &mut evals)?;
    let mut fd = eval(d, &mut evals)?;
    while b - a > tol && evals.len() < max_evals.max(2) {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - INV_PHI * (b - a);
            fc = eval(c, &mut evals)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + INV_PHI * (b - a);
            fd = eval(d, &mut evals)?;
        }
    }
    let converged = b - a <= tol;
    // the ends, when the bracket has run into one of them
    for end in [lo, hi] {
        if (end - a).abs() <= tol || (end - b).abs() <= tol {
            eval(end, &mut evals)?;
        }
    }
    let best = evals
        .iter()
        .copied()
        .filter(|e| e.f.is_finite())
        .min_by(|p, q| p.f.total_cmp(&q.f))
        .ok_or_else(|| ScoopError::Invalid("the objective was never finite".into()))?;
    Ok(Search {
        x_best: best.x,
        f_best: best.f,
        bracket: (a, b),
        evaluations: evals,
        converged,
    })
}

/// The result of [`coordinate_descent`]: the best (x, y), its value, and
/// every evaluation (x, y, f).
pub type Descent = ((f64, f64), f64, Vec<(f64, f64, f64)>);

/// A two-parameter search by coordinate descent: golden-section in x with y
/// fixed, then in y with x fixed, for `rounds` rounds or until neither moves
/// by more than its tolerance. Returns ((x, y), f, every evaluation).
#[allow(clippy::too_many_arguments)]
pub fn coordinate_descent(
    mut f: impl FnMut(f64, f64) -> Result<f64, ScoopError>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    start: (f64, f64),
    tol: (f64, f64),
    evals_per_line: usize,
    rounds: usize,
) -> Result<Descent, ScoopError> {
    let (mut x, mut y) = start;
    let mut all = Vec::new();
    let mut best = f64::INFINITY;
    for _ in 0..rounds.max(1) {
        let sx = golden_section(
            |xx| {
                let v = f(xx, y)?;
                all.push((xx, y, v));
                Ok(v)
            },
            x_range.0,
            x_range.1,
            tol.0,
            evals_per_line,
        )?;
        let moved_x = (sx.x_best - x).abs() > tol.0;
        x = sx.x_best;
        let sy = golden_section(
            |yy| {
                let v = f(x, yy)?;
                all.push((x, yy, v));
                Ok(v)
            },
            y_range.0,
            y_range.1,
            tol.1,
            evals_per_line,
        )?;
        let moved_y = (sy.x_best - y).abs() > tol.1;
        y = sy.x_best;
        best = sy.f_best.min(sx.f_best);
        if !moved_x && !moved_y {
            break;
        }
    }
    Ok(((x, y), best, all))
}

/// What the optimiser minimises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Objective {
    /// Energy per kilogram of material held at the end (J/kg).
    EnergyPerMass,
    /// Energy (J), with runs that fill less than `min_fill` (zeta) penalised
    /// by `energy * (1 + 10 (min_fill - zeta) / min_fill)`, which keeps the
    /// objective continuous for the bracketing search.
    EnergyWithMinFill { min_fill: f64 },
}

impl Objective {
    /// The objective's value for a run summary.
    pub fn value(&self, summary: &ScoopSummary) -> f64 {
        let e = summary.energy_j;
        match *self {
            Objective::EnergyPerMass => {
                let m = summary.m_w_kg;
                if m > 0.0 { e / m } else { f64::INFINITY }
            }
            Objective::EnergyWithMinFill { min_fill } => {
                let z = summary.full_bucket_rate;
                if z >= min_fill {
                    e
                } else {
                    e * (1.0 + 10.0 * (min_fill - z) / min_fill)
                }
            }
        }
    }
}

/// The options of [`optimise_scoop`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimiseOptions {
    pub objective: Objective,
    /// insertion depth range, m
    pub l_range: (f64, f64),
    pub l_tol: f64,
    /// forward speed range, m/s (None: speed fixed at the scene's)
    pub speed_range: Option<(f64, f64)>,
    pub speed_tol: f64,
    pub max_evals: usize,
    /// most rounds of the 2-D coordinate descent (depth line, then speed line)
    pub rounds: usize,
    /// scoops per evaluation ([`replica_offsets`]); the objective is their mean
    pub replicas: usize,
    /// an evaluation's replicas side by side in one engine
    /// ([`crate::scooping::side_by_side`]; each as it is alone)
    pub side_by_side: bool,
}

/// The replicas of an evaluation run side by side: each one's end.
struct Ended(Vec<Option<Result<ScoopSummary, ScoopError>>>);

impl SideBySideHooks for Ended {
    fn ended(
        &mut self,
        k: usize,
        result: Result<ScoopSummary, ScoopError>,
        _wall_s: f64,
    ) -> Result<(), ScoopError> {
        self.0[k] = Some(result);
        Ok(())
    }
}

/// Most replicas one evaluation may take.
pub const MAX_REPLICAS: usize = 9;

/// Where the replicas of one evaluation put the bucket's mid-plane, as
/// offsets across the channel (y) from the scene's: `replicas` offsets
/// `diameter / replicas` apart, centred on 0 (an odd count has the scene
/// itself in the middle, so a search with one replica shares its runs).
/// A single DEM scoop of coarse spheres is a chaotic function of its
/// trajectory (two runs 0.005 mm apart in l differed by 20% in energy per
/// kg, docs/scoop.md): moving the bucket across the same pile by a fraction
/// of a particle makes it meet other particles along the same path, a fresh
/// draw of that scatter, so the mean of the replicas and its standard error
/// say how well a depth's objective is known.
pub fn replica_offsets(replicas: usize, diameter: f64) -> Vec<f64> {
    let k = replicas.max(1);
    let step = diameter / k as f64;
    (0..k)
        .map(|i| (i as f64 - 0.5 * (k - 1) as f64) * step)
        .collect()
}

/// A difference of two means is resolved when it exceeds this many
/// standard errors of the difference (`optimum_resolution`, and the
/// verdicts of `scoop report`).
pub const RESOLVED_SIGMAS: f64 = 2.0;

/// The standard error of the difference of two means with standard errors
/// `a` and `b` (in quadrature; None unless both are known).
pub fn difference_error(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some(a?.hypot(b?))
}

/// The mean of `values` and the standard error of that mean (None for
/// fewer than two values).
pub fn mean_and_error(values: &[f64]) -> (f64, Option<f64>) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, None);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, Some((var / n).sqrt()))
}

/// The scene with insertion depth `l` (and forward speed `speed`): the
/// optimised trajectory's `l_m`, and all three drive speeds scaled with the
/// forward speed (the paper's assumption 4, equal speeds).
pub fn variant(base: &LoadedScoop, l: f64, speed: Option<f64>) -> Result<LoadedScoop, ScoopError> {
    replica(base, l, speed, 0.0)
}

/// [`variant`] with the bucket's mid-plane (and the snapshots' section)
/// moved across the channel by `y_offset` m from the scene's (a replica,
/// [`replica_offsets`]); offset 0 is the variant itself.
pub fn replica(
    base: &LoadedScoop,
    l: f64,
    speed: Option<f64>,
    y_offset: f64,
) -> Result<LoadedScoop, ScoopError> {
    let mut v = base.clone();
    v.move_across(y_offset);
    match &mut v.scoop.trajectory {
        TrajectorySpec::Optimised { l_m, .. } => *l_m = l,
        other => {
            return Err(ScoopError::Invalid(format!(
                "{}: $.trajectory.method: `scoop optimise` varies the optimised trajectory's l_m; this scene's method is {}",
                base.origin,
                other.method()
            )));
        }
    }
    // The scene's own speed is the scene itself: same hash and run folder as
    // a depth-only search, so a 2-D search reuses a 1-D search's runs.
    if let Some(s) = speed.filter(|s| *s != base.speeds().forward_m_s) {
        let mut sp = base.speeds();
        let k = s / sp.forward_m_s;
        sp.forward_m_s = s;
        sp.lift_m_s *= k;
        sp.tilt_rad_s *= k;
        v.scoop.speeds = Some(sp);
    }
    v.source_hash = crate::scooping::derived_hash(&base.source_hash, &v.scoop)?;
    Ok(v)
}

/// The objective as a search ranks it: NaN (an objective that could not
/// be computed, null in the file) as bad as an infinite one.
fn rank(objective: f64) -> f64 {
    if objective.is_nan() {
        f64::INFINITY
    } else {
        objective
    }
}

/// Whether speed moves the optimum: for every forward speed at which three
/// or more depths were simulated (the depth line searches of a 2-D search),
/// the depth with the lowest objective there. Empty for a 1-D search.
fn best_depth_by_speed(history: &[EvaluationRecord]) -> Vec<BestDepth> {
    let mut speeds: Vec<f64> = history.iter().filter_map(|e| e.forward_m_s).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds
        .into_iter()
        .filter_map(|v| {
            let line: Vec<&EvaluationRecord> = history
                .iter()
                .filter(|e| e.forward_m_s == Some(v))
                .collect();
            let best = line
                .iter()
                .filter(|e| e.objective.is_finite())
                .min_by(|a, b| a.objective.total_cmp(&b.objective))?;
            (line.len() >= 3).then_some(BestDepth {
                forward_m_s: v,
                depths_simulated: line.len(),
                l_best_m: best.l_m,
                objective_best: best.objective,
            })
        })
        .collect()
}

/// Whether the optimum stands out from the scatter: the runner-up (the
/// next-best evaluation at another depth or speed), the difference of their
/// objectives and its standard error (from the replicas of both), and
/// `resolved`: the difference exceeds twice its error. None with fewer than
/// two evaluations; `resolved` None without replicas (one run an
/// evaluation says nothing of its scatter).
fn optimum_resolution(
    history: &[EvaluationRecord],
    best: &EvaluationRecord,
) -> Option<OptimumResolution> {
    let key = |e: &EvaluationRecord| (e.l_m, e.forward_m_s);
    let runner_up = history
        .iter()
        .filter(|e| key(e) != key(best))
        .min_by(|a, b| rank(a.objective).total_cmp(&rank(b.objective)))?;
    let difference = rank(runner_up.objective) - rank(best.objective);
    let error = difference_error(best.objective_error, runner_up.objective_error);
    Some(OptimumResolution {
        runner_up: RunnerUp {
            l_m: runner_up.l_m,
            forward_m_s: runner_up.forward_m_s,
            objective: runner_up.objective,
            objective_error: runner_up.objective_error,
        },
        difference,
        difference_error: error,
        resolved: error.map(|e| difference > RESOLVED_SIGMAS * e),
    })
}

/// What `optimise.json` holds during a search (`finished: false`): the
/// options, every evaluation so far, the best of them, and the best depth at
/// each speed; the finished search adds the optimum.
fn search_record(
    scene: &str,
    options: &OptimiseOptions,
    history: &[EvaluationRecord],
) -> OptimiseRecord {
    let best = history
        .iter()
        .min_by(|a, b| rank(a.objective).total_cmp(&rank(b.objective)))
        .cloned();
    OptimiseRecord {
        scene: scene.to_string(),
        finished: false,
        objective: options.objective,
        options: *options,
        best_so_far: best,
        best_l_by_speed: best_depth_by_speed(history),
        evaluations: history.to_vec(),
        optimum: None,
    }
}

fn run_name(l: f64, speed: Option<f64>, scene_speed: f64, y_offset: f64) -> String {
    let mut name = match speed.filter(|s| *s != scene_speed) {
        Some(s) => format!("l{:06.2}mm_v{:.4}", 1000.0 * l, s),
        None => format!("l{:06.2}mm", 1000.0 * l),
    };
    if y_offset != 0.0 {
        name.push_str(&format!("_y{:+.2}mm", 1000.0 * y_offset));
    }
    name
}

/// Minimise the objective over the insertion depth (and the forward speed)
/// by simulation. Every evaluation goes to `out/runs/<name>/`; finished
/// evaluations of the same scene are read back. Writes `out/optimise.json`.
pub fn optimise_scoop(
    ctx: &GpuContext,
    base: &LoadedScoop,
    options: &OptimiseOptions,
    out: &Path,
    mut on_evaluation: impl FnMut(usize, f64, Option<f64>),
) -> Result<OptimiseRecord, ScoopError> {
    let mut history: Vec<EvaluationRecord> = Vec::new();
    let offsets = replica_offsets(options.replicas, 2.0 * base.pile.scene.max_radius());
    let mut evaluate = |l: f64, speed: Option<f64>| -> Result<f64, ScoopError> {
        on_evaluation(history.len() + 1, l, speed);
        let mut replicas = Vec::new();
        for &y_offset in &offsets {
            let v = replica(base, l, speed, y_offset)?;
            let dir =
                out.join("runs")
                    .join(run_name(l, speed, base.speeds().forward_m_s, y_offset));
            let cached = crate::output::read_record::<ScoopSummary>(&dir.join("summary.json"))
                .ok()
                .filter(|s| s.scene_hash == v.source_hash);
            replicas.push((y_offset, v, dir, cached));
        }
        let to_run: Vec<usize> = (0..replicas.len())
            .filter(|&i| replicas[i].3.is_none())
            .collect();
        let mut ran: Vec<Option<ScoopSummary>> = vec![None; replicas.len()];
        if options.side_by_side && to_run.len() > 1 {
            let jobs: Vec<ScoopJob> = to_run
                .iter()
                .map(|&i| ScoopJob {
                    loaded: &replicas[i].1,
                    out: &replicas[i].2,
                })
                .collect();
            let mut ended = Ended((0..jobs.len()).map(|_| None).collect());
            run_side_by_side(ctx, &jobs, Some(jobs.len()), &mut ended)?;
            for (j, result) in ended.0.into_iter().enumerate() {
                let result = result.ok_or_else(|| {
                    ScoopError::Invalid(format!("{}: not run", jobs[j].out.display()))
                })?;
                ran[to_run[j]] = Some(result?);
            }
        } else {
            for &i in &to_run {
                let (_, v, dir, _) = &replicas[i];
                ran[i] = Some(crate::scooping::run_scoop(ctx, v, dir, |_, _| {}, |_| {})?);
            }
        }
        let mut runs = Vec::new();
        for ((y_offset, _, dir, cached), now) in replicas.into_iter().zip(ran) {
            let reused = cached.is_some();
            let summary = cached.or(now).expect("every replica run or read back");
            runs.push(ReplicaRun::of(
                &summary,
                options.objective,
                y_offset,
                reused,
                &dir,
            ));
        }
        let entry = EvaluationRecord::of(l, speed, runs);
        log::info!(
            "evaluation {}: l = {:.2} mm{} -> {:.4}{} ({} of {} read back)",
            history.len() + 1,
            1000.0 * l,
            speed.map_or(String::new(), |s| format!(", speed {s:.3} m/s")),
            entry.objective,
            entry.objective_error.map_or(String::new(), |e| format!(
                " +- {e:.4} over {} replicas",
                offsets.len()
            )),
            entry.reused_runs,
            offsets.len()
        );
        let value = entry.objective;
        history.push(entry);
        // A search of many scoops can be stopped at any time: what it has
        // found so far is on disk after every evaluation.
        crate::output::write_record_atomic(
            &out.join("optimise.json"),
            &search_record(&base.origin, options, &history),
        )?;
        Ok(value)
    };
    let (l_best, speed_best, f_best, converged) = match options.speed_range {
        None => {
            let s = golden_section(
                |l| evaluate(l, None),
                options.l_range.0,
                options.l_range.1,
                options.l_tol,
                options.max_evals,
            )?;
            (s.x_best, None, s.f_best, s.converged)
        }
        Some(range) => {
            let start_speed = base.speeds().forward_m_s.clamp(range.0, range.1);
            let ((l, v), f, _) = coordinate_descent(
                |l, v| evaluate(l, Some(v)),
                options.l_range,
                range,
                (0.5 * (options.l_range.0 + options.l_range.1), start_speed),
                (options.l_tol, options.speed_tol),
                options.max_evals,
                options.rounds,
            )?;
            (l, Some(v), f, true)
        }
    };
    // the optimum's evaluation: its standard error over its replicas (None
    // for one), and whether it stands out from the runner-up
    let best = history
        .iter()
        .find(|e| e.l_m == l_best && e.objective == f_best);
    let mut result = search_record(&base.origin, options, &history);
    result.finished = true;
    result.optimum = Some(Optimum {
        l_opt_m: l_best,
        forward_m_s_opt: speed_best,
        objective_opt: f_best,
        objective_opt_error: best.and_then(|b| b.objective_error),
        optimum_resolution: best.and_then(|b| optimum_resolution(&history, b)),
        replicas: options.replicas,
        converged,
        theory_l_opt_m: crate::theory::l_opt(&crate::theory::TheoryParams::default()).ok(),
        adapter: ctx.describe(),
    });
    crate::output::write_record_atomic(&out.join("optimise.json"), &result)?;
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evaluation(l: f64, v: Option<f64>, f: f64, se: Option<f64>) -> EvaluationRecord {
        EvaluationRecord {
            l_m: l,
            forward_m_s: v,
            objective: f,
            objective_error: se,
            reused: false,
            energy_j: None,
            m_w_kg: None,
            full_bucket_rate: None,
            run: None,
            replicas: None,
            reused_runs: 0,
        }
    }

    #[test]
    fn golden_section_finds_a_known_minimum() {
        // (x - 0.0617)^2 + 3 on [0.03, 0.09]
        let mut calls = 0;
        let s = golden_section(
            |x| {
                calls += 1;
                Ok((x - 0.0617).powi(2) + 3.0)
            },
            0.03,
            0.09,
            1e-4,
            50,
        )
        .unwrap();
        assert!(s.converged);
        assert!((s.x_best - 0.0617).abs() < 1e-4, "{s:?}");
        assert!((s.f_best - 3.0).abs() < 1e-8);
        // golden section: log(0.06 / 1e-4) / log(phi) + 2 ~ 15 evaluations
        assert!(calls <= 17, "{calls} evaluations");
        assert_eq!(calls, s.evaluations.len());
    }

    #[test]
    fn golden_section_reports_a_minimum_at_the_end() {
        let s = golden_section(Ok, 1.0, 2.0, 1e-3, 40).unwrap();
        assert_eq!(s.x_best, 1.0);
        let s = golden_section(|x| Ok(-x), 1.0, 2.0, 1e-3, 40).unwrap();
        assert_eq!(s.x_best, 2.0);
    }

    #[test]
    fn golden_section_refuses_a_bad_bracket_and_passes_errors_on() {
        assert!(golden_section(Ok, 2.0, 1.0, 1e-3, 10).is_err());
        let e = golden_section(
            |_| Err(ScoopError::Invalid("boom".into())),
            0.0,
            1.0,
            1e-3,
            10,
        );
        assert!(e.unwrap_err().to_string().contains("boom"));
    }

    #[test]
    fn coordinate_descent_finds_a_2d_minimum() {
        // a tilted bowl with its minimum at (0.07, 0.15)
        let f = |x: f64, y: f64| {
            let (dx, dy) = (x - 0.07, (y - 0.15) * 0.2);
            Ok(dx * dx + dy * dy + 0.5 * dx * dy + 1.0)
        };
        let ((x, y), v, evals) = coordinate_descent(
            f,
            (0.03, 0.09),
            (0.05, 0.3),
            (0.06, 0.1),
            (1e-5, 1e-4),
            40,
            8,
        )
        .unwrap();
        assert!((x - 0.07).abs() < 2e-4, "x {x}");
        assert!((y - 0.15).abs() < 2e-3, "y {y}");
        assert!((v - 1.0).abs() < 1e-6);
        assert!(!evals.is_empty());
    }

    /// The record written after every evaluation names the best run so far
    /// and the best depth at each speed with three or more depths.
    #[test]
    fn a_search_record_names_the_best_run_so_far() {
        let options = OptimiseOptions {
            objective: Objective::EnergyPerMass,
            l_range: (0.05, 0.09),
            l_tol: 0.008,
            speed_range: Some((0.05, 0.2)),
            speed_tol: 0.02,
            max_evals: 6,
            rounds: 2,
            replicas: 1,
            side_by_side: false,
        };
        let e = |l: f64, v: f64, f: f64| evaluation(l, Some(v), f, None);
        let history = vec![
            e(0.06, 0.1, 4.0),
            e(0.07, 0.1, 3.5),
            e(0.08, 0.1, 3.8),
            e(0.07, 0.15, 3.2),
            e(0.07, 0.2, 3.6),
        ];
        let r = search_record("s.json", &options, &history);
        assert!(!r.finished);
        let best = r.best_so_far.as_ref().unwrap();
        assert_eq!((best.objective, best.forward_m_s), (3.2, Some(0.15)));
        assert_eq!(r.evaluations.len(), 5);
        // only the 0.1 m/s line has three depths
        assert_eq!(r.best_l_by_speed.len(), 1);
        assert_eq!(r.best_l_by_speed[0].forward_m_s, 0.1);
        assert_eq!(r.best_l_by_speed[0].l_best_m, 0.07);
        assert!(search_record("s.json", &options, &[]).best_so_far.is_none());
        // the file reads back as written; a search under way has no optimum
        let value = serde_json::to_value(&r).unwrap();
        assert!(value.get("l_opt_m").is_none() && value["finished"] == false);
        let back: OptimiseRecord = serde_json::from_value(value).unwrap();
        assert_eq!(back, r);
        let mut finished = r.clone();
        finished.finished = true;
        finished.optimum = Some(Optimum {
            l_opt_m: 0.07,
            forward_m_s_opt: Some(0.15),
            objective_opt: 3.2,
            objective_opt_error: None,
            optimum_resolution: optimum_resolution(&history, &history[3]),
            replicas: 1,
            converged: true,
            theory_l_opt_m: Some(0.028),
            adapter: "test adapter".into(),
        });
        let back: OptimiseRecord =
            serde_json::from_value(serde_json::to_value(&finished).unwrap()).unwrap();
        assert_eq!(back, finished);
    }

    #[test]
    fn replicas_sit_a_fraction_of_a_particle_apart_around_the_scene() {
        assert_eq!(replica_offsets(1, 0.012), vec![0.0]);
        assert_eq!(replica_offsets(0, 0.012), vec![0.0]);
        let three = replica_offsets(3, 0.012);
        assert_eq!(three.len(), 3);
        assert_eq!(
            three[1], 0.0,
            "an odd count keeps the scene itself: {three:?}"
        );
        assert!((three[0] + 0.004).abs() < 1e-15 && (three[2] - 0.004).abs() < 1e-15);
        let four = replica_offsets(4, 0.012);
        assert!((four[0] + 0.0045).abs() < 1e-15 && (four[3] - 0.0045).abs() < 1e-15);
        assert!(four.windows(2).all(|w| (w[1] - w[0] - 0.003).abs() < 1e-15));
        // names: the scene's own run keeps its name, the others say their offset
        assert_eq!(run_name(0.07, None, 0.1, 0.0), "l070.00mm");
        assert_eq!(run_name(0.07, None, 0.1, -0.004), "l070.00mm_y-4.00mm");
        assert_eq!(
            run_name(0.07, Some(0.2), 0.1, 0.004),
            "l070.00mm_v0.2000_y+4.00mm"
        );
    }

    /// A replica is the scene with the bucket's mid-plane moved across the
    /// pile: its own scene (hash, so its own run), and at offset 0 the
    /// variant itself.
    #[test]
    fn a_replica_moves_the_bucket_across_the_pile() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/optimised.json");
        let base = crate::scooping::load_scoop_scene(&path).unwrap();
        let v = variant(&base, 0.07, None).unwrap();
        assert_eq!(
            replica(&base, 0.07, None, 0.0).unwrap().source_hash,
            v.source_hash
        );
        let r = replica(&base, 0.07, None, 0.004).unwrap();
        let y = base.pile.scene.section_plane().0;
        assert_eq!(v.scoop.section.y_m, None);
        assert_eq!(r.scoop.section.y_m, Some(y + 0.004));
        assert_ne!(r.source_hash, v.source_hash);
        assert_eq!(r.scoop.trajectory, v.scoop.trajectory);
    }

    /// The optimum stands out only by more than twice the error of its
    /// difference from the runner-up; without replicas that is unknown.
    #[test]
    fn an_optimum_is_resolved_by_more_than_twice_its_error() {
        let e = |l: f64, f: f64, se: Option<f64>| evaluation(l, None, f, se);
        // 4.0 +- 0.1 against 3.5 +- 0.1: 0.5 > 2 * 0.141
        let h = vec![
            e(0.06, 4.0, Some(0.1)),
            e(0.07, 3.5, Some(0.1)),
            e(0.08, 4.4, Some(0.1)),
        ];
        let r = optimum_resolution(&h, &h[1]).unwrap();
        assert_eq!(r.runner_up.l_m, 0.06);
        assert!((r.difference - 0.5).abs() < 1e-12);
        assert!((r.difference_error.unwrap() - 0.02f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.resolved, Some(true));
        // 3.7 +- 0.2 against 3.5 +- 0.1: 0.2 < 2 * 0.224
        let h = vec![e(0.06, 3.7, Some(0.2)), e(0.07, 3.5, Some(0.1))];
        assert_eq!(optimum_resolution(&h, &h[1]).unwrap().resolved, Some(false));
        // one run an evaluation: unknown; one evaluation: nothing to compare
        let h = vec![e(0.06, 3.7, None), e(0.07, 3.5, None)];
        assert_eq!(optimum_resolution(&h, &h[1]).unwrap().resolved, None);
        assert!(optimum_resolution(&h[1..], &h[1]).is_none());
    }

    #[test]
    fn mean_and_standard_error() {
        assert_eq!(mean_and_error(&[3.0]), (3.0, None));
        // 2, 4, 6: mean 4, sample sd 2, standard error 2 / sqrt 3
        let (m, e) = mean_and_error(&[2.0, 4.0, 6.0]);
        assert_eq!(m, 4.0);
        assert!((e.unwrap() - 2.0 / 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn objectives() {
        let mut s = crate::scooping::summary::tests::example("optimised");
        (s.energy_j, s.m_w_kg, s.full_bucket_rate) = (4.0, 2.0, 0.4);
        assert_eq!(Objective::EnergyPerMass.value(&s), 2.0);
        assert_eq!(
            Objective::EnergyWithMinFill { min_fill: 0.3 }.value(&s),
            4.0
        );
        let v = Objective::EnergyWithMinFill { min_fill: 0.5 }.value(&s);
        assert!((v - 4.0 * (1.0 + 10.0 * 0.1 / 0.5)).abs() < 1e-12);
        let mut empty = s.clone();
        empty.m_w_kg = 0.0;
        assert!(Objective::EnergyPerMass.value(&empty).is_infinite());
    }
}
