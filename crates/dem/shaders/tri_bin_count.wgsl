// Per triangle, at list builds: count it into each cell it is binned into
// (shared/tri_bins.wgsl; integer atomics, exact in any order).
#import types
#import tri_bins

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> tri_cell_fill: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let t = linear_index(wid, nwg, lid);
    if (t >= params.n_triangles) {
        return;
    }
    let world = world_of_triangle(t, params);
    if (worlds[world].rebuild == 0u) {
        return;
    }
    let first_cell = world_first_cell(world, params);
    let a = tri_world[3u * t].xyz;
    let b = tri_world[3u * t + 1u].xyz;
    let c = tri_world[3u * t + 2u].xyz;
    let box = tri_cell_box(a, b, c, params);
    for (var k = 0u; k < box_size(box); k++) {
        let key = binned_cell(box, k, a, b, c, params);
        if (key != NOT_BINNED) {
            atomicAdd(&tri_cell_fill[first_cell + key], 1u);
        }
    }
}
