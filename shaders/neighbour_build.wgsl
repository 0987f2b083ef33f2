// Per particle (new cell order): list every particle within r_i + r_j + skin
// from the 27 surrounding cells, carrying each pair's contact history over
// from the old list (matched through new_of_old). List rows: [count, j...],
// a set IN_CONTACT bit on j means the pair touched on the last step. Two
// components of one clump never interact: they are one rigid body.
#import types
#import grid

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> cell_start: array<u32>;
@group(0) @binding(4) var<storage, read> cell_fill: array<u32>;
@group(0) @binding(5) var<storage, read> sorted_old: array<u32>;
@group(0) @binding(6) var<storage, read> new_of_old: array<u32>;
@group(0) @binding(7) var<storage, read> nbr_list: array<u32>;
@group(0) @binding(8) var<storage, read> nbr_hist: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> nbr_list_scratch: array<u32>;
@group(0) @binding(10) var<storage, read_write> nbr_hist_scratch: array<vec4<f32>>;
// ident.z: the clump a particle belongs to (NO_CLUMP for a free sphere)
@group(0) @binding(11) var<storage, read> ident: array<vec4<u32>>;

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
    let old_i = sorted_old[i];
    let old_row = old_i * (k_max + 1u);
    let old_count = nbr_list[old_row];
    let pi = pos[i];
    let clump_i = ident[i].z;
    let skin = params.domain_min.w;
    let c = cell_coord(pi.xyz, params);
    let dims = vec3<i32>(params.grid_dims.xyz);
    var count = 0u;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let cc = c + vec3<i32>(dx, dy, dz);
                if (any(cc < vec3<i32>(0)) || any(cc >= dims)) {
                    continue;
                }
                let cell = cell_index(cc, params);
                let start = cell_start[cell];
                let end = start + cell_fill[cell];
                for (var j = start; j < end; j++) {
                    if (j == i || (clump_i != NO_CLUMP && ident[j].z == clump_i)) {
                        continue;
                    }
                    let pj = pos[j];
                    let d = pi.xyz - pj.xyz;
                    let reach = pi.w + pj.w + skin;
                    if (dot(d, d) >= reach * reach) {
                        continue;
                    }
                    if (count < k_max) {
                        var entry = j;
                        let e = i * k_max + count;
                        for (var h = 0u; h < hw; h++) {
                            nbr_hist_scratch[e * hw + h] = vec4<f32>(0.0);
                        }
                        for (var q = 0u; q < old_count; q++) {
                            let raw = nbr_list[old_row + 1u + q];
                            if ((raw & IN_CONTACT) != 0u && new_of_old[raw & INDEX_MASK] == j) {
                                entry = j | IN_CONTACT;
                                let oe = old_i * k_max + q;
                                for (var h = 0u; h < hw; h++) {
                                    nbr_hist_scratch[e * hw + h] = nbr_hist[oe * hw + h];
                                }
                                break;
                            }
                        }
                        nbr_list_scratch[row + 1u + count] = entry;
                    }
                    count++;
                }
            }
        }
    }
    nbr_list_scratch[row] = min(count, k_max);
    atomicMax(&control.max_neighbours_seen, count);
}
