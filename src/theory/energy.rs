//! Phase geometry (Eq. 25 and the missing Eq. 8), the resistance of each
//! phase (Eq. 16, 19-20, 22) and the energies (Eq. 18, 21, 23, 24).

use serde::{Deserialize, Serialize};

use super::{
    Eq19Load, Eq22Load, TheoryParams, admissible_range, gauss_legendre, insertion_resistance,
    passive_force,
};

/// Gauss-Legendre panels per phase integral (the integrands are quadratics
/// in the phase variable, so one panel is already exact; eight keep the
/// quadrature exact for any smoother reading one might add).
const PANELS: usize = 8;

/// Energy of each phase and their sum `E_s` (J).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Energies {
    /// Phase 1, horizontal insertion (Eq. 18).
    pub e1: f64,
    /// Phase 2, travel parallel to the slope (Eq. 21).
    pub e2: f64,
    /// Phase 3, vertical lift (Eq. 23).
    pub e3: f64,
    /// `E_s = E_1 + E_2 + E_3` (Eq. 24).
    pub total: f64,
}

/// One row of the `E_s(l)` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Insertion depth l (m).
    pub l_m: f64,
    pub e1_j: f64,
    pub e2_j: f64,
    pub e3_j: f64,
    pub total_j: f64,
    /// Phase-2 length L (m); negative beyond [`geometric_l_max`], where the
    /// energies are the formulas' continuation, not a possible scoop.
    pub big_l_m: f64,
    /// Lift h (m).
    pub h_m: f64,
    /// Whether l is in [`admissible_range`].
    pub admissible: bool,
}

/// Phase lengths `(L, h)` (m) for insertion depth `l` (m).
///
/// `h = l tan(beta)` (Eq. 25, `l sin beta = h cos beta`): the vertical lift
/// from the lip to the pile's surface. `L` from `V = V0` with the swept
/// cross-section (the missing Eq. 8, derived in `docs/theory.md`): the lip
/// starts at the toe, goes `l` horizontally, `L` parallel to the slope, `h`
/// up to the surface, and the material enclosed between that path and the
/// surface is a parallelogram `l L sin(beta)` plus a right triangle
/// `l h / 2 = l^2 tan(beta) / 2`:
/// `V0 / d_w = l L sin(beta) + l^2 tan(beta) / 2`, so
/// `L = (V0 / d_w - l^2 tan(beta) / 2) / (l sin(beta))`.
pub fn phase_lengths(p: &TheoryParams, l: f64) -> (f64, f64) {
    let (sb, tb) = (p.beta().sin(), p.beta().tan());
    let h = l * tb;
    let big_l = (p.capacity_area() - 0.5 * l * l * tb) / (l * sb);
    (big_l, h)
}

/// The insertion depth at which `L = 0` (m): the top triangle alone holds
/// V0, `l = sqrt(2 V0 / (d_w tan beta))`. Beyond it the model has no scoop.
pub fn geometric_l_max(p: &TheoryParams) -> f64 {
    (2.0 * p.capacity_area() / p.beta().tan()).sqrt()
}

/// Phase-1 resistance along the path, Eq. 16: `F_f(s) = F_3(s) +
/// 2 F_p(s) sin(delta_br)` at the current insertion depth `s` (0 to l):
/// the wedge and the cutting-edge depth grow with the insertion.
pub fn phase1_resistance(p: &TheoryParams, s: f64) -> f64 {
    insertion_resistance(p, s) + 2.0 * passive_force(p, s) * p.delta_br().sin()
}

/// Weight F_G on the bucket after travelling `s` (0 to L) of phase 2,
/// Eq. 19 in the reading `p.readings.eq19` (N).
pub fn phase2_load(p: &TheoryParams, l: f64, s: f64) -> f64 {
    let per_length = p.gamma_n_m3 * p.width_m * l * p.beta().sin();
    match p.readings.eq19 {
        Eq19Load::Growing => per_length * s,
        Eq19Load::Full => per_length * phase_lengths(p, l).0,
    }
}

/// Phase-2 resistance along the path, Eq. 20, after travelling `s` of L:
/// `F_3(l) cos(beta) + F_p(l) sin(delta_br + beta) + (F_G(s) + G_b)
/// sin(beta)`. The wedge and the edge depth are those at the full insertion
/// `l` (the lip moves parallel to the surface, so the wedge translates
/// unchanged); only F_G varies.
pub fn phase2_resistance(p: &TheoryParams, l: f64, s: f64) -> f64 {
    let b = p.beta();
    insertion_resistance(p, l) * b.cos()
        + passive_force(p, l) * (p.delta_br() + b).sin()
        + (phase2_load(p, l, s) + p.bucket_weight()) * b.sin()
}

