// Per particle: the force and torque of every contact on this particle,
// gathered (each pair is evaluated from both sides, with exactly opposite
// results), and each workgroup's share of the force and torque on each mesh,
// reduced in workgroup memory (no float atomics).
//
// load[2i]   = (force xyz, constant-torque rolling braking magnitude)
// load[2i+1] = (torque xyz, 0)
#import types
#import contact_law

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read> pairs: array<PairParams>;
@group(0) @binding(7) var<storage, read_write> nbr_list: array<u32>;
// per original id: CONTACT_SLOTS x history_width vec4s (see types.wgsl)
@group(0) @binding(8) var<storage, read_write> contact_hist: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> planes: array<Plane>;
@group(0) @binding(10) var<storage, read> mesh_pose: array<MeshPose>;
@group(0) @binding(11) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read> wall_cand: array<u32>;
// per original id, like contact_hist: WALL_SLOTS x history_width vec4s
@group(0) @binding(13) var<storage, read_write> wall_hist: array<vec4<f32>>;
// per original id: bit s of x set, pair-contact slot s holds a contact; of
// y, wall slot s (one buffer for both: GL allows 16 storage buffers a stage)
@group(0) @binding(14) var<storage, read_write> slot_mask: array<vec2<u32>>;
@group(0) @binding(15) var<storage, read_write> load: array<vec4<f32>>;
@group(0) @binding(16) var<storage, read_write> wrench_partial: array<vec4<f32>>;

var<workgroup> share_force: array<vec3<f32>, 64>;
var<workgroup> share_torque: array<vec3<f32>, 64>;
// Whether any particle of this workgroup touched a mesh this step (workgroup
// memory starts zeroed); most workgroups of a pile touch none and skip the
// reduction and its barriers.
var<workgroup> touched_mesh: atomic<u32>;
var<workgroup> touched_mesh_uniform: u32;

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
}

const NO_MESH: u32 = 0xffffffffu;

// Wall contact c of particle i: planes first (c < n_planes), then the
// particle's candidate triangles. distance < 0 when not touching.
fn wall_touch(p: vec4<f32>, c: u32, crow: u32) -> WallTouch {
    if (c < params.n_planes) {
        let pl = planes[c];
        let s = dot(p.xyz - pl.point.xyz, pl.normal.xyz);
        if (s < p.w) {
            return WallTouch(p.xyz - s * pl.normal.xyz, pl.normal.xyz, s, c + 1u, NO_MESH);
        }
        return WallTouch(vec3<f32>(0.0), vec3<f32>(0.0), -1.0, 0u, NO_MESH);
    }
    let t = wall_cand[crow + 1u + c - params.n_planes];
    let a = tri_world[3u * t];
    let q = closest_point_triangle(p.xyz, a.xyz, tri_world[3u * t + 1u].xyz, tri_world[3u * t + 2u].xyz);
    let d = p.xyz - q;
    let dist2 = dot(d, d);
    if (dist2 < p.w * p.w && dist2 > 0.0) {
        let dist = sqrt(dist2);
        return WallTouch(q, d / dist, dist, params.n_planes + t + 1u, bitcast<u32>(a.w));
    }
    return WallTouch(vec3<f32>(0.0), vec3<f32>(0.0), -1.0, 0u, NO_MESH);
}

