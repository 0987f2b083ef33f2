// Per particle (new cell order): the triangles within r + skin (brute force
// over all triangles, at list builds only). Rows: [count, triangle...]. The
// wall-contact histories are kept by original id and need no carrying.
#import types
#import contact_law

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> wall_cand: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    if (i >= params.n_particles) {
        return;
    }
    let pi = pos[i];
    let reach = pi.w + params.domain_min.w;
    let row = i * (MAX_WALL_CANDIDATES + 1u);
    var count = 0u;
    for (var t = 0u; t < params.n_triangles; t++) {
        let q = closest_point_triangle(pi.xyz, tri_world[3u * t].xyz, tri_world[3u * t + 1u].xyz,
                                       tri_world[3u * t + 2u].xyz);
        let d = pi.xyz - q;
        if (dot(d, d) < reach * reach) {
            if (count < MAX_WALL_CANDIDATES) {
                wall_cand[row + 1u + count] = t;
            }
            count++;
        }
    }
    wall_cand[row] = min(count, MAX_WALL_CANDIDATES);
    atomicMax(&control.max_wall_candidates_seen, count);
}
