//! The straight slope section of a pile's surface, found and fitted: the
//! least-squares line, the median filter and closing that find the pile's
//! base, top and rising run, and the outlier rejection; both methods (image
//! boundary and particle profile) fit their face here.

use super::{MIN_FIT_POINTS, ReposeError, SlopeFit};

/// Least-squares line `z = k x + b` through `points` (x, z).
///
/// Errors for fewer than two points, non-finite values, or points that all share one x.
pub fn least_squares(points: &[(f64, f64)]) -> Result<SlopeFit, ReposeError> {
    if points.len() < 2 {
        return Err(ReposeError::TooFewPointsToFit {
            found: points.len(),
        });
    }
    for (index, &(x, z)) in points.iter().enumerate() {
        if !x.is_finite() || !z.is_finite() {
            return Err(ReposeError::NonFinite { index, x, z });
        }
    }
    let n = points.len() as f64;
    let xm = points.iter().map(|p| p.0).sum::<f64>() / n;
    let zm = points.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut sxx, mut sxz, mut scale) = (0.0, 0.0, 0.0);
    for &(x, z) in points {
        sxx += (x - xm) * (x - xm);
        sxz += (x - xm) * (z - zm);
        scale += x * x;
    }
    if sxx <= 1e-24 * scale.max(f64::MIN_POSITIVE) || sxx == 0.0 {
        return Err(ReposeError::DegenerateX {
            points: points.len(),
            x: points[0].0,
        });
    }
    let slope = sxz / sxx;
    let intercept = zm - slope * xm;
    let ss: f64 = points
        .iter()
        .map(|&(x, z)| (z - slope * x - intercept).powi(2))
        .sum();
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
    Ok(SlopeFit {
        slope,
        intercept,
        angle_deg: slope.atan().to_degrees(),
        points: points.len(),
        rms_residual: (ss / n).sqrt(),
        x_range: (lo, hi),
    })
}

/// How one surface (an image boundary or a particle profile) is read: its
/// name and unit for the messages, and the filters that suit its sampling.
pub(super) struct FaceSpec {
    pub(super) source_name: &'static str,
    pub(super) unit: &'static str,
    /// Width (in points) of the median filter used to find the base, top and rising run.
    pub(super) median_width: usize,
    /// Piles lower than this (base to top) are refused.
    pub(super) min_height: f64,
    /// Outlier rejection never drops points closer to the line than this.
    pub(super) min_tolerance: f64,
    /// Fit only the points on the closed surface (the upper envelope: a
    /// running maximum over three points, then a running minimum over three,
    /// as the image method's closing fills gaps between discs): a surface
    /// profile's bin whose top sphere sits in a hole of the surface would
    /// otherwise pull a short fit off the slope. Closing keeps a face rising
    /// in order exactly, so such a face loses no point.
    pub(super) fit_closed: bool,
}

