// One level of the exclusive prefix scan: each workgroup scans 256 values in
// place and writes its block total, which the next level scans in turn.
#import types

const SCAN_WG: u32 = 256u;

@group(0) @binding(0) var<uniform> scan_params: ScanParams;
@group(0) @binding(1) var<storage, read_write> scan_data: array<u32>;
@group(0) @binding(2) var<storage, read_write> block_sums: array<u32>;

var<workgroup> tile: array<u32, 256>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let block = wid.y * nwg.x + wid.x;
    let i = block * SCAN_WG + lid;
    var v = 0u;
    if (i < scan_params.count) {
        v = scan_data[i];
    }
    tile[lid] = v;
    workgroupBarrier();
    // Hillis-Steele inclusive scan; every thread reaches every barrier.
    for (var offset = 1u; offset < SCAN_WG; offset = offset << 1u) {
        var add = 0u;
        if (lid >= offset) {
            add = tile[lid - offset];
        }
        workgroupBarrier();
        tile[lid] = tile[lid] + add;
        workgroupBarrier();
    }
    if (i < scan_params.count) {
        scan_data[i] = tile[lid] - v;
    }
    if (lid == SCAN_WG - 1u) {
        block_sums[block] = tile[lid];
    }
}
