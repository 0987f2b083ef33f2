//! The paper's energy model of the optimised scoop (Section 4.2, Eq. 9-27,
//! Appendix A): a Coulomb passive-earth-pressure wedge ahead of the bucket,
//! the resistance of each of the three phases (horizontal insertion `l`,
//! travel `L` parallel to the slope, vertical lift `h`), the energy
//! `E_s(l) = E_1 + E_2 + E_3` and its stationary points.
//!
//! Self-contained: no other module of the crate is used. Every reading of an
//! ambiguous printed equation is a field of [`Readings`]; the defaults are
//! the readings that reproduce the paper's stationary points (see
//! `docs/theory.md`).
//!
//! Units: SI throughout (m, N, J, rad), except the `*_deg` fields of
//! [`TheoryParams`].

mod energy;
pub mod record;
mod stationary;
mod wedge;

#[cfg(test)]
mod tests;

pub use energy::{
    Energies, TableRow, energies, energies_closed_form, geometric_l_max, lift_load, phase_lengths,
    phase1_resistance, phase2_load, phase2_resistance, table,
};
pub use stationary::{
    Stationary, StationaryKind, admissible_range, d2_energy_dl2, denergy_dl, l_opt,
    stationary_points,
};
pub use wedge::{
    insertion_resistance, insertion_resistance_with, omega_eq13, omega_eq14, passive_force,
    passive_force_eq11, passive_force_eq15, wedge_weight,
};

use serde::{Deserialize, Serialize};

/// Errors of the theory module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TheoryError {
    #[error("invalid theory parameter {name} = {value}: {why}")]
    InvalidParam {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error(
        "Eq. 13 has no root in the physical interval ({lo_deg:.3}, {hi_deg:.3}) deg of omega \
         (beta < omega < 180 - delta_rr - delta_br); check beta and the friction angles"
    )]
    NoOmegaRoot { lo_deg: f64, hi_deg: f64 },
    #[error(
        "no admissible insertion depth: h + L sin(beta) >= {min_height_m:.4} m for every l, above \
         H_max = {h_max_m:.4} m (raise H_max or lower the capacity)"
    )]
    NoAdmissibleDepth { min_height_m: f64, h_max_m: f64 },
    #[error("invalid range of l: [{lo_m}, {hi_m}] m (need 0 < lo < hi)")]
    InvalidRange { lo_m: f64, hi_m: f64 },
}

/// Reading of Eq. 17's units. `gamma` is printed as a unit weight
/// (21000 N/m3), so `K0 gamma H S g` has units N m/s2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Eq17Units {
    /// As printed: `F_3 = K0 gamma H S g cos(kappa)` with gamma's number
    /// 21000 (equivalently: gamma read as a density of 21000 kg/m3). This is
    /// the reading that reproduces the paper's 28.1 / 115.0 mm.
    #[default]
    AsPrinted,
    /// Dimensionally consistent: `F_3 = K0 gamma H S cos(kappa)` (N), gamma a
    /// unit weight, no g.
    DropG,
}

/// Reading of Eq. 19, the weight `F_G` of the material on the bucket during
/// phase 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Eq19Load {
    /// `F_G(L') = gamma d_w l sin(beta) L'`: the material accumulates as the
    /// lip travels (the integral's upper limit is the running distance `L'`).
    #[default]
    Growing,
    /// As printed, upper limit `L`: the full parallelogram's weight
    /// `gamma d_w l sin(beta) L` from the start of phase 2.
    Full,
}

/// Reading of Eq. 22, the weight `F_G` of the material in the bucket during
/// the lift (phase 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Eq22Load {
    /// Geometric: `F_G(h') = gamma V0 - gamma d_w (h - h')^2 cot(beta) / 2`,
    /// the load grows from the parallelogram's weight to `gamma V0` as the
    /// top triangle is lifted in (the printed `tan` read as `cot`, the lower
    /// limit as the running lift `h'`).
    #[default]
    Geometric,
    /// As printed: `F_G = gamma V0 - gamma d_w int_0^h (h - h') tan(beta) dh'
    /// = gamma (V0 - d_w h^2 tan(beta) / 2)`, constant over the lift.
    AsPrinted,
}

/// Which reading of each ambiguous printed equation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Readings {
    pub eq17: Eq17Units,
    pub eq19: Eq19Load,
    pub eq22: Eq22Load,
}

/// The model's parameters; serde defaults (and [`Default`]) are the paper's
/// Appendix A.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TheoryParams {
    /// Angle of repose beta (deg).
    pub beta_deg: f64,
    /// Friction angle bulk material - bucket delta_br (deg), atan 0.4.
    pub delta_br_deg: f64,
    /// Friction angle between particles delta_rr (deg), atan 0.9.
    pub delta_rr_deg: f64,
    /// Bucket width d_w (m).
    pub width_m: f64,
    /// Bucket capacity V0 (m3).
    pub capacity_m3: f64,
    /// Horizontal length of the bucket bottom (m); the insertion depth may
    /// not exceed it.
    pub bottom_length_m: f64,
    /// Gravitational acceleration (m/s2).
    pub g: f64,
    /// Bucket mass M_b (kg); G_b = M_b g.
    pub bucket_mass_kg: f64,
    /// Unit weight gamma of the pile (N/m3).
    pub gamma_n_m3: f64,
    /// Insertion-resistance coefficient K0.
    pub k0: f64,
    /// Angle kappa between the bucket's motion and the horizontal in Eq. 17
    /// (deg).
    pub kappa_deg: f64,
    /// Maximum lift height of the LHD H_max (m).
    pub h_max_m: f64,
    /// Readings of the ambiguous equations.
    pub readings: Readings,
}

