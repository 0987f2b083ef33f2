//! What the adapter probes (dispatch_cost, gather_cost) share: the device
//! from the environment's adapter choice, and its name for key=value lines.

use scoop::gpu::context::{AdapterChoice, GpuContext};

/// The adapter SCOOP_ADAPTER chooses and its name with spaces as `_`; on
/// failure the error is printed and the probe exits with status 1. A wgpu
/// validation error later (a binding over the adapter's limits, say) also
/// ends the probe with status 1: the library only logs it, and a probe has
/// no logger, so it would otherwise print times of 0 for kernels that never ran.
pub fn context_or_exit() -> (GpuContext, String) {
    match AdapterChoice::from_env().and_then(GpuContext::new) {
        Ok(ctx) => {
            ctx.device.on_uncaptured_error(std::sync::Arc::new(|e| {
                eprintln!("error: wgpu: {e}");
                std::process::exit(1);
            }));
            let adapter = ctx.info.name.replace(' ', "_");
            (ctx, adapter)
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
