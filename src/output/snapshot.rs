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

use super::font;
use crate::engine::ParticleState;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::gpu::buffers::map_read;
use crate::gpu::shaders;
use bytemuck::{Pod, Zeroable};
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

/// A rectangle of pixels, columns x0..x1 and rows y0..y1 (ends excluded);
/// it may reach beyond a small image, where the overlay is clipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl PixelRect {
    fn new(x0: i64, y0: i64, x1: i64, y1: i64) -> Self {
        Self { x0, y0, x1, y1 }
    }
}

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

fn layout(frame: &Frame, speed_max: f64, time_s: f64) -> OverlayLayout {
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

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct DiscInstance {
    centre: [f32; 2],
    radius: f32,
    rgba: [u8; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct SegmentInstance {
    p0: [f32; 2],
    p1: [f32; 2],
    half_width: f32,
    rgba: [u8; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ViewUniform {
    size_px: [f32; 2],
    rim_px: f32,
    rim_shade: f32,
}

/// A vertex buffer that grows (to the next power of two) and is kept.
struct InstanceBuffer {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: u64,
}

impl InstanceBuffer {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        let capacity = 4096;
        Self {
            label,
            buffer: Self::create(device, label, capacity),
            capacity,
        }
    }

    fn create(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn upload(&mut self, ctx: &GpuContext, bytes: &[u8]) -> Result<(), ScoopError> {
        let len = bytes.len() as u64;
        if len > self.capacity {
            let capacity = len.next_power_of_two();
            if capacity > ctx.limits.max_buffer_size {
                return Err(ScoopError::Invalid(format!(
                    "snapshot: {len} bytes of {} exceed the adapter's largest buffer ({} bytes); draw fewer \
                     particles (a thinner slab or a smaller window)",
                    self.label, ctx.limits.max_buffer_size
                )));
            }
            self.buffer = Self::create(&ctx.device, self.label, capacity);
            self.capacity = capacity;
        }
        if len > 0 {
            ctx.queue.write_buffer(&self.buffer, 0, bytes);
        }
        Ok(())
    }
}

/// The render target of one size, kept until the size changes.
struct Target {
    width: u32,
    height: u32,
    padded_row: u32,
    view: wgpu::TextureView,
    texture: wgpu::Texture,
    readback: wgpu::Buffer,
}

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Renders snapshots: pipelines created once per device, the render target
/// once per size, instance buffers grown as needed and reused.
pub struct SnapshotRenderer {
    device: wgpu::Device,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    discs: wgpu::RenderPipeline,
    outlines: wgpu::RenderPipeline,
    disc_buffer: InstanceBuffer,
    segment_buffer: InstanceBuffer,
    target: Option<Target>,
    disc_scratch: Vec<(f64, u32, DiscInstance)>,
    segment_scratch: Vec<SegmentInstance>,
    /// Which overlays are drawn.
    pub overlays: Overlays,
}

fn gpu_error(what: &str, e: wgpu::Error) -> ScoopError {
    ScoopError::Engine(dem::EngineError::Gpu(format!("snapshot {what}: {e}")))
}

/// Runs `f` inside validation and out-of-memory error scopes, returning
/// the first error either caught.
fn scoped<T>(
    device: &wgpu::Device,
    what: &str,
    f: impl FnOnce() -> Result<T, ScoopError>,
) -> Result<T, ScoopError> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    let v = pollster::block_on(validation.pop());
    let o = pollster::block_on(oom.pop());
    if let Some(e) = v.or(o) {
        return Err(gpu_error(what, e));
    }
    out
}

impl SnapshotRenderer {
    pub fn new(ctx: &GpuContext) -> Result<Self, ScoopError> {
        let device = &ctx.device;
        scoped(device, "pipelines", || {
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("scoop.snapshot.view"),
                size: std::mem::size_of::<ViewUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("scoop.snapshot"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("scoop.snapshot"),
                layout: &layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                }],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scoop.snapshot"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let discs = pipeline(
                device,
                &pipeline_layout,
                "discs",
                std::mem::size_of::<DiscInstance>() as u64,
                &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32, 2 => Unorm8x4],
            )?;
            let outlines = pipeline(
                device,
                &pipeline_layout,
                "outlines",
                std::mem::size_of::<SegmentInstance>() as u64,
                &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Unorm8x4],
            )?;
            Ok(Self {
                device: device.clone(),
                uniform,
                bind_group,
                discs,
                outlines,
                disc_buffer: InstanceBuffer::new(device, "scoop.snapshot.discs"),
                segment_buffer: InstanceBuffer::new(device, "scoop.snapshot.segments"),
                target: None,
                disc_scratch: Vec::new(),
                segment_scratch: Vec::new(),
                overlays: Overlays::default(),
            })
        })
    }

    /// Render one frame of `particles` (with `outlines` over them and the
    /// time stamp `time_s`) and read it back.
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        particles: &[ParticleState],
        view: &SectionView,
        outlines: &[Outline],
        time_s: f64,
    ) -> Result<Snapshot, ScoopError> {
        if ctx.device != self.device {
            return Err(ScoopError::Invalid(
                "SnapshotRenderer::render: the context is not the one the renderer was created with".into(),
            ));
        }
        let frame = view.frame()?;
        let (w, h) = (frame.width_px, frame.height_px);
        let max_dim = ctx.limits.max_texture_dimension_2d;
        if w > max_dim || h > max_dim {
            return Err(ScoopError::Invalid(format!(
                "snapshot of {w} x {h} px exceeds the adapter's largest texture ({max_dim} px a side); use a \
                 smaller width_px or height_px"
            )));
        }
        let padded_row = (w * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback_bytes = u64::from(padded_row) * u64::from(h);
        if readback_bytes > ctx.limits.max_buffer_size {
            return Err(ScoopError::Invalid(format!(
                "snapshot of {w} x {h} px needs a {readback_bytes}-byte readback buffer but the adapter allows {}; \
                 use a smaller image",
                ctx.limits.max_buffer_size
            )));
        }
        self.collect_discs(&frame, particles, view);
        self.collect_segments(&frame, outlines)?;
        let t0 = std::time::Instant::now();
        scoped(&ctx.device, "render", || self.draw(ctx, w, h, padded_row))?;
        let mut image = self.read(ctx)?;
        log::debug!(
            "snapshot {w} x {h}: {} discs, {} segments, {:.1} ms (GPU and readback)",
            self.disc_scratch.len(),
            self.segment_scratch.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
        draw_overlays(
            &mut image,
            &layout(&frame, view.speed_max, time_s),
            self.overlays,
        );
        Ok(Snapshot {
            image,
            metres_per_px: frame.metres_per_px,
        })
    }

    fn collect_discs(&mut self, frame: &Frame, particles: &[ParticleState], view: &SectionView) {
        let (w, h) = (f64::from(frame.width_px), f64::from(frame.height_px));
        let discs = &mut self.disc_scratch;
        discs.clear();
        for p in particles {
            let dy = p.position.y - view.y0;
            // (a NaN position or radius leaves the particle out)
            if dy.is_nan() || dy.abs() > view.half_thickness {
                continue;
            }
            let cut2 = if view.full_discs {
                p.radius * p.radius
            } else {
                p.radius * p.radius - dy * dy
            };
            if cut2.is_nan() || cut2 <= 0.0 {
                continue;
            }
            let r = cut2.sqrt() / frame.metres_per_px;
            let [x, y] = frame.to_px(p.position.x, p.position.z);
            if !(x + r > -1.0 && x - r < w + 1.0 && y + r > -1.0 && y - r < h + 1.0) {
                continue;
            }
            discs.push((
                dy.abs(),
                p.id,
                DiscInstance {
                    centre: [x as f32, y as f32],
                    radius: r as f32,
                    rgba: speed_colour(p.velocity.length(), view.speed_max),
                },
            ));
        }
        // Farthest from the plane first, so the discs nearest to it are on top.
        discs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    }

    fn collect_segments(&mut self, frame: &Frame, outlines: &[Outline]) -> Result<(), ScoopError> {
        let segments = &mut self.segment_scratch;
        segments.clear();
        for (k, o) in outlines.iter().enumerate() {
            if !o.width_px.is_finite() || o.width_px <= 0.0 {
                return Err(ScoopError::Invalid(format!(
                    "snapshot outline {k}: width_px = {} must be a positive number of pixels",
                    o.width_px
                )));
            }
            if let Some(p) = o
                .points
                .iter()
                .find(|p| !p[0].is_finite() || !p[1].is_finite())
            {
                return Err(ScoopError::Invalid(format!(
                    "snapshot outline {k}: point {p:?} is not finite"
                )));
            }
            let px: Vec<[f64; 2]> = o.points.iter().map(|p| frame.to_px(p[0], p[1])).collect();
            let half_width = f64::from(o.width_px) * 0.5;
            let mut push = |a: [f64; 2], b: [f64; 2]| {
                if let Some((a, b)) = clip_segment(a, b, frame, half_width + 2.0) {
                    segments.push(SegmentInstance {
                        p0: [a[0] as f32, a[1] as f32],
                        p1: [b[0] as f32, b[1] as f32],
                        half_width: half_width as f32,
                        rgba: o.rgba,
                    });
                }
            };
            match px.len() {
                0 => {}
                1 => push(px[0], px[0]),
                n => {
                    for pair in px.windows(2) {
                        push(pair[0], pair[1]);
                    }
                    if o.closed && n > 2 {
                        push(px[n - 1], px[0]);
                    }
                }
            }
        }
        Ok(())
    }

    fn ensure_target(&mut self, w: u32, h: u32, padded_row: u32) {
        if !self
            .target
            .as_ref()
            .is_some_and(|t| t.width == w && t.height == h)
        {
            let texture = self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("scoop.snapshot.target"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("scoop.snapshot.readback"),
                size: u64::from(padded_row) * u64::from(h),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.target = Some(Target {
                width: w,
                height: h,
                padded_row,
                view,
                texture,
                readback,
            });
        }
    }

    fn draw(
        &mut self,
        ctx: &GpuContext,
        w: u32,
        h: u32,
        padded_row: u32,
    ) -> Result<(), ScoopError> {
        let discs: Vec<DiscInstance> = self.disc_scratch.iter().map(|d| d.2).collect();
        self.disc_buffer.upload(ctx, bytemuck::cast_slice(&discs))?;
        self.segment_buffer
            .upload(ctx, bytemuck::cast_slice(&self.segment_scratch))?;
        let uniform = ViewUniform {
            size_px: [w as f32, h as f32],
            rim_px: (w as f32 / 800.0).max(1.0),
            rim_shade: RIM_SHADE,
        };
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        let n_discs = discs.len() as u32;
        let n_segments = self.segment_scratch.len() as u32;
        self.ensure_target(w, h, padded_row);
        let target = self.target.as_ref().expect("target just made");
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("scoop.snapshot"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scoop.snapshot"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            if n_discs > 0 {
                pass.set_pipeline(&self.discs);
                pass.set_vertex_buffer(0, self.disc_buffer.buffer.slice(..));
                pass.draw(0..6, 0..n_discs);
            }
            if n_segments > 0 {
                pass.set_pipeline(&self.outlines);
                pass.set_vertex_buffer(0, self.segment_buffer.buffer.slice(..));
                pass.draw(0..6, 0..n_segments);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([encoder.finish()]);
        Ok(())
    }

    fn read(&self, ctx: &GpuContext) -> Result<RgbaImage, ScoopError> {
        let target = self.target.as_ref().expect("drawn before read");
        let (w, h, row) = (
            target.width as usize,
            target.height as usize,
            target.padded_row as usize,
        );
        let data: Vec<u8> = map_read(&ctx.device, &target.readback, (row * h) as u64)?;
        let mut pixels = Vec::with_capacity(w * h * 4);
        for line in data.chunks_exact(row) {
            pixels.extend_from_slice(&line[..w * 4]);
        }
        RgbaImage::from_raw(target.width, target.height, pixels).ok_or_else(|| {
            ScoopError::Engine(dem::EngineError::Gpu(
                "snapshot readback has the wrong size".into(),
            ))
        })
    }
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    name: &str,
    stride: u64,
    attributes: &[wgpu::VertexAttribute],
) -> Result<wgpu::RenderPipeline, ScoopError> {
    shaders::validate_render(name)?;
    let source = shaders::compose_render(name)?;
    let label = format!("scoop.snapshot.{name}");
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let blend = wgpu::BlendState {
        color: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::SrcAlpha,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        },
        alpha: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        },
    };
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: stride,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                ..Default::default()
            },
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: FORMAT,
                    blend: Some(blend),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}

