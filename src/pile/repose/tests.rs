//! The angle of repose measured on synthetic piles: polygons, discs in speed
//! colours, clutter, sphere piles for the profile, and the error messages.

use super::*;
use image::{GrayImage, Luma, Rgba, RgbaImage};
use imageproc::distance_transform::Norm;
use imageproc::drawing::{draw_filled_circle_mut, draw_line_segment_mut};
use imageproc::morphology;

const WHITE: Rgba<u8> = Rgba([255, 255, 255, 255]);

use crate::test_log::{install_test_logger, warnings};

/// A small deterministic generator (splitmix64) so the tests need no extra crates.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A jet-like colour for t in 0..1 (blue, cyan, green, yellow, red), as speed colours.
fn jet(t: f64) -> Rgba<u8> {
    let c = |x: f64| (255.0 * (1.5 - (4.0 * t - x).abs()).clamp(0.0, 1.0)) as u8;
    Rgba([c(3.0), c(2.0), c(1.0), 255])
}

const W: u32 = 900;
const H: u32 = 520;
const FLOOR_ROW: u32 = 480;
const TOE_X: f64 = 120.0;

/// Surface height above the floor (px) of a pile whose face rises from TOE_X at `deg`.
/// `triangle`: the face is followed by a falling back face (a heap); otherwise a plateau.
fn surface(deg: f64, triangle: bool) -> impl Fn(f64) -> f64 {
    let k = deg.to_radians().tan();
    let top = (520.0 * k).min(380.0);
    let peak_x = TOE_X + top / k;
    move |x: f64| {
        let s = if x <= peak_x || !triangle {
            (x - TOE_X) * k
        } else {
            top - (x - peak_x) * 0.8
        };
        s.clamp(0.0, top)
    }
}

fn white() -> RgbaImage {
    RgbaImage::from_pixel(W, H, WHITE)
}

/// The pile as a filled polygon: every pixel centre under the surface is material.
fn polygon_pile(deg: f64, triangle: bool, colour: Rgba<u8>) -> RgbaImage {
    let s = surface(deg, triangle);
    let mut img = white();
    for x in 0..W {
        let top = s(f64::from(x) + 0.5);
        for y in 0..=FLOOR_ROW {
            let z = f64::from(FLOOR_ROW - y) + 0.5;
            if z <= top && top > 0.0 {
                img.put_pixel(x, y, colour);
            }
        }
    }
    img
}

/// The pile as many random discs (radius 4..9 px, speed colours) with centres under the surface.
fn disc_pile(deg: f64, triangle: bool, seed: u64) -> RgbaImage {
    let s = surface(deg, triangle);
    let mut img = white();
    let mut rng = Rng(seed);
    let area: f64 = (0..W).map(|x| s(f64::from(x))).sum();
    let n = (area / 12.0) as usize;
    let mut placed = 0;
    while placed < n {
        let x = rng.uniform(0.0, f64::from(W));
        let z = rng.uniform(0.0, 400.0);
        if z > s(x) {
            continue;
        }
        let r = rng.uniform(4.0, 9.0);
        let row = f64::from(FLOOR_ROW) - z;
        let colour = jet(rng.uniform(0.0, 1.0));
        draw_filled_circle_mut(&mut img, (x as i32, row as i32), r as i32, colour);
        placed += 1;
    }
    img
}

fn assert_angle(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.3} deg, want {want} +- {tol}"
    );
}

const ANGLES: [f64; 4] = [20.0, 30.0, 36.9, 45.0];

#[test]
fn polygon_piles_recover_the_angle() {
    for (i, &deg) in ANGLES.iter().enumerate() {
        let triangle = i % 2 == 1;
        let img = polygon_pile(deg, triangle, Rgba([90, 60, 40, 255]));
        let fit = repose_from_image(&img, &ReposeParams::default()).unwrap();
        eprintln!(
            "polygon {deg} deg (triangle {triangle}): opening {:.3}, closing {:.3}, beta {:.3}, threshold {}",
            fit.opening.angle_deg, fit.closing.angle_deg, fit.angle_deg, fit.threshold
        );
        assert_angle(fit.angle_deg, deg, 0.5, "polygon beta");
        assert_angle(fit.opening.angle_deg, deg, 0.5, "polygon opening");
        assert_angle(fit.closing.angle_deg, deg, 0.5, "polygon closing");
        assert!(fit.opening.points > 100 && fit.closing.points > 100);
    }
}

