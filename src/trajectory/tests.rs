use super::*;

const B: f64 = PAPER_BOTTOM_LENGTH_M;

fn pile() -> PileGeometry {
    PileGeometry::default()
}

fn speeds() -> Speeds {
    Speeds::default()
}

fn start() -> DVec2 {
    DVec2::new(-0.05, 0.0)
}

fn build(spec: &TrajectorySpec) -> Trajectory {
    Trajectory::build(spec, &pile(), &speeds(), start(), B).expect("builds")
}

/// The default speeds with combined motions stretched to end together
/// (the closed forms below put the angle in proportion to the distance).
fn together() -> Speeds {
    Speeds {
        combined: CombinedMotion::EndTogether,
        ..Speeds::default()
    }
}

fn build_together(spec: &TrajectorySpec) -> Trajectory {
    Trajectory::build(spec, &pile(), &together(), start(), B).expect("builds")
}

fn close(a: DVec2, b: DVec2, tol: f64) -> bool {
    (a - b).length() <= tol
}

/// Expected segment durations: cruise + ramp.
fn dur(cruise: f64) -> f64 {
    cruise + speeds().ramp_s
}

/// Check lip and angle at every keyframe time against `expected`
/// (lip, angle) and at mid-segment times against `mid` (lip, angle).
fn check(tr: &Trajectory, expected: &[(DVec2, f64)], mid: &[(DVec2, f64)], durs: &[f64]) {
    let k = tr.keyframes();
    assert_eq!(k.len(), expected.len(), "keyframe count");
    assert_eq!(durs.len() + 1, expected.len());
    let mut t = 0.0;
    for (i, (lip, angle)) in expected.iter().enumerate() {
        if i > 0 {
            t += durs[i - 1];
        }
        assert!(
            (k[i].t_s - t).abs() < 1e-12,
            "keyframe {i} time {} vs {t}",
            k[i].t_s
        );
        assert!(
            close(tr.lip(t), *lip, 1e-12),
            "keyframe {i} lip {:?} vs {lip:?}",
            tr.lip(t)
        );
        assert!(close(k[i].lip, *lip, 1e-12));
        assert!((tr.angle(t) - angle).abs() < 1e-12, "keyframe {i} angle");
        if i > 0 {
            let tm = t - durs[i - 1] / 2.0;
            let (ml, ma) = mid[i - 1];
            assert!(
                close(tr.lip(tm), ml, 1e-12),
                "mid {i} lip {:?} vs {ml:?}",
                tr.lip(tm)
            );
            assert!((tr.angle(tm) - ma).abs() < 1e-12, "mid {i} angle");
        }
    }
    assert!((tr.duration_s() - t).abs() < 1e-12);
}

/// Lip position when tilted by `a` about the heel fixed at `heel_w`.
fn about_heel(heel_w: DVec2, a: f64) -> DVec2 {
    heel_w + B * DVec2::new(a.cos(), a.sin())
}

#[test]
fn one_step_keyframes() {
    let tr = build(&TrajectorySpec::OneStep {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.15,
        pivot: PhasePivot::Heel,
    });
    let s = speeds();
    let t45 = 45f64.to_radians();
    let p0 = start();
    let pa = DVec2::ZERO;
    let pb = DVec2::new(B, 0.0);
    let heel = DVec2::ZERO; // heel at the toe after inserting B
    let pc = about_heel(heel, t45);
    let pd = pc + DVec2::new(0.0, 0.15);
    check(
        &tr,
        &[(p0, 0.0), (pa, 0.0), (pb, 0.0), (pc, t45), (pd, t45)],
        &[
            ((p0 + pa) / 2.0, 0.0),
            ((pa + pb) / 2.0, 0.0),
            (about_heel(heel, t45 / 2.0), t45 / 2.0),
            ((pc + pd) / 2.0, t45),
        ],
        &[
            dur(0.05 / s.forward_m_s),
            dur(B / s.forward_m_s),
            dur(t45 / s.tilt_rad_s),
            dur(0.15 / s.lift_m_s),
        ],
    );
    let names: Vec<_> = tr.phase_times().into_iter().map(|p| p.0).collect();
    assert_eq!(names, ["approach", "insert", "tilt", "lift", "end"]);
}

#[test]
fn step_by_step_keyframes() {
    let tr = build(&TrajectorySpec::StepByStep {
        step_insert_m: Some(0.03),
        step_tilt_deg: 15.0,
        steps: 2,
        final_tilt_deg: 40.0,
        lift_m: 0.1,
        pivot: PhasePivot::Heel,
        return_pivot: PhasePivot::Lip,
    });
    let s = speeds();
    let a = 15f64.to_radians();
    let f = 40f64.to_radians();
    let p = |x: f64| DVec2::new(x, 0.0);
    // step 1: insert, tilt up about the heel, back about the lip (which stays)
    let h1 = p(0.03 - B);
    let l1 = about_heel(h1, a);
    // step 2 from there: the bucket has climbed by B sin(a)
    let i2 = l1 + p(0.03);
    let h2 = i2 - p(B);
    let l2 = about_heel(h2, a);
    let top = about_heel(l2 - p(B), f);
    let lifted = top + DVec2::new(0.0, 0.1);
    let ti = dur(0.03 / s.forward_m_s);
    let tt = dur(a / s.tilt_rad_s);
    check(
        &tr,
        &[
            (start(), 0.0),
            (p(0.0), 0.0),
            (p(0.03), 0.0),
            (l1, a),
            (l1, 0.0),
            (i2, 0.0),
            (l2, a),
            (l2, 0.0),
            (top, f),
            (lifted, f),
        ],
        &[
            (p(-0.025), 0.0),
            (p(0.015), 0.0),
            (about_heel(h1, a / 2.0), a / 2.0),
            (l1, a / 2.0),
            ((l1 + i2) / 2.0, 0.0),
            (about_heel(h2, a / 2.0), a / 2.0),
            (l2, a / 2.0),
            (about_heel(l2 - p(B), f / 2.0), f / 2.0),
            ((top + lifted) / 2.0, f),
        ],
        &[
            dur(0.05 / s.forward_m_s),
            ti,
            tt,
            tt,
            ti,
            tt,
            tt,
            dur(f / s.tilt_rad_s),
            dur(0.1 / s.lift_m_s),
        ],
    );
    // the climb: each step leaves the bottom B sin(a) higher
    assert!((l2.y - 2.0 * B * a.sin()).abs() < 1e-12);
}

#[test]
fn excavation_keyframes() {
    let tr = build_together(&TrajectorySpec::Excavation {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.15,
        pivot: PhasePivot::Lip,
        boom_pin_m: None,
    });
    let s = speeds();
    let t45 = 45f64.to_radians();
    let pb = DVec2::new(B / 3.0, 0.0);
    let pc = pb + DVec2::new(0.0, 0.15);
    check(
        &tr,
        &[(start(), 0.0), (DVec2::ZERO, 0.0), (pb, 0.0), (pc, t45)],
        &[
            (DVec2::new(-0.025, 0.0), 0.0),
            (pb / 2.0, 0.0),
            ((pb + pc) / 2.0, t45 / 2.0),
        ],
        &[
            dur(0.05 / s.forward_m_s),
            dur(B / 3.0 / s.forward_m_s),
            dur((0.15 / s.lift_m_s).max(t45 / s.tilt_rad_s)),
        ],
    );
}

