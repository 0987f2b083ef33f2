//! The angle of repose of a settled pile, measured two ways (see `docs/repose.md`).
//!
//! 1. From an image of the pile's cross-section, the way the paper does it (its Section 4,
//!    Figures 14-15, Eq. 6-7): grayscale, binarise, morphological opening and, separately,
//!    closing; extract the upper boundary of each processed image; keep the straight slope
//!    section; fit `z = k x + b` by least squares in each; `beta = (atan k1 + atan k2) / 2`.
//!    [`repose_from_image`], with [`draw_fits`] for the picture of the fitted lines.
//! 2. Directly from the particles: the surface height per x bin ([`surface_profile`]), the
//!    same selection of the straight slope section and a least-squares fit
//!    ([`repose_from_profile`]).
//!
//! Conventions: x is the direction the loader drives into the pile, z is up, and the pile's
//! working face rises with x, so the fitted slope is positive. A face that falls with x is
//! refused with [`ReposeError::FaceFallsWithX`] (mirror the image or the x axis) rather than
//! flipped silently, because in a Scoop scene it means the pile or the image is the wrong
//! way round for the loader.
//!
//! In images, x is the pixel column and z = `height - 1 - row` (pixels, up from the image's
//! bottom row); boundaries are returned in image coordinates (column, row) for plotting.

use image::{GrayImage, Luma, Rgba, RgbaImage};
use imageproc::distance_transform::Norm;
use imageproc::drawing::draw_line_segment_mut;
use imageproc::morphology;
use imageproc::region_labelling::{Connectivity, connected_components};

/// The fewest boundary points (or profile bins) the slope section must hold for a fit.
pub const MIN_FIT_POINTS: usize = 5;
/// The largest disc radius accepted for opening and closing, in pixels.
pub const MAX_MORPHOLOGY_RADIUS: u32 = 254;
/// A pile lower than this (pixels, base to top of the upper boundary) shows no slope to fit.
pub const MIN_PILE_HEIGHT_PX: f64 = 4.0;

/// Colour of the boundary points of the opened image in [`draw_fits`].
pub const COLOUR_BOUNDARY_OPENING: Rgba<u8> = Rgba([255, 150, 0, 255]);
/// Colour of the boundary points of the closed image in [`draw_fits`].
pub const COLOUR_BOUNDARY_CLOSING: Rgba<u8> = Rgba([0, 190, 190, 255]);
/// Colour of the line fitted to the opened image in [`draw_fits`].
pub const COLOUR_FIT_OPENING: Rgba<u8> = Rgba([220, 0, 40, 255]);
/// Colour of the line fitted to the closed image in [`draw_fits`].
pub const COLOUR_FIT_CLOSING: Rgba<u8> = Rgba([20, 60, 255, 255]);

/// A straight line `z = slope * x + intercept` fitted by least squares.
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeFit {
    /// k, dz/dx.
    pub slope: f64,
    /// b, in the units of the fit (pixels for images, metres for profiles in SI).
    pub intercept: f64,
    /// atan(k) in degrees.
    pub angle_deg: f64,
    /// Number of points the line was fitted to.
    pub points: usize,
    /// Root-mean-square vertical residual of those points, in the units of the fit.
    pub rms_residual: f64,
    /// Smallest and largest x of those points (for drawing the fitted section).
    pub x_range: (f64, f64),
}

/// Settings of the image method. Build with `ReposeParams { roi: Some(..), ..Default::default() }`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReposeParams {
    /// Binarisation threshold on grayscale 0..255 (pixels darker than it are material); None: Otsu's method.
    pub threshold: Option<u8>,
    /// Radius in pixels of the disc structuring element for opening and closing (default 3).
    pub morphology_radius: u32,
    /// The straight slope section: boundary points whose height above the pile's base lies in
    /// [low, high] fractions of the pile's height (default 0.2 .. 0.8).
    pub height_window: (f64, f64),
    /// Region of interest in pixels (x0, y0, x1, y1), None: whole image (use it to leave out a colour bar or text).
    /// x0 and y0 are inclusive, x1 and y1 exclusive.
    pub roi: Option<(u32, u32, u32, u32)>,
}

