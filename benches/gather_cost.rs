//! What gathering a partner's state costs on the adapter: 30,720 threads each
//! read 12 partners (indices within +-300 of their own, as after the cell
//! sort) from storage buffers, rgba32float textures or uniform arrays. Modes:
//! 0 = three vec4 buffers (position, velocity, spin), 1 = three textures, 2 =
//! three textures and the indices from an rgba32uint texture, 4 = one vec4
//! buffer, 5 = one texture, 6 = three uniform arrays, 7 = one uniform array,
//! 8 = three uniform arrays and the indices from a uniform array. A uniform
//! binding holds at most 64 KiB on lavapipe (4096 vec4), so modes 6-8 wrap
//! the indices at 4096: they measure what a uniform gather would cost, not
//! a layout the engine could use at scale. The adapter's two binding limits
//! are printed first. `cargo bench --bench gather_cost`; SCOOP_ADAPTER
//! chooses.
mod common;

use std::time::Instant;
use wgpu::util::DeviceExt;

const SRC: &str = r#"
@group(0) @binding(0) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> nbr: array<u32>;
@group(0) @binding(4) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(5) var tpos: texture_2d<f32>;
@group(0) @binding(6) var tvel: texture_2d<f32>;
@group(0) @binding(7) var tomega: texture_2d<f32>;
@group(0) @binding(8) var tnbr: texture_2d<u32>;
@group(0) @binding(9) var<uniform> upos: array<vec4<f32>, 4096>;
@group(0) @binding(10) var<uniform> uvel: array<vec4<f32>, 4096>;
@group(0) @binding(11) var<uniform> uomega: array<vec4<f32>, 4096>;
@group(0) @binding(12) var<uniform> unbr: array<vec4<u32>, 4096>;
override MODE: u32 = 0u;
const K: u32 = 12u;
fn tc(j: u32) -> vec2<i32> { return vec2<i32>(i32(j & 2047u), i32(j >> 11u)); }
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    let i = g.x;
    if (i >= arrayLength(&out)) { return; }
    var acc = vec4<f32>(0.0);
    for (var k = 0u; k < K; k++) {
        var j: u32;
        if (MODE >= 2u) {
            let t = textureLoad(tnbr, vec2<i32>(i32(((i * 3u) + k / 4u) & 2047u), i32(((i * 3u) + k / 4u) >> 11u)), 0);
            j = t[k % 4u];
        } else if (MODE == 8u) {
            let e = i * K + k;
            j = unbr[(e / 4u) & 4095u][e % 4u];
        } else {
            j = nbr[i * K + k];
        }
        if (MODE == 0u) {
            acc += pos[j] + vel[j] + omega[j];
        } else if (MODE == 4u) {
            acc += pos[j];
        } else if (MODE == 6u || MODE == 8u) {
            let ju = j & 4095u;
            acc += upos[ju] + uvel[ju] + uomega[ju];
        } else if (MODE == 7u) {
            acc += upos[j & 4095u];
        } else if (MODE == 5u) {
            acc += textureLoad(tpos, tc(j), 0);
        } else {
            acc += textureLoad(tpos, tc(j), 0) + textureLoad(tvel, tc(j), 0) + textureLoad(tomega, tc(j), 0);
        }
    }
    out[i] = acc;
}
"#;

