use super::*;
use glam::{DMat3, DQuat, DVec3};
use std::f64::consts::PI;
use std::f64::consts::TAU;

/// Documented accuracy of the column integration at DEFAULT_RESOLUTION
/// (relative; measured errors are ~10x smaller, see DEFAULT_RESOLUTION).
const MP_TOL: f64 = 1e-4;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn mat_rel(a: DMat3, b: DMat3) -> f64 {
    let d = (a - b).to_cols_array();
    let n = b.to_cols_array();
    let dn = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let bn = n.iter().map(|x| x * x).sum::<f64>().sqrt();
    dn / bn
}

fn sphere(offset: [f64; 3], r: f64) -> ComponentSphere {
    ComponentSphere {
        offset_m: offset,
        radius_m: r,
    }
}

fn template(name: &str, spheres: Vec<ComponentSphere>) -> ClumpTemplate {
    ClumpTemplate {
        name: name.into(),
        spheres,
    }
}

/// An irregular four-sphere fragment with three clearly distinct principal moments.
fn irregular() -> ClumpTemplate {
    template(
        "irregular",
        vec![
            sphere([0.0, 0.0, 0.0], 1.0),
            sphere([1.3, 0.0, 0.0], 0.8),
            sphere([0.0, 1.0, 0.0], 0.6),
            sphere([0.2, 0.3, 0.9], 0.5),
        ],
    )
}

