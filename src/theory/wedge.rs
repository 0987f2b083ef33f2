//! The Coulomb passive wedge ahead of the bucket (Eq. 9-15) and the
//! insertion resistance of the cutting edge (Eq. 17).

use super::{Eq17Units, TheoryError, TheoryParams};

/// Eq. 13 cross-multiplied, so that it has no poles:
/// `sin w sin(w + d_rr) sin(2w + d_rr + d_br - beta)
///  - sin(w - beta) sin(w + d_rr + d_br) sin(2w + d_rr)`.
///
/// Eq. 13 as printed (a ratio on each side) has poles at `w = beta`
/// (`sin(w - beta) = 0`), at `w = pi - d_rr - d_br` and, inside the physical
/// interval, at `2w + d_rr + d_br - beta = pi` (76.6 deg at the paper's
/// values), where a sign change of the ratio form is not a root.
fn eq13_residual(p: &TheoryParams, w: f64) -> f64 {
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    w.sin() * (w + a).sin() * (2.0 * w + a + c - b).sin()
        - (w - b).sin() * (w + a + c).sin() * (2.0 * w + a).sin()
}

/// The wedge's shape factor `sin w sin(w + d_rr) / (sin(w - beta)
/// sin(w + d_rr + d_br))` of Eq. 11; `F_p = gamma d_w l^2 sin(beta) / 2 *`
/// this.
fn shape_factor(p: &TheoryParams, w: f64) -> f64 {
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    w.sin() * (w + a).sin() / ((w - b).sin() * (w + a + c).sin())
}

/// omega (rad), the slip surface's angle to the horizontal, by solving
/// Eq. 13 numerically: the condition `dF_p/domega = 0` (Eq. 12).
///
/// The physical interval is `beta < omega < pi - d_rr - d_br`: there the
/// wedge (Eq. 10) and `F_p` (Eq. 11) are positive, and `F_p` tends to
/// `+inf` at both ends, so it has a minimum inside: the passive (limit)
/// state. Eq. 13 (cross-multiplied, see `eq13_residual`) is scanned on 720
/// sub-intervals of that interval, each sign change is refined by
/// bisection to machine precision, and the root at which `F_p` is a minimum
/// (second difference of `F_p` > 0; the smallest `F_p` if several) is
/// returned. The second root of Eq. 13 in `(beta, pi)` (156.8 deg at the
/// paper's values) lies beyond `pi - d_rr` (F_p is negative on
/// `(pi - d_rr - d_br, pi - d_rr)` and positive again after): there F_p is
/// a maximum, not the passive minimum, and the force triangle of Eq. 9
/// would need an angle `omega + d_rr + d_br > pi`, so it is rejected.
pub fn omega_eq13(p: &TheoryParams) -> Result<f64, TheoryError> {
    p.validate()?;
    let lo = p.beta();
    let hi = std::f64::consts::PI - p.delta_rr() - p.delta_br();
    let no_root = TheoryError::NoOmegaRoot {
        lo_deg: lo.to_degrees(),
        hi_deg: hi.to_degrees(),
    };
    let n = 720;
    let eps = (hi - lo) * 1e-9;
    let (a0, b0) = (lo + eps, hi - eps);
    let step = (b0 - a0) / n as f64;
    let mut best: Option<(f64, f64)> = None;
    let mut x0 = a0;
    let mut r0 = eq13_residual(p, x0);
    for i in 1..=n {
        let x1 = if i == n { b0 } else { a0 + i as f64 * step };
        let r1 = eq13_residual(p, x1);
        if r0 == 0.0 || r0.signum() != r1.signum() {
            let root = if r0 == 0.0 {
                x0
            } else {
                bisect(|w| eq13_residual(p, w), x0, x1)
            };
            let h = 1e-4 * (hi - lo);
            let f = shape_factor(p, root);
            let curvature = shape_factor(p, root + h) - 2.0 * f + shape_factor(p, root - h);
            if curvature > 0.0 && best.is_none_or(|(_, fb)| f < fb) {
                best = Some((root, f));
            }
        }
        x0 = x1;
        r0 = r1;
    }
    best.map(|(w, _)| w).ok_or(no_root)
}

/// Bisection of a sign change of `f` in `[a, b]` down to adjacent floats.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// omega (rad) by the closed form Eq. 14:
/// `cot(w - beta) = sqrt(sin d_br sin(d_rr + d_br) / (sin beta sin(d_rr +
/// beta))) / sin(beta + d_rr + d_br) - cot(beta + d_rr + d_br)`, with
/// `w - beta` taken in `(0, pi)`. NaN when the square root's argument is
/// negative (parameters outside [`TheoryParams::validate`]).
pub fn omega_eq14(p: &TheoryParams) -> f64 {
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    let s = b + a + c;
    let root = (c.sin() * (a + c).sin() / (b.sin() * (a + b).sin())).sqrt();
    let cot = root / s.sin() - s.cos() / s.sin();
    b + 1.0_f64.atan2(cot)
}

/// Weight of the triangular wedge, Eq. 10 (N), for insertion depth `l` (m)
/// and slip angle `omega` (rad).
pub fn wedge_weight(p: &TheoryParams, l: f64, omega: f64) -> f64 {
    let b = p.beta();
    p.gamma_n_m3 * p.width_m * l * l * b.sin() * omega.sin() / (2.0 * (omega - b).sin())
}

/// Passive force F_p by Eq. 11 (N).
pub fn passive_force_eq11(p: &TheoryParams, l: f64, omega: f64) -> f64 {
    0.5 * p.gamma_n_m3 * p.width_m * l * l * p.beta().sin() * shape_factor(p, omega)
}

/// Passive force F_p by Eq. 15 (N), written with `cot(omega - beta)`.
pub fn passive_force_eq15(p: &TheoryParams, l: f64, omega: f64) -> f64 {
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    let x = 1.0 / (omega - b).tan();
    let num = (b.cos() + x * b.sin()) * ((b + a).cos() + x * (b + a).sin());
    let den = (b + a + c).cos() + x * (b + a + c).sin();
    0.5 * p.gamma_n_m3 * p.width_m * l * l * b.sin() * num / den
}

/// Passive force F_p (N) at insertion depth `l` (m): Eq. 11 at omega from
/// Eq. 14 (equal to Eq. 13's root to 1e-9 rad, see the tests).
pub fn passive_force(p: &TheoryParams, l: f64) -> f64 {
    passive_force_eq11(p, l, omega_eq14(p))
}

/// Insertion resistance F_3 (N), Eq. 17, with `H = l tan(beta)` and
/// `S = H d_w`, in the reading `p.readings.eq17`.
pub fn insertion_resistance(p: &TheoryParams, l: f64) -> f64 {
    insertion_resistance_with(p, l, p.readings.eq17)
}

/// F_3 (Eq. 17) in a given reading of its units: `AsPrinted`
/// `K0 gamma H S g cos(kappa)` (gamma's number as a density, kg/m3) or
/// `DropG` `K0 gamma H S cos(kappa)` (gamma a unit weight, N/m3).
pub fn insertion_resistance_with(p: &TheoryParams, l: f64, units: Eq17Units) -> f64 {
    let h = l * p.beta().tan();
    let s = h * p.width_m;
    let g = match units {
        Eq17Units::AsPrinted => p.g,
        Eq17Units::DropG => 1.0,
    };
    p.k0 * p.gamma_n_m3 * h * s * g * p.kappa().cos()
}
