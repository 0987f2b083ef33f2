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

mod draw;
mod face;
mod image_method;
mod profile;
#[cfg(test)]
mod tests;

pub use draw::{
    COLOUR_BOUNDARY_CLOSING, COLOUR_BOUNDARY_OPENING, COLOUR_FIT_CLOSING, COLOUR_FIT_OPENING,
    draw_fits,
};
pub use face::least_squares;
pub use image_method::repose_from_image;
pub use profile::{repose_from_profile, surface_profile};

/// The fewest boundary points (or profile bins) the slope section must hold for a fit.
pub const MIN_FIT_POINTS: usize = 5;
/// The largest disc radius accepted for opening and closing, in pixels.
pub const MAX_MORPHOLOGY_RADIUS: u32 = 254;
/// A pile lower than this (pixels, base to top of the upper boundary) shows no slope to fit.
pub const MIN_PILE_HEIGHT_PX: f64 = 4.0;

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

/// The height window as fractions of the pile's height, 0 <= low < high <= 1,
/// shared by both methods.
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
