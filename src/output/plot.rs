//! Line plots as RGBA images (PNG via `image`), drawn by the `plotters`
//! crate on its bitmap backend: white background, framed plot area with
//! "nice" ticks (1, 2, 5 x 10^k) and grid, title, axis labels, legend,
//! lines (solid or dashed, broken at non-finite points), markers and error
//! bars, clipped to the plot area. Text is DejaVu Sans, embedded in the
//! binary (`assets/fonts/`, its licence beside it) and rasterised by
//! `ab_glyph`, so no system font is looked up and the same plot gives the
//! same pixels on every machine.

use image::{Rgba, RgbaImage};
use plotters::prelude::*;

/// Distinct, opaque colours for series (a tab10-like palette).
pub const PALETTE: [[u8; 4]; 8] = [
    [31, 119, 180, 255],
    [255, 127, 14, 255],
    [44, 160, 44, 255],
    [214, 39, 40, 255],
    [148, 103, 189, 255],
    [140, 86, 75, 255],
    [227, 119, 194, 255],
    // tab10's olive where its grey would be: antialiased black text on
    // white passes through every grey, so a grey line could not be told
    // from the labels' edges
    [188, 189, 34, 255],
];

/// Smallest accepted image size.
pub const MIN_WIDTH_PX: u32 = 200;
pub const MIN_HEIGHT_PX: u32 = 150;

const LINE_W: u32 = 2;
const MARKER_HALF: i32 = 3;
const DASH_ON: u32 = 10;
const DASH_OFF: u32 = 6;
const TITLE_PX: f64 = 26.0;
const TEXT_PX: f64 = 17.0;
const FRAME: RGBColor = RGBColor(60, 60, 60);
const GRID: RGBColor = RGBColor(225, 225, 225);
const LEGEND_BORDER: RGBColor = RGBColor(150, 150, 150);
/// The family the embedded font is registered under.
const FONT: &str = "sans-serif";
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters, once a process.
fn register_font() -> Result<(), PlotError> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Draw("the embedded font does not load".into()))
    }
}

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
    #[error("cannot draw the plot: {0}")]
    Draw(String),
}

fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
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

/// The data ranges of one render and their labelled ticks.
#[derive(Debug, Clone)]
struct Axes {
    x: (f64, f64),
    y: (f64, f64),
    x_ticks: (f64, Vec<f64>),
    y_ticks: (f64, Vec<f64>),
}

/// Where a render put its plot area, in pixels (left, right, top, bottom
/// inclusive), and the data ranges it spans.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(not(test), allow(dead_code))] // read by the tests
struct PlotArea {
    left: i64,
    right: i64,
    top: i64,
    bottom: i64,
    x: (f64, f64),
    y: (f64, f64),
}

impl PlotArea {
    /// Data to (fractional) pixel coordinates.
    #[cfg(test)]
    fn map(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = self.left as f64
            + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left) as f64;
        let fy = self.bottom as f64
            - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top) as f64;
        (fx, fy)
    }
}

