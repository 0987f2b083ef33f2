//! A small line-plot renderer to RGBA images (PNG via `image`): white
//! background, framed plot area with "nice" ticks (1, 2, 5 x 10^k), grid,
//! title, axis labels, legend, antialiased lines clipped to the plot area.
//! Text uses the built-in 5x7 bitmap font, so no font files are needed.
//! Rendering is deterministic: the same plot gives the same pixels.

use super::font;
use super::raster::{self, blend, clip_segment};
use image::{Rgba, RgbaImage};

/// Distinct, opaque colours for series (a tab10-like palette).
pub const PALETTE: [[u8; 4]; 8] = [
    [31, 119, 180, 255],
    [255, 127, 14, 255],
    [44, 160, 44, 255],
    [214, 39, 40, 255],
    [148, 103, 189, 255],
    [140, 86, 75, 255],
    [227, 119, 194, 255],
    [127, 127, 127, 255],
];

/// Smallest accepted image size.
pub const MIN_WIDTH_PX: u32 = 200;
pub const MIN_HEIGHT_PX: u32 = 150;

const LINE_W: f64 = 2.0;
const MARKER_HALF: i64 = 3;
const DASH_ON: f64 = 10.0;
const DASH_PERIOD: f64 = 16.0;
const TITLE_SCALE: u32 = 3;
const TEXT_SCALE: u32 = 2;
const TICK_LEN: i64 = 5;
const BLACK: [u8; 4] = [0, 0, 0, 255];
const FRAME: [u8; 4] = [60, 60, 60, 255];
const GRID: [u8; 4] = [225, 225, 225, 255];
const LEGEND_BORDER: [u8; 4] = [150, 150, 150, 255];

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("the plot has no series")]
    NoSeries,
    #[error("the plot has no finite data points")]
    NoPoints,
    #[error("plot size {width}x{height} px is too small (at least {MIN_WIDTH_PX}x{MIN_HEIGHT_PX})")]
    TooSmall { width: u32, height: u32 },
    #[error("degenerate {axis} range [{lo}, {hi}]")]
    DegenerateRange {
        axis: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("cannot encode the plot as PNG: {0}")]
    Encode(#[from] image::ImageError),
}

/// One line of data. Non-finite points are skipped and break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub rgba: [u8; 4],
    /// Draw a small square at each point.
    pub markers: bool,
    pub dashed: bool,
    /// Error bars: the half-length of a vertical bar at each point (empty:
    /// none; a missing or non-finite entry: no bar at that point).
    pub errors: Vec<f64>,
}

impl Series {
    /// A solid line without markers.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, rgba: [u8; 4]) -> Self {
        Series {
            label: label.into(),
            points,
            rgba,
            markers: false,
            dashed: false,
            errors: Vec::new(),
        }
    }

    /// The same series with error bars of half-length `errors` (one per
    /// point; None draws none there).
    pub fn with_errors(mut self, errors: impl IntoIterator<Item = Option<f64>>) -> Self {
        self.errors = errors.into_iter().map(|e| e.unwrap_or(f64::NAN)).collect();
        self
    }

    /// The points with the ends of their error bars, for the axis ranges.
    fn extent(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points.iter().enumerate().flat_map(|(i, &(x, y))| {
            let e = self
                .errors
                .get(i)
                .copied()
                .filter(|e| e.is_finite())
                .unwrap_or(0.0);
            [(x, y - e), (x, y + e)]
        })
    }
}

fn png_bytes(img: &RgbaImage) -> Result<Vec<u8>, PlotError> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    /// Written horizontally above the y axis.
    pub y_label: String,
    pub series: Vec<Series>,
    pub width_px: u32,
    pub height_px: u32,
    /// `None`: from the data, padded 5% and rounded out to nice ticks.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

/// Pixel geometry of one render: the plot area and the data ranges.
#[derive(Debug, Clone, Copy)]
struct PlotArea {
    left: i64,
    right: i64,
    top: i64,
    bottom: i64,
    x: (f64, f64),
    y: (f64, f64),
}

