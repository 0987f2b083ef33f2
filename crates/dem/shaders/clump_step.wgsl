// Per clump: gather the contact forces and torques of the clump's component
// spheres (in a fixed order: deterministic, no float atomics), advance the
// rigid body one step, and place the components again (position, velocity,
// spin) from the new pose. The CPU twin is `scoop::clump::RigidBody::step`.
//
// Translation is symplectic Euler, as for spheres. Rotation: the torque
// impulse is added to the angular momentum, then the free rotor is advanced
// with the NO_SQUISH splitting R3(dt/2) R2(dt/2) R1(dt) R2(dt/2) R3(dt/2),
// each an exact rotation about one principal axis, so the quaternion stays
// unit (renormalised against rounding) and the world angular momentum of a
// free clump is conserved. Constant-torque rolling friction then brakes the
// spin the contacts saw (relative to the partners': rolling_load.wgsl), and
// at most stops it, as for spheres.
#import types
#import rolling_load

@group(0) @binding(0) var<uniform> params: SimParams;
// (one world's: World::new_batch refuses clumps)
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
// first component (original id), component count
@group(0) @binding(2) var<storage, read> clump_info: array<vec4<u32>>;
// principal moments of inertia (xyz), mass (w)
@group(0) @binding(3) var<storage, read> clump_mass: array<vec4<f32>>;
// per original particle id: the component's centre in the body frame (xyz)
@group(0) @binding(4) var<storage, read> body_offset: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> clump_pos: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> clump_vel: array<vec4<f32>>;
// body -> world rotation (x, y, z, w)
@group(0) @binding(7) var<storage, read_write> clump_quat: array<vec4<f32>>;
// angular momentum in the body frame (kept, not the angular velocity: the
// round trip Pi -> w -> Pi through f32 moments would scale it every step)
@group(0) @binding(8) var<storage, read_write> clump_momentum: array<vec4<f32>>;
// per original particle id: its slot in the particle arrays
@group(0) @binding(9) var<storage, read> slot_of: array<u32>;
@group(0) @binding(10) var<storage, read> load: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> omega: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read> ref_pos: array<vec4<f32>>;

fn not_finite(v: vec3<f32>) -> bool {
    let e = vec3<u32>(0x7f800000u);
    return any((bitcast<vec3<u32>>(v) & e) == e);
}

fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

fn quat_conj(q: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(-q.xyz, q.w);
}

struct Rotor {
    q: vec4<f32>,
    // angular momentum in the body frame
    pi: vec3<f32>,
}

// Exact flow of Pi_k^2 / 2 I_k for time tau: the body turns by
// phi = tau Pi_k / I_k about its axis k, and Pi turns the other way.
fn rotate_about(k: u32, tau: f32, r: Rotor, inv_i: vec3<f32>) -> Rotor {
    let phi = tau * r.pi[k] * inv_i[k];
    // cos and sin renormalised: a CPU adapter's approximate sin and cos
    // would otherwise scale |Pi| a little every step (an energy drift).
    let cs = normalize(vec2<f32>(cos(phi), sin(phi)));
    let c = cs.x;
    let s = cs.y;
    let a = (k + 1u) % 3u;
    let b = (k + 2u) % 3u;
    var pi = r.pi;
    pi[a] = c * r.pi[a] + s * r.pi[b];
    pi[b] = -s * r.pi[a] + c * r.pi[b];
    var half = vec4<f32>(0.0, 0.0, 0.0, cos(0.5 * phi));
    half[k] = sin(0.5 * phi);
    return Rotor(quat_mul(r.q, half), pi);
}

var<workgroup> group_max: array<f32, 64>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let c = linear_index(wid, nwg, lid);
    var moved = 0.0;
    if (c < params.clumps.x && atomicLoad(&control[0].error_code) == 0u) {
        moved = advance_clump(c);
    }
    group_max[lid] = moved;
    workgroupBarrier();
    for (var stride = 32u; stride > 0u; stride = stride >> 1u) {
        if (lid < stride) {
            group_max[lid] = max(group_max[lid], group_max[lid + stride]);
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        atomicMax(&control[0].max_disp_bits, bitcast<u32>(group_max[0]));
    }
}

