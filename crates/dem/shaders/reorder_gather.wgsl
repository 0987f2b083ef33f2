// Per new index: gather the particle state into cell order (scratch copies).
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> sorted_old: array<u32>;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read_write> pos_scratch: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> vel_scratch: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> omega_scratch: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> ident_scratch: array<vec4<u32>>;
@group(0) @binding(10) var<storage, read> worlds: array<WorldStep>;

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
    let old = sorted_old[k];
    pos_scratch[k] = pos[old];
    vel_scratch[k] = vel[old];
    omega_scratch[k] = omega[old];
    ident_scratch[k] = ident[old];
}