impl Default for ReposeParams {
    fn default() -> Self {
        Self {
            threshold: None,
            morphology_radius: 3,
            height_window: (0.2, 0.8),
            roi: None,
        }
    }
}

/// The result of the image method.
#[derive(Debug, Clone, PartialEq)]
pub struct ReposeImage {
    /// The fit to the upper boundary of the opened image (index 1 in the paper's Eq. 6).
    pub opening: SlopeFit,
    /// The fit to the upper boundary of the closed image (index 2 in the paper's Eq. 6).
    pub closing: SlopeFit,
    /// beta = (atan k1 + atan k2)/2, degrees
    pub angle_deg: f64,
    /// the two processed binary images' upper boundaries (x px, y px), for plotting
    pub boundary_opening: Vec<(f64, f64)>,
    /// See `boundary_opening`.
    pub boundary_closing: Vec<(f64, f64)>,
    /// The binarisation threshold used (material: gray < threshold), given or from Otsu's method.
    pub threshold: u8,
}

/// What can go wrong measuring the angle of repose; each message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReposeError {
    #[error(
        "the pile image is empty ({width}x{height} pixels): render the pile's cross-section first"
    )]
    EmptyImage { width: u32, height: u32 },
    #[error(
        "the pile image is too large ({width}x{height} pixels, at most 2^32 - 1 pixels): render it smaller or pass a region of interest"
    )]
    ImageTooLarge { width: u32, height: u32 },
    #[error(
        "region of interest ({x0}, {y0}, {x1}, {y1}) does not fit the {width}x{height} image: give x0 < x1 <= {width} and y0 < y1 <= {height} (x1, y1 exclusive), or None for the whole image"
    )]
    InvalidRoi {
        x0: u32,
        y0: u32,
        x1: u32,
        y1: u32,
        width: u32,
        height: u32,
    },
    #[error(
        "height window ({low}, {high}) is invalid: give fractions of the pile's height with 0 <= low < high <= 1 (default 0.2 .. 0.8)"
    )]
    InvalidWindow { low: f64, high: f64 },
    #[error(
        "morphology radius {radius} px is too large: use at most {max} px, and less than the particles' radius in pixels (default 3)"
    )]
    RadiusTooLarge { radius: u32, max: u32 },
    #[error(
        "no material in the region of interest: no pixel is darker than the threshold {threshold} (gray 0..255). Check that the particles are drawn darker than the light background, set a higher `threshold` (e.g. 250 for light colours) or choose a region of interest that contains the pile"
    )]
    NoMaterial { threshold: u8 },
    #[error(
        "every pixel of the region of interest counts as material (threshold {threshold}, gray 0..255): there is no background above the pile to find its surface against. Choose a region of interest that includes the light background above the pile, or a lower `threshold`"
    )]
    AllMaterial { threshold: u8 },
    #[error(
        "the morphological opening with a disc of radius {radius} px removed all the material: use a `morphology_radius` smaller than the particles' radius in pixels"
    )]
    OpeningRemovedAll { radius: u32 },
    #[error(
        "{source_name}: the upper boundary rises only {height:.3} {unit} from the pile's base to its top: no slope to fit. Check that the region of interest (or slab) contains the pile's working face"
    )]
    NoPile {
        source_name: String,
        height: f64,
        unit: &'static str,
    },
    #[error(
        "{source_name}: only {found} points lie on the rising slope between {low} and {high} of the pile's height ({height:.3} {unit}); at least {needed} are needed. Widen `height_window`, use a larger image (or a smaller profile bin), or check that the region of interest contains the pile's working face"
    )]
    TooFewPoints {
        source_name: String,
        found: usize,
        needed: usize,
        low: f64,
        high: f64,
        height: f64,
        unit: &'static str,
    },
    #[error(
        "{source_name}: the pile's working face falls with x (slope {slope:.4}, {angle_deg:.2} deg). In Scoop x is the direction the loader drives into the pile, so the working face must rise with x: mirror the image horizontally (image::imageops::flip_horizontal), negate x in the profile, or turn the scene round"
    )]
    FaceFallsWithX {
        source_name: String,
        slope: f64,
        angle_deg: f64,
    },
    #[error("least squares needs at least 2 points, got {found}: give more points")]
    TooFewPointsToFit { found: usize },
    #[error(
        "all {points} points have the same x ({x}): a vertical line has no finite slope; give points spread along x"
    )]
    DegenerateX { points: usize, x: f64 },
    #[error("point {index} is not finite ({x}, {z}): remove NaN and infinite values")]
    NonFinite { index: usize, x: f64, z: f64 },
    #[error(
        "the surface profile is empty: no sphere lies in the slab |y - y0| <= half_width, or the bin width is not positive. Check y0, half_width and bin"
    )]
    EmptyProfile,
}

