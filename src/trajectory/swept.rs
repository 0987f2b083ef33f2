//! The optimised trajectory's geometry (paper Section 4.1, Fig. 16-17,
//! Eq. 25) and the swept-volume relation that stands in for the paper's
//! missing Eq. 8.
//!
//! Frame: `A` is where the lip meets the pile surface at the start height
//! (the toe when the lip starts on the floor); coordinates below are
//! relative to `A`, with the slope line `z = x tan(beta)` through `A`.
//!
//! * phase 1: `A -> B = A + (l, 0)` (horizontal insertion of depth `l`);
//! * phase 2: `B -> C = B + L (cos beta, sin beta)` (parallel to the slope,
//!   so the lip stays a horizontal distance `l`, i.e. a vertical depth
//!   `l tan beta`, inside the surface);
//! * phase 3: `C -> E = C + (0, h)` (lift while tilting). With
//!   `h = l tan beta` (Eq. 25: `l sin beta = h cos beta`), `E` lies exactly
//!   on the slope line: the lift brings the lip back out of the pile.
//!
//! The material the lip has cut off is the region enclosed by the lip path
//! `A-B-C-E` and the pile surface `E-A`: the parallelogram `A B C D`
//! (`D = A + L (cos beta, sin beta)` on the surface; base `l`, height
//! `L sin beta`, area `l L sin beta`) plus the right triangle `D C E` (legs
//! `l` and `h = l tan beta`, area `l^2 tan(beta) / 2`). Setting that area
//! times the bucket width equal to the capacity (100 % fill):
//!
//! `V0 = d_w (l L sin beta + l^2 tan(beta) / 2)`
//! `=> L = (V0 / d_w - l^2 tan(beta) / 2) / (l sin beta)`.
//!
//! The lip's top height above `A` is then
//! `h + L sin beta = l tan(beta) / 2 + V0 / (d_w l)`, which falls with `l`
//! until `l = sqrt(2 V0 / (d_w tan beta))`, so `H_max` bounds `l` from
//! below: `l >= (H_max - sqrt(H_max^2 - 2 tan(beta) V0 / d_w)) / tan(beta)`.
//! `L > 0` bounds it from above: `l < sqrt(2 V0 / (d_w tan beta))`.

use serde::{Deserialize, Serialize};

use super::TrajectoryError;

/// Geometry of one optimised trajectory, everything in metres / m^2 / m^3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimisedGeometry {
    /// Horizontal insertion depth `l` (phase 1).
    pub l_m: f64,
    /// Run along the angle of repose `L` (phase 2).
    #[serde(rename = "L_m")]
    pub big_l_m: f64,
    /// Lift `h` (phase 3), `= l tan(beta)`.
    pub h_m: f64,
    /// Angle of repose `beta` (degrees).
    pub beta_deg: f64,
    /// Parallelogram area `l L sin(beta)`.
    pub parallelogram_area_m2: f64,
    /// Triangle area `l^2 tan(beta) / 2`.
    pub triangle_area_m2: f64,
    /// Swept volume `d_w * (parallelogram + triangle)`; equals `V0`.
    pub swept_volume_m3: f64,
    /// Capacity `V0`.
    pub capacity_m3: f64,
    /// Bucket inner width `d_w`.
    pub width_m: f64,
    /// `h + L sin(beta)`: the lip's top height above the insertion height.
    pub top_height_m: f64,
    /// Machine's maximum lift height.
    pub h_max_m: f64,
    /// Smallest `l` with `h + L sin(beta) <= H_max` (None if no `l` works).
    pub l_min_admissible_m: Option<f64>,
    /// Largest `l` with `L > 0` (the triangle alone fills the bucket there).
    pub l_max_admissible_m: f64,
}

/// Smallest `l` satisfying `h + L sin(beta) <= H_max`, if any.
pub fn l_min_admissible(
    beta_rad: f64,
    capacity_m3: f64,
    width_m: f64,
    h_max_m: f64,
) -> Option<f64> {
    let a = capacity_m3 / width_m;
    let tb = beta_rad.tan();
    let disc = h_max_m * h_max_m - 2.0 * tb * a;
    (disc >= 0.0).then(|| (h_max_m - disc.sqrt()) / tb)
}

/// Largest `l` with `L > 0`.
pub fn l_max_admissible(beta_rad: f64, capacity_m3: f64, width_m: f64) -> f64 {
    (2.0 * capacity_m3 / (width_m * beta_rad.tan())).sqrt()
}

/// Compute `L` and `h` from `l` (see the module docs) and check Eq. 25.
pub fn optimised_geometry(
    l_m: f64,
    beta_rad: f64,
    capacity_m3: f64,
    width_m: f64,
    h_max_m: f64,
) -> Result<OptimisedGeometry, TrajectoryError> {
    let (sb, tb) = (beta_rad.sin(), beta_rad.tan());
    let a = capacity_m3 / width_m;
    let triangle = 0.5 * l_m * l_m * tb;
    let l_max = l_max_admissible(beta_rad, capacity_m3, width_m);
    let l_min = l_min_admissible(beta_rad, capacity_m3, width_m, h_max_m);
    if triangle >= a {
        return Err(TrajectoryError::InsertionTooDeep {
            l_m,
            l_max_m: l_max,
        });
    }
    let big_l = (a - triangle) / (l_m * sb);
    let h = l_m * tb;
    let top = h + big_l * sb;
    if top > h_max_m * (1.0 + 1e-12) {
        return Err(TrajectoryError::ExceedsHmax {
            l_m,
            big_l_m: big_l,
            h_m: h,
            top_m: top,
            h_max_m,
            l_min_m: l_min,
            l_max_m: l_max,
        });
    }
    let parallelogram = l_m * big_l * sb;
    Ok(OptimisedGeometry {
        l_m,
        big_l_m: big_l,
        h_m: h,
        beta_deg: beta_rad.to_degrees(),
        parallelogram_area_m2: parallelogram,
        triangle_area_m2: triangle,
        swept_volume_m3: width_m * (parallelogram + triangle),
        capacity_m3,
        width_m,
        top_height_m: top,
        h_max_m,
        l_min_admissible_m: l_min,
        l_max_admissible_m: l_max,
    })
}
