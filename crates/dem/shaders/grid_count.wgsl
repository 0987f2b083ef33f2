// Per particle: its cell, and a count of particles per cell (integer atomics;
// counts are exact whatever the order).
#import types
#import grid

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> particle_cell: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_start: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    if (i >= params.n_particles) {
        return;
    }
    let w = world_of_particle(i, params);
    if (worlds[w].rebuild == 0u) {
        return;
    }
    let key = world_first_cell(w, params) + cell_index(cell_coord(pos[i].xyz, params), params);
    particle_cell[i] = key;
    atomicAdd(&cell_start[key], 1u);
}
