// One workgroup, at the start of a batch's first step (the steps after it
// begin in step_turn): shared/step_begin_body.wgsl.
#import types
#import step_begin_body

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(12) var<storage, read_write> worlds: array<WorldStep>;

@compute @workgroup_size(BEGIN_WG)
fn main(@builtin(local_invocation_index) lid: u32) {
    begin_step(lid, control[0].step_in_batch);
}
