// One thread: decide whether this step rebuilds the neighbour lists, and write
// the indirect dispatch arguments of every rebuild kernel (the full sizes, or
// zero), so that the decision never needs the host.
//
// Lists hold every pair closer than the skin at the last build. Two particles
// that each moved d approach by at most 2d; a particle and a mesh by d + d_mesh.
#import types

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> rebuild_args_full: array<u32>;
@group(0) @binding(3) var<storage, read_write> rebuild_args: array<u32>;

@compute @workgroup_size(1)
fn main() {
    let skin = params.domain_min.w;
    let d_p = bitcast<f32>(atomicLoad(&control.max_disp_bits));
    let d_m = bitcast<f32>(atomicLoad(&control.max_mesh_disp_bits));
    let rebuild = control.force_rebuild != 0u || 2.0 * d_p >= skin || d_p + d_m >= skin;
    control.rebuild = select(0u, 1u, rebuild);
    if (rebuild) {
        control.force_rebuild = 0u;
        control.rebuild_count = control.rebuild_count + 1u;
        atomicStore(&control.max_disp_bits, 0u);
        atomicStore(&control.max_mesh_disp_bits, 0u);
    }
    let n = arrayLength(&rebuild_args_full);
    for (var k = 0u; k < n; k++) {
        rebuild_args[k] = select(0u, rebuild_args_full[k], rebuild);
    }
}