// Advance clump c; returns the largest displacement of its components since
// the last list build.
fn advance_clump(c: u32) -> f32 {
    let info = clump_info[c];
    let first = info.x;
    let count = info.y;
    // A clump still to be poured is not there yet.
    if (first + count > params.n_particles) {
        return 0.0;
    }
    let dt = params.gravity_dt.w;
    let x = clump_pos[c].xyz;
    let v = clump_vel[c].xyz;
    let q = clump_quat[c];
    let inertia = clump_mass[c].xyz;
    let w_body = clump_momentum[c].xyz / inertia;
    let mass = clump_mass[c].w;

    // Gather, in component order.
    var force = vec3<f32>(0.0);
    var torque = vec3<f32>(0.0);
    var braking = 0.0;
    var partner_spin = vec3<f32>(0.0);
    for (var k = 0u; k < count; k++) {
        let s = slot_of[first + k];
        let base = load_base(s);
        let f = load[base];
        let t = load[base + 1u];
        force += f.xyz;
        torque += t.xyz + cross(pos[s].xyz - x, f.xyz);
        braking += f.w;
        if (RELATIVE_SPIN) {
            partner_spin += load[base + 2u].xyz;
        }
    }

    let v_new = v + (force / mass + params.gravity_dt.xyz) * dt;
    let x_new = x + v_new * dt;
    let inv_i = 1.0 / inertia;
    var r = Rotor(q, clump_momentum[c].xyz + quat_rotate(quat_conj(q), torque * dt));
    let h = 0.5 * dt;
    // The free flow turns Pi in the body frame and keeps its length (the
    // world angular momentum); restoring the length after the five turns
    // removes the f32 rounding they add, as normalising does for q.
    let pi_length = length(r.pi);
    r = rotate_about(2u, h, r, inv_i);
    r = rotate_about(1u, h, r, inv_i);
    r = rotate_about(0u, dt, r, inv_i);
    r = rotate_about(1u, h, r, inv_i);
    r = rotate_about(2u, h, r, inv_i);
    let q_new = normalize(r.q);
    var pi_new = r.pi;
    if (pi_length > 0.0) {
        pi_new *= pi_length / length(r.pi);
    }
    var w_new = pi_new / inertia;
    // Rolling friction: brake along the spin axis the contacts saw (relative
    // to the partners' mean spin, see rolling_load.wgsl), by the summed
    // braking torque over the moment of inertia about that axis. In the body
    // frame: the old one for the spin the contacts saw, the new one after.
    var ref_old = vec3<f32>(0.0);
    var ref_new = vec3<f32>(0.0);
    if (RELATIVE_SPIN && braking > 0.0) {
        let reference = partner_spin / braking;
        ref_old = quat_rotate(quat_conj(q), reference);
        ref_new = quat_rotate(quat_conj(q_new), reference);
    }
    let relative = w_body - ref_old;
    let spin = length(relative);
    if (braking > 0.0 && spin > 0.0) {
        let axis = relative / spin;
        let along = dot(w_new - ref_new, axis);
        if (along > 0.0) {
            let i_axis = dot(inertia * axis, axis);
            w_new += (max(along - braking * dt / i_axis, 0.0) - along) * axis;
            pi_new = inertia * w_new;
        }
    }
    clump_pos[c] = vec4<f32>(x_new, 0.0);
    clump_vel[c] = vec4<f32>(v_new, 0.0);
    clump_quat[c] = q_new;
    clump_momentum[c] = vec4<f32>(pi_new, 0.0);

    // Place the components.
    let w_world = quat_rotate(q_new, w_new);
    var moved = 0.0;
    for (var k = 0u; k < count; k++) {
        let s = slot_of[first + k];
        let arm = quat_rotate(q_new, body_offset[first + k].xyz);
        let p = x_new + arm;
        pos[s] = vec4<f32>(p, pos[s].w);
        vel[s] = vec4<f32>(v_new + cross(w_world, arm), vel[s].w);
        omega[s] = vec4<f32>(w_world, omega[s].w);
        moved = max(moved, length(p - ref_pos[s].xyz));
    }

    var code = 0u;
    if (not_finite(x_new) || not_finite(v_new) || not_finite(w_new) || not_finite(q_new.xyz)) {
        code = ERR_NAN;
    } else if (dot(v_new, v_new) > params.domain_max.w * params.domain_max.w) {
        code = ERR_RUNAWAY;
    } else if (any(x_new < params.domain_min.xyz) || any(x_new > params.domain_max.xyz)) {
        code = ERR_ESCAPED;
    }
    if (code != 0u) {
        atomicMax(&control[0].error_code, code);
        atomicMin(&control[0].error_particle, first);
        atomicMin(&control[0].error_step, control[0].step_total);
    }
    return moved;
}
