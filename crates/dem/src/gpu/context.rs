//! Adapter choice and device creation, kept apart from device use so that
//! tests and tools can each open their own device.

use crate::error::EngineError;
use std::str::FromStr;

/// Which adapter to run on. `SCOOP_ADAPTER` sets it from the environment;
/// `WGPU_BACKEND` (vulkan, gl) and `WGPU_ADAPTER_NAME` (a substring) narrow
/// the search further ([`no_adapter_error`] says which of them excluded
/// every adapter).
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
    type Err = EngineError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(Self::Auto),
            "hardware" | "gpu" => Ok(Self::Hardware),
            "software" | "cpu" => Ok(Self::Software),
            other => Err(EngineError::Invalid(format!(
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
    pub fn from_env() -> Result<Self, EngineError> {
        match std::env::var("SCOOP_ADAPTER") {
            Ok(v) => v.parse(),
            Err(_) => Ok(Self::Auto),
        }
    }
}

/// The backends this build of Scoop has (wgpu's `vulkan` and `gles` features).
pub const BUILT_BACKENDS: wgpu::Backends = wgpu::Backends::VULKAN.union(wgpu::Backends::GL);

/// The backends a `WGPU_BACKEND` value names (comma-separated, as wgpu reads
/// it); a name wgpu does not know is an error naming it.
pub fn parse_backends(value: &str) -> Result<wgpu::Backends, EngineError> {
    let mut backends = wgpu::Backends::empty();
    for name in value.split(',') {
        backends |= match name.trim().to_lowercase().as_str() {
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "dx12" | "d3d12" => wgpu::Backends::DX12,
            "metal" | "mtl" => wgpu::Backends::METAL,
            "opengl" | "gles" | "gl" => wgpu::Backends::GL,
            "webgpu" => wgpu::Backends::BROWSER_WEBGPU,
            "noop" => wgpu::Backends::NOOP,
            other => {
                return Err(EngineError::UnknownBackend {
                    value: value.into(),
                    name: other.into(),
                });
            }
        };
    }
    Ok(backends)
}

/// The backends to search: `WGPU_BACKEND`'s when it is set, else Vulkan and GL.
fn backends_from_env() -> Result<wgpu::Backends, EngineError> {
    match std::env::var("WGPU_BACKEND") {
        Ok(v) => parse_backends(&v),
        Err(_) => Ok(BUILT_BACKENDS),
    }
}

/// A wgpu instance on the backends `WGPU_BACKEND` (else Vulkan and GL)
/// names, with wgpu's other environment settings applied.
pub fn instance(flags: wgpu::InstanceFlags) -> Result<wgpu::Instance, EngineError> {
    // before wgpu reads it (and only warns of a name it does not know)
    let backends = backends_from_env()?;
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.flags = flags;
    let mut desc = desc.with_env();
    desc.backends = backends;
    Ok(wgpu::Instance::new(desc))
}

/// "name (backend, type)" of each adapter.
fn describe_all(adapters: &[wgpu::Adapter]) -> Vec<String> {
    adapters
        .iter()
        .map(|a| describe_info(&a.get_info()))
        .collect()
}

/// "name (backend, type, driver version)"; the driver part only where the
/// driver reports one.
fn describe_info(i: &wgpu::AdapterInfo) -> String {
    let driver = [i.driver.trim(), i.driver_info.trim()]
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    if driver.is_empty() {
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    } else {
        format!(
            "{} ({:?}, {:?}, {driver})",
            i.name, i.backend, i.device_type
        )
    }
}

/// What to do when no adapter was chosen: `seen` the adapters found,
/// `names` their names, `name_filter` and `backend` the values of
/// `WGPU_ADAPTER_NAME` and `WGPU_BACKEND`, `unfiltered` the adapters
/// found without `WGPU_BACKEND` (asked for only when it matters).
pub fn no_adapter_advice(
    names: &[String],
    name_filter: Option<&str>,
    backend: Option<&str>,
    unfiltered: impl FnOnce() -> Vec<String>,
) -> String {
    if names.is_empty()
        && let Some(b) = backend
    {
        let built = parse_backends(b).is_ok_and(|set| set.intersects(BUILT_BACKENDS));
        let others = unfiltered();
        return format!(
            "WGPU_BACKEND={b} {}; without it wgpu sees: {}. Unset WGPU_BACKEND or correct it (vulkan or gl)",
            if built {
                "selected no adapter"
            } else {
                "selected no backend this build has (Scoop is built with vulkan and gl)"
            },
            if others.is_empty() {
                "none".to_string()
            } else {
                others.join(", ")
            }
        );
    }
    if let Some(f) = name_filter
        && !names.is_empty()
        && !names
            .iter()
            .any(|n| n.to_lowercase().contains(&f.to_lowercase()))
    {
        return format!(
            "WGPU_ADAPTER_NAME={f} excluded every adapter seen (it must be part of an adapter's \
             name): unset WGPU_ADAPTER_NAME or correct it"
        );
    }
    let mesa = "For the software adapter install Mesa's Vulkan driver: `apt-get install -y \
                mesa-vulkan-drivers libvulkan1` (GL fallback: libegl1 libegl-mesa0 libgl1-mesa-dri)";
    if names.is_empty() {
        return mesa.into();
    }
    format!("{mesa}, or choose another with --adapter auto|hardware|software")
}

/// The error for no adapter of the kind `wanted` among `adapters`, with
/// the advice of [`no_adapter_advice`] for this environment.
pub fn no_adapter_error(wanted: &str, adapters: &[wgpu::Adapter]) -> EngineError {
    let seen = describe_all(adapters);
    let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
    let name_filter = std::env::var("WGPU_ADAPTER_NAME").ok();
    let backend = std::env::var("WGPU_BACKEND").ok();
    let advice = no_adapter_advice(&names, name_filter.as_deref(), backend.as_deref(), || {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = BUILT_BACKENDS;
        let instance = wgpu::Instance::new(desc);
        describe_all(&pollster::block_on(
            instance.enumerate_adapters(wgpu::Backends::all()),
        ))
    });
    EngineError::NoAdapter {
        wanted: wanted.into(),
        seen: if seen.is_empty() {
            "none".into()
        } else {
            seen.join(", ")
        },
        advice,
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
    pub fn new(choice: AdapterChoice) -> Result<Self, EngineError> {
        // Our indirect dispatch sizes are written by our own kernel from sizes the
        // host computed, so wgpu's per-call indirect validation (which costs more
        // than a step's worth of small dispatches on a CPU adapter) is left off
        // unless WGPU_VALIDATION_INDIRECT_CALL asks for it.
        let mut flags = wgpu::InstanceFlags::default();
        flags.remove(wgpu::InstanceFlags::VALIDATION_INDIRECT_CALL);
        let instance = instance(flags)?;
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let name_filter = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .map(|s| s.to_lowercase());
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
        let Some(best) = adapters
            .iter()
            .enumerate()
            .filter_map(|(k, a)| rank(a).map(|r| (r, k)))
            .min_by_key(|(r, _)| *r)
            .map(|(_, k)| k)
        else {
            let wanted = match choice {
                AdapterChoice::Auto => "usable",
                AdapterChoice::Hardware => "hardware",
                AdapterChoice::Software => "software",
            };
            return Err(no_adapter_error(wanted, &adapters));
        };
        let adapter = adapters
            .into_iter()
            .nth(best)
            .expect("an index into adapters");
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
            return Err(EngineError::MissingLimits {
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
        .map_err(|e| EngineError::Device {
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

    /// "name (backend, type, driver)", for logs and result files. The driver
    /// matters on a CPU adapter: Debian 12's lavapipe and bookworm-backports'
    /// share the name (both on LLVM 15) but not the speed.
    pub fn describe(&self) -> String {
        describe_info(&self.info)
    }

    /// Whether this is a software (CPU) adapter.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Block until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<(), EngineError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| EngineError::Gpu(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wgpu_backend_values_parse_as_wgpu_reads_them_and_unknown_ones_are_refused() {
        assert_eq!(parse_backends("vulkan").unwrap(), wgpu::Backends::VULKAN);
        assert_eq!(parse_backends(" GL , vk").unwrap(), BUILT_BACKENDS);
        assert_eq!(parse_backends("metal").unwrap(), wgpu::Backends::METAL);
        let e = parse_backends("vulkan,foo").unwrap_err().to_string();
        assert!(e.contains("WGPU_BACKEND=vulkan,foo"), "{e}");
        assert!(e.contains("unknown backend 'foo'"), "{e}");
        assert!(e.contains("unset it"), "{e}");
    }

    #[test]
    fn the_advice_names_the_variable_that_excluded_the_adapters() {
        let names = vec!["llvmpipe (LLVM 15.0.6, 256 bits)".to_string()];
        let unused = || -> Vec<String> { panic!("not needed") };
        let a = no_adapter_advice(&names, Some("H100"), None, unused);
        assert!(a.contains("WGPU_ADAPTER_NAME=H100"), "{a}");
        assert!(a.contains("unset WGPU_ADAPTER_NAME"), "{a}");
        assert!(!a.contains("apt-get"), "{a}");
        // a filter that matches: the adapters were excluded by --adapter
        let a = no_adapter_advice(&names, Some("LLVMpipe"), None, unused);
        assert!(a.contains("--adapter"), "{a}");
        assert!(!a.contains("WGPU_ADAPTER_NAME"), "{a}");

        let others = || vec!["llvmpipe (Vulkan, Cpu)".to_string()];
        let a = no_adapter_advice(&[], None, Some("metal"), others);
        assert!(a.contains("WGPU_BACKEND=metal"), "{a}");
        assert!(a.contains("no backend this build has"), "{a}");
        assert!(a.contains("llvmpipe (Vulkan, Cpu)"), "{a}");
        assert!(a.contains("Unset WGPU_BACKEND"), "{a}");
        assert!(!a.contains("apt-get"), "{a}");
        let a = no_adapter_advice(&[], Some("llvm"), Some("gl"), Vec::new);
        assert!(a.contains("WGPU_BACKEND=gl selected no adapter"), "{a}");

        let a = no_adapter_advice(&[], None, None, unused);
        assert!(a.contains("apt-get install"), "{a}");
    }
}
