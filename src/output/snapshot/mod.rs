//! Off-screen PNG snapshots of a section through the particles, rendered on
//! the GPU with no window or display (as in the paper's EDEM figures).
//!
//! The section plane is `y = y0`, seen with x to the right and z up. Each
//! particle whose centre lies within `half_thickness` of the plane is drawn
//! as the disc where the plane cuts its sphere (radius `sqrt(r^2 - dy^2)`,
//! true scale), filled with the colour of its speed and a thin darker rim;
//! outlines (floor, walls, the bucket's section) are drawn over them as
//! lines. Both go to an `Rgba8Unorm` texture in one render pass (one draw
//! for the discs, one for the outline segments), which is copied out with
//! its rows padded to 256 bytes. The overlays (colour bar with ticks and
//! labels, time stamp, scale bar) are then drawn on the CPU into the image
//! with a built-in 5x7 bitmap font. See `docs/snapshots.md`.

mod overlay;
mod render;

pub use super::raster::PixelRect;
pub use overlay::{OverlayLayout, colour_map, overlay_layout, speed_colour};
pub use render::SnapshotRenderer;

use crate::error::ScoopError;
use image::RgbaImage;
use std::path::Path;

/// The background colour (opaque white).
pub const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
/// The colour of the overlays' text, ticks and scale bar.
pub const INK: [u8; 4] = [0, 0, 0, 255];
/// A disc's rim is its fill colour times this.
pub const RIM_SHADE: f32 = 0.55;
/// The part of Turbo used by the colour map: blue at 0, red at 1 (Turbo's
/// near-black ends are left out, so that particles at rest stay blue).
const TURBO_RANGE: (f64, f64) = (0.10, 0.85);

/// What a snapshot shows and at what size.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionView {
    /// The section plane is y = y0 (x to the right, z up); particles whose
    /// centre is within `half_thickness` of it are drawn (m).
    pub y0: f64,
    pub half_thickness: f64,
    /// The window in metres: x_min, x_max, z_min, z_max. The pixel size is
    /// (x_max - x_min) / width_px (square pixels); the image is centred on
    /// the window's vertical middle.
    pub window: [f64; 4],
    pub width_px: u32,
    /// 0: derived from the window's aspect; otherwise the image's height
    /// (the window's z extent is then cropped or extended about its middle).
    pub height_px: u32,
    /// Speed colour scale, m/s: 0 .. speed_max (values above saturate).
    pub speed_max: f64,
    /// Draw every particle of the slab at its full radius (a projection of
    /// the slab, like a side view of the pile) instead of the disc the plane
    /// cuts from it. For the angle-of-repose image: cut discs of a loose
    /// section do not touch, a projection shows the pile's silhouette.
    pub full_discs: bool,
}

impl SectionView {
    /// A view with the height derived from the window's aspect.
    pub fn new(
        y0: f64,
        half_thickness: f64,
        window: [f64; 4],
        width_px: u32,
        speed_max: f64,
    ) -> Self {
        Self {
            y0,
            half_thickness,
            window,
            width_px,
            height_px: 0,
            speed_max,
            full_discs: false,
        }
    }

    /// The image's size and its mapping from metres to pixels; refuses an
    /// empty window, a zero size and non-finite or negative settings.
    pub fn frame(&self) -> Result<Frame, ScoopError> {
        let [x_min, x_max, z_min, z_max] = self.window;
        if !self.window.iter().all(|v| v.is_finite()) || x_max <= x_min || z_max <= z_min {
            return Err(ScoopError::Invalid(format!(
                "snapshot window [x_min, x_max, z_min, z_max] = {:?} m is empty: it needs finite bounds with \
                 x_max > x_min and z_max > z_min",
                self.window
            )));
        }
        if self.width_px == 0 {
            return Err(ScoopError::Invalid(
                "snapshot width_px is 0: the image needs at least one pixel".into(),
            ));
        }
        if !self.y0.is_finite() || !self.half_thickness.is_finite() || self.half_thickness < 0.0 {
            return Err(ScoopError::Invalid(format!(
                "snapshot section y0 = {} m, half_thickness = {} m: both must be finite and the half thickness >= 0",
                self.y0, self.half_thickness
            )));
        }
        if !self.speed_max.is_finite() || self.speed_max <= 0.0 {
            return Err(ScoopError::Invalid(format!(
                "snapshot speed_max = {} m/s: the colour scale needs a finite maximum > 0",
                self.speed_max
            )));
        }
        let metres_per_px = (x_max - x_min) / f64::from(self.width_px);
        let height_px = if self.height_px > 0 {
            self.height_px
        } else {
            let h = ((z_max - z_min) / metres_per_px).round().max(1.0);
            if h > f64::from(u32::MAX) {
                return Err(ScoopError::Invalid(format!(
                    "snapshot window {:?} m at width {} px would be {h} px high: give height_px or a wider window",
                    self.window, self.width_px
                )));
            }
            h as u32
        };
        Ok(Frame {
            width_px: self.width_px,
            height_px,
            metres_per_px,
            x_min,
            z_top: 0.5 * (z_min + z_max) + 0.5 * f64::from(height_px) * metres_per_px,
        })
    }
}

/// The pixel grid of a snapshot: pixel (i, j) covers x from
/// `x_min + i * metres_per_px` and z down from `z_top - j * metres_per_px`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub width_px: u32,
    pub height_px: u32,
    pub metres_per_px: f64,
    pub x_min: f64,
    pub z_top: f64,
}

impl Frame {
    /// (x, z) in metres to image coordinates in pixels (origin at the top
    /// left corner of the image, y down; pixel (i, j) has its centre at
    /// (i + 0.5, j + 0.5)).
    pub fn to_px(&self, x: f64, z: f64) -> [f64; 2] {
        [
            (x - self.x_min) / self.metres_per_px,
            (self.z_top - z) / self.metres_per_px,
        ]
    }

    /// The pixel (column, row) holding the point (x, z), if it is in the image.
    pub fn pixel_of(&self, x: f64, z: f64) -> Option<(u32, u32)> {
        let [px, py] = self.to_px(x, z);
        let (i, j) = (px.floor(), py.floor());
        (i >= 0.0 && j >= 0.0 && i < f64::from(self.width_px) && j < f64::from(self.height_px))
            .then_some((i as u32, j as u32))
    }
}

/// A polyline in the section plane (floor, walls, the bucket's section).
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    /// (x, z) polyline in metres; a single point draws a dot.
    pub points: Vec<[f64; 2]>,
    /// Whether the last point joins the first.
    pub closed: bool,
    /// Colour, straight (not premultiplied) alpha.
    pub rgba: [u8; 4],
    /// Line width in pixels.
    pub width_px: f32,
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub image: RgbaImage,
    pub metres_per_px: f64,
}

/// Which overlays are drawn (all by default). Turning them off leaves only
/// the discs and outlines, e.g. for image analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Overlays {
    pub colour_bar: bool,
    pub time_stamp: bool,
    pub scale_bar: bool,
}

impl Default for Overlays {
    fn default() -> Self {
        Self {
            colour_bar: true,
            time_stamp: true,
            scale_bar: true,
        }
    }
}
/// Encode `snapshot` as PNG and write it to `path` atomically.
pub fn save_png(snapshot: &Snapshot, path: &Path) -> Result<(), ScoopError> {
    use image::ImageEncoder as _;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            snapshot.image.as_raw(),
            snapshot.image.width(),
            snapshot.image.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| ScoopError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e),
        })?;
    super::write_atomic(path, &bytes)
}
