// Per triangle: place the triangle at this step's mesh pose, and track how far
// any vertex has moved since the last neighbour-list build (the rebuild test).
// World triangles carry their mesh's index in w of the first vertex and its
// material in w of the second.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> mesh_pose: array<MeshPose>;
@group(0) @binding(3) var<storage, read> tri_local: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> tri_mesh: array<u32>;
@group(0) @binding(5) var<storage, read_write> tri_world: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> tri_ref: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> meshes: array<MeshInfo>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let t = linear_index(wid, nwg, lid);
    if (t >= params.n_triangles) {
        return;
    }
    let mesh = tri_mesh[t];
    let pose = mesh_pose[control.step_in_batch * params.n_meshes + mesh];
    let tags = vec3<u32>(mesh, meshes[mesh].material, 0u);
    var moved = 0.0;
    for (var k = 0u; k < 3u; k++) {
        let w = pose.position.xyz + quat_rotate(pose.orientation, tri_local[3u * t + k].xyz);
        tri_world[3u * t + k] = vec4<f32>(w, bitcast<f32>(tags[k]));
        moved = max(moved, length(w - tri_ref[3u * t + k].xyz));
    }
    // Non-negative floats order like their bit patterns, so an integer max works.
    atomicMax(&control.max_mesh_disp_bits, bitcast<u32>(moved));
}
