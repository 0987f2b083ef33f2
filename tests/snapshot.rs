//! Off-screen cross-section snapshots on the software adapter: size, disc
//! colours and extents at known positions, the slab, outlines, overlays,
//! determinism, the PNG file and the errors.

mod common;
use common::context;
use glam::DVec3;
use scoop::engine::ParticleState;
use scoop::output::snapshot::{
    Outline, Overlays, SectionView, Snapshot, SnapshotRenderer, colour_map, overlay_layout,
    save_png, speed_colour,
};

const WHITE: [u8; 4] = [255, 255, 255, 255];

fn particle(id: u32, position: DVec3, velocity: DVec3, radius: f64) -> ParticleState {
    ParticleState {
        id,
        position,
        velocity,
        angular_velocity: DVec3::ZERO,
        radius,
        mass: 1.0,
        material: 0,
    }
}

/// 400 x 300 px over 0.2 m x 0.15 m: 0.5 mm per pixel. The overlays sit in
/// the top 130 rows; the tests put their particles below.
fn view() -> SectionView {
    SectionView::new(0.0, 0.005, [0.0, 0.2, 0.0, 0.15], 400, 1.0)
}

fn pixel(s: &Snapshot, view: &SectionView, x: f64, z: f64) -> [u8; 4] {
    let (i, j) = view.frame().unwrap().pixel_of(x, z).expect("in the image");
    s.image.get_pixel(i, j).0
}

fn distance_to_white(c: [u8; 4]) -> u32 {
    c[..3].iter().map(|&v| 255 - u32::from(v)).sum()
}

/// The longest run of pixels in row `row` that are at least half way from
/// white to `rim` (a disc's edge colour): the disc's extent at 50% coverage.
fn extent_in_row(s: &Snapshot, row: u32, rim: [u8; 4]) -> u32 {
    let threshold = distance_to_white(rim) / 2;
    let (mut best, mut run) = (0, 0);
    for x in 0..s.image.width() {
        if distance_to_white(s.image.get_pixel(x, row).0) > threshold {
            run += 1;
            best = best.max(run);
        } else {
            run = 0;
        }
    }
    best
}

fn rim_of(fill: [u8; 4]) -> [u8; 4] {
    let f = |v: u8| (f32::from(v) * scoop::output::snapshot::RIM_SHADE).round() as u8;
    [f(fill[0]), f(fill[1]), f(fill[2]), 255]
}

#[test]
fn discs_show_their_speed_colour_at_their_centre_and_only_in_the_slab() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let particles = [
        particle(
            0,
            DVec3::new(0.05, 0.0, 0.04),
            DVec3::new(0.3, 0.0, 0.0),
            0.005,
        ),
        particle(
            1,
            DVec3::new(0.10, 0.002, 0.04),
            DVec3::new(0.0, 0.0, -0.8),
            0.005,
        ),
        // beyond the slab (|dy| > half_thickness): not drawn
        particle(2, DVec3::new(0.15, 0.02, 0.04), DVec3::ZERO, 0.005),
        // within the slab but the plane misses the sphere (|dy| >= r): not drawn
        particle(3, DVec3::new(0.15, -0.0045, 0.015), DVec3::ZERO, 0.004),
        // faster than speed_max: saturates
        particle(
            4,
            DVec3::new(0.05, 0.0, 0.015),
            DVec3::new(0.0, 5.0, 0.0),
            0.004,
        ),
    ];
    let s = r.render(&ctx, &particles, &v, &[], 0.25).unwrap();
    assert_eq!(s.image.dimensions(), (400, 300));
    assert!((s.metres_per_px - 0.0005).abs() < 1e-15);
    assert_eq!(pixel(&s, &v, 0.05, 0.04), speed_colour(0.3, 1.0));
    assert_eq!(pixel(&s, &v, 0.10, 0.04), speed_colour(0.8, 1.0));
    assert_eq!(pixel(&s, &v, 0.05, 0.015), colour_map(1.0));
    assert_eq!(
        pixel(&s, &v, 0.15, 0.04),
        WHITE,
        "a particle beyond the slab is drawn"
    );
    assert_eq!(
        pixel(&s, &v, 0.15, 0.015),
        WHITE,
        "a particle the plane misses is drawn"
    );
    assert_eq!(
        pixel(&s, &v, 0.19, 0.005),
        WHITE,
        "background far from particles"
    );
    assert_eq!(
        pixel(&s, &v, 0.075, 0.04),
        WHITE,
        "background between discs"
    );
    // the rim is darker than the fill
    let (i, j) = v.frame().unwrap().pixel_of(0.05, 0.04).unwrap();
    let edge = s.image.get_pixel(i + 9, j).0; // 9.5 px from the centre of a 10 px disc
    assert!(
        distance_to_white(edge) > distance_to_white(speed_colour(0.3, 1.0)),
        "{edge:?}"
    );
    // every pixel is opaque
    assert!(s.image.pixels().all(|p| p.0[3] == 255));
}