#[test]
fn disc_piles_recover_the_angle() {
    for (i, &deg) in ANGLES.iter().enumerate() {
        let triangle = i % 2 == 0;
        let img = disc_pile(deg, triangle, 7 + i as u64);
        let fit = repose_from_image(&img, &ReposeParams::default()).unwrap();
        if std::env::var("REPOSE_DUMP").is_ok() {
            let path = std::env::temp_dir().join(format!("repose_discs_{deg}.png"));
            draw_fits(&img, &fit).save(path).unwrap();
        }
        eprintln!(
            "discs {deg} deg (triangle {triangle}): opening {:.3}, closing {:.3}, beta {:.3}, threshold {}, points {}/{}",
            fit.opening.angle_deg,
            fit.closing.angle_deg,
            fit.angle_deg,
            fit.threshold,
            fit.opening.points,
            fit.closing.points
        );
        assert_angle(fit.angle_deg, deg, 0.5, "disc pile beta");
    }
}

/// Noise the opening removes: stray dots, a thin bucket outline above the pile, a thin
/// back wall taller than the pile and a floor line, and text-like marks.
fn add_clutter(img: &mut RgbaImage, deg: f64) {
    let s = surface(deg, false);
    let floor = FLOOR_ROW as f32;
    // Floor line (2 px) across the whole width, and a back wall (2 px) taller than the pile.
    for dy in 0..2 {
        draw_line_segment_mut(
            img,
            (0.0, floor + 1.0 + dy as f32),
            ((W - 1) as f32, floor + 1.0 + dy as f32),
            Rgba([40, 40, 40, 255]),
        );
    }
    for dx in 0..2 {
        let x = (W - 6 + dx) as f32;
        draw_line_segment_mut(img, (x, 10.0), (x, floor), Rgba([0, 0, 200, 255]));
    }
    // A thin bucket outline (1 px, red) above the face, touching nothing.
    let k = deg.to_radians().tan() as f32;
    let row = (f64::from(FLOOR_ROW) - s(250.0) - 70.0) as f32;
    draw_line_segment_mut(
        img,
        (250.0, row),
        (420.0, row - 170.0 * k),
        Rgba([200, 0, 0, 255]),
    );
    draw_line_segment_mut(
        img,
        (250.0, row),
        (250.0, row - 60.0),
        Rgba([200, 0, 0, 255]),
    );
    // Stray dots: one above the face, one just touching the face, one above the toe.
    for (x, dz) in [(500.0, 25.0), (380.0, 3.0), (60.0, 30.0)] {
        let row = (f64::from(FLOOR_ROW) - s(x) - dz) as i32;
        draw_filled_circle_mut(img, (x as i32, row), 2, Rgba([0, 0, 0, 255]));
    }
    // Text-like marks at the top left (thin strokes).
    for i in 0..6 {
        let x0 = 10.0 + 9.0 * i as f32;
        draw_line_segment_mut(img, (x0, 8.0), (x0 + 5.0, 20.0), Rgba([0, 0, 0, 255]));
    }
}