/// The part of segment a-b inside the image grown by `margin` pixels
/// (Liang-Barsky), so that the GPU sees no huge coordinates.
fn clip_segment(
    a: [f64; 2],
    b: [f64; 2],
    frame: &Frame,
    margin: f64,
) -> Option<([f64; 2], [f64; 2])> {
    let lo = [-margin, -margin];
    let hi = [
        f64::from(frame.width_px) + margin,
        f64::from(frame.height_px) + margin,
    ];
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        if d[k] == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return None;
        }
    }
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    Some((at(t0), at(t1)))
}

fn fill_rect(image: &mut RgbaImage, r: PixelRect, rgba: [u8; 4]) {
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    for y in r.y0.max(0)..r.y1.min(h) {
        for x in r.x0.max(0)..r.x1.min(w) {
            image.put_pixel(x as u32, y as u32, image::Rgba(rgba));
        }
    }
}

/// `text` with its top left corner at (x, y), each font pixel a
/// `scale` x `scale` block, over a white halo so that it reads over discs.
fn draw_text(image: &mut RgbaImage, x: i64, y: i64, text: &str, scale: u32) {
    let s = i64::from(scale);
    let halo = (s / 2).max(1);
    for (colour, grow) in [(BACKGROUND, halo), (INK, 0)] {
        for (k, c) in text.chars().enumerate() {
            let gx = x + k as i64 * i64::from(font::GLYPH_W + 1) * s;
            for row in 0..font::GLYPH_H {
                for col in 0..font::GLYPH_W {
                    if font::is_set(c, col, row) {
                        let px = gx + i64::from(col) * s;
                        let py = y + i64::from(row) * s;
                        fill_rect(
                            image,
                            PixelRect::new(px - grow, py - grow, px + s + grow, py + s + grow),
                            colour,
                        );
                    }
                }
            }
        }
    }
}

fn draw_overlays(image: &mut RgbaImage, l: &OverlayLayout, which: Overlays) {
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