fn rgb(c: [u8; 4]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The finite runs of a series' points (a non-finite point breaks the line).
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(run) = runs.last_mut() {
                run.push((x, y));
            }
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Points far outside the axes brought to just beyond them (plotters maps
/// to 32-bit pixels): the clipped line keeps its direction near the frame.
fn bounded(p: (f64, f64), axes: &Axes) -> (f64, f64) {
    let (xs, ys) = (axes.x.1 - axes.x.0, axes.y.1 - axes.y.0);
    (
        p.0.clamp(axes.x.0 - 1e3 * xs, axes.x.1 + 1e3 * xs),
        p.1.clamp(axes.y.0 - 1e3 * ys, axes.y.1 + 1e3 * ys),
    )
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
        Ok(self.render_with_area()?.0)
    }

    fn axes(&self) -> Result<Axes, PlotError> {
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
        Ok(Axes {
            x,
            y,
            x_ticks: nice_ticks(x.0, x.1),
            y_ticks: nice_ticks(y.0, y.1),
        })
    }

    fn render_with_area(&self) -> Result<(RgbaImage, PlotArea), PlotError> {
        let (w, h) = (self.width_px, self.height_px);
        if w < MIN_WIDTH_PX || h < MIN_HEIGHT_PX {
            return Err(PlotError::TooSmall {
                width: w,
                height: h,
            });
        }
        let axes = self.axes()?;
        register_font()?;
        let mut buf = vec![255u8; w as usize * h as usize * 3];
        let area = {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_error)?;
            let area = self.draw(&root, &axes)?;
            root.present().map_err(draw_error)?;
            area
        };
        let rgb = image::RgbImage::from_raw(w, h, buf)
            .ok_or_else(|| PlotError::Draw("the bitmap has the wrong size".into()))?;
        Ok((image::DynamicImage::ImageRgb8(rgb).to_rgba8(), area))
    }

    fn draw(
        &self,
        root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
        axes: &Axes,
    ) -> Result<PlotArea, PlotError> {
        let text = (FONT, TEXT_PX).into_font();
        let y_step = axes.y_ticks.0;
        let widest_y_label = axes
            .y_ticks
            .1
            .iter()
            .map(|&v| tick_label(v, y_step).chars().count())
            .max()
            .unwrap_or(1) as u32;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, TITLE_PX).into_font())
            .margin_top(8)
            .margin_left(10)
            .margin_right(25)
            .margin_bottom(8)
            .x_label_area_size(52)
            .y_label_area_size(22 + 10 * widest_y_label)
            .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
            .map_err(draw_error)?;
        // plotters picks 1-2-5 ticks of its own, at most as many as ours (so
        // on our step where the range ends on our ticks); each is labelled
        // at the finest power of ten it is a multiple of
        let (x_span, y_span) = (axes.x.1 - axes.x.0, axes.y.1 - axes.y.0);
        let x_fmt = |v: &f64| compact_label(*v, x_span);
        let y_fmt = |v: &f64| compact_label(*v, y_span);
        chart
            .configure_mesh()
            .x_labels(axes.x_ticks.1.len().max(2))
            .y_labels(axes.y_ticks.1.len().max(2))
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(text.clone())
            .axis_desc_style(text.clone())
            .bold_line_style(GRID)
            .light_line_style(TRANSPARENT)
            .axis_style(FRAME)
            .draw()
            .map_err(draw_error)?;
        let mut labelled = false;
        for s in &self.series {
            let style = rgb(s.rgba).stroke_width(LINE_W);
            let runs = finite_runs(&s.points);
            for (k, run) in runs.iter().enumerate() {
                let run: Vec<(f64, f64)> = run.iter().map(|&p| bounded(p, axes)).collect();
                let drawn = if s.dashed {
                    chart.draw_series(DashedLineSeries::new(run, DASH_ON, DASH_OFF, style))
                } else {
                    chart.draw_series(LineSeries::new(run, style))
                }
                .map_err(draw_error)?;
                if k == 0 && !s.label.is_empty() {
                    let (colour, markers, dashed) = (rgb(s.rgba), s.markers, s.dashed);
                    // the key: a short line (two dashes for a dashed series)
                    // and the marker (none: a pixel under the line)
                    drawn.label(s.label.as_str()).legend(move |(x, y)| {
                        let (a, b) = if dashed {
                            ((0, 10), (16, 26))
                        } else {
                            ((0, 26), (0, 26))
                        };
                        let m = if markers { MARKER_HALF } else { 0 };
                        let line = colour.stroke_width(LINE_W);
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(a.0, 0), (a.1, 0)], line)
                            + PathElement::new(vec![(b.0, 0), (b.1, 0)], line)
                            + Rectangle::new([(13 - m, -m), (13 + m, m)], colour.filled())
                    });
                    labelled = true;
                }
            }
            let bars = s
                .points
                .iter()
                .zip(&s.errors)
                .filter(|((x, y), e)| x.is_finite() && y.is_finite() && e.is_finite());
            chart
                .draw_series(bars.map(|(&(x, y), &e)| {
                    let (lo, hi) = (bounded((x, y - e), axes).1, bounded((x, y + e), axes).1);
                    ErrorBar::new_vertical(x, lo, y, hi, style, 8)
                }))
                .map_err(draw_error)?;
            if s.markers {
                let fill = rgb(s.rgba).filled();
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|(x, y)| x.is_finite() && y.is_finite())
                            .map(|&p| {
                                EmptyElement::at(bounded(p, axes))
                                    + Rectangle::new(
                                        [(-MARKER_HALF, -MARKER_HALF), (MARKER_HALF, MARKER_HALF)],
                                        fill,
                                    )
                            }),
                    )
                    .map_err(draw_error)?;
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(10)
                .legend_area_size(36)
                .background_style(WHITE)
                .border_style(LEGEND_BORDER)
                .label_font(text)
                .draw()
                .map_err(draw_error)?;
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        Ok(PlotArea {
            left: i64::from(xr.start),
            right: i64::from(xr.end) - 1,
            top: i64::from(yr.start),
            bottom: i64::from(yr.end) - 1,
            x: axes.x,
            y: axes.y,
        })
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

