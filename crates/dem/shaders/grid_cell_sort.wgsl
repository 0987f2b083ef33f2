// Per cell: order the cell's particles by their original id (insertion sort;
// cells hold a handful), so the sorted order is (cell, id) on every run and
// every adapter.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cell_start: array<u32>;
@group(0) @binding(2) var<storage, read> cell_fill: array<u32>;
@group(0) @binding(3) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read_write> sorted_old: array<u32>;
@group(0) @binding(5) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let c = linear_index(wid, nwg, lid);
    if (c >= params.n_cells) {
        return;
    }
    let w = world_of_cell(c, params);
    if (worlds[w].rebuild == 0u) {
        return;
    }
    let start = cell_start[c] + worlds[w].sort_shift;
    let count = cell_fill[c];
    for (var a = 1u; a < count; a++) {
        let item = sorted_old[start + a];
        let key = ident[item].x;
        var b = a;
        loop {
            if (b == 0u) {
                break;
            }
            let prev = sorted_old[start + b - 1u];
            if (ident[prev].x <= key) {
                break;
            }
            sorted_old[start + b] = prev;
            b = b - 1u;
        }
        sorted_old[start + b] = item;
    }
}
