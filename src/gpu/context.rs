//! Adapter choice and device creation, kept apart from device use so that
//! tests and tools can each open their own device.

use crate::error::ScoopError;
use std::str::FromStr;

/// Which adapter to run on. `SCOOP_ADAPTER` sets it from the environment;
/// `WGPU_BACKEND` (vulkan, gl) and `WGPU_ADAPTER_NAME` (a substring) narrow
/// the search further.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AdapterChoice {
    /// A hardware GPU when there is one, else the software adapter.
    #[default]
    Auto,
    /// A hardware GPU only.
    Hardware,
    /// The software adapter only (Mesa lavapipe, or llvmpipe through GL).
    Software,
}

impl FromStr for AdapterChoice {
    type Err = ScoopError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(Self::Auto),
            "hardware" | "gpu" => Ok(Self::Hardware),
            "software" | "cpu" => Ok(Self::Software),
            other => Err(ScoopError::Invalid(format!(
                "adapter '{other}': expected auto, hardware or software"
            ))),
        }
    }
}

/// The `--adapter` word `FromStr` reads back.
impl std::fmt::Display for AdapterChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Hardware => "hardware",
            Self::Software => "software",
        })
    }
}

impl AdapterChoice {
    /// `SCOOP_ADAPTER`, or `Auto`.
    pub fn from_env() -> Result<Self, ScoopError> {
        match std::env::var("SCOOP_ADAPTER") {
            Ok(v) => v.parse(),
            Err(_) => Ok(Self::Auto),
        }
    }
}

/// An open device with what we know of its adapter.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
}

impl GpuContext {
    /// Open a device on the chosen adapter. Logs the adapter's name, backend and type.
    pub fn new(choice: AdapterChoice) -> Result<Self, ScoopError> {
        // Our indirect dispatch sizes are written by our own kernel from sizes the
        // host computed, so wgpu's per-call indirect validation (which costs more
        // than a step's worth of small dispatches on a CPU adapter) is left off
        // unless WGPU_VALIDATION_INDIRECT_CALL asks for it.
        let mut flags = wgpu::InstanceFlags::default();
        flags.remove(wgpu::InstanceFlags::VALIDATION_INDIRECT_CALL);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        desc.flags = flags;
        let desc = desc.with_env();
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let name_filter = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .map(|s| s.to_lowercase());
        let seen: Vec<String> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
            })
            .collect();
        let rank = |a: &wgpu::Adapter| -> Option<u32> {
            let i = a.get_info();
            if let Some(f) = &name_filter
                && !i.name.to_lowercase().contains(f)
            {
                return None;
            }
            let software = i.device_type == wgpu::DeviceType::Cpu;
            let vulkan = i.backend == wgpu::Backend::Vulkan;
            let kind = match i.device_type {
                wgpu::DeviceType::DiscreteGpu => 0,
                wgpu::DeviceType::IntegratedGpu => 1,
                wgpu::DeviceType::VirtualGpu => 2,
                wgpu::DeviceType::Other => 3,
                wgpu::DeviceType::Cpu => 4,
            };
            match choice {
                AdapterChoice::Hardware if software => None,
                AdapterChoice::Software if !software => None,
                // Vulkan before GL at equal kind: GL is the last resort.
                _ => Some(kind * 2 + u32::from(!vulkan)),
            }
        };
        let adapter = adapters
            .into_iter()
            .filter_map(|a| rank(&a).map(|r| (r, a)))
            .min_by_key(|(r, _)| *r)
            .map(|(_, a)| a)
            .ok_or_else(|| ScoopError::NoAdapter {
                wanted: match choice {
                    AdapterChoice::Auto => "usable",
                    AdapterChoice::Hardware => "hardware",
                    AdapterChoice::Software => "software",
                }
                .into(),
                seen: if seen.is_empty() {
                    "none".into()
                } else {
                    seen.join(", ")
                },
            })?;
        let info = adapter.get_info();
        log::info!(
            "adapter: {} ({:?}, {:?}, driver {} {})",
            info.name,
            info.backend,
            info.device_type,
            info.driver,
            info.driver_info
        );
        let available = adapter.limits();
        let needed_storage = 16u32;
        if available.max_storage_buffers_per_shader_stage < needed_storage {
            return Err(ScoopError::MissingLimits {
                adapter: info.name.clone(),
                what: "storage buffers per shader stage".into(),
                needed: needed_storage.into(),
                available: available.max_storage_buffers_per_shader_stage.into(),
            });
        }
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("scoop.device"),
            required_features: features,
            required_limits: available.clone(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }))
        .map_err(|e| ScoopError::Device {
            adapter: info.name.clone(),
            message: e.to_string(),
        })?;
        device.on_uncaptured_error(std::sync::Arc::new(|e| log::error!("wgpu: {e}")));
        Ok(Self {
            adapter,
            device,
            queue,
            limits: available,
            info,
        })
    }

    /// "name (backend, type)", for logs and result files.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// Whether this is a software (CPU) adapter.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Block until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<(), ScoopError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| ScoopError::Gpu(e.to_string()))
    }
}