/// 5-point Gauss-Legendre on [a, b] split into `n` panels; exact for the
/// piecewise polynomials (degree <= 4) used below.
fn gauss(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let h = (b - a) / n as f64;
    (0..n)
        .map(|k| {
            let m = a + (k as f64 + 0.5) * h;
            X.iter()
                .zip(W)
                .map(|(x, w)| w * f(m + 0.5 * h * x))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// Union of two equal spheres (radius r, centres at +-d/2 on an axis), by
/// 1D slice integration along the axis, independent of the 3D method: each
/// slice is a disc of radius rho(s), rho^2 = max over the spheres of
/// r^2 - (s - c)^2. Returns (volume, I_axis, I_perp about the CoM).
fn two_sphere_union(r: f64, d: f64) -> (f64, f64, f64) {
    let rho2 = |s: f64| {
        let a = r * r - (s - 0.5 * d).powi(2);
        let b = r * r - (s + 0.5 * d).powi(2);
        a.max(b).max(0.0)
    };
    let l = 0.5 * d + r;
    // The integrands are polynomial on [-l, 0] and [0, l] (kink at s = 0).
    let int = |f: &dyn Fn(f64) -> f64| gauss(f, -l, 0.0, 4) + gauss(f, 0.0, l, 4);
    let v = int(&|s| PI * rho2(s));
    let i_axis = int(&|s| 0.5 * PI * rho2(s).powi(2));
    let i_perp = int(&|s| 0.25 * PI * rho2(s).powi(2) + PI * rho2(s) * s * s);
    (v, i_axis, i_perp)
}

// ---------------------------------------------------------------------------
// Mass properties
// ---------------------------------------------------------------------------

#[test]
fn two_sphere_union_matches_closed_form() {
    let (r, d) = (1.0, 1.2);
    let (v, i_axis, i_perp) = two_sphere_union(r, d);
    // The 1D reference itself against the lens formula (exact to rounding).
    let v_lens = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens_volume(r, d);
    assert!(rel(v, v_lens) < 1e-12, "1D reference {v} vs lens {v_lens}");

    let axes = [
        DVec3::X,
        DVec3::new(0.3, -0.5, 0.8).normalize(),
        DVec3::new(1.0, 1.0, 1.0).normalize(),
    ];
    for a in axes {
        let c = DVec3::new(0.7, -1.1, 2.3);
        let t = template(
            "pair-test",
            vec![
                sphere((c + 0.5 * d * a).to_array(), r),
                sphere((c - 0.5 * d * a).to_array(), r),
            ],
        );
        let mp = t.mass_properties(DEFAULT_RESOLUTION).expect("valid");
        let aat = DMat3::from_cols(a * a.x, a * a.y, a * a.z);
        let expected = aat * i_axis + (DMat3::IDENTITY - aat) * i_perp;
        let ev = rel(mp.volume_m3, v);
        let ei = mat_rel(mp.inertia_m5, expected);
        let ec = (mp.center_of_mass_m - c).length() / r;
        log::info!("pair axis {a:?}: volume err {ev:.2e}, inertia err {ei:.2e}, com err {ec:.2e}");
        // Tolerance: the documented accuracy MP_TOL (relative) for volume and inertia.
        assert!(ev < MP_TOL, "volume rel err {ev:.3e} for axis {a:?}");
        assert!(ei < MP_TOL, "inertia rel err {ei:.3e} for axis {a:?}");
        assert!(ec < MP_TOL, "com err {ec:.3e} for axis {a:?}");
        // Principal moments: I_perp, I_perp, I_axis (I_axis < I_perp for a pair).
        assert!(i_axis < i_perp);
        let pm = mp.principal_moments_m5;
        assert!(
            rel(pm.x, i_axis) < MP_TOL && rel(pm.z, i_perp) < MP_TOL,
            "{pm:?}"
        );
        // Body x axis is the symmetry axis.
        assert!((mp.principal_axes * DVec3::X).dot(a).abs() > 1.0 - 1e-8);
    }
}

#[test]
fn accuracy_improves_with_resolution() {
    // Guards against a method that is only accidentally right at one resolution.
    let (r, d) = (1.0, 1.2);
    let (v, _, i_perp) = two_sphere_union(r, d);
    let t = template(
        "pair",
        vec![sphere([0.6, 0.0, 0.0], r), sphere([-0.6, 0.0, 0.0], r)],
    );
    let err = |n| {
        let mp = t.mass_properties(n).expect("valid");
        (rel(mp.volume_m3, v), rel(mp.principal_moments_m5.z, i_perp))
    };
    let (v32, i32) = err(32);
    let (v256, i256) = err(256);
    log::info!("res 32: {v32:.2e} {i32:.2e}; res 256: {v256:.2e} {i256:.2e}");
    assert!(v256 < v32 && i256 < i32);
    // Still within 0.5 % at a coarse 32 x 32 grid.
    assert!(v32 < 5e-3 && i32 < 5e-3);
}

#[test]
fn single_sphere_is_exact() {
    let r = 0.7;
    let t = template("ball", vec![sphere([1.0, 2.0, 3.0], r)]);
    let mp = t.mass_properties(DEFAULT_RESOLUTION).expect("valid");
    let v = 4.0 / 3.0 * PI * r.powi(3);
    // Exact closed form: tolerances are rounding only.
    assert!(rel(mp.volume_m3, v) < 1e-15);
    assert!(rel(mp.principal_moments_m5.x, 0.4 * v * r * r) < 1e-15);
    assert!(rel(mp.principal_moments_m5.z, 0.4 * v * r * r) < 1e-15);
    assert_eq!(mp.center_of_mass_m, DVec3::new(1.0, 2.0, 3.0));
    assert!(rel(mp.equivalent_radius(), r) < 1e-15);
    assert!(rel(mp.bounding_radius(), r) < 1e-15);
}

#[test]
fn rigid_motion_of_template_keeps_principal_moments() {
    let t = irregular();
    let mp = t.mass_properties(DEFAULT_RESOLUTION).expect("valid");
    let rot = DQuat::from_axis_angle(DVec3::new(0.2, 0.9, -0.4).normalize(), 1.1);
    let shift = DVec3::new(-3.0, 0.5, 7.0);
    let moved = template(
        "moved",
        t.spheres
            .iter()
            .map(|s| sphere((rot * s.centre() + shift).to_array(), s.radius_m))
            .collect(),
    );
    let mq = moved.mass_properties(DEFAULT_RESOLUTION).expect("valid");
    for k in 0..3 {
        let e = rel(mq.principal_moments_m5[k], mp.principal_moments_m5[k]);
        // Different grid alignment: both within MP_TOL of the truth.
        log::info!("rotated moment {k}: rel diff {e:.2e}");
        assert!(e < 2.0 * MP_TOL, "moment {k}: rel diff {e:.2e}");
        // Principal axes rotate with the template (up to sign).
        let a = rot * (mp.principal_axes * DVec3::AXES[k]);
        let b = mq.principal_axes * DVec3::AXES[k];
        assert!(a.dot(b).abs() > 1.0 - 1e-6, "axis {k}: {a:?} vs {b:?}");
    }
    let com = rot * mp.center_of_mass_m + shift;
    assert!(
        (mq.center_of_mass_m - com).length() < MP_TOL,
        "{:?}",
        mq.center_of_mass_m - com
    );
    assert!(rel(mq.volume_m3, mp.volume_m3) < 2.0 * MP_TOL);
}

#[test]
fn principal_frame_is_sorted_right_handed_and_diagonalises() {
    let t = irregular();
    let t0 = std::time::Instant::now();
    let mp = t.mass_properties(DEFAULT_RESOLUTION).expect("valid");
    log::info!("mass_properties(512), 4 spheres: {:?}", t0.elapsed());
    let pm = mp.principal_moments_m5;
    assert!(pm.x < pm.y && pm.y < pm.z, "{pm:?}");
    // Distinct by more than 5 % (used as the asymmetric body below).
    assert!(pm.y / pm.x > 1.05 && pm.z / pm.y > 1.05, "{pm:?}");
    let r = DMat3::from_quat(mp.principal_axes);
    assert!((r.determinant() - 1.0).abs() < 1e-12);
    let d = r.transpose() * mp.inertia_m5 * r;
    let diag = DMat3::from_diagonal(pm);
    assert!(mat_rel(d, diag) < 1e-12, "{d:?}");
    // Jacobi on a dense matrix with known spectrum.
    let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.3, -1.2, 2.0);
    let m = DMat3::from_quat(q)
        * DMat3::from_diagonal(DVec3::new(5.0, 1.0, 3.0))
        * DMat3::from_quat(q).transpose();
    let (ev, axes) = principal_frame(m);
    assert!((ev - DVec3::new(1.0, 3.0, 5.0)).abs().max_element() < 1e-13);
    let ra = DMat3::from_quat(axes);
    assert!(mat_rel(ra.transpose() * m * ra, DMat3::from_diagonal(ev)) < 1e-14);
}

#[test]
fn scaling_template_matches_scaled_properties() {
    let t = irregular();
    let s = 0.035;
    let a = t
        .scaled(s)
        .expect("valid")
        .mass_properties(DEFAULT_RESOLUTION)
        .expect("valid");
    let b = t
        .mass_properties(DEFAULT_RESOLUTION)
        .expect("valid")
        .scaled(s)
        .expect("valid");
    // The grid scales with the bounding box, so only rounding differs.
    assert!(rel(a.volume_m3, b.volume_m3) < 1e-12);
    assert!(mat_rel(a.inertia_m5, b.inertia_m5) < 1e-10);
    assert!((a.center_of_mass_m - b.center_of_mass_m).length() < 1e-12);
    assert!(rel(a.bounding_radius(), b.bounding_radius()) < 1e-12);
    assert!(
        rel(
            b.volume_m3,
            t.mass_properties(64).unwrap().volume_m3 * s.powi(3)
        ) < 1e-3
    );
    assert!(matches!(t.scaled(0.0), Err(ClumpError::BadScale { .. })));
    assert!(matches!(
        b.scaled(f64::NAN),
        Err(ClumpError::BadScale { .. })
    ));
}

// ---------------------------------------------------------------------------
// Library
// ---------------------------------------------------------------------------

#[test]
fn library_shapes_are_normalised() {
    for name in library_names() {
        let t = library(name).expect("listed name");
        t.validate().expect("library shapes are valid");
        let mp = t.mass_properties(DEFAULT_RESOLUTION).expect("valid");
        let e = (mp.equivalent_radius() - 1.0).abs();
        log::info!(
            "{name}: r_eq err {e:.2e}, moments {:?}, r_bound {}",
            mp.principal_moments_m5,
            mp.bounding_radius()
        );
        // Volume error MP_TOL -> equivalent-radius error MP_TOL / 3.
        assert!(
            e < MP_TOL / 3.0,
            "{name}: equivalent radius {}",
            mp.equivalent_radius()
        );
        assert!(
            mp.center_of_mass_m.length() < MP_TOL,
            "{name}: com {:?}",
            mp.center_of_mass_m
        );
        assert!(mp.bounding_radius() >= 1.0 - 1e-12, "{name}");
    }
    assert!(library("cube").is_none());
    let pm = |n: &str| {
        library(n)
            .unwrap()
            .mass_properties(DEFAULT_RESOLUTION)
            .unwrap()
            .principal_moments_m5
    };
    // Symmetries: tetra isotropic; triangle oblate (I1 = I2 < I3); elongated prolate.
    let t = pm("tetra");
    assert!(rel(t.x, t.z) < MP_TOL, "{t:?}");
    let t = pm("triangle");
    assert!(rel(t.x, t.y) < MP_TOL && t.z > 1.2 * t.y, "{t:?}");
    let t = pm("elongated");
    assert!(rel(t.y, t.z) < MP_TOL && t.x < 0.5 * t.y, "{t:?}");
    // Sphere: exact 2/5 m r^2 with r = 1.
    assert!(rel(pm("sphere").x, 0.4 * 4.0 / 3.0 * PI) < 1e-15);
}

// ---------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------

#[test]
fn validation_names_the_offending_field() {
    let e = template("empty", vec![]).validate().unwrap_err();
    assert!(matches!(e, ClumpError::NoSpheres { .. }));
    assert!(e.to_string().contains("spheres"));

    let e = template(
        "r",
        vec![sphere([0.0; 3], 1.0), sphere([1.0, 0.0, 0.0], -1.0)],
    )
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("spheres[1].radius_m"), "{e}");

    let e = template("o", vec![sphere([f64::NAN, 0.0, 0.0], 1.0)])
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("spheres[0].offset_m"), "{e}");

    // Sphere 2 is far away; 0 and 1 overlap.
    let e = template(
        "gap",
        vec![
            sphere([0.0; 3], 1.0),
            sphere([1.5, 0.0, 0.0], 1.0),
            sphere([5.0, 0.0, 0.0], 1.0),
        ],
    )
    .validate()
    .unwrap_err();
    assert_eq!(
        e,
        ClumpError::Disconnected {
            name: "gap".into(),
            index: 2
        }
    );
    assert!(e.to_string().contains("spheres[2]"), "{e}");
    // Connected through a chain, and touching counts.
    template(
        "chain",
        vec![
            sphere([0.0; 3], 1.0),
            sphere([4.0, 0.0, 0.0], 1.0),
            sphere([2.0, 0.0, 0.0], 1.0),
        ],
    )
    .validate()
    .expect("touching chain is connected");

    let e = library("pair").unwrap().mass_properties(4).unwrap_err();
    assert!(matches!(e, ClumpError::BadResolution { value: 4, .. }));
}

