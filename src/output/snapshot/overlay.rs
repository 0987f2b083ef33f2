//! The overlays of a snapshot, drawn on the CPU over the rendered image:
//! the colour bar with its ticks and labels, the time stamp and the scale
//! bar, laid out from the image's size.

use super::{BACKGROUND, Frame, INK, Overlays, SectionView, TURBO_RANGE};
use crate::error::ScoopError;
use crate::output::font;
use crate::output::raster::{self, Halo, PixelRect, fill_rect};
use image::RgbaImage;

/// Where the overlays go for a view (and a time stamp).
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayLayout {
    /// Integer scale of the 5x7 font: width / 400 or height / 200 px,
    /// whichever is smaller, within 1..=4.
    pub font_scale: u32,
    /// The colour bar's gradient (speed_max at the top row, 0 at the bottom
    /// row), inside a one-pixel black frame.
    pub colour_bar: PixelRect,
    /// The heading "speed (m/s)" above the bar.
    pub colour_bar_title: PixelRect,
    /// The tick labels: 0, speed_max / 2, speed_max.
    pub tick_labels: [String; 3],
    /// The rows of the three ticks (0, speed_max / 2, speed_max).
    pub tick_rows: [i64; 3],
    /// The time stamp's text, and where it goes.
    pub time_stamp: String,
    pub time_stamp_rect: PixelRect,
    /// The scale bar itself (without its label), its length and its label.
    pub scale_bar: PixelRect,
    pub scale_bar_m: f64,
    pub scale_bar_label: String,
}

const COLOUR_BAR_TITLE: &str = "speed (m/s)";

/// The overlay layout of `view` with time stamp `time_s`.
pub fn overlay_layout(view: &SectionView, time_s: f64) -> Result<OverlayLayout, ScoopError> {
    Ok(layout(&view.frame()?, view.speed_max, time_s))
}

pub(super) fn layout(frame: &Frame, speed_max: f64, time_s: f64) -> OverlayLayout {
    let w = i64::from(frame.width_px);
    let h = i64::from(frame.height_px);
    let s = (w / 400).min(h / 200).clamp(1, 4);
    let su = s as u32;
    let glyph_h = i64::from(font::GLYPH_H) * s;
    let margin = 6 * s;
    let text_w = |t: &str| i64::from(font::text_width(t, su));

    let tick_labels = [fmt_num(0.0), fmt_num(0.5 * speed_max), fmt_num(speed_max)];
    let label_w = tick_labels.iter().map(|t| text_w(t)).max().unwrap_or(0);
    let (bar_w, tick, gap) = (6 * s, 3 * s, 2 * s);
    let bar_x1 = w - margin - label_w - gap - tick;
    let bar_x0 = bar_x1 - bar_w;
    let title_w = text_w(COLOUR_BAR_TITLE);
    let colour_bar_title =
        PixelRect::new(w - margin - title_w, margin, w - margin, margin + glyph_h);
    let bar_y0 = margin + glyph_h + 5 * s + glyph_h / 2;
    let bar_h = (h / 3).min(80 * s).max(8);
    let bar_y1 = bar_y0 + bar_h;
    let tick_rows = [bar_y1 - 1, (bar_y0 + bar_y1 - 1) / 2, bar_y0];

    let time_stamp = format!("t = {time_s:.3} s");
    let time_stamp_rect = PixelRect::new(
        margin,
        margin,
        margin + text_w(&time_stamp),
        margin + glyph_h,
    );

    let width_m = f64::from(frame.width_px) * frame.metres_per_px;
    let scale_bar_m = round_length(width_m / 5.0);
    let bar_len = (scale_bar_m / frame.metres_per_px).round() as i64;
    let sb_y0 = margin + glyph_h + 6 * s;
    let scale_bar = PixelRect::new(margin, sb_y0, margin + bar_len.max(1), sb_y0 + 3 * s);
    let scale_bar_label = fmt_length(scale_bar_m);

    OverlayLayout {
        font_scale: su,
        colour_bar: PixelRect::new(bar_x0, bar_y0, bar_x1, bar_y1),
        colour_bar_title,
        tick_labels,
        tick_rows,
        time_stamp,
        time_stamp_rect,
        scale_bar,
        scale_bar_m,
        scale_bar_label,
    }
}

/// The 1-2-5 length nearest (in ratio) to `target` metres.
fn round_length(target: f64) -> f64 {
    let e = target.log10().floor();
    let mut best = 1.0;
    let mut best_err = f64::INFINITY;
    for k in [e - 1.0, e, e + 1.0] {
        for m in [1.0, 2.0, 5.0] {
            let c = m * 10f64.powf(k);
            let err = (c / target).ln().abs();
            if err < best_err {
                best = c;
                best_err = err;
            }
        }
    }
    best
}

