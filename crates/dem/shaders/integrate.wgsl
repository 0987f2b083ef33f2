// Per particle: semi-implicit Euler for translation and rotation of spheres,
// then the health checks (NaN, escape, runaway speed) and the displacement
// since the last list build.
#import types
#import rolling_load
#import periodic

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> omega: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read> load: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> ref_pos: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> worlds: array<WorldStep>;

fn not_finite(v: vec3<f32>) -> bool {
    // By bit pattern: comparisons with NaN may be folded away by compilers.
    let e = vec3<u32>(0x7f800000u);
    return any((bitcast<vec3<u32>>(v) & e) == e);
}

// Outside the domain along an axis that is not periodic (periodic ones wrap).
fn escaped(x: vec3<f32>) -> bool {
    let out = (x < params.domain_min.xyz) | (x > params.domain_max.xyz);
    let wraps = vec3<bool>(periodic_axis(0u), periodic_axis(1u), periodic_axis(2u));
    return any(out & !wraps);
}

// The workgroup's largest displacement, as f32 bits: displacements are >= 0,
// so their bit patterns order as the floats do (an integer max is exact and
// order-independent; workgroup memory starts zeroed).
var<workgroup> group_max_bits: atomic<u32>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    // After a failure the state is frozen where it failed, for the diagnosis.
    var moved = 0.0;
    // the worlds of the workgroup's first particle and of this one
    let n = params.n_particles;
    let group_world = world_of_particle(min(i - lid, max(n, 1u) - 1u), params);
    var world = group_world;
    if (i < n) {
        world = world_of_particle(i, params);
    }
    // Clump components move with their clump (clump_step).
    if (i < n && ident[i].z == NO_CLUMP && atomicLoad(&control[world].error_code) == 0u) {
        moved = advance_particle(i, world);
    }
    // The largest displacement: reduced in the workgroup first, so that one
    // atomic per workgroup (not per particle) reaches the control block. A
    // workgroup atomic and one barrier, not a tree of barriers: each barrier
    // is a switch between the lanes' coroutines on CPU adapters.
    // (a particle of the next world in a workgroup that straddles two
    // takes its own to its world's block: each world's maximum is its own)
    if (world == group_world) {
        atomicMax(&group_max_bits, bitcast<u32>(moved));
    } else {
        atomicMax(&control[world].max_disp_bits, bitcast<u32>(moved));
    }
    workgroupBarrier();
    if (lid == 0u) {
        atomicMax(&control[group_world].max_disp_bits, atomicLoad(&group_max_bits));
    }
}

// Integrate particle i; returns its displacement since the last list build.
fn advance_particle(i: u32, world: u32) -> f32 {
    let dt = params.gravity_dt.w;
    let p = pos[i];
    let v = vel[i];
    let w = omega[i];
    let base = load_base(i);
    let f = load[base];
    let t = load[base + 1u];
    let v_new = v.xyz + (f.xyz * v.w + params.gravity_dt.xyz) * dt;
    let x_new = wrap_position(p.xyz + v_new * dt, params);
    var w_new = w.xyz + t.xyz * (w.w * dt);
    // Constant-torque rolling friction brakes the spin the contacts saw,
    // relative to the partners' (rolling_load.wgsl), and at most stops it: a
    // braking torque never reverses that spin (the model otherwise chatters
    // about zero).
    let reference = rolling_reference_spin(base, f.w);
    let relative = w.xyz - reference;
    let spin = length(relative);
    if (f.w > 0.0 && spin > 0.0) {
        let axis = relative / spin;
        let along = dot(w_new - reference, axis);
        if (along > 0.0) {
            w_new += (max(along - f.w * w.w * dt, 0.0) - along) * axis;
        }
    }
    pos[i] = vec4<f32>(x_new, p.w);
    vel[i] = vec4<f32>(v_new, v.w);
    omega[i] = vec4<f32>(w_new, w.w);

    var code = 0u;
    if (not_finite(x_new) || not_finite(v_new) || not_finite(w_new)) {
        code = ERR_NAN;
    } else if (dot(v_new, v_new) > worlds[world].runaway_speed * worlds[world].runaway_speed) {
        code = ERR_RUNAWAY;
    } else if (escaped(x_new)) {
        code = ERR_ESCAPED;
    }
    if (code != 0u) {
        atomicMax(&control[world].error_code, code);
        atomicMin(&control[world].error_particle, ident[i].x);
        atomicMin(&control[world].error_step, control[world].step_total);
    }
    return length(nearest_image(x_new - ref_pos[i].xyz, params));
}
