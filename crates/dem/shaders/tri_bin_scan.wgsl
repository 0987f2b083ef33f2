// One workgroup, at list builds: each cell's first entry in the triangle bins
// (an exclusive scan of the counts: each thread sums a contiguous block of
// cells, one thread scans the block sums), the end of the last cell after
// it, and the counts emptied for the scatter to fill again. More entries
// than the bins hold (the host bounds them from the triangles' sizes, so
// this cannot happen short of a fault) is an error, ERR_TRI_BINS.
#import types

const SCAN_WG: u32 = 256u;
override TRI_BIN_CAPACITY: u32 = 1u;

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(4) var<storage, read> worlds: array<WorldStep>;
@group(0) @binding(2) var<storage, read_write> tri_cell_fill: array<u32>;
@group(0) @binding(3) var<storage, read_write> tri_cell_start: array<u32>;

var<workgroup> block_start: array<u32, 256>;

@compute @workgroup_size(256)
fn main(@builtin(local_invocation_index) lid: u32) {
    let n = params.n_cells;
    let per = (n + SCAN_WG - 1u) / SCAN_WG;
    let begin = min(lid * per, n);
    let end = min(begin + per, n);
    var sum = 0u;
    for (var c = begin; c < end; c++) {
        sum += tri_cell_fill[c];
    }
    block_start[lid] = sum;
    workgroupBarrier();
    if (lid == 0u) {
        var total = 0u;
        for (var b = 0u; b < SCAN_WG; b++) {
            let s = block_start[b];
            block_start[b] = total;
            total += s;
        }
        tri_cell_start[n] = total;
        if (total > TRI_BIN_CAPACITY) {
            // the bins are shared: every world that built them is stopped
            for (var w = 0u; w < WORLDS; w++) {
                if (worlds[w].rebuild != 0u) {
                    atomicMax(&control[w].error_code, ERR_TRI_BINS);
                }
            }
        }
    }
    workgroupBarrier();
    var at = block_start[lid];
    for (var c = begin; c < end; c++) {
        tri_cell_start[c] = at;
        at += tri_cell_fill[c];
        tri_cell_fill[c] = 0u;
    }
}
