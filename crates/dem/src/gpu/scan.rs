//! Multi-level exclusive prefix scan of a u32 buffer (block scans of 256,
//! then the block sums, recursively, then the offsets added back down).

use super::buffers::{storage_zeroed, uniform_init};
use super::kernel::Kernels;
use super::types::{SCAN_WG, ScanParams, dispatch_dims};
use crate::error::EngineError;

/// The scan's kernels. They bind the scan's own buffers, level by level,
/// not a world's.
pub const KERNELS: [&str; 2] = [SCAN_BLOCKS, SCAN_ADD];
pub const SCAN_BLOCKS: &str = "scan_blocks";
pub const SCAN_ADD: &str = "scan_add";

/// The scan kernels' bindings, by their WGSL names.
pub const SCAN_PARAMS: &str = "scan_params";
pub const SCAN_DATA: &str = "scan_data";
pub const BLOCK_SUMS: &str = "block_sums";
pub const BINDINGS: [&str; 3] = [SCAN_PARAMS, SCAN_DATA, BLOCK_SUMS];

/// The element count of each level, `[n, ceil(n/256), ..., 1]`: one scan per
/// level except the last; level 0 is the scanned buffer itself.
fn level_counts(count: u32) -> Vec<u32> {
    let mut counts = vec![count.max(1)];
    loop {
        let next = counts.last().copied().unwrap_or(1).div_ceil(SCAN_WG);
        counts.push(next);
        if next <= 1 {
            break;
        }
    }
    counts
}

fn groups_of(counts: &[u32]) -> Vec<u32> {
    counts[..counts.len() - 1]
        .iter()
        .map(|c| c.div_ceil(SCAN_WG))
        .collect()
}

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
        let counts = level_counts(count);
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
        let scan_blocks = kernels.get(SCAN_BLOCKS);
        let scan_add = kernels.get(SCAN_ADD);
        let mut blocks = Vec::new();
        let mut adds = Vec::new();
        for l in 0..params.len() {
            let lookup = |name: &str| match name {
                SCAN_PARAMS => Some(&params[l]),
                SCAN_DATA => Some(level_buf(l)),
                BLOCK_SUMS => Some(&sums[l]),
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
        groups_of(&self.counts)
    }

    /// Workgroup count of each scanned level of a scan of `count` elements
    /// (the [`PrefixScan::level_groups`] of one built for them).
    pub fn level_groups_of(count: u32) -> Vec<u32> {
        groups_of(&level_counts(count))
    }

    /// Encode the scan; `dispatch(pass, level)` issues the level's workgroups
    /// (directly, or indirectly from a rebuild argument slot).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass,
        kernels: &Kernels,
        mut dispatch: impl FnMut(&mut wgpu::ComputePass, usize),
    ) {
        pass.set_pipeline(&kernels.get(SCAN_BLOCKS).pipeline);
        for (l, bg) in self.blocks.iter().enumerate() {
            pass.set_bind_group(0, bg, &[]);
            dispatch(pass, l);
        }
        pass.set_pipeline(&kernels.get(SCAN_ADD).pipeline);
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