/// Grey-scale closing of a sequence with a flat element of three points: the
/// running maximum over each point and its neighbours, then the running
/// minimum of that (a sequence's ends use the neighbours they have).
fn closing3(z: &[f64]) -> Vec<f64> {
    let window = |v: &[f64], k: usize| k.saturating_sub(1)..(k + 2).min(v.len());
    let dilated: Vec<f64> = (0..z.len())
        .map(|k| {
            z[window(z, k)]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    (0..z.len())
        .map(|k| {
            dilated[window(&dilated, k)]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

fn median_filter(z: &[f64], width: usize) -> Vec<f64> {
    let half = width / 2;
    let mut buf = Vec::with_capacity(2 * half + 1);
    (0..z.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(z.len());
            buf.clear();
            buf.extend_from_slice(&z[lo..hi]);
            buf.sort_by(f64::total_cmp);
            buf[buf.len() / 2]
        })
        .collect()
}

/// Select the rising slope section of a boundary `(x, z)` sorted by x and fit it.
///
/// The boundary is median-filtered (to ignore stray dots, thin walls and single particles);
/// its lowest and highest filtered values are the pile's base and top. A rising run goes from
/// the last point below the window's low edge to the first point above its high edge (the left
/// end of the boundary counts as low, so a face cut by the image's left edge still counts);
/// falling runs likewise the other way. The points of the longest rising run whose raw heights
/// lie in the window are fitted by least squares, dropping points off the line by more than
/// 3.5 robust standard deviations (at most a few rounds).
pub(super) fn fit_rising_face(
    pts: &[(f64, f64)],
    (low, high): (f64, f64),
    spec: &FaceSpec,
) -> Result<SlopeFit, ReposeError> {
    let source_name = spec.source_name.to_string();
    let z: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let f = median_filter(&z, spec.median_width);
    let base = f.iter().copied().fold(f64::INFINITY, f64::min);
    let top = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pile_height = top - base;
    let flat = pile_height.is_nan()
        || pile_height <= spec.min_height
        || pile_height <= 1e-12 * top.abs().max(base.abs());
    if flat {
        return Err(ReposeError::NoPile {
            source_name,
            height: if pile_height.is_finite() {
                pile_height
            } else {
                0.0
            },
            unit: spec.unit,
        });
    }
    let lo = base + low * pile_height;
    let hi = base + high * pile_height;
    let in_window = |z: f64| z >= lo && z <= hi;
    // with fit_closed, the points under the closed surface (holes) are left out
    let closed = if spec.fit_closed {
        closing3(&z)
    } else {
        z.clone()
    };
    let select = |a: usize, b: usize| -> Vec<(f64, f64)> {
        (a..b)
            .filter(|&k| pts[k].1 >= closed[k])
            .map(|k| pts[k])
            .filter(|p| in_window(p.1))
            .collect()
    };

    let mut rising: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut falling: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run_start_low: Option<usize> = Some(0);
    let mut run_start_high: Option<usize> = None;
    for (i, &fi) in f.iter().enumerate() {
        if fi < lo {
            if let Some(s) = run_start_high.take() {
                falling.push(select(s, i));
            }
            run_start_low = Some(i + 1);
        } else if fi > hi {
            if let Some(s) = run_start_low.take() {
                rising.push(select(s, i));
            }
            run_start_high = Some(i + 1);
        }
    }
    if let Some(s) = run_start_high {
        // A falling face cut by the right end of the boundary.
        falling.push(select(s, f.len()));
    }
    let best_rising = rising.into_iter().max_by_key(Vec::len).unwrap_or_default();
    let best_falling = falling.into_iter().max_by_key(Vec::len).unwrap_or_default();

    if best_rising.len() < MIN_FIT_POINTS {
        if best_falling.len() >= MIN_FIT_POINTS
            && best_falling.len() > best_rising.len()
            && let Ok(fit) = least_squares(&best_falling)
        {
            return Err(ReposeError::FaceFallsWithX {
                source_name,
                slope: fit.slope,
                angle_deg: fit.angle_deg,
            });
        }
        return Err(ReposeError::TooFewPoints {
            source_name,
            found: best_rising.len(),
            needed: MIN_FIT_POINTS,
            low,
            high,
            height: pile_height,
            unit: spec.unit,
        });
    }

    let mut sel = best_rising;
    let mut fit = least_squares(&sel)?;
    for _ in 0..5 {
        let res: Vec<f64> = sel
            .iter()
            .map(|&(x, z)| z - fit.slope * x - fit.intercept)
            .collect();
        let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let mad = abs[abs.len() / 2];
        let tol = (3.5 * 1.4826 * mad).max(spec.min_tolerance);
        let kept: Vec<(f64, f64)> = sel
            .iter()
            .zip(&res)
            .filter(|(_, r)| r.abs() <= tol)
            .map(|(p, _)| *p)
            .collect();
        if kept.len() == sel.len() || kept.len() < MIN_FIT_POINTS {
            break;
        }
        sel = kept;
        fit = least_squares(&sel)?;
    }
    warn_if_bent(&sel, spec.source_name);
    if fit.slope <= 0.0 {
        return Err(ReposeError::FaceFallsWithX {
            source_name,
            slope: fit.slope,
            angle_deg: fit.angle_deg,
        });
    }
    Ok(fit)
}

/// Warn when the two halves (in x) of the fitted section differ in angle by more than
/// [`BENT_FACE_DEG`]: something other than a straight face got into the section.
fn warn_if_bent(sel: &[(f64, f64)], source_name: &str) {
    if sel.len() < 2 * MIN_FIT_POINTS {
        return;
    }
    let (a, b) = sel.split_at(sel.len() / 2);
    if let (Ok(fa), Ok(fb)) = (least_squares(a), least_squares(b))
        && (fa.angle_deg - fb.angle_deg).abs() > BENT_FACE_DEG
    {
        log::warn!(
            "{source_name}: the slope section is not straight (its lower half rises at {:.1} deg, its upper half at {:.1} deg): check that nothing else (a colour bar, wall or text) touches the pile inside the region of interest, and narrow height_window if the face is curved",
            fa.angle_deg,
            fb.angle_deg
        );
    }
}

/// See [`warn_if_bent`], degrees.
const BENT_FACE_DEG: f64 = 5.0;