#[test]
fn the_cut_radius_shrinks_with_the_distance_from_the_plane() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let radius = 0.005; // 10 px
    let dys = [0.0, 0.003, -0.0045, 0.0049];
    let particles: Vec<_> = dys
        .iter()
        .enumerate()
        .map(|(k, &dy)| {
            particle(
                k as u32,
                DVec3::new(0.03 + 0.04 * k as f64, dy, 0.04),
                DVec3::ZERO,
                radius,
            )
        })
        .collect();
    let s = r.render(&ctx, &particles, &v, &[], 0.0).unwrap();
    let frame = v.frame().unwrap();
    let rim = rim_of(speed_colour(0.0, 1.0));
    for (k, &dy) in dys.iter().enumerate() {
        let cut_px = (radius * radius - dy * dy).sqrt() / frame.metres_per_px;
        // measure in a strip of the image around this disc only
        let (i, j) = frame.pixel_of(0.03 + 0.04 * k as f64, 0.04).unwrap();
        let strip = image::imageops::crop_imm(&s.image, i - 15, 0, 30, s.image.height()).to_image();
        let extent = extent_in_row(
            &Snapshot {
                image: strip,
                metres_per_px: frame.metres_per_px,
            },
            j,
            rim,
        );
        eprintln!("dy = {dy}: cut radius {cut_px:.2} px, extent {extent} px");
        assert!(
            (f64::from(extent) - 2.0 * cut_px).abs() <= 1.0,
            "dy = {dy}: extent {extent} px, expected {:.2}",
            2.0 * cut_px
        );
    }
}

#[test]
fn outlines_carry_their_colour() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let floor = Outline {
        points: vec![[-1.0, 0.01], [1.0, 0.01]],
        closed: false,
        rgba: [40, 40, 40, 255],
        width_px: 5.0,
    };
    let bucket = Outline {
        points: vec![[0.12, 0.08], [0.18, 0.08], [0.18, 0.03], [0.12, 0.03]],
        closed: true,
        rgba: [200, 30, 150, 255],
        width_px: 3.0,
    };
    let p = particle(0, DVec3::new(0.05, 0.0, 0.0125), DVec3::ZERO, 0.003);
    let s = r
        .render(&ctx, &[p], &v, &[floor.clone(), bucket], 0.0)
        .unwrap();
    for x in [0.01, 0.1, 0.19] {
        assert_eq!(pixel(&s, &v, x, 0.01), floor.rgba, "floor at x = {x}");
    }
    // the closing segment (0.12, 0.03) - (0.12, 0.08) and the others
    for (x, z) in [(0.12, 0.05), (0.15, 0.08), (0.18, 0.05), (0.15, 0.03)] {
        assert_eq!(
            pixel(&s, &v, x, z),
            [200, 30, 150, 255],
            "bucket at ({x}, {z})"
        );
    }
    assert_eq!(pixel(&s, &v, 0.15, 0.055), WHITE, "inside the bucket");
    // the floor is drawn over the particle that rests on it
    assert_eq!(pixel(&s, &v, 0.05, 0.01), floor.rgba);
    assert_eq!(pixel(&s, &v, 0.05, 0.0135), speed_colour(0.0, 1.0));
    // an open polyline does not close
    let open = Outline {
        closed: false,
        ..Outline {
            points: vec![[0.12, 0.08], [0.18, 0.08], [0.18, 0.03], [0.12, 0.03]],
            closed: true,
            rgba: [200, 30, 150, 255],
            width_px: 3.0,
        }
    };
    let s = r.render(&ctx, &[], &v, &[open], 0.0).unwrap();
    assert_eq!(pixel(&s, &v, 0.12, 0.055), WHITE);
    assert_eq!(pixel(&s, &v, 0.18, 0.055), [200, 30, 150, 255]);
}

