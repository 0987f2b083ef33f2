// The end of each step, in one workgroup: sum the workgroups' shares of each
// mesh's wrench in a fixed order (deterministic), store it in this step's slot
// of the batch's wrench series, and advance the step counters.
//
// 64 threads, not 256: CPU adapters run a workgroup's lanes as coroutines, 8
// at a time, and every barrier switches through all of them (a 256-wide tree
// cost 48 us a step on lavapipe, this one 30). Up to 64 shares, the sums are
// the same as the wider tree's, bit for bit.
#import types

const REDUCE_WG: u32 = 64u;

@group(0) @binding(10) var<storage, read> wrench_partial: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> wrench_series: array<vec4<f32>>;

var<workgroup> share_force: array<vec3<f32>, 64>;
var<workgroup> share_torque: array<vec3<f32>, 64>;

// The end of the batch's current step, run by every thread of a workgroup
// of at least REDUCE_WG (threads past it only keep the barriers company, so
// the sums are those of 64 threads whatever the width); returns the next
// step's index in the batch. The kernel declares `params`, `control` and `worlds`.
// Each world sums its own workgroups' shares (wall_list gives each world
// its own, from worlds[w].wall_group_start), lane l taking the world's
// workgroups l, l + 64, ...: the sums of the world alone.
fn end_step(lid: u32) -> u32 {
    let step = control[0].step_in_batch;
    let lane = lid < REDUCE_WG;
    let per_world = params.n_meshes / WORLDS;
    for (var w = 0u; w < WORLDS; w++) {
        // wall_forces' workgroups, the only ones with a share
        let n_groups = control[w].wall_group_count;
        let first_group = worlds[w].wall_group_start;
        for (var local_mesh = 0u; local_mesh < per_world; local_mesh++) {
            let m = w * per_world + local_mesh;
            if (lane) {
                var f = vec3<f32>(0.0);
                var t = vec3<f32>(0.0);
                for (var g = lid; g < n_groups; g += REDUCE_WG) {
                    let share = 2u * ((first_group + g) * per_world + local_mesh);
                    f += wrench_partial[share].xyz;
                    t += wrench_partial[share + 1u].xyz;
                }
                share_force[lid] = f;
                share_torque[lid] = t;
            }
            workgroupBarrier();
            for (var stride = REDUCE_WG / 2u; stride > 0u; stride = stride >> 1u) {
                if (lid < stride) {
                    share_force[lid] += share_force[lid + stride];
                    share_torque[lid] += share_torque[lid + stride];
                }
                workgroupBarrier();
            }
            if (lid == 0u) {
                wrench_series[2u * (step * params.n_meshes + m)] = vec4<f32>(share_force[0], 0.0);
                wrench_series[2u * (step * params.n_meshes + m) + 1u] = vec4<f32>(share_torque[0], 0.0);
            }
            workgroupBarrier();
        }
    }
    // every thread has read the counters before lid 0 advances them
    workgroupBarrier();
    if (lid == 0u) {
        for (var w = 0u; w < WORLDS; w++) {
            control[w].step_in_batch = step + 1u;
            control[w].step_total = control[w].step_total + 1u;
        }
    }
    return step + 1u;
}
