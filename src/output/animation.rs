//! An animated cross-section of a scoop: the snapshot renderer's frames at a
//! set rate, each with a caption band (phase, resistance, fill) under it,
//! gathered into one looping GIF that plays at the simulated time's pace.
//!
//! While the scoop runs, each frame goes to `animation_frames/NNNNN.png`
//! (atomically), so that a scoop stopped part way and continued keeps the
//! frames it had; at the end they are encoded, in order, into the GIF
//! (written atomically too) and the frame folder is removed. GIF rather than
//! APNG: every browser, image viewer and slide program plays it; its 256
//! colours a frame are enough for the speed colour map and the outlines.

use super::raster::{self, PixelRect};
use super::snapshot::{BACKGROUND, INK, Snapshot};
use crate::error::ScoopError;
use image::RgbaImage;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The folder the frames wait in until the GIF is made.
pub const FRAMES_DIR: &str = "animation_frames";
/// The most frames an animation holds: longer scoops are sampled more
/// sparsely (40 s of simulated time at 25 frames a second).
pub const MAX_ANIMATION_FRAMES: u64 = 1000;
/// The caption's font scale (the built-in 5x7 font).
const CAPTION_SCALE: u32 = 2;
/// The caption band's height, px.
const CAPTION_BAND_PX: u32 = 8 * CAPTION_SCALE + 8;
/// NeuQuant's sampling factor for the GIF palettes (1 best, 30 fastest).
const GIF_SPEED: i32 = 10;

fn io_error(path: &Path, source: std::io::Error) -> ScoopError {
    ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// What the animation's frames are taken at: every `outputs_per_frame`-th
/// output event of the scoop, so that each frame's caption is that row's
/// interval means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationClock {
    pub outputs_per_frame: u64,
    /// The simulated time between frames, s.
    pub frame_period_s: f64,
    /// The GIF's delay between frames, in its hundredths of a second.
    pub delay_cs: u16,
}

impl AnimationClock {
    /// The clock for `fps` frames per simulated second over `total_s` at an
    /// output interval of `output_interval_s`: the nearest whole number of
    /// output intervals a frame (at least one), widened where the scoop
    /// would need more than [`MAX_ANIMATION_FRAMES`].
    pub fn new(fps: f64, output_interval_s: f64, total_s: f64) -> Self {
        let wanted = (1.0 / (fps * output_interval_s)).round().max(1.0) as u64;
        let outputs = (total_s / output_interval_s).ceil().max(1.0) as u64;
        let fewest = outputs.div_ceil(MAX_ANIMATION_FRAMES - 1).max(1);
        let outputs_per_frame = wanted.max(fewest);
        let frame_period_s = outputs_per_frame as f64 * output_interval_s;
        Self {
            outputs_per_frame,
            frame_period_s,
            delay_cs: (frame_period_s * 100.0)
                .round()
                .clamp(1.0, f64::from(u16::MAX)) as u16,
        }
    }

    /// Frames a second of simulated time.
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_period_s
    }
}

/// What a frame's caption says.
#[derive(Clone, Debug, PartialEq)]
pub struct Caption {
    pub phase: String,
    /// The interval-mean resistance, N.
    pub resistance_n: f64,
    /// The held bulk volume over the bucket's struck capacity.
    pub fill: f64,
}

impl Caption {
    pub fn text(&self) -> String {
        format!(
            "{}   resistance {:.1} N   fill {:.0} %",
            self.phase,
            self.resistance_n,
            100.0 * self.fill
        )
    }
}

/// The animation as the summary records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnimationRecord {
    /// The file, relative to the scoop's folder.
    pub file: String,
    pub frames: u64,
    /// Frames a simulated second, and the playback delay between frames.
    pub fps: f64,
    pub delay_s: f64,
    pub width_px: u32,
    pub height_px: u32,
    pub bytes: u64,
}

