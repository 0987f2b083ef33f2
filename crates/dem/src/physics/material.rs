//! Materials, pair properties and the contact parameters derived from them
//! (section 1 of the physics reference).

use crate::gpu::types::PairParams;

/// An elastic solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// kg/m3
    pub density: f64,
    /// Pa
    pub shear_modulus: f64,
    pub poisson_ratio: f64,
}

impl Material {
    /// E = 2 G (1 + nu)
    pub fn youngs_modulus(&self) -> f64 {
        2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)
    }
}

/// What two materials do when they touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// coefficient of restitution, in (0, 1]
    pub restitution: f64,
    /// Coulomb friction coefficient
    pub static_friction: f64,
    /// rolling friction coefficient
    pub rolling_friction: f64,
}

/// 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j
pub fn effective_youngs(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus()
        + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus())
}

/// 1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j
pub fn effective_shear(a: &Material, b: &Material) -> f64 {
    1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus + (2.0 - b.poisson_ratio) / b.shear_modulus)
}

/// beta = ln(e) / sqrt(ln(e)^2 + pi^2), negative for e < 1.
pub fn damping_ratio(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// The derived constants of one pair, in f64 (the CPU mirror uses these).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    pub e_star: f64,
    pub g_star: f64,
    /// 2 sqrt(5/6) (-beta)
    pub damping: f64,
    pub static_friction: f64,
    pub rolling_friction: f64,
}

impl ContactParams {
    pub fn new(a: &Material, b: &Material, i: &Interaction) -> Self {
        Self {
            e_star: effective_youngs(a, b),
            g_star: effective_shear(a, b),
            damping: 2.0 * (5.0f64 / 6.0).sqrt() * -damping_ratio(i.restitution),
            static_friction: i.static_friction,
            rolling_friction: i.rolling_friction,
        }
    }

    pub fn to_gpu(&self) -> PairParams {
        PairParams {
            e_star: self.e_star as f32,
            g_star: self.g_star as f32,
            damping: self.damping as f32,
            static_friction: self.static_friction as f32,
            rolling_friction: self.rolling_friction as f32,
            ..Default::default()
        }
    }
}

/// The n x n table of pair parameters (row-major, symmetric), for particle
/// and wall materials alike. `interaction(a, b)` gives None for a pair that
/// never touches; its entry is zero.
pub fn pair_table(
    materials: &[Material],
    interaction: impl Fn(usize, usize) -> Option<Interaction>,
) -> Vec<ContactParams> {
    let n = materials.len();
    let zero = ContactParams {
        e_star: 0.0,
        g_star: 0.0,
        damping: 0.0,
        static_friction: 0.0,
        rolling_friction: 0.0,
    };
    let mut table = vec![zero; n * n];
    for a in 0..n {
        for b in 0..n {
            // Both orders from the same (min, max) evaluation: the table is exactly symmetric.
            let (lo, hi) = (a.min(b), a.max(b));
            if let Some(i) = interaction(lo, hi) {
                table[a * n + b] = ContactParams::new(&materials[lo], &materials[hi], &i);
            }
        }
    }
    table
}

/// Rayleigh time T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766).
pub fn rayleigh_time(radius: f64, m: &Material) -> f64 {
    std::f64::consts::PI * radius * (m.density / m.shear_modulus).sqrt()
        / (0.1631 * m.poisson_ratio + 0.8766)
}

/// Closed-form Hertz impact (elastic, normal) at approach speed `v`.
#[derive(Clone, Copy, Debug)]
pub struct HertzImpact {
    pub duration: f64,
    pub max_overlap: f64,
    pub max_force: f64,
}

/// t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5); delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5);
/// F_max = 4/3 E* sqrt(R*) delta_max^(3/2).
pub fn hertz_impact(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> HertzImpact {
    let duration = 2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2);
    let max_overlap = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let max_force = 4.0 / 3.0 * e_star * r_eff.sqrt() * max_overlap.powf(1.5);
    HertzImpact {
        duration,
        max_overlap,
        max_force,
    }
}

