use super::*;

fn with_angles(beta: f64, dbr: f64, drr: f64) -> TheoryParams {
    TheoryParams {
        beta_deg: beta,
        delta_br_deg: dbr,
        delta_rr_deg: drr,
        ..TheoryParams::default()
    }
}

fn all_readings() -> Vec<Readings> {
    let mut v = Vec::new();
    for eq17 in [Eq17Units::AsPrinted, Eq17Units::DropG] {
        for eq19 in [Eq19Load::Growing, Eq19Load::Full] {
            for eq22 in [Eq22Load::Geometric, Eq22Load::AsPrinted] {
                v.push(Readings { eq17, eq19, eq22 });
            }
        }
    }
    v
}

/// Composite Simpson, independent of the module's Gauss-Legendre.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(a + i as f64 * h);
    }
    s * h / 3.0
}

fn bisect_test(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if f(m).signum() == f(a).signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn defaults_are_appendix_a_and_serde_fills_them() {
    let p: TheoryParams = serde_json::from_str("{}").unwrap();
    assert_eq!(p, TheoryParams::default());
    assert!((p.delta_br_deg - 21.8014).abs() < 1e-3);
    assert!((p.delta_rr_deg - 41.9872).abs() < 1e-3);
    let q: TheoryParams =
        serde_json::from_str(r#"{"beta_deg": 30, "readings": {"eq17": "drop_g"}}"#).unwrap();
    assert_eq!(q.beta_deg, 30.0);
    assert_eq!(q.readings.eq17, Eq17Units::DropG);
    assert_eq!(q.readings.eq22, Eq22Load::Geometric);
    assert!(serde_json::from_str::<TheoryParams>(r#"{"betta_deg": 30}"#).is_err());
    let back: TheoryParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

#[test]
fn validate_rejects_bad_parameters() {
    assert!(TheoryParams::default().validate().is_ok());
    assert!(with_angles(95.0, 20.0, 40.0).validate().is_err());
    assert!(with_angles(80.0, 60.0, 50.0).validate().is_err());
    let p = TheoryParams {
        width_m: 0.0,
        ..TheoryParams::default()
    };
    assert!(matches!(
        omega_eq13(&p),
        Err(TheoryError::InvalidParam {
            name: "width_m",
            ..
        })
    ));
}

#[test]
fn omega_eq13_equals_eq14() {
    let cases = [
        (
            36.9,
            0.4_f64.atan().to_degrees(),
            0.9_f64.atan().to_degrees(),
        ),
        (30.0, 20.0, 35.0),
        (40.0, 15.0, 30.0),
        (25.0, 25.0, 40.0),
        (45.0, 10.0, 20.0),
        (20.0, 30.0, 30.0),
        (36.9, 21.8, 42.0),
    ];
    for (b, dbr, drr) in cases {
        let p = with_angles(b, dbr, drr);
        let w13 = omega_eq13(&p).unwrap();
        let w14 = omega_eq14(&p);
        assert!(
            (w13 - w14).abs() < 1e-9,
            "beta {b} dbr {dbr} drr {drr}: eq13 {} deg, eq14 {} deg",
            w13.to_degrees(),
            w14.to_degrees()
        );
    }
    let w = omega_eq14(&TheoryParams::default()).to_degrees();
    assert!((w - 83.2469).abs() < 1e-3, "omega {w}");
}

#[test]
fn omega_is_the_passive_minimum_not_the_spurious_root() {
    let p = TheoryParams::default();
    let w = omega_eq13(&p).unwrap();
    let hi = std::f64::consts::PI - p.delta_rr() - p.delta_br();
    assert!(w > p.beta() && w < hi);
    // F_p is least at omega over a fine grid of the physical interval.
    let fp = |x: f64| passive_force_eq11(&p, 0.05, x);
    let best = fp(w);
    for i in 1..2000 {
        let x = p.beta() + (hi - p.beta()) * i as f64 / 2000.0;
        assert!(
            fp(x) >= best * (1.0 - 1e-12),
            "F_p({}) < F_p(omega)",
            x.to_degrees()
        );
    }
    // The second root of Eq. 13 lies past both sign changes of F_p
    // (pi - d_rr - d_br, pi - d_rr), where F_p > 0 again but is a maximum
    // and the force triangle of Eq. 9 cannot close.
    let resid = |x: f64| {
        let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
        x.sin() * (x + a).sin() * (2.0 * x + a + c - b).sin()
            - (x - b).sin() * (x + a + c).sin() * (2.0 * x + a).sin()
    };
    let (x1, x2) = (156.0_f64.to_radians(), 158.0_f64.to_radians());
    assert!(resid(x1).signum() != resid(x2).signum());
    let w2 = bisect_test(resid, x1, x2);
    assert!(w2 > std::f64::consts::PI - p.delta_rr());
    let h = 1e-3;
    assert!(
        fp(w2 + h) - 2.0 * fp(w2) + fp(w2 - h) < 0.0,
        "second root is a maximum"
    );
    assert!(fp(0.5 * (hi + std::f64::consts::PI - p.delta_rr())) < 0.0);
}

#[test]
fn passive_force_eq11_equals_eq15() {
    for p in [
        TheoryParams::default(),
        with_angles(30.0, 20.0, 35.0),
        with_angles(40.0, 15.0, 30.0),
    ] {
        for l in [0.01, 0.028, 0.06, 0.115] {
            for w in [p.beta() + 0.1, omega_eq14(&p), 1.5, 1.8] {
                let a = passive_force_eq11(&p, l, w);
                let b = passive_force_eq15(&p, l, w);
                assert!(rel(a, b) < 1e-12, "l {l} w {w}: {a} vs {b}");
            }
            let via13 = passive_force_eq11(&p, l, omega_eq13(&p).unwrap());
            assert!(rel(passive_force(&p, l), via13) < 1e-12);
        }
    }
    // Eq. 9 with Eq. 10 is Eq. 11.
    let p = TheoryParams::default();
    let w = omega_eq14(&p);
    let (a, c) = (p.delta_rr(), p.delta_br());
    let eq9 = (w + a).sin() / (w + a + c).sin() * wedge_weight(&p, 0.05, w);
    assert!(rel(eq9, passive_force_eq11(&p, 0.05, w)) < 1e-12);
}

#[test]
fn insertion_resistance_readings() {
    let p = TheoryParams::default();
    let l = 0.05;
    let h = l * p.beta().tan();
    let printed = insertion_resistance_with(&p, l, Eq17Units::AsPrinted);
    let drop_g = insertion_resistance_with(&p, l, Eq17Units::DropG);
    assert!(rel(drop_g, 1.5 * 21000.0 * h * h * 0.103) < 1e-12);
    assert!(rel(printed, 9.8 * drop_g) < 1e-12);
    assert_eq!(insertion_resistance(&p, l), printed);
}

#[test]
fn phase_lengths_hold_v0() {
    let p = TheoryParams::default();
    for l in [0.01, 0.03, 0.06, 0.09, 0.118] {
        let (big_l, h) = phase_lengths(&p, l);
        assert!((l * p.beta().sin() - h * p.beta().cos()).abs() < 1e-15);
        let v = p.width_m * (l * big_l * p.beta().sin() + 0.5 * l * h);
        assert!(rel(v, p.capacity_m3) < 1e-12);
    }
    assert!(phase_lengths(&p, geometric_l_max(&p)).0.abs() < 1e-12);
}

#[test]
fn energies_match_closed_form_and_simpson() {
    for readings in all_readings() {
        let p = TheoryParams {
            readings,
            ..TheoryParams::default()
        };
        for l in [0.01, 0.0281, 0.05, 0.09, 0.115, 0.15] {
            let gl = energies(&p, l);
            let cf = energies_closed_form(&p, l);
            let (big_l, h) = phase_lengths(&p, l);
            let s1 = simpson(|s| phase1_resistance(&p, s), 0.0, l, 200);
            let s2 = simpson(|s| phase2_resistance(&p, l, s), 0.0, big_l, 200);
            let s3 = p.bucket_weight() * h + simpson(|s| lift_load(&p, l, s), 0.0, h, 200);
            for (name, a, b, c) in [
                ("e1", gl.e1, cf.e1, s1),
                ("e2", gl.e2, cf.e2, s2),
                ("e3", gl.e3, cf.e3, s3),
                ("total", gl.total, cf.total, s1 + s2 + s3),
            ] {
                assert!(
                    rel(a, b) < 1e-6,
                    "{readings:?} l {l} {name}: GL {a} closed {b}"
                );
                assert!(
                    rel(a, c) < 1e-6,
                    "{readings:?} l {l} {name}: GL {a} Simpson {c}"
                );
            }
        }
    }
}

#[test]
fn lift_loads_start_and_end_where_they_should() {
    let p = TheoryParams::default();
    let l = 0.05;
    let (big_l, h) = phase_lengths(&p, l);
    // Geometric reading: phase 3 starts with phase 2's final load, ends at gamma V0.
    assert!(rel(lift_load(&p, l, 0.0), phase2_load(&p, l, big_l)) < 1e-12);
    assert!(rel(lift_load(&p, l, h), p.gamma_n_m3 * p.capacity_m3) < 1e-12);
}

#[test]
fn stationary_points_are_stationary_and_classified() {
    for readings in all_readings() {
        let p = TheoryParams {
            readings,
            ..TheoryParams::default()
        };
        let pts = stationary_points(&p, (0.005, 0.2)).unwrap();
        for s in &pts {
            let slope = denergy_dl(&p, s.l_m);
            let scale = s.energy_j / s.l_m;
            assert!(
                slope.abs() < 1e-7 * scale,
                "{readings:?} {s:?}: dE/dl {slope}"
            );
            let d = 1e-3 * s.l_m;
            let (left, right) = (energies(&p, s.l_m - d).total, energies(&p, s.l_m + d).total);
            match s.kind {
                StationaryKind::Min => assert!(left > s.energy_j && right > s.energy_j),
                StationaryKind::Max => assert!(left < s.energy_j && right < s.energy_j),
                StationaryKind::Inflection => {}
            }
        }
    }
    // The default readings reproduce the paper's shape: a minimum near
    // 28.1 mm and a maximum near 115.0 mm.
    let pts = stationary_points(&TheoryParams::default(), (0.005, 0.2)).unwrap();
    assert_eq!(pts.len(), 2, "{pts:?}");
    assert_eq!(pts[0].kind, StationaryKind::Min);
    assert_eq!(pts[1].kind, StationaryKind::Max);
    assert!((pts[0].l_m - 0.0281).abs() < 2e-3, "{pts:?}");
    assert!((pts[1].l_m - 0.1150).abs() < 2e-3, "{pts:?}");
}

#[test]
fn stationary_points_on_a_known_polynomial_shape() {
    // The finite-difference dE/dl used for the stationary points agrees
    // with a finite difference of the independent closed form (here with
    // K0 = 0, a second parameter set).
    let p = TheoryParams {
        k0: 0.0,
        ..TheoryParams::default()
    };
    for l in [0.02, 0.05, 0.1] {
        let d = 1e-6;
        let fd = (energies_closed_form(&p, l + d).total - energies_closed_form(&p, l - d).total)
            / (2.0 * d);
        assert!(rel(denergy_dl(&p, l), fd) < 1e-6);
    }
    assert!(stationary_points(&p, (0.1, 0.05)).is_err());
}

#[test]
fn admissible_range_respects_h_max() {
    let p = TheoryParams::default();
    let (lo, hi) = admissible_range(&p).unwrap();
    let height = |l: f64| {
        let (big_l, h) = phase_lengths(&p, l);
        h + big_l * p.beta().sin()
    };
    assert!(
        (height(lo) - p.h_max_m).abs() < 1e-12,
        "height at l_min {}",
        height(lo)
    );
    assert!(height(lo * 0.99) > p.h_max_m);
    for i in 0..=100 {
        let l = lo + (hi - lo) * i as f64 / 100.0;
        assert!(height(l) <= p.h_max_m + 1e-12);
    }
    assert_eq!(hi, p.bottom_length_m);
    assert!((lo - 0.02754).abs() < 1e-4, "l_min {lo}");
    let opt = l_opt(&p).unwrap();
    assert!(opt >= lo && opt <= hi);
    // Too low a machine: no depth fits.
    let low = TheoryParams {
        h_max_m: 0.05,
        ..TheoryParams::default()
    };
    assert!(matches!(
        admissible_range(&low),
        Err(TheoryError::NoAdmissibleDepth { .. })
    ));
}

#[test]
fn table_rows() {
    let p = TheoryParams::default();
    let ls: Vec<f64> = (1..=15).map(|i| i as f64 * 0.01).collect();
    let rows = table(&p, &ls);
    assert_eq!(rows.len(), 15);
    for (r, &l) in rows.iter().zip(&ls) {
        assert_eq!(r.l_m, l);
        assert!(rel(r.total_j, r.e1_j + r.e2_j + r.e3_j) < 1e-12);
    }
    assert!(!rows[1].admissible && rows[2].admissible && rows[8].admissible && !rows[9].admissible);
}

#[test]
fn eq13_ratio_form_has_a_pole_inside_the_interval() {
    // The printed (ratio) form of Eq. 13 changes sign at the pole
    // 2w + d_rr + d_br - beta = pi (76.55 deg), which is not a root: the
    // cross-multiplied residual the solver uses is far from zero there.
    let p = TheoryParams::default();
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    let pole = 0.5 * (std::f64::consts::PI - a - c + b);
    assert!((pole.to_degrees() - 76.55).abs() < 0.01);
    let ratio = |w: f64| {
        w.sin() * (w + a).sin() / ((w - b).sin() * (w + a + c).sin())
            - (2.0 * w + a).sin() / (2.0 * w + a + c - b).sin()
    };
    let h = 1e-6;
    assert!(ratio(pole - h).signum() != ratio(pole + h).signum());
    let cross = w_residual(&p, pole);
    assert!(cross.abs() > 0.1, "{cross}");
    assert!((omega_eq13(&p).unwrap() - pole).abs() > 0.1);
}

fn w_residual(p: &TheoryParams, w: f64) -> f64 {
    let (b, a, c) = (p.beta(), p.delta_rr(), p.delta_br());
    w.sin() * (w + a).sin() * (2.0 * w + a + c - b).sin()
        - (w - b).sin() * (w + a + c).sin() * (2.0 * w + a).sin()
}