#[test]
fn json_round_trip_and_unknown_fields() {
    let t = library("triangle").unwrap();
    let text = serde_json::to_string(&t).unwrap();
    assert_eq!(ClumpTemplate::from_json_str(&text).unwrap(), t);
    let bad = r#"{"name":"x","spheres":[{"offset_m":[0,0,0],"radius_m":1,"colour":3}]}"#;
    let e = ClumpTemplate::from_json_str(bad).unwrap_err();
    assert!(e.to_string().contains("colour"), "{e}");
    let bad = r#"{"name":"x","spheres":[{"offset_m":[0,0,0],"radius_m":0}]}"#;
    assert!(matches!(
        ClumpTemplate::from_json_str(bad),
        Err(ClumpError::BadRadius { index: 0, .. })
    ));
}

#[test]
fn rigid_body_rejects_bad_input() {
    assert!(matches!(
        RigidBody::new(0.0, DVec3::ONE),
        Err(ClumpError::BadMass { .. })
    ));
    assert!(matches!(
        RigidBody::new(1.0, DVec3::new(1.0, 1.0, 3.0)),
        Err(ClumpError::BadInertia { .. })
    ));
    assert!(matches!(
        RigidBody::new(1.0, DVec3::new(1.0, f64::NAN, 1.0)),
        Err(ClumpError::BadInertia { .. })
    ));
    let b = RigidBody::new(1.0, DVec3::ONE).unwrap();
    let mut s = RigidState::at_rest(DVec3::ZERO);
    assert!(matches!(
        b.step(&mut s, DVec3::ZERO, DVec3::ZERO, -1e-3),
        Err(ClumpError::BadTimeStep { .. })
    ));
    assert!(matches!(
        library("pair")
            .unwrap()
            .mass_properties(64)
            .unwrap()
            .mass_kg(-1.0),
        Err(ClumpError::BadDensity { .. })
    ));
}

