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

// The most worlds side by side (World::new_batch checks it).
const MAX_WORLDS: u32 = 64u;

// The largest vertex displacement of each world's meshes, as f32 bits:
// displacements are >= 0, so their bit patterns order as the floats do (an
// integer max is exact and order-independent; workgroup memory starts
// zeroed).
var<workgroup> mesh_moved_bits: array<atomic<u32>, 64>;

// The start of step `step` of the batch, run by every thread of a workgroup
// of BEGIN_WG (the kernel declares `params`, `control` and `worlds`).
fn begin_step(lid: u32, step: u32) {
    var moved = 0.0;
    var world = 0u;
    for (var t = lid; t < params.n_triangles; t += BEGIN_WG) {
        let w = world_of_triangle(t, params);
        if (w != world) {
            atomicMax(&mesh_moved_bits[world], bitcast<u32>(moved));
            moved = 0.0;
            world = w;
        }
        let mesh = tri_mesh[t];
        let pose = mesh_pose[step * params.n_meshes + mesh];
        let tags = vec3<u32>(mesh, meshes[mesh].material, 0u);
        for (var k = 0u; k < 3u; k++) {
            let v = pose.position.xyz + quat_rotate(pose.orientation, tri_local[3u * t + k].xyz);
            tri_world[3u * t + k] = vec4<f32>(v, bitcast<f32>(tags[k]));
            moved = max(moved, length(v - tri_ref[3u * t + k].xyz));
        }
    }
    atomicMax(&mesh_moved_bits[world], bitcast<u32>(moved));
    workgroupBarrier();
    if (lid == 0u) {
        let skin = params.domain_min.w;
        let per_world = params.n_particles / WORLDS;
        var any_rebuild = false;
        var rebuilding_before = 0u;
        for (var w = 0u; w < WORLDS; w++) {
            // the largest since the last build (the test is on the running maximum)
            atomicMax(&control[w].max_mesh_disp_bits, atomicLoad(&mesh_moved_bits[w]));
            let d_p = bitcast<f32>(atomicLoad(&control[w].max_disp_bits));
            let d_m = bitcast<f32>(atomicLoad(&control[w].max_mesh_disp_bits));
            // a world stopped by an error is frozen: it rebuilds no more
            let rebuild = atomicLoad(&control[w].error_code) == 0u
                && (control[w].force_rebuild != 0u || 2.0 * d_p >= skin || d_p + d_m >= skin);
            control[w].rebuild = select(0u, 1u, rebuild);
            worlds[w].rebuild = select(0u, 1u, rebuild);
            // the scan counts only the rebuilding worlds' particles: a slot
            // from it, shifted by this, is the particle's in its own world
            worlds[w].sort_shift = w * per_world - rebuilding_before * per_world;
            if (rebuild) {
                control[w].force_rebuild = 0u;
                control[w].rebuild_count = control[w].rebuild_count + 1u;
                atomicStore(&control[w].max_disp_bits, 0u);
                atomicStore(&control[w].max_mesh_disp_bits, 0u);
                any_rebuild = true;
                rebuilding_before += 1u;
            }
        }
        let n = arrayLength(&rebuild_args_full);
        for (var k = 0u; k < n; k++) {
            rebuild_args[k] = select(0u, rebuild_args_full[k], any_rebuild);
        }
    }
}