// One contact seen through a neighbouring triangle of a flat or convex
// patch: another triangle contact of the same mesh is nearer (ties: lower
// index) and this contact's point lies on that contact's tangent plane.
fn is_duplicate(p: vec4<f32>, w: WallTouch, c: u32, n_contacts: u32, crow: u32) -> bool {
    let tol = 1e-3 * p.w;
    for (var o = params.n_planes; o < n_contacts; o++) {
        if (o == c) {
            continue;
        }
        let v = wall_touch(p, o, crow);
        if (v.distance < 0.0 || v.mesh != w.mesh) {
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
    let i = linear_index(wid, nwg, lid);
    // The reaction on at most two meshes per particle and step (a particle
    // touching a third mesh at once leaves that share out of the readback).
    var mesh_a = NO_MESH;
    var force_a = vec3<f32>(0.0);
    var torque_a = vec3<f32>(0.0);
    var mesh_b = NO_MESH;
    var force_b = vec3<f32>(0.0);
    var torque_b = vec3<f32>(0.0);
    if (i < params.n_particles) {
        let dt = params.gravity_dt.w;
        let hw = params.history_width;
        let epsd = params.grid_dims.w == ROLLING_EPSD;
        let pi = pos[i];
        let vi = vel[i];
        let wi = omega[i];
        let id_i = ident[i];
        let mat_i = id_i.y;
        // Histories live by original id: they stay put when the particles are
        // sorted, so a list rebuild needs no copy of them.
        let orig_i = id_i.x;
        let m_i = 1.0 / vi.w;
        let spin = length(wi.xyz);
        var force = vec3<f32>(0.0);
        var torque = vec3<f32>(0.0);
        var braking = 0.0;

        // ---- particle-particle, through the neighbour list ----
        let k_max = params.max_neighbours;
        let row = i * (k_max + 1u);
        let count = nbr_list[row];
        let hbase = orig_i * CONTACT_SLOTS * hw;
        let masks = slot_mask[orig_i];
        var slots = masks.x;
        var touching = 0u;
        // The pair with the particle's own material, loaded once: most
        // contacts of a pile are ore on ore, and a per-contact table load is
        // a per-lane gather on CPU adapters.
        let pp_own = pairs[mat_i * params.n_materials + mat_i];
        for (var k = 0u; k < count; k++) {
            let raw = nbr_list[row + 1u + k];
            let j = raw & INDEX_MASK;
            let was_touching = (raw & IN_CONTACT) != 0u;
            let pj = pos[j];
            let d = pi.xyz - pj.xyz;
            let dist2 = dot(d, d);
            let r_sum = pi.w + pj.w;
            // Cheap test first: most list entries are not touching.
            if (dist2 >= r_sum * r_sum) {
                if (was_touching) {
                    // The contact opened: its slot (and history) is released.
                    nbr_list[row + 1u + k] = j;
                    slots &= ~(1u << ((raw >> SLOT_SHIFT) & SLOT_BITS));
                }
                continue;
            }
            touching++;
            let dist = sqrt(dist2);
            let n = d / dist;
            let overlap = r_sum - dist;
            let vj = vel[j];
            let wj = omega[j];
            let r_eff = pi.w * pj.w / r_sum;
            let m_eff = 1.0 / (vi.w + vj.w);
            let lever_i = -(pi.w - 0.5 * overlap) * n;
            let lever_j = (pj.w - 0.5 * overlap) * n;
            let v_rel = (vi.xyz + cross(wi.xyz, lever_i)) - (vj.xyz + cross(wj.xyz, lever_j));
            var slot = (raw >> SLOT_SHIFT) & SLOT_BITS;
            // the partner's original id, kept with the slot's history
            var partner = 0u;
            var history = vec3<f32>(0.0);
            var moment = vec3<f32>(0.0);
            var pp = pp_own;
            // The partner's ident (its material and id) only where it can
            // matter: one gather less per contact in a one-material pile.
            if (!was_touching || params.clumps.y == 0u) {
                let id_j = ident[j];
                if (id_j.y != mat_i) {
                    pp = pairs[mat_i * params.n_materials + id_j.y];
                }
                partner = id_j.x;
            }
            if (was_touching) {
                let held = contact_hist[hbase + slot * hw];
                history = held.xyz;
                partner = bitcast<u32>(held.w);
                if (epsd) {
                    moment = contact_hist[hbase + slot * hw + 1u].xyz;
                }
            } else {
                // A new contact takes the lowest free slot; with all taken
                // (0xffffffff) it is evaluated without history.
                slot = firstTrailingBit(~slots & ((1u << CONTACT_SLOTS) - 1u));
            }
            let c = hertz_mindlin(pp, n, overlap, r_eff, m_eff, v_rel, history, dt);
            force += c.force;
            torque += cross(lever_i, c.force);
            var rolling = vec3<f32>(0.0);
            if (epsd) {
                rolling = rolling_epsd(pp.rolling_friction, c.normal_force, c.normal_stiffness, r_eff, n,
                                       wi.xyz - wj.xyz, moment, dt);
                torque += rolling;
            } else {
                braking += rolling_constant_torque(pp.rolling_friction, c.normal_force, length(lever_i));
            }
            if (slot < CONTACT_SLOTS) {
                contact_hist[hbase + slot * hw] = vec4<f32>(c.tangential, bitcast<f32>(partner));
                if (epsd) {
                    contact_hist[hbase + slot * hw + 1u] = vec4<f32>(rolling, 0.0);
                }
                if (!was_touching) {
                    slots |= 1u << slot;
                    nbr_list[row + 1u + k] = j | IN_CONTACT | (slot << SLOT_SHIFT);
                }
            }
        }
        var wall_slots = masks.y;
        if (touching > CONTACT_SLOTS) {
            atomicMax(&control.contact_slot_overflow, touching);
        }

        // ---- walls: planes and candidate triangles, streamed (no per-thread
        // arrays: they are slow on CPU adapters). Round 0 handles contacts
        // whose history slot matches by key; round 1 gives the others a slot,
        // inheriting an unmatched one of the same mesh (a particle rolling
        // from one triangle onto the next keeps its spring) or a free one. ----
        let crow = i * (MAX_WALL_CANDIDATES + 1u);
        let n_contacts = params.n_planes + wall_cand[crow];
        let occupied = masks.y;
        if (n_contacts > 0u || occupied != 0u) {
            let wbase = orig_i * WALL_SLOTS * hw;
            var matched = 0u;
            var handled = 0u;
            for (var round = 0u; round < 2u; round++) {
                for (var c = 0u; c < n_contacts; c++) {
                    if ((handled & (1u << c)) != 0u) {
                        continue;
                    }
                    let w = wall_touch(pi, c, crow);
                    if (w.distance < 0.0) {
                        continue;
                    }
                    if (c >= params.n_planes && is_duplicate(pi, w, c, n_contacts, crow)) {
                        continue;
                    }
                    var slot = WALL_SLOTS;
                    var inherit = false;
                    for (var s = 0u; s < WALL_SLOTS; s++) {
                        let bit = 1u << s;
                        if ((occupied & bit) == 0u || (matched & bit) != 0u) {
                            continue;
                        }
                        let key = bitcast<u32>(wall_hist[wbase + s * hw].w);
                        if (key == w.key || (round == 1u && w.mesh != NO_MESH && mesh_of_key(key) == w.mesh)) {
                            slot = s;
                            inherit = true;
                            break;
                        }
                    }
                    if (slot == WALL_SLOTS) {
                        if (round == 0u) {
                            continue;
                        }
                        for (var s = 0u; s < WALL_SLOTS; s++) {
                            if (((occupied | matched) & (1u << s)) == 0u) {
                                slot = s;
                                break;
                            }
                        }
                    }
                    handled |= 1u << c;
                    if (slot == WALL_SLOTS) {
                        // more simultaneous wall contacts than slots: ignored
                        continue;
                    }
                    matched |= 1u << slot;
                    var wall_material = 0u;
                    var wall_velocity = vec3<f32>(0.0);
                    var wall_spin = vec3<f32>(0.0);
                    var reference = vec3<f32>(0.0);
                    if (w.mesh == NO_MESH) {
                        wall_material = planes[c].material;
                    } else {
                        let pose = mesh_pose[control.step_in_batch * params.n_meshes + w.mesh];
                        wall_material = bitcast<u32>(tri_world[3u * (w.key - params.n_planes - 1u) + 1u].w);
                        wall_velocity = pose.velocity.xyz + cross(pose.angular_velocity.xyz, w.point - pose.position.xyz);
                        wall_spin = pose.angular_velocity.xyz;
                        reference = pose.torque_reference.xyz;
                    }
                    var history = vec3<f32>(0.0);
                    var moment = vec3<f32>(0.0);
                    if (inherit) {
                        history = wall_hist[wbase + slot * hw].xyz;
                        if (epsd) {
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
                    if (epsd) {
                        rolling = rolling_epsd(pp.rolling_friction, cf.normal_force, cf.normal_stiffness, pi.w, w.normal,
                                               wi.xyz - wall_spin, moment, dt);
                        torque += rolling;
                        wall_hist[wbase + slot * hw + 1u] = vec4<f32>(rolling, 0.0);
                    } else {
                        let b = rolling_constant_torque(pp.rolling_friction, cf.normal_force, w.distance);
                        braking += b;
                        if (spin > 0.0) {
                            rolling = -b * (wi.xyz / spin);
                        }
                    }
                    wall_hist[wbase + slot * hw] = vec4<f32>(cf.tangential, bitcast<f32>(w.key));
                    if (w.mesh != NO_MESH) {
                        // Reaction on the mesh: the opposite force at the contact
                        // point, and the opposite rolling couple.
                        let mf = -cf.force;
                        let mt = cross(w.point - reference, -cf.force) - rolling;
                        if (mesh_a == NO_MESH || mesh_a == w.mesh) {
                            mesh_a = w.mesh;
                            force_a += mf;
                            torque_a += mt;
                        } else if (mesh_b == NO_MESH || mesh_b == w.mesh) {
                            mesh_b = w.mesh;
                            force_b += mf;
                            torque_b += mt;
                        }
                    }
                }
            }
            // Contacts that ended: their history is forgotten.
            let ended = occupied & ~matched;
            for (var s = 0u; s < WALL_SLOTS; s++) {
                if ((ended & (1u << s)) != 0u) {
                    for (var h = 0u; h < hw; h++) {
                        wall_hist[wbase + s * hw + h] = vec4<f32>(0.0);
                    }
                }
            }
            wall_slots = matched;
        }
        if (slots != masks.x || wall_slots != masks.y) {
            slot_mask[orig_i] = vec2<u32>(slots, wall_slots);
        }
        load[2u * i] = vec4<f32>(force, braking);
        load[2u * i + 1u] = vec4<f32>(torque, 0.0);
    }

    // ---- this workgroup's share of each mesh's wrench (uniform control flow) ----
    let group = wid.y * nwg.x + wid.x;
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
    if (workgroupUniformLoad(&touched_mesh_uniform) == 0u) {
        if (lid == 0u) {
            for (var e = 2u * group * params.n_meshes; e < 2u * (group + 1u) * params.n_meshes; e++) {
                wrench_partial[e] = vec4<f32>(0.0);
            }
        }
        return;
    }
    for (var m = 0u; m < params.n_meshes; m++) {
        share_force[lid] = select(vec3<f32>(0.0), force_a, mesh_a == m) + select(vec3<f32>(0.0), force_b, mesh_b == m);
        share_torque[lid] = select(vec3<f32>(0.0), torque_a, mesh_a == m) + select(vec3<f32>(0.0), torque_b, mesh_b == m);
        workgroupBarrier();
        for (var stride = 32u; stride > 0u; stride = stride >> 1u) {
            if (lid < stride) {
                share_force[lid] += share_force[lid + stride];
                share_torque[lid] += share_torque[lid + stride];
            }
            workgroupBarrier();
        }
        if (lid == 0u) {
            wrench_partial[2u * (group * params.n_meshes + m)] = vec4<f32>(share_force[0], 0.0);
            wrench_partial[2u * (group * params.n_meshes + m) + 1u] = vec4<f32>(share_torque[0], 0.0);
        }
        workgroupBarrier();
    }
}
