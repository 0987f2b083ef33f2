// Per new index: the cell-ordered state becomes the state; remember the
// positions of this build for the rebuild test, and where each particle went.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> pos_scratch: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> vel_scratch: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> omega_scratch: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> ident_scratch: array<vec4<u32>>;
@group(0) @binding(5) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> omega: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> ident: array<vec4<u32>>;
@group(0) @binding(9) var<storage, read_write> ref_pos: array<vec4<f32>>;
// per original id: its slot, for the clumps to find their components
@group(0) @binding(10) var<storage, read_write> slot_of: array<u32>;
@group(0) @binding(11) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let k = linear_index(wid, nwg, lid);
    if (k >= params.n_particles) {
        return;
    }
    if (worlds[world_of_particle(k, params)].rebuild == 0u) {
        return;
    }
    pos[k] = pos_scratch[k];
    vel[k] = vel_scratch[k];
    omega[k] = omega_scratch[k];
    ident[k] = ident_scratch[k];
    ref_pos[k] = pos_scratch[k];
    slot_of[ident_scratch[k].x] = k;
}
