// Per particle near a wall, after contact_forces: the force and torque of its
// wall contacts (planes and candidate triangles) added to its load, and each
// workgroup's share of the force and torque on each mesh, reduced in workgroup
// memory (no float atomics). It runs only over the particles that wall_list
// listed at the last list build, so the particles inside a pile cost nothing
// here: CPU adapters would otherwise run all of this under a lane mask for
// every particle.
//
// load: force, torque and constant-torque rolling braking (rolling_load.wgsl)
#import types
#import contact_law
#import rolling_load
#import periodic

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read> pairs: array<PairParams>;
@group(0) @binding(7) var<storage, read> planes: array<Plane>;
@group(0) @binding(8) var<storage, read> mesh_pose: array<MeshPose>;
@group(0) @binding(9) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> wall_cand: array<u32>;
// per original id: WALL_SLOTS x history_width vec4s
@group(0) @binding(11) var<storage, read_write> wall_hist: array<vec4<f32>>;
// per original id: y holds the occupied wall slots (x is contact_forces')
@group(0) @binding(12) var<storage, read_write> slot_mask: array<vec2<u32>>;
@group(0) @binding(13) var<storage, read_write> load: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> wrench_partial: array<vec4<f32>>;
// the particles near a wall, ascending; control.wall_particle_count of them
@group(0) @binding(15) var<storage, read> wall_particles: array<u32>;
// per particle and step: its candidate triangles that touch, in candidate
// order (a row as long as a candidate row), then only the distinct contacts among
// them, so that the masks below cover a few contacts however many
// candidates, and touching triangles, a fine mesh gives
@group(0) @binding(16) var<storage, read_write> wall_touching: array<u32>;
@group(0) @binding(17) var<storage, read> worlds: array<WorldStep>;

// The rolling model, specialised when the pipeline is built (see contact_forces).
override EPSD: bool = false;

var<workgroup> share_force: array<vec3<f32>, 64>;
var<workgroup> share_torque: array<vec3<f32>, 64>;
// Whether any particle of this workgroup touched a mesh this step (workgroup
// memory starts zeroed); most workgroups touch none and skip the reduction.
var<workgroup> touched_mesh: atomic<u32>;
var<workgroup> touched_mesh_uniform: u32;
var<workgroup> in_list: u32;
// the world of this workgroup's particles (wall_list gives each world its
// own workgroups)
var<workgroup> group_world: u32;

// A wall contact found this step (planes and triangles).
struct WallTouch {
    point: vec3<f32>,
    // unit vector from the contact point to the particle centre
    normal: vec3<f32>,
    distance: f32,
    // 1 + plane index, or 1 + n_planes + triangle index
    key: u32,
    // mesh index, or 0xffffffff for a plane
    mesh: u32,
    // the contact point on the wall itself: `point` but where the particle
    // meets a mesh through its periodic image (periodic.wgsl)
    wall_point: vec3<f32>,
}

const NO_MESH: u32 = 0xffffffffu;

// Wall contact c of particle i: planes first (c < n_planes), then the
// triangles of row `trow` (its touching ones, wall_touching). distance < 0
// when not touching.
fn wall_touch(p: vec4<f32>, c: u32, trow: u32) -> WallTouch {
    if (c < params.n_planes) {
        return plane_touch(p, c);
    }
    return triangle_touch(p, wall_touching[trow + c - params.n_planes]);
}

// Plane c.
fn plane_touch(p: vec4<f32>, c: u32) -> WallTouch {
    let pl = planes[c];
    let s = dot(p.xyz - pl.point.xyz, pl.normal.xyz);
    if (s < p.w) {
        let q = p.xyz - s * pl.normal.xyz;
        return WallTouch(q, pl.normal.xyz, s, c + 1u, NO_MESH, q);
    }
    return WallTouch(vec3<f32>(0.0), vec3<f32>(0.0), -1.0, 0u, NO_MESH, vec3<f32>(0.0));
}