#[test]
fn coordinated_keyframes() {
    let tr = build(&TrajectorySpec::Coordinated {
        insert_m: Some(0.02),
        advance_m: 0.12,
        tilt_deg: 40.0,
        lift_m: 0.08,
        pivot: PhasePivot::Lip,
        advance_tilt_deg: Some(40.0),
    });
    let s = speeds();
    let t50 = 40f64.to_radians();
    let beta = pile().beta_rad();
    let pb = DVec2::new(0.02, 0.0);
    let pc = pb + 0.12 * DVec2::new(beta.cos(), beta.sin());
    let pd = pc + DVec2::new(0.0, 0.08);
    check(
        &tr,
        &[
            (start(), 0.0),
            (DVec2::ZERO, 0.0),
            (pb, 0.0),
            (pc, t50),
            (pd, t50),
        ],
        &[
            (DVec2::new(-0.025, 0.0), 0.0),
            (pb / 2.0, 0.0),
            ((pb + pc) / 2.0, t50 / 2.0),
            ((pc + pd) / 2.0, t50),
        ],
        &[
            dur(0.05 / s.forward_m_s),
            dur(0.02 / s.forward_m_s),
            dur((0.12 / s.forward_m_s).max(t50 / s.tilt_rad_s)),
            dur(0.08 / s.lift_m_s),
        ],
    );
    // The advance runs parallel to the slope: constant horizontal offset
    // 0.02 m from the surface.
    let k = &tr.keyframes()[3];
    assert!((pile().surface_x(k.lip.y) + 0.02 - k.lip.x).abs() < 1e-12);
}

fn optimised_spec(l: f64) -> TrajectorySpec {
    TrajectorySpec::Optimised {
        l_m: l,
        capacity_m3: PAPER_CAPACITY_M3,
        width_m: PAPER_WIDTH_M,
        h_max_m: PAPER_H_MAX_M,
        tilt_deg: 45.0,
        pivot: PhasePivot::Lip,
    }
}

/// Shoelace area of a polygon.
fn polygon_area(p: &[DVec2]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|i| p[i].perp_dot(p[(i + 1) % n]))
        .sum::<f64>()
        .abs()
}

#[test]
fn optimised_keyframes_and_constraints() {
    let beta = PAPER_REPOSE_DEG.to_radians();
    let s = speeds();
    for l in [0.03, 0.06, 0.09] {
        let tr = build_together(&optimised_spec(l));
        let g = *tr.optimised_geometry().unwrap();
        // Eq. 25: l sin(beta) = h cos(beta).
        assert!((l * beta.sin() - g.h_m * beta.cos()).abs() < 1e-15);
        assert!(g.top_height_m <= PAPER_H_MAX_M);
        assert!((g.h_m + g.big_l_m * beta.sin() - g.top_height_m).abs() < 1e-15);
        // Keyframes.
        let a = DVec2::ZERO;
        let b = DVec2::new(l, 0.0);
        let c = b + g.big_l_m * DVec2::new(beta.cos(), beta.sin());
        let e = c + DVec2::new(0.0, g.h_m);
        let t45 = 45f64.to_radians();
        check(
            &tr,
            &[(start(), 0.0), (a, 0.0), (b, 0.0), (c, 0.0), (e, t45)],
            &[
                (DVec2::new(-0.025, 0.0), 0.0),
                ((a + b) / 2.0, 0.0),
                ((b + c) / 2.0, 0.0),
                ((c + e) / 2.0, t45 / 2.0),
            ],
            &[
                dur(0.05 / s.forward_m_s),
                dur(l / s.forward_m_s),
                dur(g.big_l_m / s.forward_m_s),
                dur((g.h_m / s.lift_m_s).max(t45 / s.tilt_rad_s)),
            ],
        );
        // E lies on the pile surface.
        assert!((pile().surface_x(e.y) - e.x).abs() < 1e-12);
        // Independent swept-area check: the region between the lip path
        // A-B-C-E and the surface E-A, from the trajectory's own keyframes.
        let k = tr.keyframes();
        let poly: Vec<DVec2> = k[1..].iter().map(|k| k.lip).collect();
        let v = polygon_area(&poly) * PAPER_WIDTH_M;
        assert!(
            (v - PAPER_CAPACITY_M3).abs() < 1e-12 * PAPER_CAPACITY_M3.max(1.0),
            "V = {v}"
        );
        // And numerically: integrate the horizontal width between the path
        // and the surface over height, sampling the trajectory itself.
        let (t_a, t_e) = (k[1].t_s, k[4].t_s);
        let n = 20000;
        let mut area = 0.0;
        let mut prev = tr.lip(t_a);
        for i in 1..=n {
            let p = tr.lip(t_a + (t_e - t_a) * i as f64 / n as f64);
            // Area between path and surface: integral of (x_path - x_surface) dz.
            let w0 = prev.x - pile().surface_x(prev.y);
            let w1 = p.x - pile().surface_x(p.y);
            area += 0.5 * (w0 + w1) * (p.y - prev.y);
            prev = p;
        }
        assert!((area * PAPER_WIDTH_M / PAPER_CAPACITY_M3 - 1.0).abs() < 1e-9);
        let r = tr.report();
        assert!(r.optimised.unwrap().constraint_h_max_ok);
        println!(
            "l = {:.0} mm: L = {:.2} mm, h = {:.2} mm, h + L sin(beta) = {:.2} mm",
            l * 1e3,
            g.big_l_m * 1e3,
            g.h_m * 1e3,
            g.top_height_m * 1e3
        );
    }
}

