//! f64 mirror of `shaders/shared/contact_law.wgsl`, same names and steps.
//! Tests drive it against closed forms and against the GPU (tests/friction.rs).

use super::material::ContactParams;
use glam::DVec3;

#[derive(Clone, Copy, Debug)]
pub struct HertzMindlin {
    pub force: DVec3,
    pub normal_force: f64,
    pub tangential: DVec3,
    pub normal_stiffness: f64,
}

pub fn project_tangent(h: DVec3, n: DVec3) -> DVec3 {
    let p = h - h.dot(n) * n;
    let lp = p.length();
    if lp > 0.0 { p * (h.length() / lp) } else { p }
}

/// See the WGSL for the conventions: n from the partner to i, v_rel of i's
/// contact point relative to the partner's, overlap > 0 in contact.
#[allow(clippy::too_many_arguments)]
pub fn hertz_mindlin(
    pp: &ContactParams,
    n: DVec3,
    overlap: f64,
    r_eff: f64,
    m_eff: f64,
    v_rel: DVec3,
    history: DVec3,
    dt: f64,
) -> HertzMindlin {
    let sqrt_rd = (r_eff * overlap).sqrt();
    let s_n = 2.0 * pp.e_star * sqrt_rd;
    let s_t = 8.0 * pp.g_star * sqrt_rd;
    let v_n = v_rel.dot(n);
    let v_t = v_rel - v_n * n;
    let f_n = (2.0 / 3.0) * s_n * overlap - pp.damping * (s_n * m_eff).sqrt() * v_n;
    let mut disp = project_tangent(history, n) + v_t * dt;
    let mut f_t = -s_t * disp - pp.damping * (s_t * m_eff).sqrt() * v_t;
    let limit = pp.static_friction * f_n.max(0.0);
    let ft_len = f_t.length();
    if ft_len > limit {
        f_t *= limit / ft_len;
        let d_len = disp.length();
        if d_len > 0.0 {
            disp *= limit / (s_t * d_len);
        }
    }
    HertzMindlin {
        force: f_n * n + f_t,
        normal_force: f_n,
        tangential: disp,
        normal_stiffness: s_n,
    }
}

pub fn rolling_constant_torque(mu_r: f64, normal_force: f64, lever: f64) -> f64 {
    mu_r * normal_force.max(0.0) * lever
}

#[allow(clippy::too_many_arguments)]
pub fn rolling_epsd(
    mu_r: f64,
    normal_force: f64,
    normal_stiffness: f64,
    r_eff: f64,
    n: DVec3,
    omega_rel: DVec3,
    moment_in: DVec3,
    dt: f64,
) -> DVec3 {
    let k_r = 2.25 * normal_stiffness * mu_r * mu_r * r_eff * r_eff;
    let w_roll = omega_rel - omega_rel.dot(n) * n;
    let mut m = project_tangent(moment_in, n) - k_r * w_roll * dt;
    let limit = mu_r * r_eff * normal_force.max(0.0);
    let lm = m.length();
    if lm > limit {
        m *= limit / lm;
    }
    m
}