/// Weight F_G of the material in the bucket after lifting `s` (0 to h) in
/// phase 3, Eq. 22 in the reading `p.readings.eq22` (N).
pub fn lift_load(p: &TheoryParams, l: f64, s: f64) -> f64 {
    let (_, h) = phase_lengths(p, l);
    let b = p.beta();
    match p.readings.eq22 {
        Eq22Load::Geometric => {
            let rest = h - s;
            p.gamma_n_m3 * p.capacity_m3 - 0.5 * p.gamma_n_m3 * p.width_m * rest * rest / b.tan()
        }
        Eq22Load::AsPrinted => p.gamma_n_m3 * (p.capacity_m3 - 0.5 * p.width_m * h * h * b.tan()),
    }
}

/// The energies at insertion depth `l` (m) by Gauss-Legendre quadrature of
/// Eq. 18 (over the insertion depth 0..l), Eq. 21 (over the distance
/// 0..L along the slope) and Eq. 23 (`G_b h` plus F_G over the lift 0..h).
/// Beyond [`geometric_l_max`] L < 0 and E_2 is the signed integral.
pub fn energies(p: &TheoryParams, l: f64) -> Energies {
    let (big_l, h) = phase_lengths(p, l);
    let e1 = gauss_legendre(|s| phase1_resistance(p, s), 0.0, l, PANELS);
    let e2 = gauss_legendre(|s| phase2_resistance(p, l, s), 0.0, big_l, PANELS);
    let e3 = p.bucket_weight() * h + gauss_legendre(|s| lift_load(p, l, s), 0.0, h, PANELS);
    Energies {
        e1,
        e2,
        e3,
        total: e1 + e2 + e3,
    }
}

/// The same energies in closed form (every integrand is a polynomial of
/// degree <= 2 in its phase variable): `E_1 = c l^3 / 3` with
/// `c = F_f(l) / l^2`; `E_2 = (F_3 cos b + F_p sin(d_br + b) + G_b sin b) L
/// + gamma d_w l sin^2 b L^2 / 2` (`Growing`; `L^2` without the half for
/// `Full`); `E_3 = G_b h + gamma V0 h - gamma d_w h^3 cot b / 6`
/// (`Geometric`; `G_b h + gamma (V0 - d_w h^2 tan b / 2) h` `AsPrinted`).
pub fn energies_closed_form(p: &TheoryParams, l: f64) -> Energies {
    let b = p.beta();
    let (big_l, h) = phase_lengths(p, l);
    let (gamma, dw) = (p.gamma_n_m3, p.width_m);
    let e1 = phase1_resistance(p, l) * l / 3.0;
    let base = insertion_resistance(p, l) * b.cos()
        + passive_force(p, l) * (p.delta_br() + b).sin()
        + p.bucket_weight() * b.sin();
    let k = gamma * dw * l * b.sin() * b.sin();
    let e2 = match p.readings.eq19 {
        Eq19Load::Growing => base * big_l + 0.5 * k * big_l * big_l,
        Eq19Load::Full => base * big_l + k * big_l * big_l,
    };
    let e3 = match p.readings.eq22 {
        Eq22Load::Geometric => {
            p.bucket_weight() * h + gamma * p.capacity_m3 * h
                - gamma * dw * h.powi(3) / (6.0 * b.tan())
        }
        Eq22Load::AsPrinted => {
            p.bucket_weight() * h + gamma * (p.capacity_m3 - 0.5 * dw * h * h * b.tan()) * h
        }
    };
    Energies {
        e1,
        e2,
        e3,
        total: e1 + e2 + e3,
    }
}

/// `E_s` and its parts at each insertion depth of `ls` (m).
pub fn table(p: &TheoryParams, ls: &[f64]) -> Vec<TableRow> {
    let range = admissible_range(p).ok();
    ls.iter()
        .map(|&l| {
            let e = energies(p, l);
            let (big_l, h) = phase_lengths(p, l);
            TableRow {
                l_m: l,
                e1_j: e.e1,
                e2_j: e.e2,
                e3_j: e.e3,
                total_j: e.total,
                big_l_m: big_l,
                h_m: h,
                admissible: range.is_some_and(|(lo, hi)| l >= lo && l <= hi),
            }
        })
        .collect()
}