// ---------------------------------------------------------------------------
// Rigid-body integration
// ---------------------------------------------------------------------------

struct Run {
    energy_rel: f64,
    momentum_rel: f64,
    max_norm_err: f64,
    body_w: Vec<DVec3>,
}

/// Torque-free run; records the body angular velocity every step.
fn free_run(body: &RigidBody, w0: DVec3, q0: DQuat, dt: f64, steps: usize) -> Run {
    let mut s = RigidState {
        position: DVec3::new(1.0, 2.0, 3.0),
        velocity: DVec3::new(0.1, 0.0, -0.2),
        orientation: q0,
        angular_velocity_body: w0,
    };
    let e0 = body.kinetic_energy(&s);
    let l0 = body.angular_momentum_world(&s);
    let (mut de, mut dl, mut dn) = (0.0f64, 0.0f64, 0.0f64);
    let mut body_w = Vec::with_capacity(steps);
    for _ in 0..steps {
        body.step(&mut s, DVec3::ZERO, DVec3::ZERO, dt).unwrap();
        de = de.max(rel(body.kinetic_energy(&s), e0));
        dl = dl.max((body.angular_momentum_world(&s) - l0).length() / l0.length());
        dn = dn.max((s.orientation.length() - 1.0).abs());
        body_w.push(s.angular_velocity_body);
    }
    Run {
        energy_rel: de,
        momentum_rel: dl,
        max_norm_err: dn,
        body_w,
    }
}

