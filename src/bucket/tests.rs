use super::*;

fn default_bucket() -> Bucket {
    Bucket::new(BucketSpec::default()).expect("default bucket builds")
}

fn field_of(e: &BucketError) -> &'static str {
    match e {
        BucketError::InvalidField { field, .. } => field,
        other => panic!("expected InvalidField, got {other}"),
    }
}

#[test]
fn default_capacity_matches_paper_by_polygon() {
    let b = default_bucket();
    let v = b.struck_capacity_m3();
    let rel = (v - PAPER_CAPACITY_M3).abs() / PAPER_CAPACITY_M3;
    assert!(rel < 0.02, "capacity {v} m3, {:.3}% off", rel * 100.0);
    // The chosen default is in fact much closer than 2 %.
    assert!(rel < 0.002, "capacity {v} m3, {:.3}% off", rel * 100.0);
    assert!((b.struck_area_m2() * 0.103 - v).abs() < 1e-15);
}

#[test]
fn default_back_height_hits_v0() {
    let h = BucketSpec::default()
        .back_height_for_capacity(PAPER_CAPACITY_M3)
        .unwrap();
    assert!((h - DEFAULT_BACK_HEIGHT_M).abs() < 1e-4, "solved h = {h}");
    let s = BucketSpec {
        back_height_m: h,
        ..BucketSpec::default()
    };
    let v = s.struck_capacity_m3().unwrap();
    assert!((v - PAPER_CAPACITY_M3).abs() < 1e-12);
}

#[test]
fn capacity_by_divergence_theorem_agrees() {
    let b = default_bucket();
    let vm = b.struck_capacity_from_mesh_m3();
    let vp = b.struck_capacity_m3();
    assert!((vm - vp).abs() / vp < 0.01, "mesh {vm} vs polygon {vp}");
    assert!((vm - PAPER_CAPACITY_M3).abs() / PAPER_CAPACITY_M3 < 0.02);
    // The closed solid is consistently outward oriented: signed volume > 0.
    let (v, t) = b.struck_solid_mesh();
    let signed: f64 = t
        .iter()
        .map(|t| v[t[0] as usize].dot(v[t[1] as usize].cross(v[t[2] as usize])))
        .sum::<f64>()
        / 6.0;
    assert!(signed > 0.0);
    // Translation invariance of the closed-mesh volume (a real closed solid).
    let shifted: Vec<DVec3> = v.iter().map(|p| *p + DVec3::new(0.3, -0.2, 0.7)).collect();
    assert!((capacity_from_mesh(&shifted, &t) - vm).abs() < 1e-12);
}

#[test]
fn capacity_by_grid_over_contains_agrees() {
    // Independent of the shoelace formula: count cell centres inside.
    let b = default_bucket();
    let (lo, hi) = b.vertices.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let n = 200;
    let d = (hi - lo) / n as f64;
    // Across y the struck volume is a prism: sample x-z finely, y coarsely.
    let ny = 10;
    let dy = (hi.y - lo.y) / ny as f64;
    let mut count = 0usize;
    for i in 0..n {
        for k in 0..n {
            for j in 0..ny {
                let p = DVec3::new(
                    lo.x + (i as f64 + 0.5) * d.x,
                    lo.y + (j as f64 + 0.5) * dy,
                    lo.z + (k as f64 + 0.5) * d.z,
                );
                if b.contains(p) {
                    count += 1;
                }
            }
        }
    }
    let vg = count as f64 * d.x * d.z * dy;
    let vp = b.struck_capacity_m3();
    assert!((vg - vp).abs() / vp < 0.01, "grid {vg} vs polygon {vp}");
}

