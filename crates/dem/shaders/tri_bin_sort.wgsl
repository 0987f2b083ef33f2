// Per cell, at list builds: its binned triangles in ascending order
// (insertion sort), so a particle's candidates come in the order a search of
// every triangle would list them, on every run and every adapter.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> tri_cell_start: array<u32>;
@group(0) @binding(2) var<storage, read_write> tri_binned: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let c = linear_index(wid, nwg, lid);
    if (c >= params.n_cells) {
        return;
    }
    let start = tri_cell_start[c];
    let end = tri_cell_start[c + 1u];
    for (var a = start + 1u; a < end; a++) {
        let item = tri_binned[a];
        var b = a;
        loop {
            if (b == start) {
                break;
            }
            let prev = tri_binned[b - 1u];
            if (prev <= item) {
                break;
            }
            tri_binned[b] = prev;
            b = b - 1u;
        }
        tri_binned[b] = item;
    }
}
