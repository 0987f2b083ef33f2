// At a neighbour-list build: remember where each triangle was.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> tri_ref: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let t = linear_index(wid, nwg, lid);
    if (t >= params.n_triangles || worlds[world_of_triangle(t, params)].rebuild == 0u) {
        return;
    }
    for (var k = 0u; k < 3u; k++) {
        tri_ref[3u * t + k] = tri_world[3u * t + k];
    }
}