/// Mass of a solid sphere.
pub fn sphere_mass(radius: f64, density: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * density
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORE: Material = Material {
        density: 3940.0,
        shear_modulus: 5e7,
        poisson_ratio: 0.25,
    };

    #[test]
    fn rayleigh_time_of_the_papers_ore() {
        // Reference section 3: T_R = 9.1e-5 s at R = 3 mm.
        let t = rayleigh_time(0.003, &ORE);
        assert!((t - 9.1e-5).abs() < 0.05e-5, "T_R = {t}");
    }

    #[test]
    fn damping_ratio_limits() {
        assert!(damping_ratio(1.0).abs() < 1e-15);
        assert!(damping_ratio(0.5) < 0.0);
        // e = 0.5: ln 0.5 / sqrt(ln^2 0.5 + pi^2) = -0.2155
        assert!((damping_ratio(0.5) + 0.21545).abs() < 1e-4);
    }

    #[test]
    fn effective_moduli_of_identical_materials() {
        let e = effective_youngs(&ORE, &ORE);
        assert!((e - ORE.youngs_modulus() / (2.0 * (1.0 - 0.0625))).abs() / e < 1e-12);
        let g = effective_shear(&ORE, &ORE);
        assert!((g - ORE.shear_modulus / (2.0 * (2.0 - 0.25))).abs() / g < 1e-12);
    }

    /// Ore on steel, by hand: E = 2G(1 + nu) gives 1.25e8 and 2.6e10 Pa, so
    /// 1/E* = 0.9375/1.25e8 + 0.91/2.6e10 and E* = 1.32714e8 Pa;
    /// 1/G* = 1.75/5e7 + 1.7/1e10 and G* = 2.84333e7 Pa. The impact of a 3 mm
    /// ore sphere at 0.5 m/s on steel (reference section 3, with m* = m, R* =
    /// R): t_c = 2.7107e-4 s, delta_max = 4.6021e-5 m, F_max = 3.0258 N.
    #[test]
    fn effective_moduli_and_impact_of_ore_on_steel() {
        let steel = Material {
            density: 7850.0,
            shear_modulus: 1e10,
            poisson_ratio: 0.3,
        };
        let e = effective_youngs(&ORE, &steel);
        assert!((e - 1.32714e8).abs() / 1.32714e8 < 1e-5, "E* = {e}");
        assert!((effective_youngs(&steel, &ORE) - e).abs() < 1e-6 * e);
        let g = effective_shear(&ORE, &steel);
        assert!((g - 2.84333e7).abs() / 2.84333e7 < 1e-5, "G* = {g}");
        let h = hertz_impact(sphere_mass(0.003, ORE.density), 0.003, e, 0.5);
        assert!(
            (h.duration - 2.7107e-4).abs() / 2.7107e-4 < 1e-3,
            "t_c = {}",
            h.duration
        );
        assert!(
            (h.max_overlap - 4.6021e-5).abs() / 4.6021e-5 < 1e-3,
            "delta = {}",
            h.max_overlap
        );
        assert!(
            (h.max_force - 3.0258).abs() / 3.0258 < 1e-3,
            "F = {}",
            h.max_force
        );
    }

    #[test]
    fn pair_table_is_symmetric() {
        let steel = Material {
            density: 7850.0,
            shear_modulus: 1e10,
            poisson_ratio: 0.3,
        };
        let t = pair_table(&[ORE, steel], |a, b| {
            Some(Interaction {
                restitution: 0.5,
                static_friction: if a == b { 0.9 } else { 0.4 },
                rolling_friction: 0.1,
            })
        });
        assert_eq!(t[1], t[2]);
        assert_eq!(t[0].static_friction, 0.9);
        assert_eq!(t[1].static_friction, 0.4);
    }
}