/// Least-squares line `z = k x + b` through `points` (x, z).
///
/// Errors for fewer than two points, non-finite values, or points that all share one x.
pub fn least_squares(points: &[(f64, f64)]) -> Result<SlopeFit, ReposeError> {
    if points.len() < 2 {
        return Err(ReposeError::TooFewPointsToFit {
            found: points.len(),
        });
    }
    for (index, &(x, z)) in points.iter().enumerate() {
        if !x.is_finite() || !z.is_finite() {
            return Err(ReposeError::NonFinite { index, x, z });
        }
    }
    let n = points.len() as f64;
    let xm = points.iter().map(|p| p.0).sum::<f64>() / n;
    let zm = points.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut sxx, mut sxz, mut scale) = (0.0, 0.0, 0.0);
    for &(x, z) in points {
        sxx += (x - xm) * (x - xm);
        sxz += (x - xm) * (z - zm);
        scale += x * x;
    }
    if sxx <= 1e-24 * scale.max(f64::MIN_POSITIVE) || sxx == 0.0 {
        return Err(ReposeError::DegenerateX {
            points: points.len(),
            x: points[0].0,
        });
    }
    let slope = sxz / sxx;
    let intercept = zm - slope * xm;
    let ss: f64 = points
        .iter()
        .map(|&(x, z)| (z - slope * x - intercept).powi(2))
        .sum();
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
    Ok(SlopeFit {
        slope,
        intercept,
        angle_deg: slope.atan().to_degrees(),
        points: points.len(),
        rms_residual: (ss / n).sqrt(),
        x_range: (lo, hi),
    })
}

/// The pile's surface height per x bin: for each bin `floor(x / bin)` of width `bin`, the top
/// (z + r) of the highest sphere whose centre lies in the bin and within the slab
/// `|y - y0| <= half_width`. Spheres are `(x, y, z, r)`. Returns `(bin centre x, height)`
/// sorted by x, for the bins that hold a sphere. Spheres with non-finite values or a negative
/// radius are skipped; a non-positive or non-finite `bin`, or a negative `half_width`, gives an
/// empty profile (which [`repose_from_profile`] reports as [`ReposeError::EmptyProfile`]).
pub fn surface_profile(
    spheres: &[(f64, f64, f64, f64)],
    y0: f64,
    half_width: f64,
    bin: f64,
) -> Vec<(f64, f64)> {
    if !(bin.is_finite() && bin > 0.0 && y0.is_finite() && half_width >= 0.0) {
        log::warn!(
            "surface_profile: bin {bin}, y0 {y0} and half_width {half_width} must be finite with bin > 0 and half_width >= 0; returning an empty profile"
        );
        return Vec::new();
    }
    let mut top: std::collections::BTreeMap<i64, f64> = std::collections::BTreeMap::new();
    let mut skipped = 0usize;
    for &(x, y, z, r) in spheres {
        if !(x.is_finite() && y.is_finite() && z.is_finite() && r.is_finite() && r >= 0.0) {
            skipped += 1;
            continue;
        }
        if (y - y0).abs() > half_width {
            continue;
        }
        let b = (x / bin).floor();
        if b.abs() > 9.0e15 {
            skipped += 1;
            continue;
        }
        let h = z + r;
        top.entry(b as i64)
            .and_modify(|t| *t = t.max(h))
            .or_insert(h);
    }
    if skipped > 0 {
        log::warn!(
            "surface_profile: skipped {skipped} spheres with non-finite values or negative radius"
        );
    }
    top.into_iter()
        .map(|(b, h)| ((b as f64 + 0.5) * bin, h))
        .collect()
}

