//! What the adapter probes (dispatch_cost, gather_cost) share: the device
//! from the environment's adapter choice, and its name for key=value lines.

use scoop::gpu::context::{AdapterChoice, GpuContext};

/// The adapter SCOOP_ADAPTER chooses and its name with spaces as `_`; on
/// failure the error is printed and the probe exits with status 1.
pub fn context_or_exit() -> (GpuContext, String) {
    match AdapterChoice::from_env().and_then(GpuContext::new) {
        Ok(ctx) => {
            let adapter = ctx.info.name.replace(' ', "_");
            (ctx, adapter)
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
