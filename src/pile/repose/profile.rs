//! The particle method: the surface height of the settled spheres per x bin,
//! and the angle of repose fitted to it.

use super::face::{FaceSpec, fit_rising_face};
use super::{ReposeError, SlopeFit, check_window};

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
