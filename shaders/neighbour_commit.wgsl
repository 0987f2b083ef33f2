// Per particle: the new lists and carried histories replace the old ones.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> nbr_list_scratch: array<u32>;
@group(0) @binding(2) var<storage, read> nbr_hist_scratch: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> wall_hist_scratch: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> nbr_list: array<u32>;
@group(0) @binding(5) var<storage, read_write> nbr_hist: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> wall_hist: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> wall_mask_scratch: array<u32>;
@group(0) @binding(8) var<storage, read_write> wall_mask: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    if (i >= params.n_particles) {
        return;
    }
    let k_max = params.max_neighbours;
    let hw = params.history_width;
    let row = i * (k_max + 1u);
    let count = nbr_list_scratch[row];
    nbr_list[row] = count;
    for (var k = 0u; k < count; k++) {
        nbr_list[row + 1u + k] = nbr_list_scratch[row + 1u + k];
        for (var h = 0u; h < hw; h++) {
            let e = (i * k_max + k) * hw + h;
            nbr_hist[e] = nbr_hist_scratch[e];
        }
    }
    wall_mask[i] = wall_mask_scratch[i];
    let ws = WALL_SLOTS * hw;
    for (var s = 0u; s < ws; s++) {
        wall_hist[i * ws + s] = wall_hist_scratch[i * ws + s];
    }
}