#[test]
fn free_flight_conserves_energy_and_momentum() {
    let clump = ClumpBody::from_template(&irregular(), DEFAULT_RESOLUTION).unwrap();
    let body = clump.rigid_body(2700.0).unwrap();
    let q0 = DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 0.8);
    let omega = TAU; // one rotation per second
    let steps_per_rotation = 2000; // w dt = 3.1e-3 rad
    let rotations = 60;
    let dt = 1.0 / steps_per_rotation as f64;
    for (label, w0) in [
        ("major", DVec3::new(0.05, 0.08, 1.0)),
        ("minor", DVec3::new(1.0, 0.08, 0.05)),
    ] {
        let r = free_run(
            &body,
            w0.normalize() * omega,
            q0,
            dt,
            steps_per_rotation * rotations,
        );
        log::info!(
            "{label}: energy {:.2e}, momentum {:.2e}, |q| {:.2e}",
            r.energy_rel,
            r.momentum_rel,
            r.max_norm_err
        );
        // Tolerances: energy 1e-6 relative (bounded O((w dt)^2) oscillation),
        // world angular momentum 1e-10 (exact up to rounding), |q| = 1 to 1e-12.
        assert!(
            r.energy_rel < 1e-6,
            "{label}: energy drift {:.3e}",
            r.energy_rel
        );
        assert!(
            r.momentum_rel < 1e-10,
            "{label}: L drift {:.3e}",
            r.momentum_rel
        );
        assert!(
            r.max_norm_err < 1e-12,
            "{label}: |q| err {:.3e}",
            r.max_norm_err
        );
    }
}