#[test]
fn profile_is_closed_simple_convex() {
    let b = default_bucket();
    let p = &b.profile.points;
    assert_eq!(p[0], DVec2::ZERO, "starts at the lip");
    assert_eq!(
        p.len(),
        2 + 4 + 1,
        "lip, heel tangent, 4 arc points, back top"
    );
    let top = *p.last().unwrap();
    assert!((top.y - DEFAULT_BACK_HEIGHT_M).abs() < 1e-12);
    assert!(b.profile.is_convex_clockwise());
    assert!(b.profile.signed_area() < 0.0);
    // Non-adjacent edges do not intersect (simple), checked explicitly.
    let n = p.len();
    let seg_cross = |a: DVec2, b2: DVec2, c: DVec2, d: DVec2| {
        let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
        o(a, b2, c) * o(a, b2, d) < 0.0 && o(c, d, a) * o(c, d, b2) < 0.0
    };
    for i in 0..n {
        for j in i + 2..n {
            if (j + 1) % n == i {
                continue;
            }
            assert!(!seg_cross(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]));
        }
    }
    // Heel arc points lie on the circle of the heel radius.
    let c = DVec2::new(-0.09, 0.02);
    for q in &p[2..=5] {
        assert!(((*q - c).length() - 0.02).abs() < 1e-12);
    }
    // With a lip plate the profile gets a seam but the same capacity.
    let s = BucketSpec {
        lip_length_m: 0.01,
        ..BucketSpec::default()
    };
    let bl = Bucket::new(s).unwrap();
    assert_eq!(bl.profile.points[1], DVec2::new(-0.01, 0.0));
    assert!((bl.struck_capacity_m3() - b.struck_capacity_m3()).abs() < 1e-15);
}

#[test]
fn mesh_is_clean_and_on_the_surfaces() {
    let b = default_bucket();
    let hw = 0.5 * b.spec.inner_width_m;
    assert!(!b.triangles.is_empty());
    let mut min_edge = f64::MAX;
    for t in &b.triangles {
        assert!(t.iter().all(|&i| (i as usize) < b.vertices.len()));
        let [a, c, d] = t.map(|i| b.vertices[i as usize]);
        let area = 0.5 * (c - a).cross(d - a).length();
        let longest = (c - a).length().max((d - c).length()).max((a - d).length());
        assert!(area > 0.01 * longest * longest, "degenerate {t:?}");
        for e in [(c - a).length(), (d - c).length(), (a - d).length()] {
            min_edge = min_edge.min(e);
        }
    }
    // Coarse: the shortest edge (a heel-arc segment) is about 5 mm.
    assert!(min_edge > 0.004, "min edge {min_edge}");
    let on_profile = |q: DVec2| {
        let p = &b.profile.points;
        (0..p.len() - 1).any(|i| {
            let (a, c) = (p[i], p[i + 1]);
            let u = c - a;
            let s = ((q - a).dot(u) / u.length_squared()).clamp(0.0, 1.0);
            (a + s * u - q).length() < 1e-12
        })
    };
    for v in &b.vertices {
        assert!(v.y >= -hw - 1e-15 && v.y <= hw + 1e-15);
        let on_side = (v.y.abs() - hw).abs() < 1e-15 && b.profile.contains(DVec2::new(v.x, v.z));
        assert!(
            on_side || on_profile(DVec2::new(v.x, v.z)),
            "{v} off the surfaces"
        );
    }
    // Every triangle lies on one plate: either a side plate or a strip.
    for t in &b.triangles {
        let ys = t.map(|i| b.vertices[i as usize].y);
        let side =
            ys.iter().all(|y| (y - hw).abs() < 1e-15) || ys.iter().all(|y| (y + hw).abs() < 1e-15);
        let strip = ys.iter().any(|y| *y > 0.0) && ys.iter().any(|y| *y < 0.0);
        assert!(side || strip);
    }
    // Without side plates only the strips remain.
    let ns = Bucket::new(BucketSpec {
        side_plates: false,
        ..BucketSpec::default()
    })
    .unwrap();
    assert_eq!(ns.triangles.len(), 2 * (ns.profile.points.len() - 1));
    assert_eq!(
        b.triangles.len(),
        ns.triangles.len() + 2 * b.profile.points.len()
    );
}

#[test]
fn contains_lip_and_back_regions() {
    let b = default_bucket();
    // Just behind the lip, just above the bottom.
    assert!(b.contains(DVec3::new(-0.005, 0.0, 0.001)));
    assert!(b.contains(DVec3::new(-0.005, 0.05, 0.001)));
    // In front of the back plate, near its top, under the strike line.
    let top = *b.profile.points.last().unwrap();
    assert!(b.contains(DVec3::new(top.x + 0.01, 0.0, top.y - 0.01)));
    // Middle of the bucket.
    assert!(b.contains(DVec3::new(-0.06, 0.0, 0.04)));
    // Outside: below the bottom, in front of the lip, above the strike
    // line, behind the back plate, beyond the side plates, the hinge.
    assert!(!b.contains(DVec3::new(-0.04, 0.0, -0.001)));
    assert!(!b.contains(DVec3::new(0.001, 0.0, 0.0005)));
    assert!(!b.contains(DVec3::new(-0.05, 0.0, 0.1)));
    assert!(!b.contains(DVec3::new(top.x - 0.005, 0.0, top.y - 0.01)));
    assert!(!b.contains(DVec3::new(-0.06, 0.052, 0.04)));
    assert!(!b.contains(b.hinge));
}

