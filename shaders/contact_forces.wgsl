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
@group(0) @binding(8) var<storage, read_write> nbr_hist: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> planes: array<Plane>;
@group(0) @binding(10) var<storage, read> meshes: array<MeshInfo>;
@group(0) @binding(11) var<storage, read> mesh_pose: array<MeshPose>;
@group(0) @binding(12) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read> wall_cand: array<u32>;
@group(0) @binding(14) var<storage, read_write> wall_hist: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read_write> load: array<vec4<f32>>;
@group(0) @binding(16) var<storage, read_write> wrench_partial: array<vec4<f32>>;

var<workgroup> share_force: array<vec3<f32>, 64>;
var<workgroup> share_torque: array<vec3<f32>, 64>;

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
const MAX_TOUCH: u32 = 16u;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    var mesh_force: array<vec3<f32>, MAX_MESHES>;
    var mesh_torque: array<vec3<f32>, MAX_MESHES>;
    for (var m = 0u; m < MAX_MESHES; m++) {
        mesh_force[m] = vec3<f32>(0.0);
        mesh_torque[m] = vec3<f32>(0.0);
    }
    if (i < params.n_particles) {
        let dt = params.gravity_dt.w;
        let hw = params.history_width;
        let epsd = params.grid_dims.w == ROLLING_EPSD;
        let pi = pos[i];
        let vi = vel[i];
        let wi = omega[i];
        let mat_i = ident[i].y;
        let m_i = 1.0 / vi.w;
        let spin = length(wi.xyz);
        var force = vec3<f32>(0.0);
        var torque = vec3<f32>(0.0);
        var braking = 0.0;

        // ---- particle-particle, through the neighbour list ----
        let k_max = params.max_neighbours;
        let row = i * (k_max + 1u);
        let count = nbr_list[row];
        for (var k = 0u; k < count; k++) {
            let raw = nbr_list[row + 1u + k];
            let j = raw & INDEX_MASK;
            let was_touching = (raw & IN_CONTACT) != 0u;
            let e = (i * k_max + k) * hw;
            let pj = pos[j];
            let d = pi.xyz - pj.xyz;
            let dist2 = dot(d, d);
            let r_sum = pi.w + pj.w;
            // Cheap test first: most list entries are not touching.
            if (dist2 >= r_sum * r_sum) {
                if (was_touching) {
                    // The contact opened: its history is forgotten.
                    nbr_list[row + 1u + k] = j;
                    for (var h = 0u; h < hw; h++) {
                        nbr_hist[e + h] = vec4<f32>(0.0);
                    }
                }
                continue;
            }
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
            let pp = pairs[mat_i * params.n_materials + ident[j].y];
            var history = vec3<f32>(0.0);
            if (was_touching) {
                history = nbr_hist[e].xyz;
            }
            let c = hertz_mindlin(pp, n, overlap, r_eff, m_eff, v_rel, history, dt);
            force += c.force;
            torque += cross(lever_i, c.force);
            nbr_hist[e] = vec4<f32>(c.tangential, 0.0);
            if (epsd) {
                var moment = vec3<f32>(0.0);
                if (was_touching) {
                    moment = nbr_hist[e + 1u].xyz;
                }
                let mr = rolling_epsd(pp.rolling_friction, c.normal_force, c.normal_stiffness, r_eff, n,
                                      wi.xyz - wj.xyz, moment, dt);
                torque += mr;
                nbr_hist[e + 1u] = vec4<f32>(mr, 0.0);
            } else {
                braking += rolling_constant_torque(pp.rolling_friction, c.normal_force, length(lever_i));
            }
            if (!was_touching) {
                nbr_list[row + 1u + k] = j | IN_CONTACT;
            }
        }

        // ---- walls: gather touching planes and candidate triangles ----
        var touch: array<WallTouch, MAX_TOUCH>;
        var n_touch = 0u;
        for (var p = 0u; p < params.n_planes; p++) {
            let pl = planes[p];
            let s = dot(pi.xyz - pl.point.xyz, pl.normal.xyz);
            if (s < pi.w && n_touch < MAX_TOUCH) {
                touch[n_touch] = WallTouch(pi.xyz - s * pl.normal.xyz, pl.normal.xyz, s, p + 1u, NO_MESH);
                n_touch++;
            }
        }
        let first_tri_touch = n_touch;
        let crow = i * (MAX_WALL_CANDIDATES + 1u);
        let n_cand = wall_cand[crow];
        for (var c = 0u; c < n_cand; c++) {
            let t = wall_cand[crow + 1u + c];
            let a = tri_world[3u * t];
            let q = closest_point_triangle(pi.xyz, a.xyz, tri_world[3u * t + 1u].xyz, tri_world[3u * t + 2u].xyz);
            let d = pi.xyz - q;
            let dist2 = dot(d, d);
            if (dist2 < pi.w * pi.w && dist2 > 0.0 && n_touch < MAX_TOUCH) {
                let dist = sqrt(dist2);
                touch[n_touch] = WallTouch(q, d / dist, dist, params.n_planes + t + 1u, bitcast<u32>(a.w));
                n_touch++;
            }
        }
        // Triangle contacts, nearest first; one whose contact point lies on the
        // tangent plane of a nearer contact of the same mesh is the same contact
        // seen through a neighbouring triangle of a flat or convex patch.
        for (var a = first_tri_touch; a < n_touch; a++) {
            var best = a;
            for (var b = a + 1u; b < n_touch; b++) {
                if (touch[b].distance < touch[best].distance ||
                    (touch[b].distance == touch[best].distance && touch[b].key < touch[best].key)) {
                    best = b;
                }
            }
            let tmp = touch[a];
            touch[a] = touch[best];
            touch[best] = tmp;
        }
        var keep: array<bool, MAX_TOUCH>;
        let tol = 1e-3 * pi.w;
        for (var a = 0u; a < n_touch; a++) {
            keep[a] = true;
            if (a >= first_tri_touch) {
                for (var b = first_tri_touch; b < a; b++) {
                    if (keep[b] && touch[b].mesh == touch[a].mesh &&
                        abs(dot(touch[b].normal, pi.xyz - touch[a].point) - touch[b].distance) < tol) {
                        keep[a] = false;
                        break;
                    }
                }
            }
        }

        // ---- wall contact histories: match by key; a new triangle contact
        // inherits an unmatched slot of the same mesh (a particle rolling from
        // one triangle onto its neighbour keeps its spring) ----
        let wbase = i * WALL_SLOTS * hw;
        var slot_key: array<u32, WALL_SLOTS>;
        var slot_used: array<bool, WALL_SLOTS>;
        for (var s = 0u; s < WALL_SLOTS; s++) {
            slot_key[s] = bitcast<u32>(wall_hist[wbase + s * hw].w);
            slot_used[s] = false;
        }
        var touch_slot: array<u32, MAX_TOUCH>;
        for (var a = 0u; a < n_touch; a++) {
            touch_slot[a] = WALL_SLOTS;
            if (!keep[a]) {
                continue;
            }
            for (var s = 0u; s < WALL_SLOTS; s++) {
                if (!slot_used[s] && slot_key[s] == touch[a].key) {
                    touch_slot[a] = s;
                    slot_used[s] = true;
                    break;
                }
            }
        }
        for (var a = 0u; a < n_touch; a++) {
            if (!keep[a] || touch_slot[a] != WALL_SLOTS || touch[a].mesh == NO_MESH) {
                continue;
            }
            for (var s = 0u; s < WALL_SLOTS; s++) {
                let sk = slot_key[s];
                if (!slot_used[s] && sk > params.n_planes &&
                    bitcast<u32>(tri_world[3u * (sk - params.n_planes - 1u)].w) == touch[a].mesh) {
                    touch_slot[a] = s;
                    slot_used[s] = true;
                    break;
                }
            }
        }
        var new_tangential: array<vec4<f32>, WALL_SLOTS>;
        var new_moment: array<vec4<f32>, WALL_SLOTS>;
        for (var s = 0u; s < WALL_SLOTS; s++) {
            new_tangential[s] = vec4<f32>(0.0);
            new_moment[s] = vec4<f32>(0.0);
        }
        var n_slots = 0u;
        for (var a = 0u; a < n_touch; a++) {
            if (!keep[a] || n_slots >= WALL_SLOTS) {
                continue;
            }
            let w = touch[a];
            var wall_material = 0u;
            var wall_velocity = vec3<f32>(0.0);
            var wall_spin = vec3<f32>(0.0);
            var reference = vec3<f32>(0.0);
            if (w.mesh == NO_MESH) {
                wall_material = planes[w.key - 1u].material;
            } else {
                let info = meshes[w.mesh];
                let pose = mesh_pose[control.step_in_batch * params.n_meshes + w.mesh];
                wall_material = info.material;
                wall_velocity = pose.velocity.xyz + cross(pose.angular_velocity.xyz, w.point - pose.position.xyz);
                wall_spin = pose.angular_velocity.xyz;
                reference = pose.position.xyz + quat_rotate(pose.orientation, info.torque_reference.xyz);
            }
            var history = vec3<f32>(0.0);
            var moment = vec3<f32>(0.0);
            if (touch_slot[a] < WALL_SLOTS) {
                history = wall_hist[wbase + touch_slot[a] * hw].xyz;
                if (epsd) {
                    moment = wall_hist[wbase + touch_slot[a] * hw + 1u].xyz;
                }
            }
            let pp = pairs[mat_i * params.n_materials + wall_material];
            let lever = w.point - pi.xyz;
            let v_rel = vi.xyz + cross(wi.xyz, lever) - wall_velocity;
            let c = hertz_mindlin(pp, w.normal, pi.w - w.distance, pi.w, m_i, v_rel, history, dt);
            force += c.force;
            let contact_torque = cross(lever, c.force);
            torque += contact_torque;
            var rolling = vec3<f32>(0.0);
            if (epsd) {
                rolling = rolling_epsd(pp.rolling_friction, c.normal_force, c.normal_stiffness, pi.w, w.normal,
                                       wi.xyz - wall_spin, moment, dt);
                torque += rolling;
                new_moment[n_slots] = vec4<f32>(rolling, 0.0);
            } else {
                let b = rolling_constant_torque(pp.rolling_friction, c.normal_force, w.distance);
                braking += b;
                if (spin > 0.0) {
                    rolling = -b * (wi.xyz / spin);
                }
            }
            new_tangential[n_slots] = vec4<f32>(c.tangential, bitcast<f32>(w.key));
            n_slots++;
            if (w.mesh != NO_MESH) {
                // Reaction on the mesh: the opposite force at the contact point,
                // and the opposite rolling couple.
                mesh_force[w.mesh] -= c.force;
                mesh_torque[w.mesh] += cross(w.point - reference, -c.force) - rolling;
            }
        }
        for (var s = 0u; s < WALL_SLOTS; s++) {
            wall_hist[wbase + s * hw] = new_tangential[s];
            if (epsd) {
                wall_hist[wbase + s * hw + 1u] = new_moment[s];
            }
        }
        load[2u * i] = vec4<f32>(force, braking);
        load[2u * i + 1u] = vec4<f32>(torque, 0.0);
    }

    // ---- this workgroup's share of each mesh's wrench (uniform control flow) ----
    let group = wid.y * nwg.x + wid.x;
    for (var m = 0u; m < params.n_meshes; m++) {
        share_force[lid] = mesh_force[m];
        share_torque[lid] = mesh_torque[m];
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