/// A tick's label on an axis spanning `span`: [`tick_label`] at the
/// coarsest power of ten `v` is a multiple of ("0.25", "2e6", "120").
fn compact_label(v: f64, span: f64) -> String {
    if !(v.is_finite() && span.is_finite() && span > 0.0) || v.abs() < span * 1e-9 {
        return "0".into();
    }
    let top = span.log10().floor() as i32 + 1;
    for k in (top - 15..=top).rev() {
        let step = 10f64.powi(k);
        let n = v / step;
        if (n - n.round()).abs() < 1e-6 {
            return tick_label(v, step);
        }
    }
    tick_label(v, 10f64.powi(top - 15))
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

    /// Whether a pixel within `r` of (`px`, `py`) has colour `c` (lines
    /// are antialiased: their middle has the series' own colour).
    fn near(img: &RgbaImage, (px, py): (f64, f64), r: i64, c: [u8; 4]) -> bool {
        (-r..=r).any(|dy| {
            (-r..=r).any(|dx| {
                let (x, y) = (px.round() as i64 + dx, py.round() as i64 + dy);
                x >= 0
                    && y >= 0
                    && (x as u32) < img.width()
                    && (y as u32) < img.height()
                    && img.get_pixel(x as u32, y as u32).0 == c
            })
        })
    }

    #[test]
    fn series_colour_appears_where_a_data_point_maps() {
        let p = example();
        let (img, frame) = p.render_with_area().unwrap();
        // a point well away from the legend (top right)
        assert!(near(&img, frame.map(1.0, 0.5), 1, PALETTE[0]));
        // a marker of the second series
        assert!(near(&img, frame.map(0.0, 0.9), 1, PALETTE[3]));
        // and not where no series goes
        assert!(!near(&img, frame.map(1.0, 0.1), 3, PALETTE[0]));
    }

    #[test]
    fn the_legend_has_text_and_both_keys_at_the_top_right() {
        let p = example();
        let (img, frame) = p.render_with_area().unwrap();
        let (x0, x1) = ((frame.left + frame.right) / 2, frame.right);
        let (y0, y1) = (frame.top, frame.top + (frame.bottom - frame.top) / 3);
        let count = |f: &dyn Fn([u8; 4]) -> bool| {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .filter(|&(x, y)| f(img.get_pixel(x as u32, y as u32).0))
                .count()
        };
        let dark = count(&|c| c[0] < 80 && c[1] < 80 && c[2] < 80);
        assert!(dark > 50, "{dark} dark pixels in the legend text");
        for c in [PALETTE[0], PALETTE[3]] {
            let n = count(&|p| p == c);
            assert!(n > 5, "{c:?}: {n}");
        }
    }

    #[test]
    fn the_title_and_labels_are_drawn_in_the_embedded_font() {
        let mut p = example();
        p.title = String::new();
        p.x_label = String::new();
        p.y_label = String::new();
        let bare = p.render().unwrap();
        let full = example().render().unwrap();
        let differ = bare
            .pixels()
            .zip(full.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(differ > 300, "{differ} pixels of title and labels");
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
        assert_eq!(compact_label(0.25, 1.0), "0.25");
        assert_eq!(compact_label(0.2, 1.0), "0.2");
        assert_eq!(compact_label(0.30000000000000004, 1.0), "0.3");
        assert_eq!(compact_label(2e6, 1e7), "2e6");
        assert_eq!(compact_label(120.0, 200.0), "120");
        assert_eq!(compact_label(1.5e-4, 1e-3), "1.5e-4");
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
        let (img, frame) = p.render_with_area().unwrap();
        assert!(frame.y.0 <= 0.5 && frame.y.1 >= 1.5, "{:?}", frame.y);
        for y in [0.6, 1.3, 1.45] {
            assert!(
                near(&img, frame.map(0.0, y), 1, PALETTE[0]),
                "bar at x = 0, y = {y}"
            );
            assert!(
                !near(&img, frame.map(2.0, y), 1, PALETTE[0]),
                "no bar at x = 2, y = {y}"
            );
        }
        assert!(
            !near(&img, frame.map(0.0, 1.7), 1, PALETTE[0]),
            "the bar ends at 1.5"
        );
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