#[test]
fn invalid_specs_refused_with_field_named() {
    let d = BucketSpec::default;
    let cases: Vec<(BucketSpec, &str)> = vec![
        (
            BucketSpec {
                inner_width_m: 0.0,
                ..d()
            },
            "inner_width_m",
        ),
        (
            BucketSpec {
                bottom_length_m: -0.1,
                ..d()
            },
            "bottom_length_m",
        ),
        (
            BucketSpec {
                back_height_m: f64::NAN,
                ..d()
            },
            "back_height_m",
        ),
        (
            BucketSpec {
                back_angle_deg: 45.0,
                ..d()
            },
            "back_angle_deg",
        ),
        (
            BucketSpec {
                back_angle_deg: 170.0,
                ..d()
            },
            "back_angle_deg",
        ),
        (
            BucketSpec {
                heel_radius_m: -0.01,
                ..d()
            },
            "heel_radius_m",
        ),
        (
            BucketSpec {
                heel_radius_m: 0.2,
                ..d()
            },
            "heel_radius_m",
        ),
        (
            BucketSpec {
                heel_radius_m: 0.095,
                back_height_m: 0.5,
                ..d()
            },
            "heel_radius_m",
        ),
        (
            BucketSpec {
                arc_segments: 0,
                ..d()
            },
            "arc_segments",
        ),
        (
            BucketSpec {
                mass_kg: 0.0,
                ..d()
            },
            "mass_kg",
        ),
        (
            BucketSpec {
                lip_length_m: 0.09,
                ..d()
            },
            "lip_length_m",
        ),
        (
            BucketSpec {
                plate_thickness_m: 0.05,
                ..d()
            },
            "plate_thickness_m",
        ),
        (
            BucketSpec {
                hinge_m: [f64::INFINITY, 0.0],
                ..d()
            },
            "hinge_m[0]",
        ),
        (
            BucketSpec {
                hinge_m: [-0.05, 0.03],
                ..d()
            },
            "hinge_m",
        ),
    ];
    for (s, field) in cases {
        let e = Bucket::new(s.clone()).expect_err(field);
        assert_eq!(field_of(&e), field, "{s:?}");
        assert!(e.to_string().contains(field), "{e}");
        assert!(e.to_string().contains("expected"), "{e}");
    }
    // A sharp heel (radius 0) is allowed.
    let sharp = Bucket::new(BucketSpec {
        heel_radius_m: 0.0,
        ..d()
    })
    .unwrap();
    assert_eq!(sharp.profile.points.len(), 3);
}