#[test]
fn translation_is_symplectic_euler() {
    let body = RigidBody::new(2.0, DVec3::ONE).unwrap();
    let mut s = RigidState::at_rest(DVec3::ZERO);
    let f = DVec3::new(0.0, 0.0, -19.62); // g = 9.81 on 2 kg
    let dt = 0.01;
    for _ in 0..100 {
        body.step(&mut s, f, DVec3::ZERO, dt).unwrap();
    }
    // v_n = n a dt, x_n = a dt^2 n (n + 1) / 2 for v += a dt; x += v dt.
    let a = -9.81;
    assert!((s.velocity.z - 100.0 * a * dt).abs() < 1e-12);
    assert!((s.position.z - a * dt * dt * 100.0 * 101.0 / 2.0).abs() < 1e-12);
    // A constant torque on a sphere-like body: L = tau t exactly.
    let tau = DVec3::new(0.3, -0.1, 0.2);
    let mut s = RigidState::at_rest(DVec3::ZERO);
    for _ in 0..100 {
        body.step(&mut s, DVec3::ZERO, tau, dt).unwrap();
    }
    assert!((body.angular_momentum_world(&s) - tau * 1.0).length() < 1e-12);
}

fn flips(w: &[DVec3], k: usize) -> Option<usize> {
    let s0 = w[0][k].signum();
    w.iter().position(|v| v[k].signum() != s0)
}

#[test]
fn intermediate_axis_is_unstable_major_and_minor_are_stable() {
    let inertia = DVec3::new(1.0, 2.0, 3.0);
    let body = RigidBody::new(1.0, inertia).unwrap();
    let omega = TAU;
    let eps: f64 = 1e-3;
    let dt = 1e-3;
    // Linear growth rate of a perturbation about axis 2.
    let lambda = omega
        * ((inertia.y - inertia.x) * (inertia.z - inertia.y) / (inertia.x * inertia.z)).sqrt();
    // Bound: the perturbation reaches O(1) after ~ln(1/eps)/lambda; allow 2x margin.
    let t_bound = 2.0 * (16.0 / eps).ln() / lambda;
    let steps = (t_bound / dt) as usize;
    let r = free_run(
        &body,
        DVec3::new(eps, 1.0, eps) * omega,
        DQuat::IDENTITY,
        dt,
        steps,
    );
    let flip = flips(&r.body_w, 1);
    log::info!(
        "intermediate flip after {:?} s (bound {t_bound:.2} s)",
        flip.map(|n| n as f64 * dt)
    );
    assert!(
        flip.is_some(),
        "no flip about the intermediate axis within {t_bound} s"
    );

    for (k, w0) in [
        (0, DVec3::new(1.0, eps, eps)),
        (2, DVec3::new(eps, eps, 1.0)),
    ] {
        let r = free_run(&body, w0 * omega, DQuat::IDENTITY, dt, steps);
        assert!(flips(&r.body_w, k).is_none(), "axis {k} flipped");
        // Deviation stays of the order of the perturbation (bound 10 eps).
        let dev = r
            .body_w
            .iter()
            .map(|w| {
                let mut p = *w;
                p[k] = 0.0;
                p.length() / omega
            })
            .fold(0.0, f64::max);
        assert!(dev < 10.0 * eps, "axis {k}: deviation {dev:.2e}");
    }
}