// Triangle t (its key names the triangle).
fn triangle_touch(p: vec4<f32>, t: u32) -> WallTouch {
    let a = tri_world[3u * t];
    let b = tri_world[3u * t + 1u].xyz;
    let c3 = tri_world[3u * t + 2u].xyz;
    let x = image_near(p.xyz, min(a.xyz, min(b, c3)), max(a.xyz, max(b, c3)), params);
    let d = triangle_offset(x, a.xyz, b, c3);
    let q = x - d;
    let dist2 = dot(d, d);
    if (dist2 < p.w * p.w && dist2 > 0.0) {
        let dist = sqrt(dist2);
        var point = q;
        if (PERIODIC_AXES != 0u) {
            point = q - (x - p.xyz);
        }
        return WallTouch(point, d / dist, dist, params.n_planes + t + 1u, bitcast<u32>(a.w), q);
    }
    return WallTouch(vec3<f32>(0.0), vec3<f32>(0.0), -1.0, 0u, NO_MESH, vec3<f32>(0.0));
}

// Marks an entry of wall_touching as a duplicate (triangle indices stay
// below it).
const DUPLICATE: u32 = 0x80000000u;

// One contact seen through a neighbouring triangle of a flat or convex
// patch: another of the `n_touch` touching triangles listed in row `trow`,
// of the same mesh, is nearer (ties: lower index) and this contact's point
// lies on that contact's tangent plane.
fn is_duplicate(p: vec4<f32>, w: WallTouch, c: u32, n_touch: u32, trow: u32) -> bool {
    let tol = 1e-3 * p.w;
    for (var o = 0u; o < n_touch; o++) {
        if (o == c) {
            continue;
        }
        let v = triangle_touch(p, wall_touching[trow + o] & ~DUPLICATE);
        if (v.mesh != w.mesh) {
            continue;
        }
        let nearer = v.distance < w.distance || (v.distance == w.distance && o < c);
        if (nearer && abs(dot(v.normal, p.xyz - w.point) - v.distance) < tol) {
            return true;
        }
    }
    return false;
}

