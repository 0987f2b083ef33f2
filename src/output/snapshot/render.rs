//! The GPU half of a snapshot: the discs and outline segments as instances,
//! one render pass into an off-screen texture, and its rows copied out.

use super::overlay::{draw_overlays, layout, speed_colour};
use super::{Frame, Outline, Overlays, RIM_SHADE, SectionView, Snapshot};
use crate::engine::ParticleState;
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::gpu::buffers::map_read;
use crate::gpu::shaders;
use crate::output::raster;
use bytemuck::{Pod, Zeroable};
use image::RgbaImage;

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

/// The part of segment a-b inside the image grown by `margin` pixels, so
/// that the GPU sees no huge coordinates.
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
    raster::clip_segment(a, b, lo, hi).map(|(p, q, _)| (p, q))
}