impl PlotArea {
    /// Data to (fractional) pixel coordinates; pixel `i` has its centre at `i`.
    fn map(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = self.left as f64
            + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left) as f64;
        let fy = self.bottom as f64
            - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top) as f64;
        (fx, fy)
    }

    /// Whether pixel (`px`, `py`) is strictly inside the frame.
    fn inside(&self, px: i64, py: i64) -> bool {
        px > self.left && px < self.right && py > self.top && py < self.bottom
    }
}

impl Plot {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            width_px: 900,
            height_px: 600,
            x_range: None,
            y_range: None,
        }
    }

    pub fn add(&mut self, series: Series) -> &mut Self {
        self.series.push(series);
        self
    }

    /// Renders and encodes as PNG bytes (e.g. for `write_atomic`).
    pub fn render_png(&self) -> Result<Vec<u8>, PlotError> {
        png_bytes(&self.render()?)
    }

    /// These plots one above the other, as PNG bytes (a run's `force.png`).
    pub fn stacked_png(plots: &[&Plot]) -> Result<Vec<u8>, PlotError> {
        let images = plots
            .iter()
            .map(|p| p.render())
            .collect::<Result<Vec<_>, _>>()?;
        let width = images.iter().map(RgbaImage::width).max().unwrap_or(0);
        let height = images.iter().map(RgbaImage::height).sum();
        let mut img = RgbaImage::from_pixel(width, height, Rgba([255, 255, 255, 255]));
        let mut top = 0i64;
        for part in &images {
            image::imageops::overlay(&mut img, part, 0, top);
            top += i64::from(part.height());
        }
        png_bytes(&img)
    }

    pub fn render(&self) -> Result<RgbaImage, PlotError> {
        let (w, h) = (self.width_px, self.height_px);
        if w < MIN_WIDTH_PX || h < MIN_HEIGHT_PX {
            return Err(PlotError::TooSmall {
                width: w,
                height: h,
            });
        }
        let (frame, xt, yt) = self.layout()?;
        let mut img = RgbaImage::from_pixel(w, h, Rgba([255, 255, 255, 255]));

        // grid
        for &(v, _) in &xt {
            let px = frame.map(v, frame.y.0).0.round() as i64;
            vline(&mut img, px, frame.top, frame.bottom, GRID);
        }
        for &(v, _) in &yt {
            let py = frame.map(frame.x.0, v).1.round() as i64;
            hline(&mut img, frame.left, frame.right, py, GRID);
        }

        // data
        for s in &self.series {
            draw_series(&mut img, &frame, s);
        }

        // frame, ticks and tick labels
        hline(&mut img, frame.left, frame.right, frame.top, FRAME);
        hline(&mut img, frame.left, frame.right, frame.bottom, FRAME);
        vline(&mut img, frame.left, frame.top, frame.bottom, FRAME);
        vline(&mut img, frame.right, frame.top, frame.bottom, FRAME);
        let th = (font::CAP_H * TEXT_SCALE) as i64;
        // label every `every`-th x tick so that labels do not overlap
        let widest = xt
            .iter()
            .map(|(_, l)| font::text_width(l, TEXT_SCALE))
            .max()
            .unwrap_or(0) as f64;
        let spacing = match xt.as_slice() {
            [a, b, ..] => (frame.map(b.0, 0.0).0 - frame.map(a.0, 0.0).0).abs(),
            _ => f64::INFINITY,
        };
        let every = ((widest + 12.0) / spacing).ceil().max(1.0) as usize;
        for (i, (v, label)) in xt.iter().enumerate() {
            let px = frame.map(*v, frame.y.0).0.round() as i64;
            vline(&mut img, px, frame.bottom, frame.bottom + TICK_LEN, FRAME);
            if i % every != 0 {
                continue;
            }
            let tw = font::text_width(label, TEXT_SCALE) as i64;
            let x = (px - tw / 2).clamp(0, (w as i64 - tw).max(0));
            raster::draw_text(
                &mut img,
                x,
                frame.bottom + TICK_LEN + 4,
                label,
                TEXT_SCALE,
                BLACK,
                None,
            );
        }
        for (v, label) in &yt {
            let py = frame.map(frame.x.0, *v).1.round() as i64;
            hline(&mut img, frame.left - TICK_LEN, frame.left, py, FRAME);
            let tw = font::text_width(label, TEXT_SCALE) as i64;
            raster::draw_text(
                &mut img,
                frame.left - TICK_LEN - 4 - tw,
                py - th / 2,
                label,
                TEXT_SCALE,
                BLACK,
                None,
            );
        }

        // title, axis labels
        let tw = font::text_width(&self.title, TITLE_SCALE) as i64;
        raster::draw_text(
            &mut img,
            (w as i64 - tw) / 2,
            10,
            &self.title,
            TITLE_SCALE,
            BLACK,
            None,
        );
        let xw = font::text_width(&self.x_label, TEXT_SCALE) as i64;
        let cx = (frame.left + frame.right) / 2;
        raster::draw_text(
            &mut img,
            cx - xw / 2,
            h as i64 - 10 - th,
            &self.x_label,
            TEXT_SCALE,
            BLACK,
            None,
        );
        raster::draw_text(
            &mut img,
            10,
            frame.top - 14 - th,
            &self.y_label,
            TEXT_SCALE,
            BLACK,
            None,
        );

        self.draw_legend(&mut img, &frame);
        Ok(img)
    }

    /// Plot area, ranges and labelled ticks.
    #[allow(clippy::type_complexity)]
    fn layout(&self) -> Result<(PlotArea, Vec<(f64, String)>, Vec<(f64, String)>), PlotError> {
        if self.series.is_empty() {
            return Err(PlotError::NoSeries);
        }
        let finite: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.extent())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        if finite.is_empty() {
            return Err(PlotError::NoPoints);
        }
        let x = match self.x_range {
            Some(r) => check_range("x", r)?,
            None => auto_range("x", finite.iter().map(|p| p.0))?,
        };
        let y = match self.y_range {
            Some(r) => check_range("y", r)?,
            None => auto_range("y", finite.iter().map(|p| p.1))?,
        };
        let label = |t: (f64, Vec<f64>)| -> Vec<(f64, String)> {
            let (step, vals) = t;
            vals.into_iter().map(|v| (v, tick_label(v, step))).collect()
        };
        let xt = label(nice_ticks(x.0, x.1));
        let yt = label(nice_ticks(y.0, y.1));

        let th = (font::CAP_H * TEXT_SCALE) as i64;
        let ylab_w = yt
            .iter()
            .map(|(_, s)| font::text_width(s, TEXT_SCALE))
            .max()
            .unwrap_or(0) as i64;
        let left = 12 + ylab_w + 4 + TICK_LEN;
        let top = 10 + (font::GLYPH_H * TITLE_SCALE) as i64 + 12 + th + 14;
        let bottom = self.height_px as i64 - (10 + th + 10 + th + 4 + TICK_LEN);
        let right = self.width_px as i64 - 25;
        if right - left < 50 || bottom - top < 50 {
            return Err(PlotError::TooSmall {
                width: self.width_px,
                height: self.height_px,
            });
        }
        Ok((
            PlotArea {
                left,
                right,
                top,
                bottom,
                x,
                y,
            },
            xt,
            yt,
        ))
    }

    /// Legend box at the top right inside the plot area: (x0, y0, x1, y1).
    fn legend_rect(&self, frame: &PlotArea) -> Option<(i64, i64, i64, i64)> {
        let labels: Vec<&str> = self.series.iter().map(|s| s.label.as_str()).collect();
        if labels.iter().all(|l| l.is_empty()) {
            return None;
        }
        let tw = labels
            .iter()
            .map(|l| font::text_width(l, TEXT_SCALE))
            .max()
            .unwrap_or(0) as i64;
        let row = (font::GLYPH_H * TEXT_SCALE) as i64 + 6;
        let w = 8 + 28 + 8 + tw + 8;
        let h = 6 + row * labels.len() as i64 + 2;
        let x1 = frame.right - 10;
        let y0 = frame.top + 10;
        Some((x1 - w, y0, x1, y0 + h))
    }

    fn draw_legend(&self, img: &mut RgbaImage, frame: &PlotArea) {
        let Some((x0, y0, x1, y1)) = self.legend_rect(frame) else {
            return;
        };
        for py in y0..=y1 {
            hline(img, x0, x1, py, [255, 255, 255, 255]);
        }
        hline(img, x0, x1, y0, LEGEND_BORDER);
        hline(img, x0, x1, y1, LEGEND_BORDER);
        vline(img, x0, y0, y1, LEGEND_BORDER);
        vline(img, x1, y0, y1, LEGEND_BORDER);
        let row = (font::GLYPH_H * TEXT_SCALE) as i64 + 6;
        let th = (font::CAP_H * TEXT_SCALE) as i64;
        for (i, s) in self.series.iter().enumerate() {
            let ty = y0 + 8 + row * i as i64;
            let cy = ty + th / 2;
            let (sx0, sx1) = (x0 + 8, x0 + 8 + 28);
            let mut dash = 0.0;
            draw_segment(
                img,
                None,
                (sx0 as f64, cy as f64),
                (sx1 as f64, cy as f64),
                s.rgba,
                s.dashed,
                &mut dash,
            );
            if s.markers {
                draw_marker(img, None, ((sx0 + sx1) / 2) as f64, cy as f64, s.rgba);
            }
            raster::draw_text(img, sx1 + 8, ty, &s.label, TEXT_SCALE, BLACK, None);
        }
    }
}

