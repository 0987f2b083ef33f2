// The contact law as pure functions of a pair's parameters (LAMMPS GRANULAR
// style). Mirrored in f64 by src/physics/contact.rs; keep the two in step.
//
// Conventions: body i is the one computing; n points from the partner to i;
// v_rel is the velocity of i's contact point relative to the partner's;
// overlap > 0 in contact. Every expression is odd in (n, v_rel, history), so
// the partner's evaluation of the same pair gives exactly the opposite force.

struct HertzMindlin {
    // force on i
    force: vec3<f32>,
    // total normal force (elastic + damping; negative near the end of a damped impact)
    normal_force: f32,
    // updated tangential displacement history
    tangential: vec3<f32>,
    // normal stiffness S_n, for the rolling spring
    normal_stiffness: f32,
}

// Keep a history vector in the current tangent plane without changing its length.
fn project_tangent(h: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let p = h - dot(h, n) * n;
    let lp = length(p);
    if (lp > 0.0) {
        return p * (length(h) / lp);
    }
    return p;
}

fn hertz_mindlin(
    pp: PairParams,
    n: vec3<f32>,
    overlap: f32,
    r_eff: f32,
    m_eff: f32,
    v_rel: vec3<f32>,
    history: vec3<f32>,
    dt: f32,
) -> HertzMindlin {
    let sqrt_rd = sqrt(r_eff * overlap);
    let s_n = 2.0 * pp.e_star * sqrt_rd;
    let s_t = 8.0 * pp.g_star * sqrt_rd;
    let v_n = dot(v_rel, n);
    let v_t = v_rel - v_n * n;
    // 4/3 E* sqrt(R*) delta^(3/2) = 2/3 S_n delta. The total is not clamped at
    // zero, so the coefficient of restitution equals the input exactly.
    let f_n = (2.0 / 3.0) * s_n * overlap - pp.damping * sqrt(s_n * m_eff) * v_n;
    var disp = project_tangent(history, n) + v_t * dt;
    var f_t = -s_t * disp - pp.damping * sqrt(s_t * m_eff) * v_t;
    let limit = pp.static_friction * max(f_n, 0.0);
    let ft_len = length(f_t);
    if (ft_len > limit) {
        // Sliding: the force sits on the Coulomb limit and the spring is
        // truncated so that S_t |delta_t| = mu_s F_n.
        f_t = f_t * (limit / ft_len);
        let d_len = length(disp);
        if (d_len > 0.0) {
            disp = disp * (limit / (s_t * d_len));
        }
    }
    return HertzMindlin(f_n * n + f_t, f_n, disp, s_n);
}

// The constant directional torque's magnitude, mu_r F_n R_i, with i's own
// lever arm R_i (EDEM's standard rolling friction, type A). The contact
// kernels sum it per particle (with the partners' spins it is taken against:
// rolling_load.wgsl), and the integrators apply it without letting it reverse
// the spin it brakes (the model otherwise chatters about zero).
fn rolling_constant_torque(mu_r: f32, normal_force: f32, lever: f32) -> f32 {
    return mu_r * max(normal_force, 0.0) * lever;
}

// Elastic-plastic spring-dashpot rolling resistance (Ai et al. 2011, model C,
// without the viscous term): a rolling spring k_r = 2.25 S_n mu_r^2 R*^2 on
// the relative rotation, its moment capped at mu_r R* F_n. Returns the
// updated moment, which is also the torque on i.
fn rolling_epsd(
    mu_r: f32,
    normal_force: f32,
    normal_stiffness: f32,
    r_eff: f32,
    n: vec3<f32>,
    omega_rel: vec3<f32>,
    moment_in: vec3<f32>,
    dt: f32,
) -> vec3<f32> {
    let k_r = 2.25 * normal_stiffness * mu_r * mu_r * r_eff * r_eff;
    let w_roll = omega_rel - dot(omega_rel, n) * n;
    var m = project_tangent(moment_in, n) - k_r * w_roll * dt;
    let limit = mu_r * r_eff * max(normal_force, 0.0);
    let lm = length(m);
    if (lm > limit) {
        m = m * (limit / lm);
    }
    return m;
}

// LIGGGHTS 3.8's constant directional torque (`rolling_friction cdt`): per
// contact, mu_r times the elastic normal force times the lever, along that
// contact's own spin relative to the partner, less its torsional part (so a
// spin partly about the normal is braked by less than the full torque). The
// torque on i; applied as it is, without a cap at the spin's stopping, as
// LIGGGHTS applies it.
fn rolling_cdt(mu_r: f32, elastic_normal_force: f32, lever: f32, n: vec3<f32>, omega_rel: vec3<f32>) -> vec3<f32> {
    let w = length(omega_rel);
    if (w > 0.0) {
        let t = omega_rel * (mu_r * max(elastic_normal_force, 0.0) * lever / w);
        return dot(t, n) * n - t;
    }
    return vec3<f32>(0.0);
}

// p less its closest point of triangle (a, b, c) (Ericson, Real-Time
// Collision Detection, 5.1.5, the same regions), formed from differences
// to the triangle's corners, so that a contact's gap is never the
// difference of two points rounded at their coordinates' size: on a face,
// the normal times p's height above it (the barycentric sum loses the
// digits of a slender facet's face distance in f32; tests/walls.rs, the
// fillet test). Works for any triangle orientation (two-sided walls).
fn triangle_offset(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) {
        return ap;
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) {
        return bp;
    }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        return ap - ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) {
        return cp;
    }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        return ap - ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        return bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let n = normalize(cross(ab, ac));
    return n * dot(ap, n);
}

// Closest point of triangle (a, b, c) to p.
fn closest_point_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    return p - triangle_offset(p, a, b, c);
}
