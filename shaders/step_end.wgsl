// One workgroup, at the end of each step: sum the workgroups' shares of each
// mesh's wrench in a fixed order (deterministic), store it in this step's slot
// of the batch's wrench series, and advance the step counters.
//
// 64 threads, not 256: CPU adapters run a workgroup's lanes as coroutines, 8
// at a time, and every barrier switches through all of them (a 256-wide tree
// cost 48 us a step on lavapipe, this one 30). Up to 64 shares, the sums are
// the same as the wider tree's, bit for bit.
#import types

const REDUCE_WG: u32 = 64u;

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> wrench_partial: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> wrench_series: array<vec4<f32>>;

var<workgroup> share_force: array<vec3<f32>, 64>;
var<workgroup> share_torque: array<vec3<f32>, 64>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) lid: u32) {
    // wall_forces' workgroups, the only ones with a share
    let n_groups = control.wall_group_count;
    let step = control.step_in_batch;
    for (var m = 0u; m < params.n_meshes; m++) {
        var f = vec3<f32>(0.0);
        var t = vec3<f32>(0.0);
        for (var g = lid; g < n_groups; g += REDUCE_WG) {
            f += wrench_partial[2u * (g * params.n_meshes + m)].xyz;
            t += wrench_partial[2u * (g * params.n_meshes + m) + 1u].xyz;
        }
        share_force[lid] = f;
        share_torque[lid] = t;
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
    if (lid == 0u) {
        control.step_in_batch = step + 1u;
        control.step_total = control.step_total + 1u;
    }
}