/// LIGGGHTS 3.8's constant directional torque (`rolling_friction cdt`), the
/// torque on i: `mu_r F_n lever` along the contact's spin relative to the
/// partner, less its part along the normal `n`. `elastic_normal_force` is
/// the Hertz spring's part alone (LIGGGHTS' `kn deltan`); the lever is the
/// effective radius for a pair, `R - overlap/2` against a wall.
pub fn rolling_cdt(
    mu_r: f64,
    elastic_normal_force: f64,
    lever: f64,
    n: DVec3,
    omega_rel: DVec3,
) -> DVec3 {
    let w = omega_rel.length();
    if w > 0.0 {
        let t = omega_rel * (mu_r * elastic_normal_force.max(0.0) * lever / w);
        return t.dot(n) * n - t;
    }
    DVec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::material::{
        ContactParams, Interaction, Material, hertz_impact, sphere_mass,
    };

    fn params(e: f64) -> ContactParams {
        let ore = Material {
            density: 3940.0,
            shear_modulus: 5e7,
            poisson_ratio: 0.25,
        };
        ContactParams::new(
            &ore,
            &ore,
            &Interaction {
                restitution: e,
                static_friction: 0.5,
                rolling_friction: 0.0,
            },
        )
    }

    /// Integrate a head-on impact of two spheres with the mirror (f64,
    /// velocity Verlet-free semi-implicit Euler as on the GPU) and return the
    /// rebound ratio and peak force.
    fn impact(pp: &ContactParams, v0: f64) -> (f64, f64) {
        let r = 0.003;
        let m = sphere_mass(r, 3940.0);
        let m_eff = m / 2.0;
        let r_eff = r / 2.0;
        let t_c = hertz_impact(m_eff, r_eff, pp.e_star, v0).duration;
        let dt = t_c / 2000.0;
        // relative coordinate: overlap grows at the approach speed
        let (mut overlap, mut v_app, mut peak) = (0.0f64, v0, 0.0f64);
        loop {
            let f = if overlap > 0.0 {
                hertz_mindlin(
                    pp,
                    DVec3::Z,
                    overlap,
                    r_eff,
                    m_eff,
                    DVec3::Z * -v_app,
                    DVec3::ZERO,
                    dt,
                )
                .normal_force
            } else {
                0.0
            };
            peak = peak.max(f);
            v_app -= f / m_eff * dt;
            overlap += v_app * dt;
            if overlap <= 0.0 && v_app < 0.0 {
                return (-v_app / v0, peak);
            }
        }
    }

    #[test]
    fn restitution_equals_the_input_at_two_speeds() {
        for e in [0.3, 0.5, 0.9] {
            for v in [0.1, 2.0] {
                let (ratio, _) = impact(&params(e), v);
                assert!(
                    (ratio - e).abs() < 2e-3,
                    "e = {e}, v = {v}: rebound ratio {ratio}"
                );
            }
        }
    }

    #[test]
    fn elastic_peak_force_matches_hertz() {
        let pp = params(1.0);
        let (ratio, peak) = impact(&pp, 1.0);
        let r = 0.003;
        let m = sphere_mass(r, 3940.0);
        let h = hertz_impact(m / 2.0, r / 2.0, pp.e_star, 1.0);
        assert!((ratio - 1.0).abs() < 1e-3);
        assert!(
            (peak - h.max_force).abs() / h.max_force < 0.01,
            "{peak} vs {}",
            h.max_force
        );
    }

    #[test]
    fn friction_saturates_at_the_coulomb_limit() {
        let pp = params(0.5);
        let c = hertz_mindlin(
            &pp,
            DVec3::Z,
            1e-5,
            0.0015,
            1e-3,
            DVec3::X,
            DVec3::X * 1.0,
            1e-5,
        );
        let ft = c.force - c.force.dot(DVec3::Z) * DVec3::Z;
        assert!((ft.length() - 0.5 * c.normal_force).abs() < 1e-9 * c.normal_force);
        let s_t = 8.0 * pp.g_star * (0.0015f64 * 1e-5).sqrt();
        assert!((s_t * c.tangential.length() - 0.5 * c.normal_force).abs() < 1e-9 * c.normal_force);
    }

    #[test]
    fn the_pair_law_is_antisymmetric() {
        let pp = params(0.5);
        let n = DVec3::new(0.3, -0.4, 0.866).normalize();
        let v = DVec3::new(0.2, 0.1, -0.3);
        let h = DVec3::new(1e-6, 2e-6, 0.0);
        let a = hertz_mindlin(&pp, n, 2e-5, 0.0015, 1e-3, v, h, 1e-5);
        let b = hertz_mindlin(&pp, -n, 2e-5, 0.0015, 1e-3, -v, -h, 1e-5);
        assert_eq!(a.force, -b.force);
        assert_eq!(a.tangential, -b.tangential);
    }

    /// cdt's closed forms: a pure rolling spin gets the full torque against
    /// it; a pure torsion (spin about the normal) none; a mixed spin the
    /// full torque scaled by the rolling part's share of the spin, in the
    /// tangent plane; no spin, no torque; the partner's evaluation (n and
    /// the relative spin reversed) the opposite torque.
    #[test]
    fn cdt_torque_closed_forms() {
        let (mu_r, f_n, lever) = (0.3, 2.0, 0.003);
        let full = mu_r * f_n * lever;
        let n = DVec3::Z;
        let t = rolling_cdt(mu_r, f_n, lever, n, DVec3::new(5.0, 0.0, 0.0));
        assert!((t - DVec3::new(-full, 0.0, 0.0)).length() < 1e-15);
        // independent of the spin's magnitude
        let t_slow = rolling_cdt(mu_r, f_n, lever, n, DVec3::new(1e-3, 0.0, 0.0));
        assert!((t_slow - t).length() < 1e-15);
        assert_eq!(
            rolling_cdt(mu_r, f_n, lever, n, DVec3::new(0.0, 0.0, 7.0)),
            DVec3::ZERO
        );
        let mixed = rolling_cdt(mu_r, f_n, lever, n, DVec3::new(3.0, 0.0, 4.0));
        assert!((mixed - DVec3::new(-0.6 * full, 0.0, 0.0)).length() < 1e-15);
        assert!(mixed.dot(n).abs() < 1e-18);
        assert_eq!(rolling_cdt(mu_r, f_n, lever, n, DVec3::ZERO), DVec3::ZERO);
        // a tension (negative spring force) gives no torque
        assert_eq!(rolling_cdt(mu_r, -1.0, lever, n, DVec3::X), DVec3::ZERO);
        let n = DVec3::new(0.3, -0.4, 0.866).normalize();
        let w = DVec3::new(2.0, -1.0, 0.5);
        let a = rolling_cdt(mu_r, f_n, lever, n, w);
        let b = rolling_cdt(mu_r, f_n, lever, -n, -w);
        assert_eq!(a, -b);
        // against the rolling part of the spin, of magnitude full * |w_t| / |w|
        let w_t = w - w.dot(n) * n;
        assert!((a.length() - full * w_t.length() / w.length()).abs() < 1e-15);
        assert!((a.normalize() + w_t.normalize()).length() < 1e-12);
    }
}