impl Default for TheoryParams {
    fn default() -> Self {
        Self {
            beta_deg: 36.9,
            delta_br_deg: 0.4_f64.atan().to_degrees(),
            delta_rr_deg: 0.9_f64.atan().to_degrees(),
            width_m: 0.103,
            capacity_m3: 5.38e-4,
            bottom_length_m: 0.09,
            g: 9.8,
            bucket_mass_kg: 1.745,
            gamma_n_m3: 21000.0,
            k0: 1.5,
            kappa_deg: 0.0,
            h_max_m: 0.2,
            readings: Readings::default(),
        }
    }
}

impl TheoryParams {
    /// beta (rad).
    pub fn beta(&self) -> f64 {
        self.beta_deg.to_radians()
    }
    /// delta_br (rad).
    pub fn delta_br(&self) -> f64 {
        self.delta_br_deg.to_radians()
    }
    /// delta_rr (rad).
    pub fn delta_rr(&self) -> f64 {
        self.delta_rr_deg.to_radians()
    }
    /// kappa (rad).
    pub fn kappa(&self) -> f64 {
        self.kappa_deg.to_radians()
    }
    /// Bucket weight G_b = M_b g (N).
    pub fn bucket_weight(&self) -> f64 {
        self.bucket_mass_kg * self.g
    }
    /// Capacity per unit width, V0 / d_w (m2): the area of the swept
    /// cross-section at 100% fill.
    pub fn capacity_area(&self) -> f64 {
        self.capacity_m3 / self.width_m
    }

    /// Checks that every parameter is finite and in the range the model
    /// needs (0 < beta < 90 deg, friction angles in [0, 90), beta + delta_rr
    /// + delta_br < 180 deg, positive sizes and weights).
    pub fn validate(&self) -> Result<(), TheoryError> {
        let checks: [(&'static str, f64, bool, &'static str); 12] = [
            (
                "beta_deg",
                self.beta_deg,
                self.beta_deg > 0.0 && self.beta_deg < 90.0,
                "need 0 < beta < 90 deg",
            ),
            (
                "delta_br_deg",
                self.delta_br_deg,
                (0.0..90.0).contains(&self.delta_br_deg),
                "need 0 <= delta_br < 90 deg",
            ),
            (
                "delta_rr_deg",
                self.delta_rr_deg,
                (0.0..90.0).contains(&self.delta_rr_deg),
                "need 0 <= delta_rr < 90 deg",
            ),
            (
                "width_m",
                self.width_m,
                self.width_m > 0.0,
                "need a positive width",
            ),
            (
                "capacity_m3",
                self.capacity_m3,
                self.capacity_m3 > 0.0,
                "need a positive capacity",
            ),
            (
                "bottom_length_m",
                self.bottom_length_m,
                self.bottom_length_m > 0.0,
                "need a positive bottom length",
            ),
            ("g", self.g, self.g > 0.0, "need a positive g"),
            (
                "bucket_mass_kg",
                self.bucket_mass_kg,
                self.bucket_mass_kg >= 0.0,
                "need a non-negative mass",
            ),
            (
                "gamma_n_m3",
                self.gamma_n_m3,
                self.gamma_n_m3 > 0.0,
                "need a positive unit weight",
            ),
            ("k0", self.k0, self.k0 >= 0.0, "need a non-negative K0"),
            (
                "kappa_deg",
                self.kappa_deg,
                self.kappa_deg.abs() < 90.0,
                "need |kappa| < 90 deg",
            ),
            (
                "h_max_m",
                self.h_max_m,
                self.h_max_m > 0.0,
                "need a positive H_max",
            ),
        ];
        for (name, value, ok, why) in checks {
            if !value.is_finite() || !ok {
                return Err(TheoryError::InvalidParam { name, value, why });
            }
        }
        let sum = self.beta_deg + self.delta_br_deg + self.delta_rr_deg;
        if sum >= 180.0 {
            return Err(TheoryError::InvalidParam {
                name: "beta_deg + delta_br_deg + delta_rr_deg",
                value: sum,
                why: "need beta + delta_rr + delta_br < 180 deg (else the wedge has no slip surface)",
            });
        }
        Ok(())
    }
}

/// Composite Gauss-Legendre quadrature (5 points per panel) of `f` over
/// `[a, b]` (signed: `b < a` gives the negative of the integral over
/// `[b, a]`). Exact for polynomials of degree <= 9 on each panel.
pub fn gauss_legendre(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        128.0 / 225.0,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let n = panels.max(1);
    let step = (b - a) / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let mid = a + (i as f64 + 0.5) * step;
        let half = 0.5 * step;
        for (x, w) in X.iter().zip(W.iter()) {
            sum += w * f(mid + half * x) * half;
        }
    }
    sum
}
