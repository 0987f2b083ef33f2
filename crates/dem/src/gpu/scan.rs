//! Multi-level exclusive prefix scan of a u32 buffer (block scans of 256,
//! then the block sums, recursively, then the offsets added back down).

use super::buffers::{storage_zeroed, uniform_init};
use super::kernel::Kernels;
use super::types::{SCAN_WG, ScanParams, dispatch_dims};
use crate::error::EngineError;

pub struct PrefixScan {
    /// element count of each level; level 0 is the scanned buffer itself
    counts: Vec<u32>,
    _sums: Vec<wgpu::Buffer>,
    _params: Vec<wgpu::Buffer>,
    blocks: Vec<wgpu::BindGroup>,
    adds: Vec<wgpu::BindGroup>,
}

impl PrefixScan {
    pub fn new(
        device: &wgpu::Device,
        kernels: &Kernels,
        data: &wgpu::Buffer,
        count: u32,
    ) -> Result<Self, EngineError> {
        let mut counts = vec![count.max(1)];
        loop {
            let next = counts.last().copied().unwrap_or(1).div_ceil(SCAN_WG);
            counts.push(next);
            if next <= 1 {
                break;
            }
        }
        // counts = [n, ceil(n/256), ..., 1]: one scan per level except the last
        let sums: Vec<wgpu::Buffer> = counts[1..]
            .iter()
            .map(|&c| storage_zeroed(device, "scoop.scan_sums", 4 * u64::from(c)))
            .collect();
        let params: Vec<wgpu::Buffer> = counts[..counts.len() - 1]
            .iter()
            .map(|&c| {
                uniform_init(
                    device,
                    "scoop.scan_params",
                    &ScanParams {
                        count: c,
                        ..Default::default()
                    },
                )
            })
            .collect();
        let level_buf = |l: usize| if l == 0 { data } else { &sums[l - 1] };
        let scan_blocks = kernels.get("scan_blocks");
        let scan_add = kernels.get("scan_add");
        let mut blocks = Vec::new();
        let mut adds = Vec::new();
        for l in 0..params.len() {
            let lookup = |name: &str| match name {
                "scan_params" => Some(&params[l]),
                "scan_data" => Some(level_buf(l)),
                "block_sums" => Some(&sums[l]),
                _ => None,
            };
            blocks.push(scan_blocks.bind(device, lookup)?);
            adds.push(scan_add.bind(device, lookup)?);
        }
        Ok(Self {
            counts,
            _sums: sums,
            _params: params,
            blocks,
            adds,
        })
    }

    /// Workgroup count of each scanned level.
    pub fn level_groups(&self) -> Vec<u32> {
        self.counts[..self.counts.len() - 1]
            .iter()
            .map(|c| c.div_ceil(SCAN_WG))
            .collect()
    }

    /// Encode the scan; `dispatch(pass, level)` issues the level's workgroups
    /// (directly, or indirectly from a rebuild argument slot).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass,
        kernels: &Kernels,
        mut dispatch: impl FnMut(&mut wgpu::ComputePass, usize),
    ) {
        pass.set_pipeline(&kernels.get("scan_blocks").pipeline);
        for (l, bg) in self.blocks.iter().enumerate() {
            pass.set_bind_group(0, bg, &[]);
            dispatch(pass, l);
        }
        pass.set_pipeline(&kernels.get("scan_add").pipeline);
        for l in (0..self.adds.len().saturating_sub(1)).rev() {
            pass.set_bind_group(0, &self.adds[l], &[]);
            dispatch(pass, l);
        }
    }

    /// Encode with direct dispatches.
    pub fn encode_direct(&self, pass: &mut wgpu::ComputePass, kernels: &Kernels) {
        let groups = self.level_groups();
        self.encode(pass, kernels, |pass, l| {
            let [x, y, z] = dispatch_dims(groups[l]);
            pass.dispatch_workgroups(x, y, z);
        });
    }
}

/// Exclusive prefix scan of `values` on the GPU (for tests and tools).
pub fn scan_exclusive(
    ctx: &super::GpuContext,
    kernels: &Kernels,
    values: &[u32],
) -> Result<Vec<u32>, EngineError> {
    let data = super::buffers::storage_init(
        &ctx.device,
        "scoop.scan_test",
        values,
        wgpu::BufferUsages::empty(),
    );
    let scan = PrefixScan::new(&ctx.device, kernels, &data, values.len() as u32)?;
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        scan.encode_direct(&mut pass, kernels);
    }
    ctx.queue.submit([encoder.finish()]);
    super::buffers::read_back(&ctx.device, &ctx.queue, &data, values.len())
}
