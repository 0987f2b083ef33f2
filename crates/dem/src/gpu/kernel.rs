//! Compute pipelines built from the kernels' own declarations: the bind-group
//! layout comes from naga's reflection of each kernel, and buffers are bound
//! by the names the WGSL gives its globals.

use super::shaders::{self, Binding, BindingKind};
use crate::error::EngineError;

/// One compiled kernel (entry point `main`) with its reflected bindings.
pub struct Kernel {
    pub name: &'static str,
    pub pipeline: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
    pub bindings: Vec<Binding>,
}

impl Kernel {
    /// Compile kernel `name`, giving its pipeline-overridable constants the
    /// values in `constants` (by name; those the kernel does not declare are
    /// left out, the ones it declares but `constants` lacks keep their defaults).
    pub fn new(
        device: &wgpu::Device,
        name: &'static str,
        constants: &[(&str, f64)],
    ) -> Result<Self, EngineError> {
        let (module, _) = shaders::validate(name)?;
        let declared: Vec<(String, f64)> = module
            .overrides
            .iter()
            .filter_map(|(_, o)| {
                let o_name = o.name.as_deref()?;
                constants
                    .iter()
                    .find(|(c, _)| *c == o_name)
                    .map(|(c, v)| ((*c).to_string(), *v))
            })
            .collect();
        let bindings = shaders::reflect_bindings(name, &module)?;
        let source = shaders::compose(name)?;
        let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings
            .iter()
            .map(|b| wgpu::BindGroupLayoutEntry {
                binding: b.binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match b.kind {
                        BindingKind::Uniform => wgpu::BufferBindingType::Uniform,
                        BindingKind::StorageRead => {
                            wgpu::BufferBindingType::Storage { read_only: true }
                        }
                        BindingKind::StorageReadWrite => {
                            wgpu::BufferBindingType::Storage { read_only: false }
                        }
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let label = format!("scoop.{name}");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(&label),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(&label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(&label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&label),
            layout: Some(&pipeline_layout),
            module: &shader,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &declared
                    .iter()
                    .map(|(c, v)| (c.as_str(), *v))
                    .collect::<Vec<_>>(),
                ..Default::default()
            },
            cache: None,
        });
        Ok(Self {
            name,
            pipeline,
            layout,
            bindings,
        })
    }

    /// A bind group with each declared global bound to the buffer `lookup` gives for its name.
    pub fn bind<'a>(
        &self,
        device: &wgpu::Device,
        lookup: impl Fn(&str) -> Option<&'a wgpu::Buffer>,
    ) -> Result<wgpu::BindGroup, EngineError> {
        let mut entries = Vec::with_capacity(self.bindings.len());
        for b in &self.bindings {
            let buffer = lookup(&b.name).ok_or_else(|| EngineError::Binding {
                kernel: self.name.into(),
                name: b.name.clone(),
            })?;
            entries.push(wgpu::BindGroupEntry {
                binding: b.binding,
                resource: buffer.as_entire_binding(),
            });
        }
        Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.name),
            layout: &self.layout,
            entries: &entries,
        }))
    }
}

/// Every kernel of the engine, compiled once per device.
pub struct Kernels {
    list: Vec<Kernel>,
}

impl Kernels {
    /// Compile every kernel, specialised by `constants` (see [`Kernel::new`]).
    pub fn new(device: &wgpu::Device, constants: &[(&str, f64)]) -> Result<Self, EngineError> {
        let list = shaders::KERNELS
            .iter()
            .map(|(n, _)| Kernel::new(device, n, constants))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { list })
    }

    pub fn get(&self, name: &str) -> &Kernel {
        // Names are the compile-time table's; a miss is a programming error.
        self.list
            .iter()
            .find(|k| k.name == name)
            .unwrap_or_else(|| panic!("unknown kernel {name}"))
    }
}