#[test]
fn clutter_is_removed_by_the_opening() {
    for (i, &deg) in ANGLES.iter().enumerate() {
        for discs in [false, true] {
            let mut img = if discs {
                disc_pile(deg, false, 100 + i as u64)
            } else {
                polygon_pile(deg, false, Rgba([120, 120, 120, 255]))
            };
            add_clutter(&mut img, deg);
            let fit = repose_from_image(&img, &ReposeParams::default()).unwrap();
            if std::env::var("REPOSE_DUMP").is_ok() {
                let path = std::env::temp_dir().join(format!("repose_clutter_{deg}_{discs}.png"));
                draw_fits(&img, &fit).save(path).unwrap();
            }
            eprintln!(
                "clutter {deg} deg (discs {discs}): opening {:.3}, closing {:.3}, beta {:.3}",
                fit.opening.angle_deg, fit.closing.angle_deg, fit.angle_deg
            );
            assert_angle(fit.angle_deg, deg, 0.5, "cluttered beta");
            // The opened boundary holds none of the thin clutter: no point above the pile.
            // Discs (radius <= 8 px) stick out of the face by at most 8 / cos(angle) px.
            let s = surface(deg, false);
            let margin = 9.0 / deg.to_radians().cos() + 2.0;
            for &(x, y) in &fit.boundary_opening {
                let z = f64::from(FLOOR_ROW) - y;
                assert!(
                    z <= s(x) + margin,
                    "opened boundary point ({x}, {y}) lies above the pile"
                );
            }
        }
    }
}

#[test]
fn opening_removes_a_dot_and_a_line() {
    let mut bin = GrayImage::new(60, 40);
    for y in 20..40 {
        for x in 0..60 {
            bin.put_pixel(x, y, Luma([255]));
        }
    }
    draw_filled_circle_mut(&mut bin, (10, 5), 1, Luma([255]));
    draw_line_segment_mut(&mut bin, (20.0, 10.0), (55.0, 12.0), Luma([255]));
    let opened = morphology::open(&bin, Norm::L2, 3);
    for y in 0..20 {
        for x in 0..60 {
            assert_eq!(opened.get_pixel(x, y)[0], 0, "({x}, {y}) survived");
        }
    }
    assert_eq!(opened.get_pixel(30, 30)[0], 255);
}

#[test]
fn roi_and_given_threshold() {
    let mut img = polygon_pile(30.0, false, Rgba([60, 60, 60, 255]));
    // A thick colour bar at the right that the opening cannot remove.
    for y in 20..400 {
        for x in (W - 40)..(W - 15) {
            img.put_pixel(x, y, jet(f64::from(y) / 400.0));
        }
    }
    // Without a region of interest the bar, touching the pile, is taken for part of it:
    // the fit comes out wrong and a warning says the section is not straight.
    install_test_logger();
    let whole = repose_from_image(&img, &ReposeParams::default()).unwrap();
    eprintln!("colour bar, whole image: beta {:.3}", whole.angle_deg);
    assert!(
        warnings()
            .iter()
            .any(|w| w.contains("not straight") && w.contains("colour bar")),
        "no warning about the bent section"
    );
    let params = ReposeParams {
        roi: Some((0, 0, W - 50, H)),
        threshold: Some(200),
        ..Default::default()
    };
    let fit = repose_from_image(&img, &params).unwrap();
    assert_eq!(fit.threshold, 200);
    assert_angle(fit.angle_deg, 30.0, 0.5, "roi beta");
    assert!(fit.boundary_opening.iter().all(|p| p.0 < f64::from(W - 50)));
    // A region of interest whose left edge cuts the face half way up still finds it.
    let cut = ReposeParams {
        roi: Some((350, 0, W - 50, H)),
        ..Default::default()
    };
    let fit = repose_from_image(&img, &cut).unwrap();
    assert_angle(fit.angle_deg, 30.0, 0.5, "face cut by the roi");
    assert!(fit.boundary_closing.iter().all(|p| p.0 >= 350.0));
}

