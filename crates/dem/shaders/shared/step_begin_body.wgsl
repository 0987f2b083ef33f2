// The start of each step, in one workgroup: place every mesh triangle at this
// step's pose (tracking how far any vertex has moved since the last list
// build), then decide whether this step rebuilds the neighbour lists and write
// the indirect dispatch arguments of every rebuild kernel (the full sizes, or
// zero), so that the decision never needs the host.
//
// One kernel, not two: on CPU adapters each dispatch costs a fork and join of
// the driver's threads (about 20 us on two cores), more than this work. A
// workgroup loops over the triangles: BEGIN_WG threads, set per adapter when
// the pipeline is built (256 on GPUs, so that a mesh of thousands of
// triangles takes a few passes; 64 on CPU adapters, whose workgroup lanes
// run as coroutines, 8 at a time, each through the whole loop).
//
// Lists hold every pair closer than the skin at the last build. Two particles
// that each moved d approach by at most 2d; a particle and a mesh by d + d_mesh.
// World triangles carry their mesh's index in w of the first vertex and its
// material in w of the second.
#import types

override BEGIN_WG: u32 = 64u;

@group(0) @binding(2) var<storage, read> mesh_pose: array<MeshPose>;
@group(0) @binding(3) var<storage, read> tri_local: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> tri_mesh: array<u32>;
@group(0) @binding(5) var<storage, read_write> tri_world: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> tri_ref: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> meshes: array<MeshInfo>;
@group(0) @binding(8) var<storage, read> rebuild_args_full: array<u32>;
@group(0) @binding(9) var<storage, read_write> rebuild_args: array<u32>;

// The largest vertex displacement, as f32 bits: displacements are >= 0, so
// their bit patterns order as the floats do (an integer max is exact and
// order-independent; workgroup memory starts zeroed).
var<workgroup> mesh_moved_bits: atomic<u32>;

// The start of step `step` of the batch, run by every thread of a workgroup
// of BEGIN_WG (the kernel declares `params` and `control`).
fn begin_step(lid: u32, step: u32) {
    var moved = 0.0;
    for (var t = lid; t < params.n_triangles; t += BEGIN_WG) {
        let mesh = tri_mesh[t];
        let pose = mesh_pose[step * params.n_meshes + mesh];
        let tags = vec3<u32>(mesh, meshes[mesh].material, 0u);
        for (var k = 0u; k < 3u; k++) {
            let w = pose.position.xyz + quat_rotate(pose.orientation, tri_local[3u * t + k].xyz);
            tri_world[3u * t + k] = vec4<f32>(w, bitcast<f32>(tags[k]));
            moved = max(moved, length(w - tri_ref[3u * t + k].xyz));
        }
    }
    atomicMax(&mesh_moved_bits, bitcast<u32>(moved));
    workgroupBarrier();
    if (lid == 0u) {
        // the largest since the last build (the test is on the running maximum)
        atomicMax(&control.max_mesh_disp_bits, atomicLoad(&mesh_moved_bits));
        let skin = params.domain_min.w;
        let d_p = bitcast<f32>(atomicLoad(&control.max_disp_bits));
        let d_m = bitcast<f32>(atomicLoad(&control.max_mesh_disp_bits));
        let rebuild = control.force_rebuild != 0u || 2.0 * d_p >= skin || d_p + d_m >= skin;
        control.rebuild = select(0u, 1u, rebuild);
        if (rebuild) {
            control.force_rebuild = 0u;
            control.rebuild_count = control.rebuild_count + 1u;
            atomicStore(&control.max_disp_bits, 0u);
            atomicStore(&control.max_mesh_disp_bits, 0u);
        }
        let n = arrayLength(&rebuild_args_full);
        for (var k = 0u; k < n; k++) {
            rebuild_args[k] = select(0u, rebuild_args_full[k], rebuild);
        }
    }
}