/// The angle of repose from a surface profile `(x, z)` (e.g. from [`surface_profile`]): the
/// rising slope section whose heights lie in `height_window` fractions of the pile's height
/// (base: the profile's lowest point, top: its highest, both after a 5-bin median filter that
/// ignores single stray particles), fitted by least squares to the bins on the profile's closing
/// (a running maximum over three bins, then a running minimum over three): a bin whose top
/// sphere sits in a hole of the surface is left out, a face rising in order keeps every bin.
pub fn repose_from_profile(
    profile: &[(f64, f64)],
    height_window: (f64, f64),
) -> Result<SlopeFit, ReposeError> {
    check_window(height_window)?;
    if profile.is_empty() {
        return Err(ReposeError::EmptyProfile);
    }
    for (index, &(x, z)) in profile.iter().enumerate() {
        if !x.is_finite() || !z.is_finite() {
            return Err(ReposeError::NonFinite { index, x, z });
        }
    }
    let mut pts = profile.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let spec = FaceSpec {
        source_name: "surface profile",
        unit: "m",
        median_width: 5,
        min_height: 0.0,
        min_tolerance: 0.0,
        fit_closed: true,
    };
    fit_rising_face(&pts, height_window, &spec)
}

/// The paper's method (Section 4, Eq. 6-7): grayscale, binarise, morphological opening and
/// (separately) closing, extract the upper boundary (for each pixel column in the ROI, the
/// topmost material pixel), keep the straight slope section, fit z = k x + b by least squares
/// in each processed image (z measured upward, in pixels), beta = mean of atan(k).
///
/// Two steps the paper does by eye are automated: the pile is the largest 8-connected body of
/// material in the closed image (both processed images are restricted to it, which drops text,
/// a colour bar or a bucket outline that does not touch the pile), and the straight section is
/// the rising run of the boundary between `height_window` fractions of the pile's height, with
/// points more than 3.5 robust standard deviations off the line dropped before the final fit.
pub fn repose_from_image(
    img: &RgbaImage,
    params: &ReposeParams,
) -> Result<ReposeImage, ReposeError> {
    check_window(params.height_window)?;
    let radius = params.morphology_radius;
    if radius > MAX_MORPHOLOGY_RADIUS {
        return Err(ReposeError::RadiusTooLarge {
            radius,
            max: MAX_MORPHOLOGY_RADIUS,
        });
    }
    let (width, height) = img.dimensions();
    if width == 0 || height == 0 {
        return Err(ReposeError::EmptyImage { width, height });
    }
    if u64::from(width) * u64::from(height) >= 1 << 32 {
        return Err(ReposeError::ImageTooLarge { width, height });
    }
    let (x0, y0, x1, y1) = params.roi.unwrap_or((0, 0, width, height));
    if !(x0 < x1 && x1 <= width && y0 < y1 && y1 <= height) {
        return Err(ReposeError::InvalidRoi {
            x0,
            y0,
            x1,
            y1,
            width,
            height,
        });
    }
    let (rw, rh) = (x1 - x0, y1 - y0);

    // 1. Grayscale: the darkest channel (see `gray_level`); transparent pixels count as white.
    let gray = GrayImage::from_fn(rw, rh, |x, y| {
        Luma([gray_level(img.get_pixel(x0 + x, y0 + y))])
    });

    // 2. Binarise: material (255) where darker than the threshold.
    let threshold = match params.threshold {
        Some(t) => t,
        None => otsu_threshold(&gray),
    };
    let mut binary = GrayImage::new(rw, rh);
    let mut material = 0u64;
    for (b, g) in binary.pixels_mut().zip(gray.pixels()) {
        if g[0] < threshold {
            b[0] = 255;
            material += 1;
        }
    }
    log::debug!(
        "repose: threshold {threshold}, {material} material pixels of {}",
        u64::from(rw) * u64::from(rh)
    );
    if material == 0 {
        return Err(ReposeError::NoMaterial { threshold });
    }
    if material == u64::from(rw) * u64::from(rh) {
        return Err(ReposeError::AllMaterial { threshold });
    }

    // 3. Opening and, separately, closing with a disc of the given radius.
    let k = radius as u8; // radius <= 254 checked above
    let mut opened = morphology::open(&binary, Norm::L2, k);
    let mut closed = morphology::close(&binary, Norm::L2, k);

    // The pile: the largest 8-connected body of material in the closed image.
    let labels = connected_components(&closed, Connectivity::Eight, Luma([0u8]));
    let mut areas: Vec<u64> = Vec::new();
    for l in labels.pixels() {
        let l = l[0] as usize;
        if l > 0 {
            if areas.len() < l {
                areas.resize(l, 0);
            }
            areas[l - 1] += 1;
        }
    }
    let total: u64 = areas.iter().sum();
    let (pile_label, pile_area) = areas
        .iter()
        .enumerate()
        .max_by_key(|&(_, a)| *a)
        .map(|(i, &a)| (i as u32 + 1, a))
        .unwrap_or((0, 0));
    if total > 0 && (pile_area as f64) < 0.5 * total as f64 {
        log::warn!(
            "repose: the largest body of material holds only {pile_area} of {total} closed pixels; if the pile's particles are drawn apart, raise morphology_radius so that closing joins them"
        );
    }
    for ((o, c), l) in opened
        .pixels_mut()
        .zip(closed.pixels_mut())
        .zip(labels.pixels())
    {
        if l[0] != pile_label {
            o[0] = 0;
            c[0] = 0;
        }
    }
    if !opened.pixels().any(|p| p[0] > 0) {
        return Err(ReposeError::OpeningRemovedAll { radius });
    }

    // 4. Upper boundaries, in image coordinates and as (x, z) with z up.
    let boundary_opening = upper_boundary(&opened, x0, y0);
    let boundary_closing = upper_boundary(&closed, x0, y0);
    let to_xz = |b: &[(f64, f64)]| -> Vec<(f64, f64)> {
        b.iter()
            .map(|&(x, y)| (x, f64::from(height - 1) - y))
            .collect()
    };

    // 5. The straight slope section and the fits (Eq. 6), then Eq. 7.
    let median_width = (4 * radius as usize + 3).max(9);
    let spec = |source_name| FaceSpec {
        source_name,
        unit: "px",
        median_width,
        min_height: MIN_PILE_HEIGHT_PX,
        min_tolerance: 1.0,
        // the paper's method fits the processed images' boundary itself
        fit_closed: false,
    };
    let opening = fit_rising_face(
        &to_xz(&boundary_opening),
        params.height_window,
        &spec("opened image"),
    )?;
    let closing = fit_rising_face(
        &to_xz(&boundary_closing),
        params.height_window,
        &spec("closed image"),
    )?;
    let angle_deg = 0.5 * (opening.angle_deg + closing.angle_deg);
    log::debug!(
        "repose: opening {:.3} deg ({} points), closing {:.3} deg ({} points), beta {:.3} deg",
        opening.angle_deg,
        opening.points,
        closing.angle_deg,
        closing.points,
        angle_deg
    );
    Ok(ReposeImage {
        opening,
        closing,
        angle_deg,
        boundary_opening,
        boundary_closing,
        threshold,
    })
}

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