#[test]
fn the_overlays_are_where_the_layout_says() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let layout = overlay_layout(&v, 0.123).unwrap();
    assert_eq!(layout.time_stamp, "t = 0.123 s");
    assert_eq!(
        layout.tick_labels,
        ["0".to_string(), "0.5".into(), "1".into()]
    );
    // 1/5 of 0.2 m is 40 mm: the nearest 1-2-5 length is 50 mm
    assert!((layout.scale_bar_m - 0.05).abs() < 1e-12);
    assert_eq!(layout.scale_bar_label, "50 mm");
    assert_eq!(layout.scale_bar.x1 - layout.scale_bar.x0, 100);
    let s = r.render(&ctx, &[], &v, &[], 0.123).unwrap();
    let b = layout.colour_bar;
    assert!(b.x0 > 300 && b.x1 < 400 && b.y0 > 0 && b.y1 < 150, "{b:?}");
    let px = |x: i64, y: i64| s.image.get_pixel(x as u32, y as u32).0;
    let mid_x = (b.x0 + b.x1) / 2;
    assert_eq!(px(mid_x, b.y0), colour_map(1.0), "top of the bar");
    assert_eq!(px(mid_x, b.y1 - 1), colour_map(0.0), "bottom of the bar");
    let mid = px(mid_x, layout.tick_rows[1]);
    let near = |a: [u8; 4], b: [u8; 4]| a.iter().zip(b).all(|(&p, q)| p.abs_diff(q) <= 6);
    assert!(
        near(mid, colour_map(0.5)),
        "middle tick of the bar: {mid:?}"
    );
    assert_eq!(
        px(b.x0 - 1, (b.y0 + b.y1) / 2),
        [0, 0, 0, 255],
        "frame of the bar"
    );
    assert_eq!(px(b.x0 - 3, (b.y0 + b.y1) / 2), WHITE, "beside the bar");
    let dark_in = |x0: i64, y0: i64, x1: i64, y1: i64| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| px(x, y) == [0, 0, 0, 255])
            .count()
    };
    let t = layout.time_stamp_rect;
    assert!(dark_in(t.x0, t.y0, t.x1, t.y1) > 30, "time stamp text");
    let sb = layout.scale_bar;
    assert!(dark_in(sb.x0, sb.y0, sb.x1, sb.y1) >= 100, "scale bar");
    let tt = layout.colour_bar_title;
    assert!(dark_in(tt.x0, tt.y0, tt.x1, tt.y1) > 30, "colour bar title");
    // with the overlays off the image is blank
    r.overlays = Overlays {
        colour_bar: false,
        time_stamp: false,
        scale_bar: false,
    };
    let s = r.render(&ctx, &[], &v, &[], 0.123).unwrap();
    assert!(s.image.pixels().all(|p| p.0 == WHITE));
}

#[test]
fn the_colour_map_runs_blue_to_red() {
    let blue = colour_map(0.0);
    let red = colour_map(1.0);
    assert!(blue[2] > 200 && blue[0] < 100, "{blue:?}");
    assert!(red[0] > 200 && red[2] < 50, "{red:?}");
    let mid = colour_map(0.5);
    assert!(mid[1] > 200, "green-yellow in the middle: {mid:?}");
    assert_eq!(colour_map(-1.0), blue);
    assert_eq!(colour_map(7.0), red);
    assert_eq!(colour_map(f64::NAN), red);
    assert_eq!(speed_colour(2.0, 4.0), colour_map(0.5));
    // the values docs/snapshots.md lists
    assert_eq!(colour_map(0.0), [73, 88, 221, 255]);
    assert_eq!(colour_map(0.5), [130, 253, 91, 255]);
    assert_eq!(colour_map(1.0), [217, 59, 16, 255]);
}

fn heap(n_side: u32) -> Vec<ParticleState> {
    let mut out = Vec::new();
    let mut id = 0;
    for k in 0..n_side {
        for m in 0..n_side {
            let x = 0.01 + 0.009 * f64::from(k);
            let z = 0.01 + 0.009 * f64::from(m);
            let y = 0.003 * (f64::from((k * 7 + m * 3) % 5) - 2.0);
            let speed = 0.05 * f64::from((k + m) % 20);
            out.push(particle(
                id,
                DVec3::new(x, y, z),
                DVec3::new(speed, 0.0, 0.0),
                0.004,
            ));
            id += 1;
        }
    }
    out
}