#[test]
fn errors_on_bad_images_and_params() {
    let p = ReposeParams::default();
    assert!(matches!(
        repose_from_image(&RgbaImage::new(0, 0), &p),
        Err(ReposeError::EmptyImage { .. })
    ));
    assert!(matches!(
        repose_from_image(&white(), &p),
        Err(ReposeError::NoMaterial { .. })
    ));
    let black = RgbaImage::from_pixel(50, 40, Rgba([0, 0, 0, 255]));
    assert!(matches!(
        repose_from_image(&black, &p),
        Err(ReposeError::AllMaterial { .. })
    ));
    let given = ReposeParams {
        threshold: Some(128),
        ..Default::default()
    };
    assert!(matches!(
        repose_from_image(&black, &given),
        Err(ReposeError::AllMaterial { threshold: 128 })
    ));
    // Fully transparent pixels count as background.
    assert!(matches!(
        repose_from_image(&RgbaImage::new(30, 30), &p),
        Err(ReposeError::NoMaterial { .. })
    ));
    let img = polygon_pile(30.0, false, Rgba([0, 0, 0, 255]));
    let bad_roi = ReposeParams {
        roi: Some((10, 10, 10, 50)),
        ..Default::default()
    };
    assert!(matches!(
        repose_from_image(&img, &bad_roi),
        Err(ReposeError::InvalidRoi { .. })
    ));
    let outside = ReposeParams {
        roi: Some((0, 0, W + 1, H)),
        ..Default::default()
    };
    assert!(matches!(
        repose_from_image(&img, &outside),
        Err(ReposeError::InvalidRoi { .. })
    ));
    for window in [(0.8, 0.2), (-0.1, 0.5), (0.2, 1.5), (f64::NAN, 0.5)] {
        let bad = ReposeParams {
            height_window: window,
            ..Default::default()
        };
        assert!(matches!(
            repose_from_image(&img, &bad),
            Err(ReposeError::InvalidWindow { .. })
        ));
    }
    let big = ReposeParams {
        morphology_radius: 1000,
        ..Default::default()
    };
    assert!(matches!(
        repose_from_image(&img, &big),
        Err(ReposeError::RadiusTooLarge { .. })
    ));
    // A radius larger than the particles erases them in the opening.
    let mut specks = white();
    for i in 0..40u32 {
        draw_filled_circle_mut(
            &mut specks,
            (20 + 20 * i as i32, 400 - 8 * i as i32),
            2,
            Rgba([0, 0, 0, 255]),
        );
    }
    let err = repose_from_image(&specks, &ReposeParams::default()).unwrap_err();
    assert!(
        matches!(err, ReposeError::OpeningRemovedAll { radius: 3 }),
        "{err}"
    );
    // A flat slab has no slope.
    let mut slab = white();
    for y in 300..400 {
        for x in 0..W {
            slab.put_pixel(x, y, Rgba([0, 0, 0, 255]));
        }
    }
    let err = repose_from_image(&slab, &p).unwrap_err();
    assert!(matches!(err, ReposeError::NoPile { .. }), "{err}");
}

#[test]
fn too_few_points_names_the_image_and_the_window() {
    let img = polygon_pile(45.0, false, Rgba([0, 0, 0, 255]));
    let narrow = ReposeParams {
        height_window: (0.5, 0.505),
        ..Default::default()
    };
    let err = repose_from_image(&img, &narrow).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ReposeError::TooFewPoints { .. }), "{msg}");
    assert!(
        msg.contains("opened image") && msg.contains("height_window"),
        "{msg}"
    );
}

#[test]
fn face_on_the_left_is_refused_and_mirroring_fixes_it() {
    let img = polygon_pile(36.9, false, Rgba([0, 0, 0, 255]));
    let mirrored = image::imageops::flip_horizontal(&img);
    let err = repose_from_image(&mirrored, &ReposeParams::default()).unwrap_err();
    let msg = err.to_string();
    match err {
        ReposeError::FaceFallsWithX { angle_deg, .. } => {
            assert_angle(angle_deg, -36.9, 0.5, "falling face");
        }
        other => panic!("expected FaceFallsWithX, got {other}"),
    }
    assert!(
        msg.contains("must rise with x") && msg.contains("flip_horizontal"),
        "{msg}"
    );
    let back = image::imageops::flip_horizontal(&mirrored);
    let fit = repose_from_image(&back, &ReposeParams::default()).unwrap();
    assert_angle(fit.angle_deg, 36.9, 0.5, "mirrored back");
}

