//! Stationary points of `E_s(l)` (Eq. 26-27), the admissible range of l
//! (Eq. 25 and the bucket's bottom length) and the optimum.

use serde::{Deserialize, Serialize};

use super::{TheoryError, TheoryParams, energies, geometric_l_max};

/// Kind of a stationary point, from the sign of `d2E_s/dl2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StationaryKind {
    Min,
    Max,
    Inflection,
}

/// A root of `dE_s/dl`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stationary {
    /// Insertion depth (m).
    pub l_m: f64,
    pub kind: StationaryKind,
    /// `E_s` there (J).
    pub energy_j: f64,
    /// `d2E_s/dl2` there (J/m2).
    pub d2_j_per_m2: f64,
}

fn total(p: &TheoryParams, l: f64) -> f64 {
    energies(p, l).total
}

/// `dE_s/dl` (J/m) by the five-point central difference, step `1e-4 l`.
pub fn denergy_dl(p: &TheoryParams, l: f64) -> f64 {
    let d = 1e-4 * l.abs().max(1e-6);
    (-total(p, l + 2.0 * d) + 8.0 * total(p, l + d) - 8.0 * total(p, l - d) + total(p, l - 2.0 * d))
        / (12.0 * d)
}

/// `d2E_s/dl2` (J/m2) by the three-point central difference, step `1e-3 l`.
pub fn d2_energy_dl2(p: &TheoryParams, l: f64) -> f64 {
    let d = 1e-3 * l.abs().max(1e-6);
    (total(p, l + d) - 2.0 * total(p, l) + total(p, l - d)) / (d * d)
}

/// The stationary points of `E_s` in `range = (lo, hi)` (m), in increasing
/// l: `dE_s/dl` is sampled on 600 sub-intervals, each sign change refined
/// by bisection, and each root classified by `d2E_s/dl2` (`Inflection` when
/// `|E''| l^2 < 1e-9 |E_s|`). A root of even multiplicity (no sign change)
/// is not found. The range may extend past [`geometric_l_max`], where the
/// formulas are continued with `L < 0` (the paper's maximum lies near it).
pub fn stationary_points(
    p: &TheoryParams,
    range: (f64, f64),
) -> Result<Vec<Stationary>, TheoryError> {
    p.validate()?;
    let (lo, hi) = range;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(TheoryError::InvalidRange { lo_m: lo, hi_m: hi });
    }
    let n = 600;
    let step = (hi - lo) / n as f64;
    let mut out = Vec::new();
    let mut x0 = lo;
    let mut d0 = denergy_dl(p, x0);
    for i in 1..=n {
        let x1 = if i == n { hi } else { lo + i as f64 * step };
        let d1 = denergy_dl(p, x1);
        if d0 != 0.0 && d0.signum() != d1.signum() {
            let (mut a, mut b, mut da) = (x0, x1, d0);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let dm = denergy_dl(p, m);
                if dm.signum() == da.signum() {
                    a = m;
                    da = dm;
                } else {
                    b = m;
                }
            }
            let l = 0.5 * (a + b);
            let energy_j = total(p, l);
            let d2 = d2_energy_dl2(p, l);
            let kind = if d2.abs() * l * l < 1e-9 * energy_j.abs() {
                StationaryKind::Inflection
            } else if d2 > 0.0 {
                StationaryKind::Min
            } else {
                StationaryKind::Max
            };
            out.push(Stationary {
                l_m: l,
                kind,
                energy_j,
                d2_j_per_m2: d2,
            });
        }
        x0 = x1;
        d0 = d1;
    }
    Ok(out)
}

/// The admissible insertion depths `(l_min, l_max)` (m).
///
/// `l_min` from H_max (Eq. 25): `h + L sin(beta) = V0 / (d_w l) +
/// l tan(beta) / 2 <= H_max`, the smaller root of
/// `tan(beta) / 2 l^2 - H_max l + V0 / d_w = 0`. `l_max` is the least of the
/// bucket's bottom length (the paper inserts only part of the bottom), the
/// larger root, and [`geometric_l_max`] (L >= 0).
pub fn admissible_range(p: &TheoryParams) -> Result<(f64, f64), TheoryError> {
    p.validate()?;
    let tb = p.beta().tan();
    let a0 = p.capacity_area();
    let disc = p.h_max_m * p.h_max_m - 2.0 * tb * a0;
    if disc < 0.0 {
        return Err(TheoryError::NoAdmissibleDepth {
            min_height_m: (2.0 * a0 * tb).sqrt(),
            h_max_m: p.h_max_m,
        });
    }
    let lo = (p.h_max_m - disc.sqrt()) / tb;
    let hi = ((p.h_max_m + disc.sqrt()) / tb)
        .min(p.bottom_length_m)
        .min(geometric_l_max(p));
    if lo > hi {
        return Err(TheoryError::NoAdmissibleDepth {
            min_height_m: a0 / hi + 0.5 * hi * tb,
            h_max_m: p.h_max_m,
        });
    }
    Ok((lo, hi))
}

/// The insertion depth of least `E_s` in the admissible range (m): the
/// lowest of its interior minima and its two ends.
pub fn l_opt(p: &TheoryParams) -> Result<f64, TheoryError> {
    let (lo, hi) = admissible_range(p)?;
    let mut best = (lo, total(p, lo));
    let end = (hi, total(p, hi));
    if end.1 < best.1 {
        best = end;
    }
    if hi > lo {
        for s in stationary_points(p, (lo, hi))? {
            if s.kind == StationaryKind::Min && s.energy_j < best.1 {
                best = (s.l_m, s.energy_j);
            }
        }
    }
    Ok(best.0)
}