/// A scoop's animation being made.
pub struct Animation {
    out: PathBuf,
    clock: AnimationClock,
}

impl Animation {
    /// The animation of the scoop writing into `out` (its frame folder made
    /// if missing; frames already there from a stopped run are kept).
    pub fn open(out: &Path, clock: AnimationClock) -> Result<Self, ScoopError> {
        let dir = out.join(FRAMES_DIR);
        std::fs::create_dir_all(&dir).map_err(|e| io_error(&dir, e))?;
        Ok(Self {
            out: out.to_path_buf(),
            clock,
        })
    }

    pub fn clock(&self) -> AnimationClock {
        self.clock
    }

    fn frame_path(&self, index: u64) -> PathBuf {
        self.out.join(FRAMES_DIR).join(format!("{index:05}.png"))
    }

    /// Frame `index`: `snapshot` with the caption band under it.
    pub fn add(
        &self,
        index: u64,
        snapshot: &Snapshot,
        caption: &Caption,
    ) -> Result<(), ScoopError> {
        let framed = with_caption(&snapshot.image, &caption.text());
        super::snapshot::save_png(
            &Snapshot {
                image: framed,
                metres_per_px: snapshot.metres_per_px,
            },
            &self.frame_path(index),
        )
    }

    /// The GIF `scoop.gif` from frames 0 .. `frames` (all must be there),
    /// and the frame folder removed.
    pub fn finish(self, frames: u64) -> Result<AnimationRecord, ScoopError> {
        let gif_path = self.out.join("scoop.gif");
        super::ownership::check_free(&[&gif_path])?;
        let mut bytes = Vec::new();
        let (mut width_px, mut height_px) = (0, 0);
        {
            let mut encoder = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, GIF_SPEED);
            encoder
                .set_repeat(image::codecs::gif::Repeat::Infinite)
                .map_err(|e| io_error(&gif_path, std::io::Error::other(e)))?;
            let delay = image::Delay::from_numer_denom_ms(u32::from(self.clock.delay_cs) * 10, 1);
            for k in 0..frames {
                let path = self.frame_path(k);
                let frame = image::open(&path)
                    .map_err(|e| {
                        ScoopError::Invalid(format!(
                            "animation frame '{}' cannot be read ({e}): run the scoop again with --no-animation, or \
                             remove its folder and run it afresh",
                            path.display()
                        ))
                    })?
                    .to_rgba8();
                (width_px, height_px) = frame.dimensions();
                encoder
                    .encode_frame(image::Frame::from_parts(frame, 0, 0, delay))
                    .map_err(|e| io_error(&gif_path, std::io::Error::other(e)))?;
            }
        }
        super::write_atomic(&gif_path, &bytes)?;
        remove_frames(&self.out.join(FRAMES_DIR))?;
        Ok(AnimationRecord {
            file: "scoop.gif".into(),
            frames,
            fps: self.clock.fps(),
            delay_s: f64::from(self.clock.delay_cs) / 100.0,
            width_px,
            height_px,
            bytes: bytes.len() as u64,
        })
    }
}

/// `image` with a white band under it holding `text`.
pub fn with_caption(image: &RgbaImage, text: &str) -> RgbaImage {
    let (w, h) = image.dimensions();
    let mut framed = RgbaImage::from_pixel(w, h + CAPTION_BAND_PX, image::Rgba(BACKGROUND));
    image::imageops::replace(&mut framed, image, 0, 0);
    raster::fill_rect(
        &mut framed,
        PixelRect::new(0, i64::from(h), i64::from(w), i64::from(h) + 1),
        INK,
    );
    raster::draw_text(
        &mut framed,
        6,
        i64::from(h) + 5,
        text,
        CAPTION_SCALE,
        INK,
        None,
    );
    framed
}