fn main() {
    let (ctx, adapter) = common::context_or_exit();
    let n: u32 = 30720;
    let k = 12u32;
    let d = &ctx.device;
    let w = 2048u32;
    let h = n.div_ceil(w);
    let nbr = partners(n, k);
    let state: Vec<f32> = (0..n * 4).map(|x| x as f32 * 1e-3).collect();
    let buf = |data: &[u8], usage| {
        d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: data,
            usage,
        })
    };
    let s = wgpu::BufferUsages::STORAGE;
    let bp = buf(bytemuck::cast_slice(&state), s);
    let bv = buf(bytemuck::cast_slice(&state), s);
    let bw = buf(bytemuck::cast_slice(&state), s);
    let bn = buf(bytemuck::cast_slice(&nbr), s);
    let bo = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: n as u64 * 16,
        usage: s,
        mapped_at_creation: false,
    });
    let tex = |fmt, data: &[u8], hh: u32| texture(&ctx, fmt, data, w, hh);
    let f = wgpu::TextureFormat::Rgba32Float;
    let tp = tex(f, bytemuck::cast_slice(&state), h);
    let tv = tex(f, bytemuck::cast_slice(&state), h);
    let tw = tex(f, bytemuck::cast_slice(&state), h);
    let tn = tex(
        wgpu::TextureFormat::Rgba32Uint,
        bytemuck::cast_slice(&nbr),
        (n * 3).div_ceil(w),
    );
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(SRC.into()),
    });
    println!(
        "limits max_uniform_buffer_binding_size={} max_storage_buffer_binding_size={}",
        ctx.limits.max_uniform_buffer_binding_size, ctx.limits.max_storage_buffer_binding_size
    );
    let u = wgpu::BufferUsages::UNIFORM;
    let up = buf(bytemuck::cast_slice(&state[..4096 * 4]), u);
    let uv = buf(bytemuck::cast_slice(&state[..4096 * 4]), u);
    let uw = buf(bytemuck::cast_slice(&state[..4096 * 4]), u);
    let un = buf(bytemuck::cast_slice(&nbr[..4096 * 4]), u);
    let bgl_entries = layout_entries();
    let bgl = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &bgl_entries,
    });
    let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let mut entries = vec![];
    let bufs = [&bp, &bv, &bw, &bn, &bo];
    for (b, x) in bufs.iter().enumerate() {
        entries.push(wgpu::BindGroupEntry {
            binding: b as u32,
            resource: x.as_entire_binding(),
        });
    }
    let views = [&tp, &tv, &tw, &tn];
    for (b, x) in views.iter().enumerate() {
        entries.push(wgpu::BindGroupEntry {
            binding: 5 + b as u32,
            resource: wgpu::BindingResource::TextureView(x),
        });
    }
    for (b, x) in [&up, &uv, &uw, &un].iter().enumerate() {
        entries.push(wgpu::BindGroupEntry {
            binding: 9 + b as u32,
            resource: x.as_entire_binding(),
        });
    }
    let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &bgl,
        entries: &entries,
    });
    for mode in [0u32, 1, 2, 4, 5, 6, 7, 8, 0, 1, 2, 4, 5, 6, 7, 8] {
        let ms = ms_per_dispatch(&ctx, &pl, &module, &bg, mode, n);
        println!(
            "gather mode={mode} ms_per_dispatch={ms:.3} ns_per_entry={:.2} adapter={adapter}",
            ms * 1e6 / (n * k) as f64
        );
    }
}

/// Each of `n` threads' `k` partners, within +-300 of its own index (as
/// after the cell sort), from a fixed xorshift sequence.
fn partners(n: u32, k: u32) -> Vec<u32> {
    let mut rng = 12345u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    (0..n * k)
        .map(|e| {
            let i = (e / k) as i64;
            let o = (next() % 600) as i64 - 300;
            (i + o).clamp(0, n as i64 - 1) as u32
        })
        .collect()
}

/// A `w` x `h` texture of 16-byte texels holding `data` (zero-padded).
fn texture(
    ctx: &scoop::gpu::GpuContext,
    fmt: wgpu::TextureFormat,
    data: &[u8],
    w: u32,
    hh: u32,
) -> wgpu::TextureView {
    let t = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: w,
            height: hh,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: fmt,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut padded = data.to_vec();
    padded.resize((w * hh * 16) as usize, 0);
    ctx.queue.write_texture(
        t.as_image_copy(),
        &padded,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w * 16),
            rows_per_image: None,
        },
        wgpu::Extent3d {
            width: w,
            height: hh,
            depth_or_array_layers: 1,
        },
    );
    t.create_view(&Default::default())
}

/// Bindings 0-4 storage buffers (4 the output), 5-8 textures (8 the
/// indices), 9-12 uniform arrays.
fn layout_entries() -> Vec<wgpu::BindGroupLayoutEntry> {
    (0..13u32)
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: if b >= 9 {
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                }
            } else if b < 5 {
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: b != 4 },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                }
            } else {
                wgpu::BindingType::Texture {
                    sample_type: if b == 8 {
                        wgpu::TextureSampleType::Uint
                    } else {
                        wgpu::TextureSampleType::Float { filterable: false }
                    },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                }
            },
            count: None,
        })
        .collect()
}

/// The mean time of one dispatch of the gather in `mode`, ms, over 100
/// after 5 to warm up.
fn ms_per_dispatch(
    ctx: &scoop::gpu::GpuContext,
    pl: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    bg: &wgpu::BindGroup,
    mode: u32,
    n: u32,
) -> f64 {
    let d = &ctx.device;
    let consts = [("MODE", mode as f64)];
    let p = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: Some(pl),
        module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &consts,
            ..Default::default()
        },
        cache: None,
    });
    let reps = 100;
    let run = |reps: u32| {
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&p);
            pass.set_bind_group(0, bg, &[]);
            for _ in 0..reps {
                pass.dispatch_workgroups(n / 64, 1, 1);
            }
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait_idle().unwrap();
    };
    run(5);
    let t = Instant::now();
    run(reps);
    t.elapsed().as_secs_f64() * 1e3 / reps as f64
}
