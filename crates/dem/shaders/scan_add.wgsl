// Add each block's scanned offset (from the level above) to its values.
#import types

const SCAN_WG: u32 = 256u;

@group(0) @binding(0) var<uniform> scan_params: ScanParams;
@group(0) @binding(1) var<storage, read_write> scan_data: array<u32>;
@group(0) @binding(2) var<storage, read> block_sums: array<u32>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let block = wid.y * nwg.x + wid.x;
    let i = block * SCAN_WG + lid;
    if (i < scan_params.count) {
        scan_data[i] = scan_data[i] + block_sums[block];
    }
}