fn check_range(axis: &'static str, (lo, hi): (f64, f64)) -> Result<(f64, f64), PlotError> {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if !(lo.is_finite() && hi.is_finite() && span.is_finite())
        || span <= scale * 1e-12
        || span < 1e-300
    {
        return Err(PlotError::DegenerateRange { axis, lo, hi });
    }
    Ok((lo, hi))
}

/// Data range padded 5% each side and rounded out to the nice tick step.
fn auto_range(
    axis: &'static str,
    values: impl Iterator<Item = f64>,
) -> Result<(f64, f64), PlotError> {
    let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let span = hi - lo;
    if span > lo.abs().max(hi.abs()) * 1e-12 && span > 1e-300 {
        lo -= 0.05 * span;
        hi += 0.05 * span;
    } else {
        // constant data: a window around the value
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        lo -= pad;
        hi += pad;
    }
    check_range(axis, (lo, hi))?;
    let step = nice_step(lo, hi);
    let (rlo, rhi) = ((lo / step).floor() * step, (hi / step).ceil() * step);
    check_range(axis, (rlo, rhi))
}

/// A step of 1, 2 or 5 x 10^k giving about five intervals over `lo..hi`.
fn nice_step(lo: f64, hi: f64) -> f64 {
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.5 {
        1.0
    } else if f <= 3.0 {
        2.0
    } else if f <= 7.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// The step and the multiples of it within `lo..=hi` (tiny tolerance).
fn nice_ticks(lo: f64, hi: f64) -> (f64, Vec<f64>) {
    let step = nice_step(lo, hi);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let vals = (first..=last.min(first + 100))
        .map(|n| if n == 0 { 0.0 } else { n as f64 * step })
        .collect();
    (step, vals)
}

/// Compact label for tick `v` on a grid of `step`: "0.05", "120",
/// "1.5e-4", "2e6".
fn tick_label(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    let step_exp = step.abs().log10().floor() as i32;
    let v_exp = v.abs().log10().floor() as i32;
    if (-3..5).contains(&step_exp) && v_exp < 5 {
        let decimals = (-step_exp).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        let digits = (v_exp - step_exp).max(0) as usize;
        let s = format!("{v:.digits$e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

fn hline(img: &mut RgbaImage, x0: i64, x1: i64, y: i64, rgba: [u8; 4]) {
    for x in x0.min(x1)..=x0.max(x1) {
        blend(img, x, y, rgba, 1.0);
    }
}

fn vline(img: &mut RgbaImage, x: i64, y0: i64, y1: i64, rgba: [u8; 4]) {
    for y in y0.min(y1)..=y0.max(y1) {
        blend(img, x, y, rgba, 1.0);
    }
}

fn draw_marker(img: &mut RgbaImage, clip: Option<&PlotArea>, fx: f64, fy: f64, rgba: [u8; 4]) {
    let (cx, cy) = (fx.round() as i64, fy.round() as i64);
    for py in cy - MARKER_HALF..=cy + MARKER_HALF {
        for px in cx - MARKER_HALF..=cx + MARKER_HALF {
            if clip.is_none_or(|f| f.inside(px, py)) {
                blend(img, px, py, rgba, 1.0);
            }
        }
    }
}

fn draw_series(img: &mut RgbaImage, frame: &PlotArea, s: &Series) {
    let mut prev: Option<(f64, f64)> = None;
    let mut dash = 0.0;
    for &(x, y) in &s.points {
        if !(x.is_finite() && y.is_finite()) {
            prev = None;
            continue;
        }
        let p = frame.map(x, y);
        if let Some(q) = prev {
            draw_segment(img, Some(frame), q, p, s.rgba, s.dashed, &mut dash);
        } else if !s.dashed {
            dash = 0.0;
        }
        prev = Some(p);
    }
    for (&(x, y), &e) in s.points.iter().zip(&s.errors) {
        if !(x.is_finite() && y.is_finite() && e.is_finite()) {
            continue;
        }
        let (lo, hi) = (frame.map(x, y - e), frame.map(x, y + e));
        if lo.0.abs() > 1e7 || lo.1.abs() > 1e7 || hi.1.abs() > 1e7 {
            continue;
        }
        let mut dash = 0.0;
        draw_segment(img, Some(frame), lo, hi, s.rgba, false, &mut dash);
        for end in [lo, hi] {
            let (a, b) = ((end.0 - 4.0, end.1), (end.0 + 4.0, end.1));
            draw_segment(img, Some(frame), a, b, s.rgba, false, &mut dash);
        }
    }
    if s.markers {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                let (fx, fy) = frame.map(x, y);
                if fx.abs() < 1e7 && fy.abs() < 1e7 {
                    draw_marker(img, Some(frame), fx, fy, s.rgba);
                }
            }
        }
    }
}

/// Antialiased thick segment (coverage from the distance to the segment),
/// clipped to the inside of `clip` if given. `dash` is the arc length
/// already drawn along the polyline, for the dash pattern; it is advanced.
fn draw_segment(
    img: &mut RgbaImage,
    clip: Option<&PlotArea>,
    a: (f64, f64),
    b: (f64, f64),
    rgba: [u8; 4],
    dashed: bool,
    dash: &mut f64,
) {
    let full_len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if !full_len.is_finite() {
        return;
    }
    let start_dash = *dash;
    *dash += full_len;
    let m = LINE_W + 2.0;
    let bx = match clip {
        Some(f) => (
            f.left as f64 - m,
            f.top as f64 - m,
            f.right as f64 + m,
            f.bottom as f64 + m,
        ),
        None => (-m, -m, img.width() as f64 + m, img.height() as f64 + m),
    };
    let Some(([p0, p1], [q0, q1], t0)) =
        clip_segment([a.0, a.1], [b.0, b.1], [bx.0, bx.1], [bx.2, bx.3])
    else {
        return;
    };
    let (p, q) = ((p0, p1), (q0, q1));
    let dash0 = start_dash + t0 * full_len;
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let len2 = dx * dx + dy * dy;
    let r = LINE_W / 2.0 + 1.0;
    let x_major = dx.abs() >= dy.abs();
    let (u0, u1) = if x_major {
        (p.0.min(q.0), p.0.max(q.0))
    } else {
        (p.1.min(q.1), p.1.max(q.1))
    };
    let (u0, u1) = ((u0 - r).floor() as i64, (u1 + r).ceil() as i64);
    for u in u0..=u1 {
        // centre of the line at this major coordinate (clamped to the ends)
        let c = if x_major {
            if dx == 0.0 {
                p.1
            } else {
                p.1 + ((u as f64 - p.0) / dx).clamp(0.0, 1.0) * dy
            }
        } else if dy == 0.0 {
            p.0
        } else {
            p.0 + ((u as f64 - p.1) / dy).clamp(0.0, 1.0) * dx
        };
        let (v0, v1) = ((c - r - 1.0).floor() as i64, (c + r + 1.0).ceil() as i64);
        for v in v0..=v1 {
            let (px, py) = if x_major { (u, v) } else { (v, u) };
            if let Some(f) = clip
                && !f.inside(px, py)
            {
                continue;
            }
            let (ex, ey) = (px as f64 - p.0, py as f64 - p.1);
            let t = if len2 > 0.0 {
                ((ex * dx + ey * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = ((ex - t * dx).powi(2) + (ey - t * dy).powi(2)).sqrt();
            let cov = (LINE_W / 2.0 + 0.5 - d).clamp(0.0, 1.0);
            if cov <= 0.0 {
                continue;
            }
            if dashed && (dash0 + t * len2.sqrt()).rem_euclid(DASH_PERIOD) >= DASH_ON {
                continue;
            }
            blend(img, px, py, rgba, cov);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Plot {
        let mut p = Plot::new("Test plot", "x", "y");
        p.add(Series::new(
            "rising",
            vec![(0.0, 0.0), (1.0, 0.5), (2.0, 0.93)],
            PALETTE[0],
        ));
        p.add(Series {
            markers: true,
            dashed: true,
            ..Series::new(
                "falling",
                vec![(0.0, 0.9), (1.0, 0.4), (2.0, 0.1)],
                PALETTE[3],
            )
        });
        p
    }

    #[test]
    fn image_has_the_requested_size() {
        let mut p = example();
        p.width_px = 640;
        p.height_px = 480;
        let img = p.render().unwrap();
        assert_eq!((img.width(), img.height()), (640, 480));
        let img = example().render().unwrap();
        assert_eq!((img.width(), img.height()), (900, 600));
    }

    #[test]
    fn series_colour_appears_where_a_data_point_maps() {
        let p = example();
        let img = p.render().unwrap();
        let (frame, _, _) = p.layout().unwrap();
        // a point well away from the legend (top right)
        let (fx, fy) = frame.map(1.0, 0.5);
        let px = img.get_pixel(fx.round() as u32, fy.round() as u32);
        assert_eq!(px.0, PALETTE[0]);
        // a marker of the second series
        let (fx, fy) = frame.map(0.0, 0.9);
        let px = img.get_pixel(fx.round() as u32 + 2, fy.round() as u32 + 2);
        assert_eq!(px.0, PALETTE[3]);
    }

    #[test]
    fn legend_text_area_is_not_white() {
        let p = example();
        let img = p.render().unwrap();
        let (frame, _, _) = p.layout().unwrap();
        let (x0, y0, x1, y1) = p.legend_rect(&frame).unwrap();
        let text_x0 = x0 + 8 + 28 + 8;
        let dark = (y0 + 1..y1)
            .flat_map(|y| (text_x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x as u32, y as u32).0 == BLACK)
            .count();
        assert!(dark > 50, "{dark} dark pixels in the legend text");
        // both legend colours are present
        for c in [PALETTE[0], PALETTE[3]] {
            let n = (y0..y1)
                .flat_map(|y| (x0..text_x0).map(move |x| (x, y)))
                .filter(|&(x, y)| img.get_pixel(x as u32, y as u32).0 == c)
                .count();
            assert!(n > 5, "{c:?}: {n}");
        }
    }

    #[test]
    fn nice_ticks_are_one_two_five() {
        let (step, t) = nice_ticks(0.0, 0.93);
        assert!((step - 0.2).abs() < 1e-12);
        let want = [0.0, 0.2, 0.4, 0.6, 0.8];
        assert_eq!(t.len(), want.len());
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
        assert_eq!(nice_ticks(-3.0, 47.0).0, 10.0);
        assert!((nice_ticks(0.0, 2.4e-3).0 - 5e-4).abs() < 1e-15);
        let labels: Vec<String> = t.iter().map(|&v| tick_label(v, step)).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8"]);
        assert_eq!(tick_label(0.05, 0.05), "0.05");
        assert_eq!(tick_label(1.5e-4, 5e-5), "1.5e-4");
        assert_eq!(tick_label(3e-4, 1e-4), "3e-4");
        assert_eq!(tick_label(2e6, 1e6), "2e6");
        assert_eq!(tick_label(120.0, 20.0), "120");
        assert_eq!(tick_label(20000.0, 5000.0), "20000");
        assert_eq!(tick_label(200000.0, 100000.0), "2e5");
        assert_eq!(tick_label(-1.5e-4, 5e-5), "-1.5e-4");
        // automatic range is padded and rounded out to the ticks
        let r = auto_range("y", [0.0, 0.93].into_iter()).unwrap();
        assert!(
            (r.0 + 0.2).abs() < 1e-12 && (r.1 - 1.0).abs() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn nan_and_infinite_points_do_not_panic() {
        let mut p = Plot::new("nan", "x", "y");
        p.add(Series {
            markers: true,
            ..Series::new(
                "gappy",
                vec![
                    (0.0, 1.0),
                    (1.0, f64::NAN),
                    (f64::INFINITY, 2.0),
                    (2.0, 3.0),
                    (3.0, f64::NEG_INFINITY),
                    (4.0, 1.0),
                ],
                PALETTE[1],
            )
        });
        p.render().unwrap();
        // points far outside an explicit range are clipped, not drawn off-image
        p.y_range = Some((0.0, 1e-3));
        p.x_range = Some((1.0, 1.0 + 1e-6));
        p.render().unwrap();
    }

    /// An error bar spans y - e .. y + e at its point only, and the axis
    /// range takes it in.
    #[test]
    fn error_bars_are_drawn_where_given_and_fit_the_axes() {
        let mut p = Plot::new("bars", "x", "y");
        p.add(
            Series::new("s", vec![(0.0, 1.0), (2.0, 1.0)], PALETTE[0])
                .with_errors([Some(0.5), None]),
        );
        let img = p.render().unwrap();
        let (frame, _, _) = p.layout().unwrap();
        assert!(frame.y.0 <= 0.5 && frame.y.1 >= 1.5, "{:?}", frame.y);
        let colour_at = |x: f64, y: f64| {
            let (px, py) = frame.map(x, y);
            img.get_pixel(px.round() as u32, py.round() as u32).0
        };
        for y in [0.6, 1.3, 1.45] {
            assert_eq!(colour_at(0.0, y), PALETTE[0], "bar at x = 0, y = {y}");
            assert_ne!(colour_at(2.0, y), PALETTE[0], "no bar at x = 2, y = {y}");
        }
        assert_ne!(colour_at(0.0, 1.7), PALETTE[0], "the bar ends at 1.5");
    }

    #[test]
    fn errors() {
        assert!(matches!(
            Plot::new("a", "b", "c").render(),
            Err(PlotError::NoSeries)
        ));
        let mut p = Plot::new("a", "b", "c");
        p.add(Series::new("s", vec![(f64::NAN, 1.0)], PALETTE[0]));
        assert!(matches!(p.render(), Err(PlotError::NoPoints)));
        let mut p = example();
        p.width_px = 50;
        assert!(matches!(p.render(), Err(PlotError::TooSmall { .. })));
        let mut p = example();
        p.x_range = Some((1.0, 1.0));
        assert!(matches!(
            p.render(),
            Err(PlotError::DegenerateRange { axis: "x", .. })
        ));
        p.x_range = Some((0.0, f64::NAN));
        assert!(matches!(p.render(), Err(PlotError::DegenerateRange { .. })));
        // a single point (constant data) still renders
        let mut p = Plot::new("a", "b", "c");
        p.add(Series::new("one", vec![(2.0, 5.0)], PALETTE[0]));
        p.render().unwrap();
    }

    #[test]
    fn two_renders_are_identical() {
        let a = example().render().unwrap();
        let b = example().render().unwrap();
        assert_eq!(a.as_raw(), b.as_raw());
        let png = example().render_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