/// Removes the frame folder: the frames Scoop wrote there and its ledger;
/// a file it did not write stays, and so does the folder then.
fn remove_frames(dir: &Path) -> Result<(), ScoopError> {
    let entries = std::fs::read_dir(dir).map_err(|e| io_error(dir, e))?;
    for entry in entries {
        let path = entry.map_err(|e| io_error(dir, e))?.path();
        if path.extension().is_some_and(|e| e == "png") {
            super::ownership::remove_ours(&path)?;
        }
    }
    let ledger = dir.join(super::ownership::LEDGER);
    let only_ledger = std::fs::read_dir(dir)
        .map_err(|e| io_error(dir, e))?
        .filter_map(Result::ok)
        .all(|e| e.path() == ledger);
    if only_ledger {
        let _ = std::fs::remove_file(&ledger);
        std::fs::remove_dir(dir).map_err(|e| io_error(dir, e))?;
    } else {
        log::warn!(
            "{} holds files Scoop did not write; it is left in place",
            dir.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_takes_whole_output_intervals_and_bounds_the_frames() {
        let c = AnimationClock::new(25.0, 0.01, 5.0);
        assert_eq!(c.outputs_per_frame, 4);
        assert!((c.fps() - 25.0).abs() < 1e-9);
        assert_eq!(c.delay_cs, 4);
        // an output interval longer than a frame: one frame an output
        let c = AnimationClock::new(25.0, 0.05, 5.0);
        assert_eq!(c.outputs_per_frame, 1);
        assert_eq!(c.delay_cs, 5);
        // 100 s at 25 a second would be 2,500 frames
        let c = AnimationClock::new(25.0, 0.01, 100.0);
        assert!((100.0 / c.frame_period_s) as u64 <= MAX_ANIMATION_FRAMES);
        assert_eq!(c.outputs_per_frame, 11);
    }

    #[test]
    fn a_caption_band_goes_under_the_frame_with_its_text() {
        let image = RgbaImage::from_pixel(200, 50, image::Rgba([10, 20, 200, 255]));
        let framed = with_caption(&image, "fill 45 %");
        assert_eq!(framed.dimensions(), (200, 50 + CAPTION_BAND_PX));
        assert_eq!(framed.get_pixel(100, 25).0, [10, 20, 200, 255]);
        let inked = (50..framed.height())
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| framed.get_pixel(x, y).0 == INK)
            .count();
        // the rule under the frame and the glyphs
        assert!(inked > 200 + 50, "{inked} ink pixels");
    }

    #[test]
    fn frames_become_a_looping_gif_at_the_clocks_delay_and_the_folder_goes() {
        let dir = std::env::temp_dir().join(format!("scoop-animation-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let clock = AnimationClock::new(25.0, 0.01, 0.2);
        let anim = Animation::open(&dir, clock).unwrap();
        for k in 0..3u8 {
            let snap = Snapshot {
                image: RgbaImage::from_pixel(64, 32, image::Rgba([80 * k, 0, 255 - 80 * k, 255])),
                metres_per_px: 1e-3,
            };
            let caption = Caption {
                phase: "penetration".into(),
                resistance_n: 12.34,
                fill: 0.5,
            };
            anim.add(u64::from(k), &snap, &caption).unwrap();
        }
        let record = anim.finish(3).unwrap();
        assert_eq!(record.frames, 3);
        assert_eq!(
            (record.width_px, record.height_px),
            (64, 32 + CAPTION_BAND_PX)
        );
        assert!(!dir.join(FRAMES_DIR).exists());
        use image::AnimationDecoder as _;
        let file = std::io::BufReader::new(std::fs::File::open(dir.join("scoop.gif")).unwrap());
        let frames = image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(frames.len(), 3);
        for f in &frames {
            assert_eq!(f.delay().numer_denom_ms(), (40, 1));
        }
        // the third frame is mostly red
        let px = frames[2].buffer().get_pixel(32, 16).0;
        assert!(px[0] > 150 && px[2] < 100, "{px:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
