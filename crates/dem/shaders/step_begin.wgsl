// One workgroup, at the start of a batch's first step (the steps after it
// begin in step_turn): shared/step_begin_body.wgsl.
#import types
#import step_begin_body

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;

@compute @workgroup_size(BEGIN_WG)
fn main(@builtin(local_invocation_index) lid: u32) {
    begin_step(lid, control.step_in_batch);
}