/// Spheres on a jittered grid under the plane face z = tan(deg) (x - x_toe), plus spheres
/// outside the slab that stand higher and must be ignored, and one stray particle above.
fn sphere_pile(deg: f64, seed: u64) -> Vec<(f64, f64, f64, f64)> {
    let mut rng = Rng(seed);
    let r = 0.005;
    let k = deg.to_radians().tan();
    let top = 0.3;
    let face = |x: f64| (k * (x - 0.05)).clamp(0.0, top);
    let mut spheres = Vec::new();
    let d = 2.0 * r;
    let (nx, ny, nz) = (((0.05 + top / k + 0.1) / d) as i32, 5, (top / d) as i32 + 2);
    for i in 0..nx {
        for j in -ny..=ny {
            for l in 0..nz {
                let x = (f64::from(i) + 0.5) * d + rng.uniform(-0.3, 0.3) * r;
                let y = f64::from(j) * d + rng.uniform(-0.3, 0.3) * r;
                let z = r + f64::from(l) * d + rng.uniform(-0.2, 0.2) * r;
                if z + r <= face(x) + 0.5 * r || l == 0 {
                    spheres.push((x, y, z, r * rng.uniform(0.9, 1.1)));
                }
            }
        }
    }
    // Tall column outside the slab.
    for l in 0..60 {
        spheres.push((0.1, 0.2, r + f64::from(l) * d, r));
    }
    // A stray particle in flight above the face.
    spheres.push((0.05 + 0.5 * top / k, 0.0, 0.6 * top + 0.05, r));
    spheres
}

#[test]
fn profile_recovers_the_slope() {
    for (i, &deg) in ANGLES.iter().enumerate() {
        let spheres = sphere_pile(deg, 42 + i as u64);
        let profile = surface_profile(&spheres, 0.0, 0.03, 0.01);
        let fit = repose_from_profile(&profile, (0.2, 0.8)).unwrap();
        eprintln!(
            "profile {deg} deg: {:.3} deg, {} bins, rms {:.4} m",
            fit.angle_deg, fit.points, fit.rms_residual
        );
        assert_angle(fit.angle_deg, deg, 1.0, "profile");
        assert!(fit.points >= 10);
    }
}

/// A short face (as on a heap a few spheres high) with one bin whose top sphere sits in a
/// hole of the surface, 14 mm below the face: the fit follows the face (within 1 deg of
/// 27 deg; fitting every bin gave 10.9 deg on such a heap, against 26.9 from its image).
#[test]
fn a_hole_in_the_surface_does_not_pull_the_profile_fit() {
    let k = 27f64.to_radians().tan();
    let mut profile: Vec<(f64, f64)> = (0..8).map(|i| (0.003 * f64::from(i), 0.006)).collect();
    for i in 0..16 {
        let x = 0.024 + 0.003 * f64::from(i);
        profile.push((x, 0.006 + k * (x - 0.021)));
    }
    profile[19].1 -= 0.014;
    let fit = repose_from_profile(&profile, (0.2, 0.8)).unwrap();
    assert_angle(fit.angle_deg, 27.0, 1.0, "profile with a hole");
}

