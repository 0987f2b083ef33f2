// One workgroup between two steps of a batch: the end of the one
// (shared/step_end_body.wgsl: the mesh wrench reduced, the counters
// advanced) and the start of the next (shared/step_begin_body.wgsl: the
// meshes placed, the rebuild decided). One dispatch instead of two: on CPU
// adapters each dispatch costs a fork and join of the driver's threads.
#import types
#import step_end_body
#import step_begin_body

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(12) var<storage, read_write> worlds: array<WorldStep>;

@compute @workgroup_size(BEGIN_WG)
fn main(@builtin(local_invocation_index) lid: u32) {
    let next = end_step(lid);
    // the counters lid 0 advanced, seen by every thread before the next step
    storageBarrier();
    begin_step(lid, next);
}