#[test]
fn optimised_exceeding_h_max_refused() {
    let err = Trajectory::build(&optimised_spec(0.02), &pile(), &speeds(), start(), B).unwrap_err();
    match &err {
        TrajectoryError::ExceedsHmax {
            top_m,
            h_max_m,
            l_min_m,
            ..
        } => {
            assert!(top_m > h_max_m);
            let l_min = l_min_m.unwrap();
            assert!(l_min > 0.02 && l_min < 0.03, "{l_min}");
            // At l_min the constraint is exactly active.
            let g = optimised_geometry(
                l_min,
                PAPER_REPOSE_DEG.to_radians(),
                PAPER_CAPACITY_M3,
                PAPER_WIDTH_M,
                PAPER_H_MAX_M,
            )
            .unwrap();
            assert!((g.top_height_m - PAPER_H_MAX_M).abs() < 1e-12);
        }
        e => panic!("wrong error {e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("H_max") && msg.contains("admissible l"),
        "{msg}"
    );
    // Too deep an insertion: L would be negative.
    let err = Trajectory::build(&optimised_spec(0.13), &pile(), &speeds(), start(), B).unwrap_err();
    assert!(
        matches!(err, TrajectoryError::InsertionTooDeep { .. }),
        "{err}"
    );
    // A pile too low for the path.
    let low = PileGeometry {
        crest_height_m: 0.1,
        ..pile()
    };
    let err = Trajectory::build(&optimised_spec(0.03), &low, &speeds(), start(), B).unwrap_err();
    assert!(matches!(err, TrajectoryError::BeyondCrest { .. }), "{err}");
}

#[test]
fn start_inside_pile_refused() {
    let spec = optimised_spec(0.06);
    // 1 cm up the slope, 1 mm inside the surface.
    let z = 0.01;
    let x = pile().surface_x(z) + 0.001;
    let err = Trajectory::build(&spec, &pile(), &speeds(), DVec2::new(x, z), B).unwrap_err();
    assert!(
        matches!(err, TrajectoryError::StartInsidePile { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("inside the pile"));
    // Just outside is accepted, and the approach is then tiny.
    let ok = Trajectory::build(&spec, &pile(), &speeds(), DVec2::new(-0.01, z), B);
    assert!(ok.is_ok());
    let err = Trajectory::build(&spec, &pile(), &speeds(), DVec2::new(-0.1, -0.01), B).unwrap_err();
    assert!(matches!(err, TrajectoryError::StartBelowFloor { .. }));
    let err = Trajectory::build(&spec, &pile(), &speeds(), DVec2::new(-0.1, 0.5), B).unwrap_err();
    assert!(matches!(err, TrajectoryError::StartAboveCrest { .. }));
}

#[test]
fn bad_parameters_refused() {
    let spec = optimised_spec(0.06);
    let bad = Speeds {
        forward_m_s: 0.0,
        ..speeds()
    };
    let err = Trajectory::build(&spec, &pile(), &bad, start(), B).unwrap_err();
    assert_eq!(
        err,
        TrajectoryError::NonPositive {
            name: "speeds.forward_m_s",
            value: 0.0
        }
    );
    let err = Trajectory::build(
        &TrajectorySpec::OneStep {
            insert_m: Some(-0.01),
            tilt_deg: 45.0,
            lift_m: 0.1,
            pivot: PhasePivot::Heel,
        },
        &pile(),
        &speeds(),
        start(),
        B,
    )
    .unwrap_err();
    assert!(err.to_string().contains("insert_m"), "{err}");
    let err = Trajectory::build(&spec, &pile(), &speeds(), start(), 0.0).unwrap_err();
    assert!(err.to_string().contains("bottom_length_m"));
    let slow = Speeds {
        ramp_s: 0.6,
        ..speeds()
    };
    let err = Trajectory::build(&spec, &pile(), &slow, start(), B).unwrap_err();
    assert!(matches!(err, TrajectoryError::RampTooLong { .. }), "{err}");
    // Tilting about the lip on the floor would push the heel into it:
    // excavation with too little lift for its tilt.
    let err = Trajectory::build(
        &TrajectorySpec::Excavation {
            insert_m: None,
            tilt_deg: 60.0,
            lift_m: 0.01,
            pivot: PhasePivot::Lip,
            boom_pin_m: None,
        },
        &pile(),
        &speeds(),
        start(),
        B,
    )
    .unwrap_err();
    assert!(
        matches!(err, TrajectoryError::BelowFloor { point: "heel", .. }),
        "{err}"
    );
}

fn all_specs() -> Vec<TrajectorySpec> {
    vec![
        serde_json::from_str(r#"{"method": "one_step"}"#).unwrap(),
        serde_json::from_str(r#"{"method": "step_by_step"}"#).unwrap(),
        serde_json::from_str(r#"{"method": "excavation"}"#).unwrap(),
        serde_json::from_str(r#"{"method": "excavation", "boom_pin_m": [-0.4, 0.15]}"#).unwrap(),
        serde_json::from_str(r#"{"method": "coordinated"}"#).unwrap(),
        serde_json::from_str(r#"{"method": "optimised"}"#).unwrap(),
        dig_and_dump(),
    ]
}

/// A path of the user's: insert, rock back on the heel, run up the slope
/// while curling, lift while curling, then dump forward about the lip.
fn dig_and_dump() -> TrajectorySpec {
    serde_json::from_str(
        r#"{"method": "keyframes", "phases": [
            {"name": "insert", "dx_m": 0.06},
            {"name": "rock", "pivot": "heel", "turn_deg": 20},
            {"name": "crowd", "dx_m": 0.04, "dz_m": 0.03, "turn_deg": 10, "combined": "end_together"},
            {"name": "lift", "dz_m": 0.1, "turn_deg": 15},
            {"name": "dump", "turn_deg": -30, "speed_m_s": 0.05}
        ]}"#,
    )
    .unwrap()
}

fn phase(name: &str, dx_m: f64, dz_m: f64, turn_deg: f64, pivot: PhasePivot) -> PhaseSpec {
    PhaseSpec {
        name: Some(name.into()),
        dx_m,
        dz_m,
        turn_deg,
        pivot,
        speed_m_s: None,
        duration_s: None,
        boom: None,
        combined: None,
    }
}

/// Degrees that convert back to exactly `rad` (a keyframe's `turn_deg`
/// for a method's turn in radians, so that the two paths agree to the bit
/// where a turn at its own rate divides by it).
fn degrees_of(rad: f64) -> f64 {
    let d = rad.to_degrees();
    [
        d,
        d.next_up(),
        d.next_down(),
        d.next_up().next_up(),
        d.next_down().next_down(),
    ]
    .into_iter()
    .find(|d| d.to_radians() == rad)
    .unwrap_or(d)
}

/// The same poses at the same times, bit for bit, and the same keyframes.
fn assert_same_path(a: &Trajectory, b: &Trajectory) {
    assert_eq!(a.keyframes(), b.keyframes());
    assert_eq!(a.phase_times(), b.phase_times());
    let t_end = a.duration_s();
    assert_eq!(t_end, b.duration_s());
    for i in 0..=400 {
        let t = t_end * i as f64 / 400.0;
        assert_eq!(a.lip(t), b.lip(t), "lip at {t}");
        assert_eq!(a.angle(t), b.angle(t), "angle at {t}");
        assert_eq!(a.lip_velocity(t), b.lip_velocity(t), "lip velocity at {t}");
        assert_eq!(a.angular_velocity(t), b.angular_velocity(t));
    }
}

/// Three of the paper's methods written as keyframes are the same paths,
/// bit for bit: the keyframes' moves, pivots and default speeds are the
/// methods' own.
#[test]
fn keyframes_reproduce_the_paper_methods() {
    use PhasePivot::{Heel, Hinge, Lip};
    let one_step = build(&serde_json::from_str(r#"{"method": "one_step"}"#).unwrap());
    let keyed = build(&TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", B, 0.0, 0.0, Lip),
            phase("tilt", 0.0, 0.0, 45.0, Hinge),
            phase("lift", 0.0, 0.15, 0.0, Lip),
        ],
    });
    assert_eq!(keyed.method(), "keyframes");
    assert_same_path(&one_step, &keyed);

    let excavation = build(&serde_json::from_str(r#"{"method": "excavation"}"#).unwrap());
    let keyed = build(&TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", B / 3.0, 0.0, 0.0, Lip),
            phase("lift_tilt", 0.0, 0.15, 45.0, Hinge),
        ],
    });
    assert_same_path(&excavation, &keyed);
    // the former one-step, about the heel
    let on_heel =
        build(&serde_json::from_str(r#"{"method": "one_step", "pivot": "heel"}"#).unwrap());
    let keyed = build(&TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", B, 0.0, 0.0, Lip),
            phase("tilt", 0.0, 0.0, 45.0, Heel),
            phase("lift", 0.0, 0.15, 0.0, Lip),
        ],
    });
    assert_same_path(&on_heel, &keyed);

    let coordinated = build(&serde_json::from_str(r#"{"method": "coordinated"}"#).unwrap());
    let beta = pile().beta_rad();
    // the advance's curl is tied to its distance (the coordinated method's
    // own timing under either `combined`)
    let advance = PhaseSpec {
        combined: Some(CombinedMotion::EndTogether),
        ..phase(
            "advance_tilt",
            0.15 * beta.cos(),
            0.15 * beta.sin(),
            beta.to_degrees(),
            Lip,
        )
    };
    let keyed = build(&TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", B / 3.0, 0.0, 0.0, Lip),
            advance,
            phase("lift", 0.0, 0.1, degrees_of(45f64.to_radians() - beta), Lip),
        ],
    });
    assert_same_path(&coordinated, &keyed);
}

/// A phase's time: its distance at its speed (the lift speed for a move
/// straight up or down, the forward speed otherwise, or its own), or its
/// turn at the tilt rate, whichever is longer, plus the ramp; unnamed
/// phases are numbered.
#[test]
fn keyframe_phases_take_their_speeds() {
    let s = Speeds {
        forward_m_s: 0.1,
        lift_m_s: 0.05,
        tilt_rad_s: 0.5,
        ramp_s: 0.02,
        combined: CombinedMotion::OwnRates,
    };
    let mut fast = phase("fast", 0.02, 0.0, 0.0, PhasePivot::Lip);
    fast.speed_m_s = Some(0.4);
    fast.name = None;
    let spec = TrajectorySpec::Keyframes {
        phases: vec![
            phase("forward", 0.03, 0.0, 0.0, PhasePivot::Lip),
            phase("up", 0.0, 0.04, 0.0, PhasePivot::Lip),
            phase("slope", 0.03, 0.04, 0.0, PhasePivot::Lip),
            phase("curl", 0.0, 0.01, 30.0, PhasePivot::Lip),
            fast,
        ],
    };
    let tr = Trajectory::build(&spec, &pile(), &s, DVec2::new(-0.05, 0.02), B).unwrap();
    let times = tr.phase_times();
    let names: Vec<&str> = times.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "approach", "forward", "up", "slope", "curl", "phase5", "end"
        ]
    );
    let took: Vec<f64> = times.windows(2).map(|w| w[1].1 - w[0].1).collect();
    let want = [
        (pile().surface_x(0.02) + 0.05) / 0.1,
        0.03 / 0.1,
        0.04 / 0.05,
        0.05 / 0.1,
        (0.01f64 / 0.05).max(30f64.to_radians() / 0.5),
        0.02 / 0.4,
    ];
    for (k, (t, w)) in took.iter().zip(want).enumerate() {
        assert!(
            (t - (w + s.ramp_s)).abs() < 1e-12,
            "phase {k}: {t} s vs {}",
            w + s.ramp_s
        );
    }
    // timed phases take exactly their time, ramps included, however fast
    // that drives the bucket; without ramps a path is a polyline in time
    let timed = |d: f64| PhaseSpec {
        duration_s: Some(d),
        ..phase("timed", 0.05, 0.02, 10.0, PhasePivot::Lip)
    };
    let tr = Trajectory::build(
        &TrajectorySpec::Keyframes {
            phases: vec![timed(0.25)],
        },
        &pile(),
        &s,
        DVec2::new(-0.05, 0.02),
        B,
    )
    .unwrap();
    let k = tr.keyframes();
    assert!((k[2].t_s - k[1].t_s - 0.25).abs() < 1e-12);
    let flat = Speeds { ramp_s: 0.0, ..s };
    let tr = Trajectory::build(
        &TrajectorySpec::Keyframes {
            phases: vec![
                timed(0.1),
                PhaseSpec {
                    name: Some("next".into()),
                    ..timed(0.3)
                },
            ],
        },
        &pile(),
        &flat,
        DVec2::new(-0.05, 0.02),
        B,
    )
    .unwrap();
    let k = tr.keyframes();
    assert!((k[2].t_s - k[1].t_s - 0.1).abs() < 1e-12);
    assert!((k[3].t_s - k[2].t_s - 0.3).abs() < 1e-12);
    // constant speed within a phase: 0.05 m in 0.1 s, then in 0.3 s
    let mid = 0.5 * (k[1].t_s + k[2].t_s);
    assert!(
        (tr.lip_velocity(mid).x - 0.5).abs() < 1e-9,
        "{:?}",
        tr.lip_velocity(mid)
    );
    let mid = 0.5 * (k[2].t_s + k[3].t_s);
    assert!((tr.lip_velocity(mid).x - 0.05 / 0.3).abs() < 1e-9);
    // the dump phase of the example turns at the tilt rate (its speed
    // moves nothing) and ends level with the angle summed over the phases
    let tr = build(&dig_and_dump());
    let end = tr.keyframes().last().unwrap();
    assert!((end.angle_rad - 15f64.to_radians()).abs() < 1e-12);
    assert_eq!(end.phase, "dump");
}

#[test]
fn bad_keyframes_name_the_phase_and_the_field() {
    use PhasePivot::Lip;
    let err = |phases: Vec<PhaseSpec>| {
        Trajectory::build(
            &TrajectorySpec::Keyframes { phases },
            &pile(),
            &speeds(),
            start(),
            B,
        )
        .unwrap_err()
    };
    let field_of = |e: &TrajectoryError| match e {
        TrajectoryError::Phase { index, field, .. } => (*index, *field),
        other => panic!("not a phase error: {other}"),
    };
    assert!(matches!(err(vec![]), TrajectoryError::Phases { .. }));
    let many = vec![phase("p", 0.001, 0.0, 0.0, Lip); MAX_KEYFRAME_PHASES + 1];
    assert!(matches!(err(many), TrajectoryError::Phases { .. }));
    let ok = phase("insert", 0.05, 0.0, 0.0, Lip);
    for (bad, field) in [
        (phase("x", f64::NAN, 0.0, 0.0, Lip), Some("dx_m")),
        (phase("x", 0.0, f64::INFINITY, 0.0, Lip), Some("dz_m")),
        (phase("x", 0.0, 0.0, 0.0, Lip), None),
        (phase("hold", 0.0, 0.01, 0.0, Lip), Some("name")),
        (phase("../up", 0.0, 0.01, 0.0, Lip), Some("name")),
        (phase("", 0.0, 0.01, 0.0, Lip), Some("name")),
        (phase("insert", 0.0, 0.01, 0.0, Lip), Some("name")),
        (
            PhaseSpec {
                speed_m_s: Some(0.0),
                ..phase("up", 0.0, 0.01, 0.0, Lip)
            },
            Some("speed_m_s"),
        ),
        (
            PhaseSpec {
                duration_s: Some(0.06),
                ..phase("up", 0.0, 0.01, 0.0, Lip)
            },
            Some("duration_s"),
        ),
        (
            PhaseSpec {
                duration_s: Some(f64::INFINITY),
                ..phase("up", 0.0, 0.01, 0.0, Lip)
            },
            Some("duration_s"),
        ),
        (
            PhaseSpec {
                duration_s: Some(1.0),
                speed_m_s: Some(0.1),
                ..phase("up", 0.0, 0.01, 0.0, Lip)
            },
            Some("duration_s"),
        ),
    ] {
        let e = err(vec![ok.clone(), bad.clone()]);
        assert_eq!(field_of(&e), (1, field), "{bad:?}: {e}");
    }
    // the bucket angle summed over the phases stays within 90 deg
    let e = err(vec![
        phase("up", 0.0, 0.1, 60.0, Lip),
        phase("more", 0.0, 0.01, 40.0, Lip),
    ]);
    assert_eq!(field_of(&e), (1, Some("turn_deg")), "{e}");
    assert!(e.to_string().contains("100 deg"), "{e}");
    // tilting back about the lip on the floor drives the heel into it
    let e = err(vec![ok.clone(), phase("curl", 0.0, 0.0, 30.0, Lip)]);
    assert!(
        matches!(&e, TrajectoryError::BelowFloor { point: "heel", phase, .. } if phase == "curl"),
        "{e}"
    );
    // unknown fields and pivots are refused when the scene is read
    for json in [
        r#"{"method": "keyframes", "phases": [{"dx": 0.1}]}"#,
        r#"{"method": "keyframes", "phases": [{"dx_m": 0.1, "pivot": "toe"}]}"#,
        r#"{"method": "keyframes"}"#,
    ] {
        assert!(
            serde_json::from_str::<TrajectorySpec>(json).is_err(),
            "{json}"
        );
    }
}

#[test]
fn velocities_match_finite_differences_and_are_continuous() {
    let s = speeds();
    for spec in all_specs() {
        let tr = build(&spec);
        let t_end = tr.duration_s();
        // Largest possible acceleration: the cosine ramp's peak slope
        // (pi / 2) v_max / r, with v_max the largest lip speed (the tilt's
        // lip speed about the heel is tilt_rad_s * B).
        // the pivot's speed and the turn about it, the hinge the farthest
        // pivot from the lip
        let lever = BucketPivots::of_bottom(B).hinge.length().max(B);
        let v_max = (s.forward_m_s.max(s.lift_m_s) + s.tilt_rad_s * lever) * 1.5;
        let a_max = std::f64::consts::FRAC_PI_2 * v_max / s.ramp_s;
        let w_max = std::f64::consts::FRAC_PI_2 * s.tilt_rad_s / s.ramp_s;
        let n = 20000;
        let dt = t_end / n as f64;
        let h = 1e-6;
        let mut prev_v = tr.lip_velocity(0.0);
        let mut prev_w = tr.angular_velocity(0.0);
        for i in 0..=n {
            let t = i as f64 * dt;
            let v = tr.lip_velocity(t);
            let w = tr.angular_velocity(t);
            // Continuity: no jump larger than the ramp's acceleration allows.
            assert!(
                (v - prev_v).length() <= a_max * dt + 1e-12,
                "{}: jump at {t}",
                tr.method()
            );
            assert!((w - prev_w).abs() <= w_max * dt + 1e-12);
            prev_v = v;
            prev_w = w;
            // Finite difference (central, clamped to the trajectory).
            let (t0, t1) = ((t - h).max(0.0), (t + h).min(t_end));
            let fd = (tr.lip(t1) - tr.lip(t0)) / (t1 - t0);
            let fdw = (tr.angle(t1) - tr.angle(t0)) / (t1 - t0);
            assert!(
                (fd - v).length() < 1e-6,
                "{}: v {v:?} vs fd {fd:?} at {t}",
                tr.method()
            );
            assert!((fdw - w).abs() < 1e-5);
            // A point of the bucket (the heel) moves consistently too.
            let heel = DVec2::new(-B, 0.0);
            let fdh = (tr.pose_about(heel, t1).0 - tr.pose_about(heel, t0).0) / (t1 - t0);
            assert!((fdh - tr.point_velocity(heel, t)).length() < 1e-6);
        }
        // At every phase change the velocity is zero on both sides.
        for (_, t) in tr.phase_times() {
            for tt in [t - 1e-9, t, t + 1e-9] {
                assert!(tr.lip_velocity(tt).length() < 1e-6);
                assert!(tr.angular_velocity(tt).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn pose_conventions() {
    let tr = build(&all_specs()[0]);
    let t = tr.duration_s();
    let a = tr.angle(t);
    assert!(a > 0.0);
    // Tilted back: the lip is above the heel.
    let (heel, _) = tr.pose_about(DVec2::new(-B, 0.0), t);
    assert!(tr.lip(t).y > heel.y);
    // The 3-D rotation agrees with the 2-D one on the bucket-frame x axis.
    let q = tr.rotation(t);
    let x = q * DVec3::X;
    assert!((x - DVec3::new(a.cos(), 0.0, a.sin())).length() < 1e-12);
    assert!((tr.angular_velocity3(t).y + tr.angular_velocity(t)).abs() < 1e-15);
    assert_eq!(tr.lip3(t, 0.5).y, 0.5);
    // Outside the time range the pose is held.
    assert_eq!(tr.lip(-1.0), start());
    assert_eq!(tr.lip(t + 5.0), tr.lip(t));
}

#[test]
fn spec_serde_and_report() {
    let s: TrajectorySpec =
        serde_json::from_str(r#"{"method": "optimised", "l_m": 0.045}"#).unwrap();
    assert_eq!(s, optimised_spec(0.045));
    let back: TrajectorySpec = serde_json::from_value(serde_json::to_value(&s).unwrap()).unwrap();
    assert_eq!(back, s);
    assert!(serde_json::from_str::<TrajectorySpec>(r#"{"method": "optimised", "x": 1}"#).is_err());
    for spec in all_specs() {
        let tr = build(&spec);
        let r = tr.report();
        assert_eq!(r.method, spec.method());
        assert_eq!(r.keyframes.len(), tr.keyframes().len());
        let back: crate::trajectory::TrajectoryReport =
            serde_json::from_value(serde_json::to_value(&r).unwrap()).unwrap();
        assert_eq!(back, r, "the record reads back as written");
    }
    let r = serde_json::to_value(build(&optimised_spec(0.06)).report()).unwrap();
    for key in [
        "l_m",
        "L_m",
        "h_m",
        "top_height_m",
        "h_max_m",
        "swept_volume_m3",
    ] {
        assert!(r["optimised"][key].is_number(), "{key}");
    }
}

/// A tilt about the hinge keeps the hinge where it is and carries the lip
/// on its arc about it: with the hinge `h` (bucket frame), after the insert
/// the hinge is at `lip + h`, and at angle a the lip is `hinge_w - rot(a, h)`.
#[test]
fn a_tilt_about_the_hinge_keeps_the_hinge_fixed() {
    let pivots = BucketPivots::of_bottom(B);
    assert!(close(pivots.hinge, DVec2::new(-0.125, 0.035), 1e-15));
    let spec = TrajectorySpec::OneStep {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.15,
        pivot: PhasePivot::Hinge,
    };
    let tr = build(&spec);
    let s = speeds();
    let t45 = 45f64.to_radians();
    let (p0, pa, pb) = (start(), DVec2::ZERO, DVec2::new(B, 0.0));
    let hinge_w = pb + pivots.hinge;
    let about_hinge = |a: f64| hinge_w - rot(a, pivots.hinge);
    let pc = about_hinge(t45);
    let pd = pc + DVec2::new(0.0, 0.15);
    check(
        &tr,
        &[(p0, 0.0), (pa, 0.0), (pb, 0.0), (pc, t45), (pd, t45)],
        &[
            ((p0 + pa) / 2.0, 0.0),
            ((pa + pb) / 2.0, 0.0),
            (about_hinge(t45 / 2.0), t45 / 2.0),
            ((pc + pd) / 2.0, t45),
        ],
        &[
            dur(0.05 / s.forward_m_s),
            dur(B / s.forward_m_s),
            dur(t45 / s.tilt_rad_s),
            dur(0.15 / s.lift_m_s),
        ],
    );
    // the closed form of the default bucket: the lip rises 99 mm and moves
    // 12 mm back at 45 deg
    let c = 0.5f64.sqrt();
    let expected = DVec2::new(
        B - 0.125 + 0.125 * c + 0.035 * c,
        0.035 + 0.125 * c - 0.035 * c,
    );
    assert!(close(pc, expected, 1e-12), "{pc:?} vs {expected:?}");
    assert!((pc.y - 0.0986).abs() < 1e-4 && (pb.x - pc.x - 0.0119).abs() < 1e-4);
    // the hinge stays put through the tilt
    let kf = tr.keyframes();
    for i in 0..=20 {
        let t = kf[2].t_s + (kf[3].t_s - kf[2].t_s) * i as f64 / 20.0;
        assert!(close(tr.pose_about(pivots.hinge, t).0, hinge_w, 1e-12));
    }
}

/// Combined moves about the hinge: the hinge runs on the move's line (up
/// by h in the optimised phase 3, along the slope in the coordinated
/// advance) while the bucket turns about it; a keyframes phase about the
/// hinge is the same path.
#[test]
fn combined_moves_about_the_hinge_carry_the_hinge_on_the_line() {
    let pivots = BucketPivots::of_bottom(B);
    let t45 = 45f64.to_radians();
    let spec = TrajectorySpec::Optimised {
        l_m: 0.06,
        capacity_m3: PAPER_CAPACITY_M3,
        width_m: PAPER_WIDTH_M,
        h_max_m: PAPER_H_MAX_M,
        tilt_deg: 45.0,
        pivot: PhasePivot::Hinge,
    };
    let tr = build(&spec);
    let g = *tr.optimised_geometry().unwrap();
    let kf = tr.keyframes();
    let (k2, k3) = (&kf[3], &kf[4]);
    assert_eq!(k3.phase, "phase3_tilt_lift");
    let h0 = k2.lip + rot(0.0, pivots.hinge);
    let h1 = k3.lip + rot(t45, pivots.hinge);
    assert!(
        close(h1 - h0, DVec2::new(0.0, g.h_m), 1e-12),
        "{:?}",
        h1 - h0
    );
    for i in 0..=20 {
        let t = k2.t_s + (k3.t_s - k2.t_s) * i as f64 / 20.0;
        let h = tr.pose_about(pivots.hinge, t).0;
        assert!(
            (h.x - h0.x).abs() < 1e-12,
            "the hinge rises on a vertical line"
        );
    }
    // the same phase written as keyframes about the hinge
    let keyed = TrajectorySpec::Keyframes {
        phases: vec![
            phase("phase1_insert", g.l_m, 0.0, 0.0, PhasePivot::Lip),
            phase(
                "phase2_slope",
                g.big_l_m * pile().beta_rad().cos(),
                g.big_l_m * pile().beta_rad().sin(),
                0.0,
                PhasePivot::Lip,
            ),
            PhaseSpec {
                speed_m_s: Some(speeds().lift_m_s),
                ..phase("phase3_tilt_lift", 0.0, g.h_m, 45.0, PhasePivot::Hinge)
            },
        ],
    };
    let kt = build(&keyed);
    for (a, b) in tr.keyframes().iter().zip(kt.keyframes()) {
        assert!(close(a.lip, b.lip, 1e-12) && (a.angle_rad - b.angle_rad).abs() < 1e-12);
    }
    // the coordinated advance about the hinge
    let spec = TrajectorySpec::Coordinated {
        insert_m: None,
        advance_m: 0.1,
        tilt_deg: 45.0,
        lift_m: 0.05,
        pivot: PhasePivot::Hinge,
        advance_tilt_deg: Some(45.0),
    };
    let tr = build(&spec);
    let kf = tr.keyframes();
    let i = kf.iter().position(|k| k.phase == "advance_tilt").unwrap();
    let d = (kf[i].lip + rot(kf[i].angle_rad, pivots.hinge))
        - (kf[i - 1].lip + rot(kf[i - 1].angle_rad, pivots.hinge));
    let beta = pile().beta_rad();
    assert!(
        close(d, 0.1 * DVec2::new(beta.cos(), beta.sin()), 1e-12),
        "{d:?}"
    );
    // and the pivots serialise by name, the old defaults left out
    let v = serde_json::to_value(&spec).unwrap();
    assert_eq!(v["pivot"], "hinge");
    let plain: TrajectorySpec = serde_json::from_str(r#"{"method": "one_step"}"#).unwrap();
    assert!(matches!(
        plain,
        TrajectorySpec::OneStep {
            pivot: PhasePivot::Hinge,
            ..
        }
    ));
    assert!(serde_json::to_value(&plain).unwrap().get("pivot").is_none());
    let back: TrajectorySpec =
        serde_json::from_str(r#"{"method": "step_by_step", "return_pivot": "heel"}"#).unwrap();
    assert!(matches!(
        back,
        TrajectorySpec::StepByStep {
            pivot: PhasePivot::Heel,
            return_pivot: PhasePivot::Heel,
            ..
        }
    ));
}

/// Step-by-step tilting back about the pivot it rose on: the bucket comes
/// back to the floor each step and the next insert starts there,
/// `step_insert` further in.
#[test]
fn step_by_step_returns_to_the_floor_about_its_own_pivot() {
    let tr = build(
        &serde_json::from_str(
            r#"{"method": "step_by_step", "step_insert_m": 0.03, "steps": 3, "return_pivot": "heel"}"#,
        )
        .unwrap(),
    );
    let a = 15f64.to_radians();
    let kf = tr.keyframes();
    for i in 1..=3 {
        let name = |what: &str| format!("step{i}_{what}");
        let at = |what: &str| kf.iter().find(|k| k.phase == name(what)).unwrap();
        let inserted = DVec2::new(0.03 * i as f64, 0.0);
        assert!(close(at("insert").lip, inserted, 1e-12), "step {i}");
        // up about the heel fixed at the lip's point B behind
        assert!(close(
            at("tilt_up").lip,
            about_heel(inserted - DVec2::new(B, 0.0), a),
            1e-12
        ));
        // and back down to the same place
        assert!(close(at("tilt_back").lip, inserted, 1e-12), "step {i}");
        assert_eq!(at("tilt_back").angle_rad, 0.0);
    }
}

/// A boom swing: the hinge runs on the arc about the boom's pin (its
/// distance from the pin fixed, its end `pin + rot(sweep, r0)`) while the
/// bucket curls about it; an excavation with `boom_pin_m` raises the hinge
/// by exactly `lift_m` on that arc.
#[test]
fn a_boom_swing_carries_the_hinge_on_its_arc() {
    let pivots = BucketPivots::of_bottom(B);
    let pin_rel = DVec2::new(-0.4, 0.15);
    let spec = TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", 0.03, 0.0, 0.0, PhasePivot::Lip),
            PhaseSpec {
                boom: Some(BoomSpec {
                    pin_m: pin_rel.to_array(),
                    turn_deg: 20.0,
                }),
                ..phase("swing", 0.0, 0.0, 45.0, PhasePivot::Hinge)
            },
        ],
    };
    let tr = build(&spec);
    let kf = tr.keyframes();
    let (k0, k1) = (&kf[2], &kf[3]);
    let hinge0 = k0.lip + rot(k0.angle_rad, pivots.hinge);
    let pin = hinge0 + pin_rel;
    let sweep = 20f64.to_radians();
    let expected_end = pin + rot(sweep, -pin_rel);
    let hinge1 = k1.lip + rot(k1.angle_rad, pivots.hinge);
    assert!(
        close(hinge1, expected_end, 1e-12),
        "{hinge1:?} vs {expected_end:?}"
    );
    assert!((k1.angle_rad - 45f64.to_radians()).abs() < 1e-12);
    let s = speeds();
    let arc = sweep * pin_rel.length();
    let cruise = (arc / s.lift_m_s).max(45f64.to_radians() / s.tilt_rad_s);
    assert!((k1.t_s - k0.t_s - dur(cruise)).abs() < 1e-12);
    for i in 0..=40 {
        let t = k0.t_s + (k1.t_s - k0.t_s) * i as f64 / 40.0;
        let h = tr.pose_about(pivots.hinge, t).0;
        assert!(
            ((h - pin).length() - pin_rel.length()).abs() < 1e-12,
            "on the arc at {t}"
        );
        // the velocity is the arc's: finite differences agree
        let e = 1e-6;
        let (ta, tb) = ((t - e).max(0.0), (t + e).min(tr.duration_s()));
        let fd = (tr.lip(tb) - tr.lip(ta)) / (tb - ta);
        assert!((fd - tr.lip_velocity(t)).length() < 1e-6, "{t}");
    }
    // excavation on the boom: the hinge rises by lift_m on the arc
    let exc = TrajectorySpec::Excavation {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.15,
        pivot: PhasePivot::Hinge,
        boom_pin_m: Some([-0.4, 0.15]),
    };
    let tr = build(&exc);
    let kf = tr.keyframes();
    let (a, b) = (&kf[kf.len() - 2], &kf[kf.len() - 1]);
    let (ha, hb) = (
        a.lip + rot(a.angle_rad, pivots.hinge),
        b.lip + rot(b.angle_rad, pivots.hinge),
    );
    assert!((hb.y - ha.y - 0.15).abs() < 1e-12, "{}", hb.y - ha.y);
    assert!(((hb - (ha + pin_rel)).length() - pin_rel.length()).abs() < 1e-12);
    // unlike a vertical lift, the arc moves the hinge along x too
    assert!((hb.x - ha.x).abs() > 1e-3, "{}", hb.x - ha.x);
    // a boom that cannot reach, a pin in front, a boom phase that also moves
    let reach = TrajectorySpec::Excavation {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.9,
        pivot: PhasePivot::Hinge,
        boom_pin_m: Some([-0.4, 0.15]),
    };
    let e = Trajectory::build(&reach, &pile(), &speeds(), start(), B).unwrap_err();
    assert!(e.to_string().contains("cannot raise the hinge"), "{e}");
    let front = TrajectorySpec::Excavation {
        insert_m: None,
        tilt_deg: 45.0,
        lift_m: 0.1,
        pivot: PhasePivot::Hinge,
        boom_pin_m: Some([0.4, 0.15]),
    };
    let e = Trajectory::build(&front, &pile(), &speeds(), start(), B).unwrap_err();
    assert!(e.to_string().contains("behind the hinge"), "{e}");
    let both = TrajectorySpec::Keyframes {
        phases: vec![PhaseSpec {
            boom: Some(BoomSpec {
                pin_m: [-0.4, 0.15],
                turn_deg: 10.0,
            }),
            ..phase("swing", 0.02, 0.0, 0.0, PhasePivot::Hinge)
        }],
    };
    let e = Trajectory::build(&both, &pile(), &speeds(), start(), B).unwrap_err();
    assert!(e.to_string().contains("boom"), "{e}");
}

/// A phase that lifts and curls at once: under the paper's assumption 4
/// each motion runs at its own speed from the phase's start, so the lift
/// (0.01 m at 0.05 m/s) is over while the curl (30 deg at 0.5 rad/s) goes
/// on; the phase lasts as long as the curl. Stretched to end together, the
/// lift is still under way then. Both against the ramped profile's closed
/// form, and the velocities against finite differences.
#[test]
fn combined_motions_run_at_their_own_rates() {
    let own = Speeds {
        forward_m_s: 0.1,
        lift_m_s: 0.05,
        tilt_rad_s: 0.5,
        ramp_s: 0.02,
        combined: CombinedMotion::OwnRates,
    };
    let together = Speeds {
        combined: CombinedMotion::EndTogether,
        ..own
    };
    let spec = |pivot| TrajectorySpec::Keyframes {
        phases: vec![phase("curl", 0.0, 0.01, 30.0, pivot)],
    };
    let turn = 30f64.to_radians();
    let (lift_s, turn_s) = (0.01 / 0.05, turn / 0.5);
    for pivot in [PhasePivot::Lip, PhasePivot::Hinge] {
        let a = Trajectory::build(&spec(pivot), &pile(), &own, DVec2::new(-0.05, 0.05), B).unwrap();
        let b = Trajectory::build(&spec(pivot), &pile(), &together, DVec2::new(-0.05, 0.05), B)
            .unwrap();
        // the same phase length, the same end pose
        assert_eq!(a.phase_times(), b.phase_times());
        let t0 = a.phase_times()[1].1;
        let end = a.duration_s();
        assert!((end - t0 - (turn_s + 0.02)).abs() < 1e-12);
        assert!((a.lip(end) - b.lip(end)).length() < 1e-12);
        assert!((a.angle(end) - turn).abs() < 1e-12);
        let lift = Profile {
            cruise_s: lift_s,
            ramp_s: 0.02,
        };
        let curl = Profile {
            cruise_s: turn_s,
            ramp_s: 0.02,
        };
        let stretched = Profile {
            cruise_s: turn_s,
            ramp_s: 0.02,
        };
        let p = BucketPivots::of_bottom(B).point(pivot);
        for tl in [0.01, 0.1, lift_s + 0.02, 0.5, 0.9, turn_s] {
            let t = t0 + tl;
            // the pivot point rises with the lift's own profile, the angle
            // with the curl's
            assert!((a.angle(t) - curl.s(tl) * turn).abs() < 1e-12, "{tl}");
            let (pa, _) = a.pose_about(p, t);
            let (pa0, _) = a.pose_about(p, t0);
            assert!(((pa - pa0).y - lift.s(tl) * 0.01).abs() < 1e-12, "{tl}");
            assert!((pa - pa0).x.abs() < 1e-12);
            let (pb, _) = b.pose_about(p, t);
            assert!(
                ((pb - pa0).y - stretched.s(tl) * 0.01).abs() < 1e-12,
                "{tl}"
            );
            // velocities are the derivatives of the poses
            let h = 1e-6;
            let fd = (a.lip(t + h) - a.lip(t - h)) / (2.0 * h);
            assert!(
                (fd - a.lip_velocity(t)).length() < 1e-6,
                "{tl}: {fd} vs {}",
                a.lip_velocity(t)
            );
            let fw = (a.angle(t + h) - a.angle(t - h)) / (2.0 * h);
            assert!((fw - a.angular_velocity(t)).abs() < 1e-6);
        }
        // once the lift is done the pivot stays while the curl goes on
        let (done, _) = a.pose_about(p, t0 + lift_s + 0.02);
        let (later, _) = a.pose_about(p, t0 + 0.9);
        assert!((done - later).length() < 1e-12);
        assert!(a.angle(t0 + 0.9) > a.angle(t0 + lift_s + 0.02) + 0.1);
    }
}

/// A turn shorter than the move keeps to its own rate too, and a phase
/// that only moves or only turns is the same path under either timing.
#[test]
fn the_shorter_motion_ends_first_and_single_motions_do_not_change() {
    let own = Speeds {
        forward_m_s: 0.1,
        lift_m_s: 0.1,
        tilt_rad_s: 1.0,
        ramp_s: 0.02,
        combined: CombinedMotion::OwnRates,
    };
    let together = Speeds {
        combined: CombinedMotion::EndTogether,
        ..own
    };
    let start = DVec2::new(-0.05, 0.02);
    let long_move = TrajectorySpec::Keyframes {
        phases: vec![phase("advance_curl", 0.06, 0.0, 5.0, PhasePivot::Lip)],
    };
    let a = Trajectory::build(&long_move, &pile(), &own, start, B).unwrap();
    let t0 = a.phase_times()[1].1;
    let turn_s = 5f64.to_radians() / 1.0;
    // the curl is over after its own cruise and ramp, the move is not
    let t = t0 + turn_s + 0.02;
    assert!((a.angle(t) - 5f64.to_radians()).abs() < 1e-12);
    assert!(a.lip(t).x < a.lip(a.duration_s()).x - 0.01);
    let singles = TrajectorySpec::Keyframes {
        phases: vec![
            phase("insert", 0.04, 0.0, 0.0, PhasePivot::Lip),
            phase("tilt", 0.0, 0.0, 20.0, PhasePivot::Heel),
            phase("lift", 0.0, 0.03, 0.0, PhasePivot::Lip),
        ],
    };
    assert_same_path(
        &Trajectory::build(&singles, &pile(), &own, start, B).unwrap(),
        &Trajectory::build(&singles, &pile(), &together, start, B).unwrap(),
    );
}

/// `speeds.combined` in a scene: either timing by name, the default when
/// it is left out, anything else refused naming the two.
#[test]
fn combined_timing_is_read_by_name() {
    let together: Speeds = serde_json::from_str(r#"{"combined": "end_together"}"#).unwrap();
    assert_eq!(together.combined, CombinedMotion::EndTogether);
    assert_eq!(together.forward_m_s, Speeds::default().forward_m_s);
    let left_out: Speeds = serde_json::from_str(r#"{"ramp_s": 0.02}"#).unwrap();
    assert_eq!(left_out.combined, CombinedMotion::OwnRates);
    let err = serde_json::from_str::<Speeds>(r#"{"combined": "sideways"}"#).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("end_together") && text.contains("own_rates"),
        "{text}"
    );
}

/// Coordinated's advance curls to the slope's angle as the lip runs up the
/// slope line under either timing (the curl at its own rate would run
/// ahead and swing the heel below the floor); its lift, which moves and
/// curls, is what the timing changes: under own rates the rest of the curl
/// ends before the lift does, the end pose the same.
#[test]
fn coordinated_keeps_its_advance_tied_under_either_timing() {
    let spec: TrajectorySpec = serde_json::from_str(r#"{"method": "coordinated"}"#).unwrap();
    let own = build(&spec);
    let tied = build_together(&spec);
    // (name, start): approach, insert, advance_tilt, lift, end
    let times = own.phase_times();
    assert_eq!(times, tied.phase_times(), "phase starts");
    assert_eq!(times[2].0, "advance_tilt");
    let (advance_start, advance_end) = (times[2].1, times[3].1);
    for i in 0..=100 {
        let t = advance_start + (advance_end - advance_start) * i as f64 / 100.0;
        assert_eq!(own.lip(t), tied.lip(t), "advance at {t}");
        assert_eq!(own.angle(t), tied.angle(t), "advance at {t}");
    }
    let end = own.duration_s();
    assert!((own.lip(end) - tied.lip(end)).length() < 1e-12);
    assert!((own.angle(end) - tied.angle(end)).abs() < 1e-12);
    // half way through the lift the curl at its own rate is further on
    let mid = (advance_end + end) / 2.0;
    assert!(own.angle(mid) > tied.angle(mid) + 0.01);
}

/// A keyframes phase's own `combined` overrides the scene's: the phase
/// timed end-together under own-rate speeds is the end-together path, bit
/// for bit, and the reverse; with a `duration_s` it is refused by name.
#[test]
fn a_keyframes_phase_names_its_own_timing() {
    let curl = |combined| TrajectorySpec::Keyframes {
        phases: vec![PhaseSpec {
            combined,
            ..phase("curl", 0.0, 0.01, 30.0, PhasePivot::Hinge)
        }],
    };
    let start = DVec2::new(-0.05, 0.05);
    let with = |spec: &TrajectorySpec, s: &Speeds| {
        Trajectory::build(spec, &pile(), s, start, B).expect("builds")
    };
    let (own, tied) = (speeds(), together());
    assert_eq!(own.combined, CombinedMotion::OwnRates, "the default");
    let same = |a: &Trajectory, b: &Trajectory| {
        let end = a.duration_s();
        assert_eq!(end, b.duration_s());
        (0..=200).all(|i| {
            let t = end * i as f64 / 200.0;
            a.lip(t) == b.lip(t) && a.angle(t) == b.angle(t)
        })
    };
    let together_phase = with(&curl(Some(CombinedMotion::EndTogether)), &own);
    assert!(same(&together_phase, &with(&curl(None), &tied)));
    assert!(!same(&together_phase, &with(&curl(None), &own)));
    let own_phase = with(&curl(Some(CombinedMotion::OwnRates)), &tied);
    assert!(same(&own_phase, &with(&curl(None), &own)));
    let timed = TrajectorySpec::Keyframes {
        phases: vec![PhaseSpec {
            combined: Some(CombinedMotion::OwnRates),
            duration_s: Some(0.5),
            ..phase("curl", 0.0, 0.01, 30.0, PhasePivot::Hinge)
        }],
    };
    let err = Trajectory::build(&timed, &pile(), &own, start, B).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("combined") && text.contains("duration_s"),
        "{text}"
    );
}