/// A length for a label: "50 mm", "0.5 mm", "2 m".
fn fmt_length(m: f64) -> String {
    if m >= 1.0 {
        format!("{} m", fmt_num(m))
    } else {
        format!("{} mm", fmt_num(m * 1e3))
    }
}

/// A number with three significant digits, trailing zeros dropped.
fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (2 - magnitude).clamp(0, 9) as usize;
    let mut s = format!("{x:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    s
}

/// The colour map, `s` in 0..1 (clamped; NaN saturates): the middle of
/// Google's Turbo, a perceptually smoothed rainbow (blue, cyan, green,
/// yellow, orange, red), opaque.
///
/// Turbo's polynomial approximation: Copyright 2019 Google LLC,
/// Apache-2.0 (Anton Mikhailov, colour map; Ruofei Du, approximation).
pub fn colour_map(s: f64) -> [u8; 4] {
    let s = if s.is_nan() { 1.0 } else { s.clamp(0.0, 1.0) };
    let t = TURBO_RANGE.0 + s * (TURBO_RANGE.1 - TURBO_RANGE.0);
    const R: [f64; 6] = [
        0.135_721_38,
        4.615_392_60,
        -42.660_322_58,
        132.131_082_34,
        -152.942_393_96,
        59.286_379_43,
    ];
    const G: [f64; 6] = [
        0.091_402_61,
        2.194_188_39,
        4.842_966_58,
        -14.185_033_33,
        4.277_298_57,
        2.829_566_04,
    ];
    const B: [f64; 6] = [
        0.106_673_30,
        12.641_946_08,
        -60.582_048_36,
        110.362_767_71,
        -89.903_109_12,
        27.348_249_73,
    ];
    let poly = |c: &[f64; 6]| {
        let v = c.iter().rev().fold(0.0, |acc, k| acc * t + k);
        (v.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    [poly(&R), poly(&G), poly(&B), 255]
}

/// The fill colour of a particle moving at `speed` m/s on a scale of
/// 0..`speed_max`.
pub fn speed_colour(speed: f64, speed_max: f64) -> [u8; 4] {
    colour_map(speed / speed_max)
}

/// `text` with its top left corner at (x, y), each font pixel a
/// `scale` x `scale` block, over a white halo so that it reads over discs.
fn draw_text(image: &mut RgbaImage, x: i64, y: i64, text: &str, scale: u32) {
    let halo = Halo {
        rgba: BACKGROUND,
        grow_px: (i64::from(scale) / 2).max(1),
    };
    raster::draw_text(image, x, y, text, scale, INK, Some(halo));
}

pub(super) fn draw_overlays(image: &mut RgbaImage, l: &OverlayLayout, which: Overlays) {
    let s = i64::from(l.font_scale);
    let cap_h = i64::from(font::CAP_H) * s;
    if which.colour_bar {
        let b = l.colour_bar;
        fill_rect(
            image,
            PixelRect::new(b.x0 - 1, b.y0 - 1, b.x1 + 1, b.y1 + 1),
            INK,
        );
        let rows = (b.y1 - b.y0).max(2);
        for y in b.y0..b.y1 {
            let frac = (b.y1 - 1 - y) as f64 / (rows - 1) as f64;
            fill_rect(
                image,
                PixelRect::new(b.x0, y, b.x1, y + 1),
                colour_map(frac),
            );
        }
        let thick = (s / 2).max(1);
        let tick = 3 * s;
        for (row, label) in l.tick_rows.iter().zip(&l.tick_labels) {
            let y = row - thick / 2;
            fill_rect(image, PixelRect::new(b.x1, y, b.x1 + tick, y + thick), INK);
            draw_text(
                image,
                b.x1 + tick + 2 * s,
                row - cap_h / 2,
                label,
                l.font_scale,
            );
        }
        let t = l.colour_bar_title;
        draw_text(image, t.x0, t.y0, COLOUR_BAR_TITLE, l.font_scale);
    }
    if which.time_stamp {
        let t = l.time_stamp_rect;
        draw_text(image, t.x0, t.y0, &l.time_stamp, l.font_scale);
    }
    if which.scale_bar {
        let b = l.scale_bar;
        let thick = s.max(2);
        let mid = (b.y0 + b.y1) / 2;
        fill_rect(
            image,
            PixelRect::new(b.x0, mid - thick / 2, b.x1, mid - thick / 2 + thick),
            INK,
        );
        let end = s.max(1);
        fill_rect(image, PixelRect::new(b.x0, b.y0, b.x0 + end, b.y1), INK);
        fill_rect(image, PixelRect::new(b.x1 - end, b.y0, b.x1, b.y1), INK);
        draw_text(
            image,
            b.x1 + 3 * s,
            mid - cap_h / 2,
            &l.scale_bar_label,
            l.font_scale,
        );
    }
}