/// The two methods agree on the same pile: the slab's spheres drawn as discs at true scale
/// (as the snapshot renderer does) and measured from the image, against the profile.
#[test]
fn image_and_profile_agree_on_a_sphere_pile() {
    for (i, &deg) in [30.0, 36.9].iter().enumerate() {
        let spheres = sphere_pile(deg, 7 + i as u64);
        let (y0, half_width) = (0.0, 0.03);
        let px_per_m = 900.0;
        let (w, h) = (1000u32, 360u32);
        let mut img = RgbaImage::from_pixel(w, h, WHITE);
        let mut rng = Rng(1);
        for &(x, y, z, r) in &spheres {
            if (y - y0).abs() <= half_width {
                let col = (x * px_per_m) as i32;
                let row = f64::from(h - 1) - z * px_per_m - 10.0;
                let colour = jet(rng.uniform(0.0, 0.3));
                draw_filled_circle_mut(&mut img, (col, row as i32), (r * px_per_m) as i32, colour);
            }
        }
        let image_fit = repose_from_image(&img, &ReposeParams::default()).unwrap();
        let profile = surface_profile(&spheres, y0, half_width, 0.01);
        let profile_fit = repose_from_profile(&profile, (0.2, 0.8)).unwrap();
        eprintln!(
            "sphere pile {deg} deg: image {:.3} deg, profile {:.3} deg",
            image_fit.angle_deg, profile_fit.angle_deg
        );
        assert_angle(
            image_fit.angle_deg,
            profile_fit.angle_deg,
            2.0,
            "image vs profile",
        );
        assert_angle(image_fit.angle_deg, deg, 1.0, "image of spheres");
    }
}

#[test]
fn surface_profile_bins_and_slab() {
    let spheres = [
        (0.05, 0.0, 1.0, 0.1),
        (0.07, 0.0, 2.0, 0.1), // same bin, higher
        (0.15, 0.0, 0.5, 0.2),
        (0.15, 5.0, 9.0, 0.2),     // outside the slab
        (f64::NAN, 0.0, 1.0, 0.1), // skipped
        (0.25, 0.0, 1.0, -1.0),    // skipped
        (-0.05, -0.5, 0.3, 0.1),   // negative x, on the slab's edge
    ];
    let p = surface_profile(&spheres, 0.0, 0.5, 0.1);
    assert_eq!(p.len(), 3);
    assert!((p[0].0 + 0.05).abs() < 1e-12 && (p[0].1 - 0.4).abs() < 1e-12);
    assert!((p[1].0 - 0.05).abs() < 1e-12 && (p[1].1 - 2.1).abs() < 1e-12);
    assert!((p[2].0 - 0.15).abs() < 1e-12 && (p[2].1 - 0.7).abs() < 1e-12);
    assert!(surface_profile(&spheres, 0.0, 0.5, 0.0).is_empty());
    assert!(surface_profile(&spheres, 0.0, -1.0, 0.1).is_empty());
    assert_eq!(
        repose_from_profile(&[], (0.2, 0.8)),
        Err(ReposeError::EmptyProfile)
    );
    // A falling profile is refused.
    let falling: Vec<(f64, f64)> = (0..50)
        .map(|i| (f64::from(i), 50.0 - f64::from(i)))
        .collect();
    assert!(matches!(
        repose_from_profile(&falling, (0.2, 0.8)),
        Err(ReposeError::FaceFallsWithX { .. })
    ));
    let few: Vec<(f64, f64)> = (0..4).map(|i| (f64::from(i), f64::from(i))).collect();
    assert!(matches!(
        repose_from_profile(&few, (0.2, 0.8)),
        Err(ReposeError::TooFewPoints { .. })
    ));
}

