//! Drawing into RGBA images on the CPU for the snapshots' overlays and the
//! animation's caption: one rectangle type, one blend, one text drawer over
//! the built-in bitmap font and one segment clipper. (The line plots are
//! drawn by `plotters`, `plot`.)

use super::font;
use image::RgbaImage;

/// A rectangle of pixels, columns x0..x1 and rows y0..y1 (ends excluded);
/// it may reach beyond the image, where it is clipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl PixelRect {
    pub fn new(x0: i64, y0: i64, x1: i64, y1: i64) -> Self {
        Self { x0, y0, x1, y1 }
    }
}

/// Pixel (`px`, `py`) blended towards `rgba` by its alpha times `coverage`
/// (an opaque colour at full coverage replaces the pixel); pixels outside
/// the image are left alone.
pub fn blend(img: &mut RgbaImage, px: i64, py: i64, rgba: [u8; 4], coverage: f64) {
    if px < 0 || py < 0 || px >= img.width() as i64 || py >= img.height() as i64 {
        return;
    }
    let a = (rgba[3] as f64 / 255.0) * coverage.clamp(0.0, 1.0);
    if a <= 0.0 {
        return;
    }
    let p = img.get_pixel_mut(px as u32, py as u32);
    for (dst, &src) in p.0.iter_mut().zip(&rgba).take(3) {
        let v = *dst as f64 * (1.0 - a) + src as f64 * a;
        *dst = v.round().clamp(0.0, 255.0) as u8;
    }
    p.0[3] = 255;
}

/// The part of `r` inside the image, blended with `rgba` at full coverage.
pub fn fill_rect(img: &mut RgbaImage, r: PixelRect, rgba: [u8; 4]) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    for y in r.y0.max(0)..r.y1.min(h) {
        for x in r.x0.max(0)..r.x1.min(w) {
            blend(img, x, y, rgba, 1.0);
        }
    }
}

/// A halo drawn under text so that it reads over a busy image: its colour
/// and how many pixels it reaches beyond each font pixel.
#[derive(Clone, Copy, Debug)]
pub struct Halo {
    pub rgba: [u8; 4],
    pub grow_px: i64,
}

/// `text` in `rgba` with its top left corner at (`x`, `y`), each font pixel
/// a `scale` x `scale` block; under a `halo` first, if one is given, so that
/// no glyph's halo covers its neighbour's ink.
pub fn draw_text(
    img: &mut RgbaImage,
    x: i64,
    y: i64,
    text: &str,
    scale: u32,
    rgba: [u8; 4],
    halo: Option<Halo>,
) {
    let layers = halo
        .map(|h| (h.rgba, h.grow_px))
        .into_iter()
        .chain([(rgba, 0)]);
    for (colour, grow) in layers {
        for_each_font_pixel(x, y, text, scale, |px, py| {
            let s = i64::from(scale);
            fill_rect(
                img,
                PixelRect::new(px - grow, py - grow, px + s + grow, py + s + grow),
                colour,
            );
        });
    }
}

/// Calls `f` with the top left corner of each set font pixel of `text`
/// drawn from (`x`, `y`) at `scale`.
fn for_each_font_pixel(x: i64, y: i64, text: &str, scale: u32, mut f: impl FnMut(i64, i64)) {
    let s = i64::from(scale);
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as i64 * i64::from(font::GLYPH_W + 1) * s;
        for row in 0..font::GLYPH_H {
            for col in 0..font::GLYPH_W {
                if font::is_set(c, col, row) {
                    f(gx + i64::from(col) * s, y + i64::from(row) * s);
                }
            }
        }
    }
}

/// The part of segment `a`-`b` inside the box `lo`..`hi` (Liang-Barsky):
/// its end points and the parameter along `a`-`b` of the first one; `None`
/// when the segment misses the box.
pub fn clip_segment(
    a: [f64; 2],
    b: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
) -> Option<([f64; 2], [f64; 2], f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        for (p, q) in [(-d[k], a[k] - lo[k]), (d[k], hi[k] - a[k])] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
    }
    if t0 > t1 || !t0.is_finite() || !t1.is_finite() {
        return None;
    }
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    Some((at(t0), at(t1), t0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_across_the_box_is_cut_at_its_sides() {
        let (p, q, t0) =
            clip_segment([-1.0, 0.5], [3.0, 0.5], [0.0, 0.0], [2.0, 1.0]).expect("crosses");
        assert_eq!((p, q, t0), ([0.0, 0.5], [2.0, 0.5], 0.25));
    }

    #[test]
    fn a_segment_outside_is_dropped() {
        assert!(clip_segment([3.0, 0.0], [4.0, 1.0], [0.0, 0.0], [2.0, 2.0]).is_none());
        assert!(clip_segment([0.5, 3.0], [1.5, 3.0], [0.0, 0.0], [2.0, 2.0]).is_none());
    }

    #[test]
    fn a_segment_inside_is_kept_whole_in_either_direction() {
        let (p, q, t0) =
            clip_segment([1.5, 1.0], [0.5, 0.25], [0.0, 0.0], [2.0, 2.0]).expect("inside");
        assert_eq!((p, q, t0), ([1.5, 1.0], [0.5, 0.25], 0.0));
    }

    #[test]
    fn text_is_drawn_over_its_halo() {
        let mut img = RgbaImage::from_pixel(40, 12, image::Rgba([90, 90, 90, 255]));
        let halo = Halo {
            rgba: [255, 255, 255, 255],
            grow_px: 1,
        };
        draw_text(&mut img, 2, 2, "1", 1, [0, 0, 0, 255], Some(halo));
        let pixels: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
        assert!(pixels.contains(&[0, 0, 0, 255]), "ink");
        assert!(pixels.contains(&[255, 255, 255, 255]), "halo");
        assert!(pixels.contains(&[90, 90, 90, 255]), "untouched background");
    }
}
