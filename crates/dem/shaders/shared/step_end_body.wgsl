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
// step's index in the batch. The kernel declares `params` and `control`.
fn end_step(lid: u32) -> u32 {
    // wall_forces' workgroups, the only ones with a share
    let n_groups = control.wall_group_count;
    let step = control.step_in_batch;
    let lane = lid < REDUCE_WG;
    for (var m = 0u; m < params.n_meshes; m++) {
        if (lane) {
            var f = vec3<f32>(0.0);
            var t = vec3<f32>(0.0);
            for (var g = lid; g < n_groups; g += REDUCE_WG) {
                f += wrench_partial[2u * (g * params.n_meshes + m)].xyz;
                t += wrench_partial[2u * (g * params.n_meshes + m) + 1u].xyz;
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
    // every thread has read the counters before lid 0 advances them
    workgroupBarrier();
    if (lid == 0u) {
        control.step_in_batch = step + 1u;
        control.step_total = control.step_total + 1u;
    }
    return step + 1u;
}
