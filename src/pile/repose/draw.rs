//! The picture of the image method's fit: the boundary points and the two
//! fitted lines drawn over the pile's image, for `repose.png`.

use super::{ReposeImage, SlopeFit};
use image::{Rgba, RgbaImage};
use imageproc::drawing::draw_line_segment_mut;

/// Colour of the boundary points of the opened image in [`draw_fits`].
pub const COLOUR_BOUNDARY_OPENING: Rgba<u8> = Rgba([255, 150, 0, 255]);
/// Colour of the boundary points of the closed image in [`draw_fits`].
pub const COLOUR_BOUNDARY_CLOSING: Rgba<u8> = Rgba([0, 190, 190, 255]);
/// Colour of the line fitted to the opened image in [`draw_fits`].
pub const COLOUR_FIT_OPENING: Rgba<u8> = Rgba([220, 0, 40, 255]);
/// Colour of the line fitted to the closed image in [`draw_fits`].
pub const COLOUR_FIT_CLOSING: Rgba<u8> = Rgba([20, 60, 255, 255]);

/// The image with the two fitted lines (and the boundary points) drawn over it, for `repose.png`.
///
/// Boundary points of the opened image are orange, of the closed image teal; the line fitted
/// to the opened image is solid red, to the closed image dashed blue, each 2 px thick, over its
/// fitted x range extended by a quarter of its length on each side. `img` must be the image
/// the fit was made on (z is converted back to rows with its height).
pub fn draw_fits(img: &RgbaImage, fit: &ReposeImage) -> RgbaImage {
    let mut out = img.clone();
    let (w, h) = out.dimensions();
    if w == 0 || h == 0 {
        return out;
    }
    for (points, colour) in [
        (&fit.boundary_opening, COLOUR_BOUNDARY_OPENING),
        (&fit.boundary_closing, COLOUR_BOUNDARY_CLOSING),
    ] {
        for &(x, y) in points {
            if x.is_finite() && y.is_finite() && x >= 0.0 && y >= 0.0 {
                let (xi, yi) = (x.round() as u64, y.round() as u64);
                if xi < u64::from(w) && yi < u64::from(h) {
                    out.put_pixel(xi as u32, yi as u32, colour);
                }
            }
        }
    }
    // The opening's line solid, the closing's dashed on top, so both show where they coincide.
    for (line, colour, dashed) in [
        (&fit.opening, COLOUR_FIT_OPENING, false),
        (&fit.closing, COLOUR_FIT_CLOSING, true),
    ] {
        let Some((a, b)) = clipped_segment(line, w, h) else {
            continue;
        };
        let length = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let pieces = if dashed {
            (length / DASH_PX).ceil().max(1.0) as usize
        } else {
            1
        };
        for i in (0..pieces).step_by(if dashed { 2 } else { 1 }) {
            let t0 = i as f32 / pieces as f32;
            let t1 = ((i + 1) as f32 / pieces as f32).min(1.0);
            let p = |t: f32| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            let (s, e) = (p(t0), p(t1));
            for dy in [0.0f32, 1.0] {
                draw_line_segment_mut(&mut out, (s.0, s.1 + dy), (e.0, e.1 + dy), colour);
            }
        }
    }
    out
}

/// Dash length of the closing's line in [`draw_fits`], pixels.
const DASH_PX: f32 = 8.0;

type Segment = ((f32, f32), (f32, f32));

/// The fitted line over its x range extended by a quarter on each side, clipped to the image,
/// in image coordinates (column, row).
fn clipped_segment(fit: &SlopeFit, w: u32, h: u32) -> Option<Segment> {
    let (k, b) = (fit.slope, fit.intercept);
    let (xa, xb) = fit.x_range;
    if ![k, b, xa, xb].iter().all(|v| v.is_finite()) {
        return None;
    }
    let ext = 0.25 * (xb - xa).abs();
    let mut xs = xa.min(xb) - ext;
    let mut xe = xa.max(xb) + ext;
    xs = xs.max(0.0);
    xe = xe.min(f64::from(w - 1));
    let zmax = f64::from(h - 1);
    // Keep 0 <= z <= h - 1 (z = k x + b).
    if k.abs() > 1e-12 {
        let (za, zb) = ((0.0 - b) / k, (zmax - b) / k);
        xs = xs.max(za.min(zb));
        xe = xe.min(za.max(zb));
    } else if !(0.0..=zmax).contains(&b) {
        return None;
    }
    if xs.is_nan() || xe.is_nan() || xs > xe {
        return None;
    }
    let row = |x: f64| (zmax - (k * x + b)) as f32;
    Some(((xs as f32, row(xs)), (xe as f32, row(xe))))
}