#[test]
fn symmetric_top_precession_rate() {
    let inertia = DVec3::new(1.0, 1.0, 1.6);
    let body = RigidBody::new(1.0, inertia).unwrap();
    let w3 = TAU;
    let dt = 1e-3;
    let steps = 20_000; // 20 s, 6 precession periods
    let r = free_run(&body, DVec3::new(0.4, 0.0, w3), DQuat::IDENTITY, dt, steps);
    // Unwrapped phase of (w1, w2).
    let mut phase = 0.0;
    let mut prev = 0.0f64;
    for w in &r.body_w {
        let a = w.y.atan2(w.x);
        let mut d = a - prev;
        while d > PI {
            d -= TAU;
        }
        while d < -PI {
            d += TAU;
        }
        phase += d;
        prev = a;
    }
    let measured = phase / (steps as f64 * dt);
    let analytic = (inertia.z - inertia.x) / inertia.x * w3;
    let e = rel(measured, analytic);
    log::info!("precession {measured:.6} vs {analytic:.6} rad/s, rel err {e:.2e}");
    // Tolerance 0.5 % (brief); the sign (counter-clockwise) is checked too.
    assert!(e < 5e-3, "precession rate {measured} vs {analytic}");
    // w3 is constant for a symmetric top.
    let dw3 = r
        .body_w
        .iter()
        .map(|w| (w.z - w3).abs() / w3)
        .fold(0.0, f64::max);
    log::info!("w3 dev {dw3:.2e}");
    assert!(dw3 < 1e-5, "w3 deviation {dw3:.2e}");
}

// ---------------------------------------------------------------------------
// Component positions and force gathering
// ---------------------------------------------------------------------------

#[test]
fn component_positions_follow_the_body() {
    let t = irregular();
    let clump = ClumpBody::from_template(&t, DEFAULT_RESOLUTION).unwrap();
    let s = RigidState {
        position: DVec3::new(5.0, -1.0, 2.0),
        velocity: DVec3::ZERO,
        orientation: DQuat::from_axis_angle(DVec3::new(0.3, 0.4, 0.5).normalize(), 2.0),
        angular_velocity_body: DVec3::ZERO,
    };
    let p = component_positions_world(&clump, &s);
    assert_eq!(p.len(), t.spheres.len());
    // Rigid: pairwise distances equal those in the template.
    for i in 0..p.len() {
        for j in 0..p.len() {
            let dw = p[i].distance(p[j]);
            let dt = t.spheres[i].centre().distance(t.spheres[j].centre());
            assert!((dw - dt).abs() < 1e-12);
        }
        assert!((s.world_to_body(p[i]) - clump.component_offsets_body_m[i]).length() < 1e-12);
    }
    // The template's centre of mass maps to the state position.
    let mp = clump.mass_properties;
    let com_world = s.body_to_world(mp.template_to_body(mp.center_of_mass_m));
    assert!((com_world - s.position).length() < 1e-12);
}

#[test]
fn gathered_force_and_torque() {
    // Single sphere: the component is at the CoM, so tau = delta x F.
    let ball = ClumpBody::from_template(&library("sphere").unwrap(), 64).unwrap();
    let s = RigidState {
        position: DVec3::new(1.0, 2.0, 3.0),
        velocity: DVec3::ZERO,
        orientation: DQuat::from_rotation_z(0.7),
        angular_velocity_body: DVec3::ZERO,
    };
    let f = DVec3::new(1.0, -2.0, 0.5);
    let delta = DVec3::new(0.0, 0.0, -1.0);
    let (fs, ts) = gather_component_forces(
        &ball,
        &s,
        &[ComponentForce {
            component: 0,
            contact_offset_world_m: delta,
            force_world_n: f,
        }],
    )
    .unwrap();
    assert!((fs - f).length() < 1e-15);
    assert!((ts - delta.cross(f)).length() < 1e-15);

    // Pair: a couple of +-F y at the two sphere centres, body x along world x
    // after the orientation; torque = (p1 - p0) x F, force zero.
    let pair = ClumpBody::from_template(&library("pair").unwrap(), 64).unwrap();
    let p = component_positions_world(&pair, &s);
    let fy = DVec3::new(0.0, 3.0, 0.0);
    let forces = [
        ComponentForce {
            component: 0,
            contact_offset_world_m: DVec3::ZERO,
            force_world_n: -fy,
        },
        ComponentForce {
            component: 1,
            contact_offset_world_m: DVec3::ZERO,
            force_world_n: fy,
        },
    ];
    let (fs, ts) = gather_component_forces(&pair, &s, &forces).unwrap();
    assert!(fs.length() < 1e-15);
    assert!((ts - (p[1] - p[0]).cross(fy)).length() < 1e-12);
    assert!(ts.length() > 1.0, "couple must not vanish: {ts:?}");

    // General case against sum (c_i + delta_i - x) x F_i from the world positions.
    let clump = ClumpBody::from_template(&irregular(), 64).unwrap();
    let p = component_positions_world(&clump, &s);
    let forces: Vec<ComponentForce> = (0..7)
        .map(|k| {
            let x = k as f64;
            ComponentForce {
                component: k % 4,
                contact_offset_world_m: DVec3::new(x.sin(), x.cos(), 0.3 * x).normalize() * 0.4,
                force_world_n: DVec3::new(1.0 + x, -x * x, 2.0 * x.cos()),
            }
        })
        .collect();
    let (fs, ts) = gather_component_forces(&clump, &s, &forces).unwrap();
    let (mut fe, mut te) = (DVec3::ZERO, DVec3::ZERO);
    for cf in &forces {
        fe += cf.force_world_n;
        te += (p[cf.component] + cf.contact_offset_world_m - s.position).cross(cf.force_world_n);
    }
    assert!((fs - fe).length() < 1e-12 * fe.length());
    assert!((ts - te).length() < 1e-12 * te.length());

    let e = gather_component_forces(
        &clump,
        &s,
        &[ComponentForce {
            component: 4,
            contact_offset_world_m: DVec3::ZERO,
            force_world_n: DVec3::X,
        }],
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("component_forces[0].component = 4"),
        "{e}"
    );
}