// ---------------------------------------------------------------------------------------------

fn check_window((low, high): (f64, f64)) -> Result<(), ReposeError> {
    if low.is_finite()
        && high.is_finite()
        && (0.0..=1.0).contains(&low)
        && low < high
        && high <= 1.0
    {
        Ok(())
    } else {
        Err(ReposeError::InvalidWindow { low, high })
    }
}

/// Gray level of a pixel: its darkest channel, composited over white (transparent is white).
///
/// For gray pixels this is the ordinary gray level. For coloured particles it is what makes
/// them separable from a white background: Rec. 601 luma puts yellow (226) and cyan (179) speed
/// colours close to white, and Otsu's method then counts them as background.
fn gray_level(p: &Rgba<u8>) -> u8 {
    let [r, g, b, a] = p.0;
    let darkest = f64::from(r.min(g).min(b));
    let alpha = f64::from(a) / 255.0;
    (alpha * darkest + (1.0 - alpha) * 255.0)
        .round()
        .clamp(0.0, 255.0) as u8
}

/// Otsu's threshold, as "material: gray < t". A uniform image gives 128 (dark pixels are
/// material), so an all-white image has no material and an all-black one no background.
fn otsu_threshold(gray: &GrayImage) -> u8 {
    let mut hist = [0u64; 256];
    for p in gray.pixels() {
        hist[p[0] as usize] += 1;
    }
    let total: f64 = hist.iter().sum::<u64>() as f64;
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(v, &c)| v as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0.0f64, 0.0f64);
    let mut between = [f64::NEG_INFINITY; 255];
    for (t, &c) in hist.iter().enumerate().take(255) {
        w0 += c as f64;
        sum0 += t as f64 * c as f64;
        let w1 = total - w0;
        if w0 > 0.0 && w1 > 0.0 {
            let d = sum0 / w0 - (sum_all - sum0) / w1;
            between[t] = w0 * w1 * d * d;
        }
    }
    let best = between.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !best.is_finite() {
        return 128;
    }
    // All levels between two well-separated classes score the same: take the middle of the
    // best-scoring range, not its first level, so colours just lighter than the darkest class
    // still count as material.
    let near = |v: f64| v >= best * (1.0 - 1e-9);
    let first = between.iter().position(|&v| near(v)).unwrap_or(0);
    let last = between.iter().rposition(|&v| near(v)).unwrap_or(first);
    // Class 0 is gray <= t, so material is gray < t + 1.
    ((first + last) / 2 + 1) as u8
}