#[test]
fn rendering_is_deterministic_and_the_target_follows_the_size() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let particles = heap(12);
    let outline = Outline {
        points: vec![[0.0, 0.005], [0.2, 0.005]],
        closed: false,
        rgba: [0, 0, 0, 160],
        width_px: 2.0,
    };
    let a = r
        .render(&ctx, &particles, &v, std::slice::from_ref(&outline), 1.5)
        .unwrap();
    let small = SectionView {
        width_px: 160,
        height_px: 90,
        ..v.clone()
    };
    let b = r.render(&ctx, &particles, &small, &[], 1.5).unwrap();
    assert_eq!(b.image.dimensions(), (160, 90));
    let c = r
        .render(&ctx, &particles, &v, std::slice::from_ref(&outline), 1.5)
        .unwrap();
    assert_eq!(
        a.image.as_raw(),
        c.image.as_raw(),
        "same renderer, same frame"
    );
    let mut fresh = SnapshotRenderer::new(&ctx).unwrap();
    let d = fresh.render(&ctx, &particles, &v, &[outline], 1.5).unwrap();
    assert_eq!(a.image.as_raw(), d.image.as_raw(), "a fresh renderer");
    // the order of the particles does not matter
    let mut reversed = particles.clone();
    reversed.reverse();
    let e = r.render(&ctx, &reversed, &small, &[], 1.5).unwrap();
    assert_eq!(b.image.as_raw(), e.image.as_raw(), "particle order");
}