fn mesh_of_key(key: u32) -> u32 {
    if (key <= params.n_planes) {
        return NO_MESH;
    }
    return bitcast<u32>(tri_world[3u * (key - params.n_planes - 1u)].w);
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    // The 2-D dispatch may hold a few workgroups past the list's end.
    let global_group = wid.y * nwg.x + wid.x;
    if (lid == 0u) {
        var w = 0u;
        for (var v = 1u; v < WORLDS; v++) {
            if (global_group >= worlds[v].wall_group_start) {
                w = v;
            }
        }
        group_world = w;
        let local = global_group - worlds[w].wall_group_start;
        in_list = select(0u, 1u, local < control[w].wall_group_count);
    }
    if (workgroupUniformLoad(&in_list) == 0u) {
        return;
    }
    let world = workgroupUniformLoad(&group_world);
    // the group within its world, and the world's part of the list
    let group = global_group - worlds[world].wall_group_start;
    let list_base = world * (params.n_particles / WORLDS);
    let e = group * WG + lid;
    let count = control[world].wall_particle_count;
    let listed = e < count;
    let i = select(0u, wall_particles[list_base + min(e, count - 1u)], listed);
    // The reaction on at most MESH_SHARES = 3 meshes per particle and step,
    // as many as meet in the corner of a box built of meshes; a particle
    // touching a fourth at once leaves that share out of the readback and
    // says so in control.wall_overflow_bits. (Named variables, not an array:
    // CPU adapters keep per-thread arrays in memory.)
    var mesh_a = NO_MESH;
    var force_a = vec3<f32>(0.0);
    var torque_a = vec3<f32>(0.0);
    var mesh_b = NO_MESH;
    var force_b = vec3<f32>(0.0);
    var torque_b = vec3<f32>(0.0);
    var mesh_c = NO_MESH;
    var force_c = vec3<f32>(0.0);
    var torque_c = vec3<f32>(0.0);
    var meshes_missed = 0u;
    if (listed) {
        let dt = params.gravity_dt.w;
        let hw = params.history_width;
        let pi = pos[i];
        let vi = vel[i];
        let wi = omega[i];
        let id_i = ident[i];
        let mat_i = id_i.y;
        let orig_i = id_i.x;
        let m_i = 1.0 / vi.w;
        // Continue the sums contact_forces left, in the same order as one pass
        // over all contacts would make them.
        let base = load_base(i);
        let pair_load = load[base];
        var force = pair_load.xyz;
        var braking = pair_load.w;
        var torque = load[base + 1u].xyz;
        var partner_spin = vec3<f32>(0.0);
        if (RELATIVE_SPIN) {
            partner_spin = load[base + 2u].xyz;
        }
        let occupied = slot_mask[orig_i].y;

        // ---- walls: planes and candidate triangles (no per-thread arrays:
        // they are slow on CPU adapters). As in contact_forces, work is done in
        // loops over bit masks, never behind a branch most lanes skip: first
        // which candidates touch, then which of the triangle contacts are
        // duplicates, then round 0 for the contacts whose history slot matches
        // by key and round 1 for the others, which inherit an unmatched slot
        // of the same mesh (a particle rolling from one triangle onto the next
        // keeps its spring) or take a free one. ----
        let crow = i * (WALL_CANDIDATES + 1u);
        let trow = i * WALL_CANDIDATES;
        let wbase = orig_i * WALL_SLOTS * hw;
        var touching = 0u;
        for (var c = 0u; c < params.n_planes; c++) {
            touching |= select(0u, 1u << c, plane_touch(pi, c).distance >= 0.0);
        }
        // The candidates that touch are listed in candidate order; the
        // distinct ones among them become contacts n_planes, n_planes + 1,
        // ...: the masks cover those only (a few), not the candidates
        // (hundreds near a fine mesh) or the touching triangles (tens).
        var n_touch = 0u;
        for (var k = 0u; k < wall_cand[crow]; k++) {
            let t = wall_cand[crow + 1u + k];
            if (triangle_touch(pi, t).distance >= 0.0) {
                wall_touching[trow + n_touch] = t;
                n_touch++;
            }
        }
        // The duplicates among the touching triangles (each against all the
        // others), then the distinct ones moved to the front in their order:
        // contact n_planes + j is the j-th distinct one.
        for (var c = 0u; c < n_touch; c++) {
            let t = wall_touching[trow + c];
            if (is_duplicate(pi, triangle_touch(pi, t), c, n_touch, trow)) {
                wall_touching[trow + c] = t | DUPLICATE;
            }
        }
        var n_kept = 0u;
        for (var c = 0u; c < n_touch; c++) {
            let t = wall_touching[trow + c];
            if ((t & DUPLICATE) == 0u) {
                wall_touching[trow + n_kept] = t;
                n_kept++;
            }
        }
        let room = 32u - params.n_planes;
        if (n_kept > room) {
            // more distinct contacts than the mask holds: stop the run (the
            // diagnosis names the particle) rather than drop forces
            atomicMax(&control[world].error_code, ERR_WALL_TOUCH);
            atomicMin(&control[world].error_particle, orig_i);
            atomicMin(&control[world].error_step, control[world].step_total);
        }
        let kept = min(n_kept, room);
        // (a shift by 32 is not defined: the full mask is all ones)
        let kept_bits = select((1u << kept) - 1u, 0xffffffffu, kept >= 32u);
        let contacts = touching | (kept_bits << params.n_planes);
        var matched = 0u;
        var pending = 0u;
        var beyond_slots = 0u;
        for (var round = 0u; round < 2u; round++) {
            var todo = select(pending, contacts, round == 0u);
            while (todo != 0u) {
                let c = firstTrailingBit(todo);
                todo &= todo - 1u;
                let w = wall_touch(pi, c, trow);
                var slot = WALL_SLOTS;
                var inherit = false;
                var held = occupied & ~matched;
                while (held != 0u) {
                    let s = firstTrailingBit(held);
                    held &= held - 1u;
                    let key = bitcast<u32>(wall_hist[wbase + s * hw].w);
                    if (key == w.key || (round == 1u && w.mesh != NO_MESH && mesh_of_key(key) == w.mesh)) {
                        slot = s;
                        inherit = true;
                        break;
                    }
                }
                if (slot == WALL_SLOTS) {
                    if (round == 0u) {
                        pending |= 1u << c;
                        continue;
                    }
                    // the lowest free slot; none: more simultaneous wall
                    // contacts than slots, this one is evaluated without
                    // tangential history (its normal force still keeps the
                    // particle out of the wall) and counted
                    slot = min(firstTrailingBit(~(occupied | matched) & ((1u << WALL_SLOTS) - 1u)), WALL_SLOTS);
                }
                let kept = slot < WALL_SLOTS;
                if (kept) {
                    matched |= 1u << slot;
                } else {
                    beyond_slots += 1u;
                }
                var wall_material = 0u;
                var wall_velocity = vec3<f32>(0.0);
                var wall_spin = vec3<f32>(0.0);
                var reference = vec3<f32>(0.0);
                if (w.mesh == NO_MESH) {
                    wall_material = planes[c].material;
                } else {
                    let pose = mesh_pose[control[world].step_in_batch * params.n_meshes + w.mesh];
                    wall_material = bitcast<u32>(tri_world[3u * (w.key - params.n_planes - 1u) + 1u].w);
                    wall_velocity = pose.velocity.xyz + cross(pose.angular_velocity.xyz, w.wall_point - pose.position.xyz);
                    wall_spin = pose.angular_velocity.xyz;
                    reference = pose.torque_reference.xyz;
                }
                var history = vec3<f32>(0.0);
                var moment = vec3<f32>(0.0);
                if (inherit) {
                    history = wall_hist[wbase + slot * hw].xyz;
                    if (EPSD) {
                        moment = wall_hist[wbase + slot * hw + 1u].xyz;
                    }
                }
                let pp = pairs[mat_i * params.n_materials + wall_material];
                let lever = w.point - pi.xyz;
                let v_rel = vi.xyz + cross(wi.xyz, lever) - wall_velocity;
                let cf = hertz_mindlin(pp, w.normal, pi.w - w.distance, pi.w, m_i, v_rel, history, dt);
                force += cf.force;
                torque += cross(lever, cf.force);
                var rolling = vec3<f32>(0.0);
                if (EPSD) {
                    rolling = rolling_epsd(pp.rolling_friction, cf.normal_force, cf.normal_stiffness, pi.w, w.normal,
                                           wi.xyz - wall_spin, moment, dt);
                    torque += rolling;
                    if (kept) {
                        wall_hist[wbase + slot * hw + 1u] = vec4<f32>(rolling, 0.0);
                    }
                } else if (CDT) {
                    // LIGGGHTS' wall cdt: the particle's own spin (not relative
                    // to a turning mesh), the lever R - overlap/2
                    let overlap = pi.w - w.distance;
                    rolling = rolling_cdt(pp.rolling_friction, (2.0 / 3.0) * cf.normal_stiffness * overlap,
                                          pi.w - 0.5 * overlap, w.normal, wi.xyz);
                    torque += rolling;
                } else {
                    let b = rolling_constant_torque(pp.rolling_friction, cf.normal_force, w.distance);
                    braking += b;
                    // the couple the mesh takes: along the spin relative to
                    // the wall (a turning mesh; planes do not turn), or own
                    var against = wi.xyz;
                    if (RELATIVE_SPIN) {
                        partner_spin += b * wall_spin;
                        against -= wall_spin;
                    }
                    let s = length(against);
                    if (s > 0.0) {
                        rolling = -b * (against / s);
                    }
                }
                if (kept) {
                    wall_hist[wbase + slot * hw] = vec4<f32>(cf.tangential, bitcast<f32>(w.key));
                }
                if (w.mesh != NO_MESH) {
                    // Reaction on the mesh: the opposite force at the contact
                    // point, and the opposite rolling couple.
                    let mf = -cf.force;
                    let mt = cross(w.wall_point - reference, -cf.force) - rolling;
                    if (mesh_a == NO_MESH || mesh_a == w.mesh) {
                        mesh_a = w.mesh;
                        force_a += mf;
                        torque_a += mt;
                    } else if (mesh_b == NO_MESH || mesh_b == w.mesh) {
                        mesh_b = w.mesh;
                        force_b += mf;
                        torque_b += mt;
                    } else if (mesh_c == NO_MESH || mesh_c == w.mesh) {
                        mesh_c = w.mesh;
                        force_c += mf;
                        torque_c += mt;
                    } else {
                        // a contact with a fourth mesh (a count of contacts,
                        // at least the meshes missed)
                        meshes_missed += 1u;
                    }
                }
            }
        }
        // Contacts that ended: their history is forgotten.
        var ended = occupied & ~matched;
        while (ended != 0u) {
            let s = firstTrailingBit(ended);
            ended &= ended - 1u;
            for (var h = 0u; h < hw; h++) {
                wall_hist[wbase + s * hw + h] = vec4<f32>(0.0);
            }
        }
        if (matched != occupied) {
            slot_mask[orig_i].y = matched;
        }
        load[base] = vec4<f32>(force, braking);
        load[base + 1u] = vec4<f32>(torque, 0.0);
        if (RELATIVE_SPIN) {
            load[base + 2u] = vec4<f32>(partner_spin, 0.0);
        }
        var overflow = 0u;
        if (meshes_missed > 0u) {
            overflow |= 1u << (min(meshes_missed, 16u) - 1u);
        }
        if (beyond_slots > 0u) {
            overflow |= 1u << (15u + min(beyond_slots, 16u));
        }
        if (overflow != 0u) {
            atomicOr(&control[world].wall_overflow_bits, overflow);
        }
    }

    // ---- this workgroup's share of each mesh's wrench (uniform control flow) ----
    if (params.n_meshes == 0u) {
        return;
    }
    if (mesh_a != NO_MESH) {
        atomicOr(&touched_mesh, 1u);
    }
    workgroupBarrier();
    if (lid == 0u) {
        touched_mesh_uniform = atomicLoad(&touched_mesh);
    }
    // the world's meshes, [first_mesh, first_mesh + per_world); the shares
    // kept by global workgroup and the world's own mesh index
    let per_world = params.n_meshes / WORLDS;
    let first_mesh = world * per_world;
    if (workgroupUniformLoad(&touched_mesh_uniform) == 0u) {
        if (lid == 0u) {
            for (var e = 2u * global_group * per_world; e < 2u * (global_group + 1u) * per_world; e++) {
                wrench_partial[e] = vec4<f32>(0.0);
            }
        }
        return;
    }
    for (var local_mesh = 0u; local_mesh < per_world; local_mesh++) {
        let m = first_mesh + local_mesh;
        share_force[lid] = select(vec3<f32>(0.0), force_a, mesh_a == m) + select(vec3<f32>(0.0), force_b, mesh_b == m)
            + select(vec3<f32>(0.0), force_c, mesh_c == m);
        share_torque[lid] = select(vec3<f32>(0.0), torque_a, mesh_a == m) + select(vec3<f32>(0.0), torque_b, mesh_b == m)
            + select(vec3<f32>(0.0), torque_c, mesh_c == m);
        workgroupBarrier();
        for (var stride = 32u; stride > 0u; stride = stride >> 1u) {
            if (lid < stride) {
                share_force[lid] += share_force[lid + stride];
                share_torque[lid] += share_torque[lid + stride];
            }
            workgroupBarrier();
        }
        if (lid == 0u) {
            wrench_partial[2u * (global_group * per_world + local_mesh)] = vec4<f32>(share_force[0], 0.0);
            wrench_partial[2u * (global_group * per_world + local_mesh) + 1u] = vec4<f32>(share_torque[0], 0.0);
        }
        workgroupBarrier();
    }
}