#[test]
fn least_squares_matches_the_closed_form() {
    let exact: Vec<(f64, f64)> = (0..20)
        .map(|i| (f64::from(i), 0.75 * f64::from(i) + 2.0))
        .collect();
    let fit = least_squares(&exact).unwrap();
    assert!((fit.slope - 0.75).abs() < 1e-12);
    assert!((fit.intercept - 2.0).abs() < 1e-12);
    assert!(fit.rms_residual < 1e-12);
    assert_eq!(fit.points, 20);
    assert_eq!(fit.x_range, (0.0, 19.0));
    assert!((fit.angle_deg - 0.75f64.atan().to_degrees()).abs() < 1e-12);

    // Closed form on noisy data: k = (n Sxz - Sx Sz) / (n Sxx - Sx^2), b = (Sz - k Sx) / n.
    let mut rng = Rng(3);
    let pts: Vec<(f64, f64)> = (0..30)
        .map(|i| {
            let x = f64::from(i) * 0.37 + 1.0;
            (x, -1.2 * x + 4.0 + rng.uniform(-0.5, 0.5))
        })
        .collect();
    let n = pts.len() as f64;
    let sx: f64 = pts.iter().map(|p| p.0).sum();
    let sz: f64 = pts.iter().map(|p| p.1).sum();
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    let sxz: f64 = pts.iter().map(|p| p.0 * p.1).sum();
    let k = (n * sxz - sx * sz) / (n * sxx - sx * sx);
    let b = (sz - k * sx) / n;
    let fit = least_squares(&pts).unwrap();
    assert!((fit.slope - k).abs() < 1e-10 && (fit.intercept - b).abs() < 1e-10);
    let rms = (pts
        .iter()
        .map(|&(x, z)| (z - k * x - b).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    assert!((fit.rms_residual - rms).abs() < 1e-10);

    assert_eq!(
        least_squares(&[]),
        Err(ReposeError::TooFewPointsToFit { found: 0 })
    );
    assert_eq!(
        least_squares(&[(1.0, 2.0)]),
        Err(ReposeError::TooFewPointsToFit { found: 1 })
    );
    assert!(matches!(
        least_squares(&[(1.0, 2.0), (1.0, 3.0), (1.0, 5.0)]),
        Err(ReposeError::DegenerateX { points: 3, .. })
    ));
    assert!(matches!(
        least_squares(&[(1.0, 2.0), (f64::NAN, 3.0)]),
        Err(ReposeError::NonFinite { index: 1, .. })
    ));
    let two = least_squares(&[(0.0, 0.0), (2.0, 1.0)]).unwrap();
    assert!((two.slope - 0.5).abs() < 1e-15);
}

#[test]
fn draw_fits_colours_the_lines() {
    let img = polygon_pile(30.0, false, Rgba([90, 90, 90, 255]));
    let fit = repose_from_image(&img, &ReposeParams::default()).unwrap();
    let out = draw_fits(&img, &fit);
    assert_eq!(out.dimensions(), img.dimensions());
    // Along each fitted line, pixels on (or next to) the line carry its colour: the
    // solid opening line except under the closing's dashes, the dashed one about half the time.
    for (line, colour, min_share) in [
        (&fit.opening, COLOUR_FIT_OPENING, 0.3),
        (&fit.closing, COLOUR_FIT_CLOSING, 0.3),
    ] {
        let (xa, xb) = line.x_range;
        let columns: Vec<u32> = (xa.ceil() as u32..=xb.floor() as u32).collect();
        let hits = columns
            .iter()
            .filter(|&&x| {
                let row = f64::from(H - 1) - (line.slope * f64::from(x) + line.intercept);
                (row.floor() as u32 - 1..=row.ceil() as u32 + 1)
                    .any(|y| *out.get_pixel(x, y) == colour)
            })
            .count();
        let share = hits as f64 / columns.len() as f64;
        assert!(
            share >= min_share,
            "{colour:?} on only {share:.2} of the line's columns"
        );
    }
    let boundary = fit.boundary_closing[fit.boundary_closing.len() / 3];
    let p = *out.get_pixel(boundary.0 as u32, boundary.1 as u32);
    assert!(
        p == COLOUR_BOUNDARY_CLOSING || p == COLOUR_FIT_OPENING || p == COLOUR_FIT_CLOSING,
        "boundary pixel not coloured: {p:?}"
    );
    // Pixels far from the pile's surface are untouched.
    assert_eq!(out.get_pixel(5, 5), img.get_pixel(5, 5));
    // A fit that cannot be drawn leaves the image as it was.
    let mut nan = fit.clone();
    nan.opening.slope = f64::NAN;
    nan.closing.slope = f64::NAN;
    nan.boundary_opening.clear();
    nan.boundary_closing.clear();
    assert_eq!(draw_fits(&img, &nan), img);
    assert_eq!(draw_fits(&RgbaImage::new(0, 0), &fit).dimensions(), (0, 0));
}
