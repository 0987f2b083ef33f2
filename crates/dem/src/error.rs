//! The engine's errors. Each says what went wrong, with the numbers, and
//! what to do about it; none knows of scene files.

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("no {wanted} GPU adapter found (adapters seen: {seen}). {advice}")]
    NoAdapter {
        wanted: String,
        seen: String,
        /// what to do: unset or correct WGPU_BACKEND or WGPU_ADAPTER_NAME
        /// when they excluded the adapters, install Mesa when there are none,
        /// or choose another kind with --adapter
        advice: String,
    },
    #[error(
        "WGPU_BACKEND={value}: unknown backend '{name}' (wgpu knows vulkan, gl, metal, dx12, webgpu, \
         noop; Scoop is built with vulkan and gl): set WGPU_BACKEND=vulkan or gl, or unset it"
    )]
    UnknownBackend { value: String, name: String },
    #[error(
        "adapter '{adapter}' cannot run Scoop: {what} (needed {needed}, adapter allows {available})"
    )]
    MissingLimits {
        adapter: String,
        what: String,
        needed: u64,
        available: u64,
    },
    #[error(
        "adapter '{adapter}' is too small for this scene: buffer '{buffer}' needs {bytes} bytes but one binding may hold at most {limit}; {advice}"
    )]
    SceneTooLarge {
        adapter: String,
        buffer: String,
        bytes: u64,
        limit: u64,
        /// what to change, with the largest particle count that would fit
        advice: String,
    },
    #[error("could not open a device on '{adapter}': {message}")]
    Device { adapter: String, message: String },
    #[error("shader {name}: {message}")]
    Shader { name: String, message: String },
    #[error("kernel {kernel}: no buffer bound to its global '{name}' (an engine bug)")]
    Binding { kernel: String, name: String },
    #[error("GPU error: {0}")]
    Gpu(String),
    #[error("invalid setup: {0}")]
    Invalid(String),
    #[error(
        "time step {dt_s:.3e} s cannot resolve the contacts: {reason}. Use time.dt_s <= {suggested_s:.3e} s \
         (or time.rayleigh_fraction <= {suggested_fraction:.3})"
    )]
    TimeStep {
        dt_s: f64,
        reason: String,
        suggested_s: f64,
        suggested_fraction: f64,
    },
    #[error("{0}")]
    Diverged(Box<crate::engine::Diagnosis>),
    #[error(
        "neighbour list overflow: a particle had {seen} neighbours within the skin but neighbour.max_neighbours is \
         {capacity}; raise neighbour.max_neighbours (or lower neighbour.skin_fraction)"
    )]
    NeighbourOverflow { seen: u32, capacity: u32 },
    #[error(
        "wall candidate overflow: a particle was near {seen} triangles but at most {capacity} are kept; use a \
         coarser mesh (triangles larger than the particles) or a smaller neighbour.skin_fraction"
    )]
    WallCandidateOverflow { seen: u32, capacity: u32 },
}