/// For each column of the (ROI) mask, the topmost material pixel, in image coordinates.
fn upper_boundary(mask: &GrayImage, x0: u32, y0: u32) -> Vec<(f64, f64)> {
    let (w, h) = mask.dimensions();
    (0..w)
        .filter_map(|x| {
            (0..h)
                .find(|&y| mask.get_pixel(x, y)[0] > 0)
                .map(|y| (f64::from(x0 + x), f64::from(y0 + y)))
        })
        .collect()
}

struct FaceSpec {
    source_name: &'static str,
    unit: &'static str,
    /// Width (in points) of the median filter used to find the base, top and rising run.
    median_width: usize,
    /// Piles lower than this (base to top) are refused.
    min_height: f64,
    /// Outlier rejection never drops points closer to the line than this.
    min_tolerance: f64,
    /// Fit only the points on the closed surface (the upper envelope: a
    /// running maximum over three points, then a running minimum over three,
    /// as the image method's closing fills gaps between discs): a surface
    /// profile's bin whose top sphere sits in a hole of the surface would
    /// otherwise pull a short fit off the slope. Closing keeps a face rising
    /// in order exactly, so such a face loses no point.
    fit_closed: bool,
}

/// Grey-scale closing of a sequence with a flat element of three points: the
/// running maximum over each point and its neighbours, then the running
/// minimum of that (a sequence's ends use the neighbours they have).
fn closing3(z: &[f64]) -> Vec<f64> {
    let window = |v: &[f64], k: usize| k.saturating_sub(1)..(k + 2).min(v.len());
    let dilated: Vec<f64> = (0..z.len())
        .map(|k| {
            z[window(z, k)]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    (0..z.len())
        .map(|k| {
            dilated[window(&dilated, k)]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

fn median_filter(z: &[f64], width: usize) -> Vec<f64> {
    let half = width / 2;
    let mut buf = Vec::with_capacity(2 * half + 1);
    (0..z.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(z.len());
            buf.clear();
            buf.extend_from_slice(&z[lo..hi]);
            buf.sort_by(f64::total_cmp);
            buf[buf.len() / 2]
        })
        .collect()
}

/// Select the rising slope section of a boundary `(x, z)` sorted by x and fit it.
///
/// The boundary is median-filtered (to ignore stray dots, thin walls and single particles);
/// its lowest and highest filtered values are the pile's base and top. A rising run goes from
/// the last point below the window's low edge to the first point above its high edge (the left
/// end of the boundary counts as low, so a face cut by the image's left edge still counts);
/// falling runs likewise the other way. The points of the longest rising run whose raw heights
/// lie in the window are fitted by least squares, dropping points off the line by more than
/// 3.5 robust standard deviations (at most a few rounds).
fn fit_rising_face(
    pts: &[(f64, f64)],
    (low, high): (f64, f64),
    spec: &FaceSpec,
) -> Result<SlopeFit, ReposeError> {
    let source_name = spec.source_name.to_string();
    let z: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let f = median_filter(&z, spec.median_width);
    let base = f.iter().copied().fold(f64::INFINITY, f64::min);
    let top = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pile_height = top - base;
    let flat = pile_height.is_nan()
        || pile_height <= spec.min_height
        || pile_height <= 1e-12 * top.abs().max(base.abs());
    if flat {
        return Err(ReposeError::NoPile {
            source_name,
            height: if pile_height.is_finite() {
                pile_height
            } else {
                0.0
            },
            unit: spec.unit,
        });
    }
    let lo = base + low * pile_height;
    let hi = base + high * pile_height;
    let in_window = |z: f64| z >= lo && z <= hi;
    // with fit_closed, the points under the closed surface (holes) are left out
    let closed = if spec.fit_closed {
        closing3(&z)
    } else {
        z.clone()
    };
    let select = |a: usize, b: usize| -> Vec<(f64, f64)> {
        (a..b)
            .filter(|&k| pts[k].1 >= closed[k])
            .map(|k| pts[k])
            .filter(|p| in_window(p.1))
            .collect()
    };

    let mut rising: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut falling: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run_start_low: Option<usize> = Some(0);
    let mut run_start_high: Option<usize> = None;
    for (i, &fi) in f.iter().enumerate() {
        if fi < lo {
            if let Some(s) = run_start_high.take() {
                falling.push(select(s, i));
            }
            run_start_low = Some(i + 1);
        } else if fi > hi {
            if let Some(s) = run_start_low.take() {
                rising.push(select(s, i));
            }
            run_start_high = Some(i + 1);
        }
    }
    if let Some(s) = run_start_high {
        // A falling face cut by the right end of the boundary.
        falling.push(select(s, f.len()));
    }
    let best_rising = rising.into_iter().max_by_key(Vec::len).unwrap_or_default();
    let best_falling = falling.into_iter().max_by_key(Vec::len).unwrap_or_default();

    if best_rising.len() < MIN_FIT_POINTS {
        if best_falling.len() >= MIN_FIT_POINTS
            && best_falling.len() > best_rising.len()
            && let Ok(fit) = least_squares(&best_falling)
        {
            return Err(ReposeError::FaceFallsWithX {
                source_name,
                slope: fit.slope,
                angle_deg: fit.angle_deg,
            });
        }
        return Err(ReposeError::TooFewPoints {
            source_name,
            found: best_rising.len(),
            needed: MIN_FIT_POINTS,
            low,
            high,
            height: pile_height,
            unit: spec.unit,
        });
    }

    let mut sel = best_rising;
    let mut fit = least_squares(&sel)?;
    for _ in 0..5 {
        let res: Vec<f64> = sel
            .iter()
            .map(|&(x, z)| z - fit.slope * x - fit.intercept)
            .collect();
        let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let mad = abs[abs.len() / 2];
        let tol = (3.5 * 1.4826 * mad).max(spec.min_tolerance);
        let kept: Vec<(f64, f64)> = sel
            .iter()
            .zip(&res)
            .filter(|(_, r)| r.abs() <= tol)
            .map(|(p, _)| *p)
            .collect();
        if kept.len() == sel.len() || kept.len() < MIN_FIT_POINTS {
            break;
        }
        sel = kept;
        fit = least_squares(&sel)?;
    }
    warn_if_bent(&sel, spec.source_name);
    if fit.slope <= 0.0 {
        return Err(ReposeError::FaceFallsWithX {
            source_name,
            slope: fit.slope,
            angle_deg: fit.angle_deg,
        });
    }
    Ok(fit)
}

/// Warn when the two halves (in x) of the fitted section differ in angle by more than
/// [`BENT_FACE_DEG`]: something other than a straight face got into the section.
fn warn_if_bent(sel: &[(f64, f64)], source_name: &str) {
    if sel.len() < 2 * MIN_FIT_POINTS {
        return;
    }
    let (a, b) = sel.split_at(sel.len() / 2);
    if let (Ok(fa), Ok(fb)) = (least_squares(a), least_squares(b))
        && (fa.angle_deg - fb.angle_deg).abs() > BENT_FACE_DEG
    {
        log::warn!(
            "{source_name}: the slope section is not straight (its lower half rises at {:.1} deg, its upper half at {:.1} deg): check that nothing else (a colour bar, wall or text) touches the pile inside the region of interest, and narrow height_window if the face is curved",
            fa.angle_deg,
            fb.angle_deg
        );
    }
}

/// See [`warn_if_bent`], degrees.
const BENT_FACE_DEG: f64 = 5.0;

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

#[cfg(test)]
mod tests {
    use super::*;
    use imageproc::drawing::{draw_filled_circle_mut, draw_line_segment_mut};

    const WHITE: Rgba<u8> = Rgba([255, 255, 255, 255]);

    /// Collects warnings, so that tests can check them (all tests share it).
    struct TestLogger(std::sync::Mutex<Vec<String>>);
    impl log::Log for TestLogger {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Warn
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata())
                && let Ok(mut v) = self.0.lock()
            {
                v.push(r.args().to_string());
            }
        }
        fn flush(&self) {}
    }
    static LOGGER: TestLogger = TestLogger(std::sync::Mutex::new(Vec::new()));
    fn install_test_logger() {
        if log::set_logger(&LOGGER).is_ok() {
            log::set_max_level(log::LevelFilter::Warn);
        }
    }
    fn warnings() -> Vec<String> {
        LOGGER.0.lock().map(|v| v.clone()).unwrap_or_default()
    }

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
                    let path =
                        std::env::temp_dir().join(format!("repose_clutter_{deg}_{discs}.png"));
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
                    draw_filled_circle_mut(
                        &mut img,
                        (col, row as i32),
                        (r * px_per_m) as i32,
                        colour,
                    );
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
}