#[test]
fn save_png_writes_a_readable_png() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let v = view();
    let s = r.render(&ctx, &heap(8), &v, &[], 0.5).unwrap();
    let dir = std::env::temp_dir().join(format!("scoop-snapshot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pile.png");
    save_png(&s, &path).unwrap();
    let back = image::open(&path).unwrap().to_rgba8();
    assert_eq!(back.dimensions(), (400, 300));
    assert_eq!(back.as_raw(), s.image.as_raw());
    let e = save_png(&s, &dir.join("no-such-folder/pile.png")).unwrap_err();
    assert!(e.to_string().contains("no-such-folder"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_views_and_outlines_are_refused_clearly() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let mut err =
        |v: SectionView, o: &[Outline]| r.render(&ctx, &[], &v, o, 0.0).unwrap_err().to_string();
    let e = err(
        SectionView::new(0.0, 0.01, [0.1, 0.1, 0.0, 0.1], 100, 1.0),
        &[],
    );
    assert!(e.contains("empty"), "{e}");
    let e = err(
        SectionView::new(0.0, 0.01, [0.0, 0.1, 0.2, 0.1], 100, 1.0),
        &[],
    );
    assert!(e.contains("empty"), "{e}");
    let e = err(
        SectionView::new(0.0, 0.01, [0.0, f64::NAN, 0.0, 0.1], 100, 1.0),
        &[],
    );
    assert!(e.contains("empty"), "{e}");
    let e = err(
        SectionView::new(0.0, 0.01, [0.0, 0.1, 0.0, 0.1], 0, 1.0),
        &[],
    );
    assert!(e.contains("width_px is 0"), "{e}");
    let e = err(
        SectionView::new(0.0, 0.01, [0.0, 0.1, 0.0, 0.1], 100, 0.0),
        &[],
    );
    assert!(e.contains("speed_max"), "{e}");
    let e = err(
        SectionView::new(0.0, -0.01, [0.0, 0.1, 0.0, 0.1], 100, 1.0),
        &[],
    );
    assert!(e.contains("half_thickness"), "{e}");
    let max = ctx.limits.max_texture_dimension_2d;
    let e = err(
        SectionView {
            height_px: 1,
            ..SectionView::new(0.0, 0.01, [0.0, 1.0, 0.0, 0.1], max + 1, 1.0)
        },
        &[],
    );
    assert!(
        e.contains("largest texture") && e.contains(&max.to_string()),
        "{e}"
    );
    let e = err(
        SectionView::new(0.0, 0.01, [0.0, 0.1, 0.0, 100.0], 100, 1.0),
        &[],
    );
    assert!(e.contains("largest texture"), "{e}");
    let bad = Outline {
        points: vec![[0.0, 0.0], [0.1, 0.1]],
        closed: false,
        rgba: [0, 0, 0, 255],
        width_px: 0.0,
    };
    let e = err(view(), std::slice::from_ref(&bad));
    assert!(e.contains("outline 0") && e.contains("width_px"), "{e}");
    let e = err(
        view(),
        &[Outline {
            points: vec![[0.0, f64::INFINITY]],
            width_px: 1.0,
            ..bad
        }],
    );
    assert!(e.contains("not finite"), "{e}");
    // the renderer is still usable after a refusal
    assert!(r.render(&ctx, &[], &view(), &[], 0.0).is_ok());
}

/// A synthetic repose pile (a few hundred discs in the slab, the surface
/// layer sliding), a floor, a back wall and a bucket section: written to
/// $SCOOP_SNAPSHOT_EXAMPLE (default: the temporary folder) with the time
/// per frame printed.
#[test]
fn example_pile_snapshot() {
    let ctx = context();
    let mut r = SnapshotRenderer::new(&ctx).unwrap();
    let mut particles = Vec::new();
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let height = 0.12;
    let slope = 35f64.to_radians();
    let toe = height / slope.tan();
    let spacing = 0.0062;
    for layer in -2..=2 {
        let mut z = 0.003;
        let mut row = 0;
        while z < height {
            let x_end = (height - z) / slope.tan();
            let mut x = 0.003 + if row % 2 == 1 { spacing / 2.0 } else { 0.0 };
            while x < x_end {
                let radius = 0.0022 + 0.0008 * rand();
                let depth = (x_end - x) * slope.sin(); // distance below the free surface
                let along = x / toe; // 0 at the wall, 1 at the toe
                let speed = if depth < 0.012 {
                    (0.2 + 0.6 * along) * (1.0 - depth / 0.012)
                } else {
                    0.01 * rand()
                };
                let down = DVec3::new(slope.cos(), 0.0, -slope.sin());
                particles.push(particle(
                    particles.len() as u32,
                    DVec3::new(
                        x + 0.0008 * (rand() - 0.5),
                        f64::from(layer) * spacing + 0.0015 * (rand() - 0.5),
                        z + 0.0008 * (rand() - 0.5),
                    ),
                    down * speed,
                    radius,
                ));
                x += spacing;
            }
            z += spacing * 0.866;
            row += 1;
        }
    }
    let view = SectionView::new(0.0, 0.004, [-0.01, 0.30, -0.01, 0.17], 800, 0.8);
    let grey = [90, 90, 90, 255];
    let outlines = [
        Outline {
            points: vec![[-0.01, 0.0], [0.30, 0.0]],
            closed: false,
            rgba: grey,
            width_px: 3.0,
        },
        Outline {
            points: vec![[0.0, 0.0], [0.0, 0.16]],
            closed: false,
            rgba: grey,
            width_px: 3.0,
        },
        Outline {
            // a bucket's section: lip, floor, back, top
            points: vec![
                [0.19, 0.004],
                [0.265, 0.004],
                [0.29, 0.03],
                [0.29, 0.085],
                [0.255, 0.095],
            ],
            closed: false,
            rgba: [30, 30, 30, 255],
            width_px: 4.0,
        },
    ];
    let in_slab = particles
        .iter()
        .filter(|p| (p.position.y).abs() <= 0.004)
        .count();
    let frames = 5;
    let t0 = std::time::Instant::now();
    let mut s = None;
    for _ in 0..frames {
        s = Some(r.render(&ctx, &particles, &view, &outlines, 0.123).unwrap());
    }
    let per_frame = t0.elapsed().as_secs_f64() / f64::from(frames);
    let s = s.unwrap();
    let path = std::env::var_os("SCOOP_SNAPSHOT_EXAMPLE")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::env::temp_dir().join(format!("scoop-snapshot-example-{}.png", std::process::id()))
        });
    let t1 = std::time::Instant::now();
    save_png(&s, &path).unwrap();
    let png = t1.elapsed().as_secs_f64();
    eprintln!(
        "example: {} particles ({in_slab} centres in the slab), {} x {} px, {:.1} ms per frame, PNG {:.1} ms, {}",
        particles.len(),
        s.image.width(),
        s.image.height(),
        per_frame * 1e3,
        png * 1e3,
        path.display()
    );
    assert_eq!(s.image.dimensions(), (800, 465));
    if std::env::var_os("SCOOP_SNAPSHOT_EXAMPLE").is_none() {
        std::fs::remove_file(&path).unwrap();
    }
}
