// Per particle: claim a slot in its cell's range. The order inside a cell
// depends on atomic timing; grid_cell_sort makes it deterministic.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> particle_cell: array<u32>;
@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_fill: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> sorted_old: array<u32>;
@group(0) @binding(5) var<storage, read> worlds: array<WorldStep>;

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
    let key = particle_cell[i];
    let slot = cell_start[key] + worlds[w].sort_shift + atomicAdd(&cell_fill[key], 1u);
    sorted_old[slot] = i;
}
