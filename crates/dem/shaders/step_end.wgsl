// One workgroup, at the end of a batch's last step (the steps before it end
// in step_turn): shared/step_end_body.wgsl.
#import types
#import step_end_body

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(12) var<storage, read_write> worlds: array<WorldStep>;

@compute @workgroup_size(REDUCE_WG)
fn main(@builtin(local_invocation_index) lid: u32) {
    end_step(lid);
}