/// Independent reference: classical RK4 on Euler's equations and
/// q' = q (0, w) / 2 with a 10x smaller step.
fn rk4_reference(inertia: DVec3, w0: DVec3, q0: DQuat, dt: f64, steps: usize) -> (DVec3, DQuat) {
    let rhs = |w: DVec3, q: DQuat| {
        let i = inertia;
        let dw = DVec3::new(
            (i.y - i.z) / i.x * w.y * w.z,
            (i.z - i.x) / i.y * w.z * w.x,
            (i.x - i.y) / i.z * w.x * w.y,
        );
        let dq = q * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * 0.5;
        (dw, dq)
    };
    let (mut w, mut q) = (w0, q0);
    for _ in 0..steps {
        let (k1w, k1q) = rhs(w, q);
        let (k2w, k2q) = rhs(w + k1w * (0.5 * dt), q + k1q * (0.5 * dt));
        let (k3w, k3q) = rhs(w + k2w * (0.5 * dt), q + k2q * (0.5 * dt));
        let (k4w, k4q) = rhs(w + k3w * dt, q + k3q * dt);
        w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (dt / 6.0);
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
    }
    (w, q.normalize())
}

#[test]
fn asymmetric_body_trajectory_matches_rk4_reference() {
    let inertia = DVec3::new(1.0, 1.7, 2.3);
    let body = RigidBody::new(1.0, inertia).unwrap();
    let w0 = DVec3::new(2.0, 3.0, -1.5); // far from any axis: full tumbling
    let q0 = DQuat::from_axis_angle(DVec3::new(0.1, 0.7, 0.2).normalize(), 0.5);
    let (dt, steps) = (1e-3, 3000); // 3 s, about 6 rotations
    let mut s = RigidState {
        position: DVec3::ZERO,
        velocity: DVec3::ZERO,
        orientation: q0,
        angular_velocity_body: w0,
    };
    for _ in 0..steps {
        body.step(&mut s, DVec3::ZERO, DVec3::ZERO, dt).unwrap();
    }
    let (w_ref, q_ref) = rk4_reference(inertia, w0, q0, dt / 10.0, steps * 10);
    let ew = (s.angular_velocity_body - w_ref).length() / w0.length();
    let eq = s.orientation.angle_between(q_ref);
    log::info!("vs RK4 after 3 s: body w err {ew:.2e}, orientation err {eq:.2e} rad");
    // Second-order scheme at w dt ~ 4e-3: measured ~1e-5; tolerance 1e-4.
    assert!(ew < 1e-4, "body angular velocity off by {ew:.3e}");
    assert!(eq < 1e-4, "orientation off by {eq:.3e} rad");
}
