//! The paper's image method on a picture of the pile's cross-section:
//! grayscale, binarise, opening and closing, the pile's body, the upper
//! boundaries, and the fits of Eq. 6-7.

use super::face::{FaceSpec, fit_rising_face};
use super::{
    MAX_MORPHOLOGY_RADIUS, MIN_PILE_HEIGHT_PX, ReposeError, ReposeImage, ReposeParams, SlopeFit,
    check_window,
};
use image::{GrayImage, Luma, Rgba, RgbaImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology;
use imageproc::region_labelling::{Connectivity, connected_components};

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
    let roi = checked_roi(img, params)?;
    let (x0, y0, _, _) = roi;
    let height = img.height();
    let radius = params.morphology_radius;

    // 1. Grayscale: the darkest channel (see `gray_level`); transparent pixels count as white.
    let gray = grayscale(img, roi);

    // 2. Binarise: material (255) where darker than the threshold.
    let (binary, threshold) = binarise(&gray, params.threshold)?;

    // 3. Opening and, separately, closing with a disc of the given radius.
    let k = radius as u8; // radius <= 254 checked by `checked_roi`
    let mut opened = morphology::open(&binary, Norm::L2, k);
    let mut closed = morphology::close(&binary, Norm::L2, k);
    keep_the_pile(&mut opened, &mut closed);
    if !opened.pixels().any(|p| p[0] > 0) {
        return Err(ReposeError::OpeningRemovedAll { radius });
    }

    // 4. Upper boundaries, in image coordinates.
    let boundary_opening = upper_boundary(&opened, x0, y0);
    let boundary_closing = upper_boundary(&closed, x0, y0);

    // 5. The straight slope section and the fits (Eq. 6), then Eq. 7.
    let (opening, closing) = fit_both_faces(&boundary_opening, &boundary_closing, height, params)?;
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

/// The settings and the image checked before any pixel is read, in the
/// order a user fixes them (window, radius, image, region), so each
/// refusal names the one thing to change. Returns the region of interest
/// in pixels `(x0, y0, x1, y1)`, the whole image where none is given.
fn checked_roi(
    img: &RgbaImage,
    params: &ReposeParams,
) -> Result<(u32, u32, u32, u32), ReposeError> {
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
    Ok((x0, y0, x1, y1))
}

/// Step 1: the region of interest in gray levels ([`gray_level`]), so that
/// particles in any speed colour stand out against the light background.
fn grayscale(img: &RgbaImage, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> GrayImage {
    let (rw, rh) = (x1 - x0, y1 - y0);
    GrayImage::from_fn(rw, rh, |x, y| {
        Luma([gray_level(img.get_pixel(x0 + x, y0 + y))])
    })
}

/// Step 2: material (255) where the gray level is darker than the
/// threshold (the given one, or Otsu's), background (0) elsewhere; with
/// the threshold used. A region with no material, or no background above
/// the pile, has no surface to find and is refused.
fn binarise(gray: &GrayImage, given: Option<u8>) -> Result<(GrayImage, u8), ReposeError> {
    let (rw, rh) = gray.dimensions();
    let threshold = match given {
        Some(t) => t,
        None => otsu_threshold(gray),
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
    Ok((binary, threshold))
}

/// The pile: the largest 8-connected body of material in the closed image.
/// Both processed images keep only its pixels, so text, a colour bar or a
/// bucket outline that does not touch the pile cannot bend its boundary.
/// Warns when that body is under half the material: the particles are
/// drawn apart, and closing did not join them into one pile.
fn keep_the_pile(opened: &mut GrayImage, closed: &mut GrayImage) {
    let labels = connected_components(&*closed, Connectivity::Eight, Luma([0u8]));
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
}

/// Step 5 (the paper's Eq. 6): the straight slope section of each
/// processed image's upper boundary, fitted in (x, z) with z up from the
/// image's bottom row, the opened image's first (its errors are the ones
/// reported). The median filter that finds the pile's base, top and rising
/// run spans 4 r + 3 boundary points (at least 9) for a disc of radius r.
fn fit_both_faces(
    boundary_opening: &[(f64, f64)],
    boundary_closing: &[(f64, f64)],
    height: u32,
    params: &ReposeParams,
) -> Result<(SlopeFit, SlopeFit), ReposeError> {
    let radius = params.morphology_radius;
    let to_xz = |b: &[(f64, f64)]| -> Vec<(f64, f64)> {
        b.iter()
            .map(|&(x, y)| (x, f64::from(height - 1) - y))
            .collect()
    };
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
        &to_xz(boundary_opening),
        params.height_window,
        &spec("opened image"),
    )?;
    let closing = fit_rising_face(
        &to_xz(boundary_closing),
        params.height_window,
        &spec("closed image"),
    )?;
    Ok((opening, closing))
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
