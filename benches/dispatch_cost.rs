//! What one dispatch costs on the adapter, for a scene of the main job's size
//! (1744 threads, a trivial kernel, 4000 dispatches in one pass): direct,
//! indirect with zero workgroups (a rebuild kernel on a step without rebuild),
//! indirect with the full size, and direct with the pipeline and bind group
//! set again each time. `cargo bench --bench dispatch_cost`; on lavapipe,
//! compare LP_NUM_THREADS=0 (the driver's own thread) with the default.
mod common;

use std::time::Instant;
use wgpu::util::DeviceExt;

const SRC: &str = r#"
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    let i = g.x;
    if (i < arrayLength(&out)) { out[i] = out[i] * 0.5 + 1.0; }
}
"#;

// A kernel with ten storage bindings, like the engine's: switching to it and
// its bind group is part of each dispatch's cost.
const WIDE: &str = r#"
@group(0) @binding(0) var<storage, read_write> b0: array<f32>;
@group(0) @binding(1) var<storage, read_write> b1: array<f32>;
@group(0) @binding(2) var<storage, read_write> b2: array<f32>;
@group(0) @binding(3) var<storage, read_write> b3: array<f32>;
@group(0) @binding(4) var<storage, read_write> b4: array<f32>;
@group(0) @binding(5) var<storage, read_write> b5: array<f32>;
@group(0) @binding(6) var<storage, read_write> b6: array<f32>;
@group(0) @binding(7) var<storage, read_write> b7: array<f32>;
@group(0) @binding(8) var<storage, read_write> b8: array<f32>;
@group(0) @binding(9) var<storage, read_write> b9: array<f32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    let i = g.x;
    if (i < arrayLength(&b0)) {
        b0[i] = b1[i] + b2[i] + b3[i] + b4[i] + b5[i] + b6[i] + b7[i] + b8[i] + b9[i];
    }
}
"#;

fn main() {
    let (ctx, adapter) = common::context_or_exit();
    let d = &ctx.device;
    let n = 1744u32;
    // one f32 per thread
    let storage = || {
        d.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: n as u64 * 4,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let out = storage();
    let args = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&[0u32, 0, 0, n.div_ceil(64), 1, 1]),
        usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::STORAGE,
    });
    let pipeline = |src: &str| {
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: None,
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        })
    };
    let p = pipeline(SRC);
    let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &p.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: out.as_entire_binding(),
        }],
    });
    let wide = pipeline(WIDE);
    let wide_buffers: Vec<wgpu::Buffer> = (0..10).map(|_| storage()).collect();
    let wide_entries: Vec<wgpu::BindGroupEntry> = wide_buffers
        .iter()
        .enumerate()
        .map(|(b, buf)| wgpu::BindGroupEntry {
            binding: b as u32,
            resource: buf.as_entire_binding(),
        })
        .collect();
    let wide_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &wide.get_bind_group_layout(0),
        entries: &wide_entries,
    });
    let reps = 4000;
    for round in 0..2 {
        for mode in [
            "direct",
            "indirect0",
            "indirect",
            "direct_rebind",
            "indirect0_switch",
        ] {
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&p);
                pass.set_bind_group(0, &bg, &[]);
                for _ in 0..reps {
                    match mode {
                        "direct" => pass.dispatch_workgroups(n.div_ceil(64), 1, 1),
                        "direct_rebind" => {
                            pass.set_pipeline(&p);
                            pass.set_bind_group(0, &bg, &[]);
                            pass.dispatch_workgroups(n.div_ceil(64), 1, 1)
                        }
                        "indirect0" => pass.dispatch_workgroups_indirect(&args, 0),
                        // alternately the small and the wide kernel, each empty
                        "indirect0_switch" => {
                            pass.set_pipeline(&wide);
                            pass.set_bind_group(0, &wide_bg, &[]);
                            pass.dispatch_workgroups_indirect(&args, 0);
                            pass.set_pipeline(&p);
                            pass.set_bind_group(0, &bg, &[]);
                            pass.dispatch_workgroups_indirect(&args, 0);
                        }
                        _ => pass.dispatch_workgroups_indirect(&args, 12),
                    }
                }
            }
            let t = Instant::now();
            ctx.queue.submit([enc.finish()]);
            ctx.wait_idle().unwrap();
            let per = if mode == "indirect0_switch" {
                2 * reps
            } else {
                reps
            };
            let us = t.elapsed().as_secs_f64() * 1e6 / f64::from(per);
            println!(
                "dispatch round={round} mode={mode} us_per_dispatch={us:.1} adapter={adapter}"
            );
        }
    }
}