#[test]
fn serde_defaults_and_round_trip() {
    let s: BucketSpec = serde_json::from_str("{}").unwrap();
    assert_eq!(s, BucketSpec::default());
    assert_eq!(s.inner_width_m, 0.103);
    assert_eq!(s.bottom_length_m, 0.09);
    assert_eq!(s.mass_kg, 1.745);
    assert!(s.side_plates);
    let j = serde_json::to_string(&s).unwrap();
    let back: BucketSpec = serde_json::from_str(&j).unwrap();
    assert_eq!(back, s);
    let partial: BucketSpec = serde_json::from_str(r#"{"back_angle_deg": 100.0}"#).unwrap();
    assert_eq!(partial.back_angle_deg, 100.0);
    assert_eq!(partial.inner_width_m, 0.103);
    let e = serde_json::from_str::<BucketSpec>(r#"{"widht": 1.0}"#).unwrap_err();
    assert!(e.to_string().contains("widht"), "{e}");
}

#[test]
fn pose_transforms() {
    let b = default_bucket();
    let lip = DVec3::new(1.0, 0.0, 0.2);
    // Angle 0: pure translation.
    let h0 = b.hinge_world(lip, 0.0);
    assert!((h0 - (lip + b.hinge)).length() < 1e-15);
    // Positive angle tilts back: the heel drops below the lip.
    let heel = DVec3::new(-0.09, 0.0, 0.0);
    let hw = Bucket::to_world(heel, lip, 30f64.to_radians());
    assert!(hw.z < lip.z);
    assert!(((hw - lip).length() - 0.09).abs() < 1e-15);
    // lip_from_hinge inverts hinge_world.
    let a = 0.4;
    let lw = b.lip_from_hinge(b.hinge_world(lip, a), a);
    assert!((lw - lip).length() < 1e-14);
    let o = b.outline_world(DVec2::new(1.0, 0.2), a);
    assert_eq!(o.len(), b.profile.points.len() + 1);
    assert_eq!(o[0], *o.last().unwrap());
    assert_eq!(b.vertices_world(lip, a).len(), b.vertices.len());
}

#[test]
fn stl_ascii_and_binary() {
    let ascii = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 10 0 0\n   vertex 0 10 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 10 0 0\n   vertex 10 10 0\n   vertex 0 10 0\n  endloop\n endfacet\nendsolid t\n";
    let (v, t) = parse_stl(ascii.as_bytes()).unwrap();
    assert_eq!((v.len(), t.len()), (4, 2));
    let mut bin = vec![0u8; 80];
    bin.extend_from_slice(&2u32.to_le_bytes());
    for tri in [
        [[0.0f32, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]],
        [[10.0, 0.0, 0.0], [10.0, 10.0, 0.0], [0.0, 10.0, 0.0]],
    ] {
        bin.extend_from_slice(&[0u8; 12]);
        for p in tri {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0u8; 2]);
    }
    let (vb, tb) = parse_stl(&bin).unwrap();
    assert_eq!((vb, tb), (v, t));
    let b = Bucket::from_stl(
        ascii.as_bytes(),
        1e-3,
        DVec3::new(0.01, 0.0, 0.0),
        DVec3::new(-0.12, 0.0, 0.04),
        BucketSpec::default(),
    )
    .unwrap();
    assert_eq!(b.lip, DVec3::ZERO);
    assert!((b.vertices[0] - DVec3::new(-0.01, 0.0, 0.0)).length() < 1e-15);
    assert!((b.hinge - DVec3::new(-0.13, 0.0, 0.04)).length() < 1e-15);
    assert!(matches!(parse_stl(b"garbage"), Err(BucketError::Stl(_))));
    assert!(parse_stl(b"solid x\nfacet\nvertex 1 2\nendfacet\n").is_err());
    // a degenerate (collinear) facet is refused with its index, not dropped
    let degenerate = ascii.replace(
        "vertex 10 10 0\n   vertex 0 10 0",
        "vertex 20 0 0\n   vertex 30 0 0",
    );
    assert_ne!(degenerate, ascii);
    let e = parse_stl(degenerate.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("triangle 1 ") && e.contains("zero area"), "{e}");
}

#[test]
fn a_refined_bucket_is_the_same_surface_in_more_triangles() {
    let coarse = Bucket::new(BucketSpec::default()).unwrap();
    let area = |b: &Bucket| -> f64 {
        b.triangles
            .iter()
            .map(|t| {
                let [a, p, q] = t.map(|i| b.vertices[i as usize]);
                0.5 * (p - a).cross(q - a).length()
            })
            .sum()
    };
    for edge in [0.05, 0.01, 0.002] {
        let fine = Bucket::new(BucketSpec {
            mesh_edge_m: Some(edge),
            ..BucketSpec::default()
        })
        .unwrap();
        assert_eq!(
            fine.triangles.len(),
            refined_count(&coarse.vertices, &coarse.triangles, edge)
        );
        assert!(fine.triangles.len() > coarse.triangles.len());
        let longest = fine
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| fine.vertices[i as usize]);
                a.distance(b).max(b.distance(c)).max(c.distance(a))
            })
            .fold(0.0, f64::max);
        assert!(longest <= edge * (1.0 + 1e-12), "{edge}: {longest}");
        assert!((area(&fine) - area(&coarse)).abs() < 1e-12, "{edge}");
        // every fine triangle faces as its coarse one does: the enclosed
        // volume of the struck solid is the same
        assert!(
            (capacity_from_mesh(&fine.vertices, &fine.triangles)
                - capacity_from_mesh(&coarse.vertices, &coarse.triangles))
            .abs()
                < 1e-12
        );
        assert_eq!(fine.struck_capacity_m3(), coarse.struck_capacity_m3());
    }
    let e = Bucket::new(BucketSpec {
        mesh_edge_m: Some(1e-5),
        ..BucketSpec::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("mesh_edge_m") && e.contains("at most"), "{e}");
    let e = Bucket::new(BucketSpec {
        mesh_edge_m: Some(-1.0),
        ..BucketSpec::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("mesh_edge_m"), "{e}");
}
