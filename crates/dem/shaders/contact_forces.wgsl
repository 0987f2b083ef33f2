// Per particle: the force and torque of every particle-particle contact on
// this particle, gathered (each pair is evaluated from both sides, with exactly
// opposite results). The walls follow in wall_forces, for the particles near
// one only.
//
// load: force, torque and constant-torque rolling braking (rolling_load.wgsl)
#import types
#import contact_law
#import pair_history
#import rolling_load
#import periodic

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read> pairs: array<PairParams>;
@group(0) @binding(7) var<storage, read_write> nbr_list: array<u32>;
// (the pair histories, contact_hist: see pair_history.wgsl)
// per original id: bit s of x set, pair-contact slot s holds a contact; of
// y, wall slot s (wall_forces' half; one buffer for both: GL allows 16
// storage buffers a stage)
@group(0) @binding(9) var<storage, read_write> slot_mask: array<vec2<u32>>;
@group(0) @binding(10) var<storage, read_write> load: array<vec4<f32>>;

// Specialised per world when the pipeline is built (src/engine/world.rs):
// the rolling model (EPSD, declared with the pair histories; RELATIVE_SPIN,
// with the load), and whether every particle has the same material. A
// branch on a constant costs nothing; on a uniform it would cost CPU
// adapters its body.
override SINGLE_MATERIAL: bool = false;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    if (i < params.n_particles) {
        let dt = params.gravity_dt.w;
        let pi = pos[i];
        let vi = vel[i];
        let wi = omega[i];
        let id_i = ident[i];
        let mat_i = id_i.y;
        // Histories live by original id: they stay put when the particles are
        // sorted, so a list rebuild needs no copy of them.
        let orig_i = id_i.x;
        var force = vec3<f32>(0.0);
        var torque = vec3<f32>(0.0);
        var braking = 0.0;
        var partner_spin = vec3<f32>(0.0);

        // ---- particle-particle, through the neighbour list ----
        let k_max = params.max_neighbours;
        let row = i * (k_max + 1u);
        let count = nbr_list[row];
        let masks = slot_mask[orig_i];
        var slots = masks.x;
        var touching = 0u;
        // The pair with the particle's own material, loaded once: most
        // contacts of a pile are ore on ore, and a per-contact table load is
        // a per-lane gather on CPU adapters.
        let pp_own = pairs[mat_i * params.n_materials + mat_i];
        // CPU adapters run the body of a branch under a lane mask even when no
        // lane takes it; only a loop's trip count saves work. So each chunk of
        // up to 32 entries is walked once for distances alone, into bit masks,
        // and loops over those bits then visit just the opened, the new and
        // the touching contacts, in list order.
        for (var chunk = 0u; chunk < count; chunk += 32u) {
            let first = row + 1u + chunk;
            let chunk_len = min(count - chunk, 32u);
            var touch_bits = 0u;
            var opened_bits = 0u;
            var new_bits = 0u;
            for (var k = 0u; k < chunk_len; k++) {
                let raw = nbr_list[first + k];
                let pj = pos[raw & INDEX_MASK];
                let d = nearest_image(pi.xyz - pj.xyz, params);
                let r_sum = pi.w + pj.w;
                let bit = 1u << k;
                let touches = dot(d, d) < r_sum * r_sum;
                let held = (raw & IN_CONTACT) != 0u;
                touch_bits |= select(0u, bit, touches);
                opened_bits |= select(0u, bit, held && !touches);
                new_bits |= select(0u, bit, touches && !held);
            }
            // Contacts that opened release their slot (and history) first, so
            // that this step's new contacts may take it.
            while (opened_bits != 0u) {
                let k = firstTrailingBit(opened_bits);
                opened_bits &= opened_bits - 1u;
                let raw = nbr_list[first + k];
                nbr_list[first + k] = raw & INDEX_MASK;
                slots &= ~(1u << ((raw >> SLOT_SHIFT) & SLOT_BITS));
            }
            // A new contact takes the lowest free slot, with a zero spring and
            // the partner's original id; with all 16 taken it is evaluated
            // without history (and tries again next step).
            while (new_bits != 0u) {
                let k = firstTrailingBit(new_bits);
                new_bits &= new_bits - 1u;
                let slot = firstTrailingBit(~slots & ((1u << CONTACT_SLOTS) - 1u));
                if (slot < CONTACT_SLOTS) {
                    let j = nbr_list[first + k] & INDEX_MASK;
                    slots |= 1u << slot;
                    nbr_list[first + k] = j | IN_CONTACT | (slot << SLOT_SHIFT);
                    pair_hist_store(orig_i, slot, 0u, vec4<f32>(vec3<f32>(0.0), bitcast<f32>(ident[j].x)));
                    if (EPSD) {
                        pair_hist_store(orig_i, slot, 1u, vec4<f32>(0.0));
                    }
                }
            }
            while (touch_bits != 0u) {
                let k = firstTrailingBit(touch_bits);
                touch_bits &= touch_bits - 1u;
                touching++;
                let raw = nbr_list[first + k];
                let j = raw & INDEX_MASK;
                let pj = pos[j];
                let vj = vel[j];
                let wj = omega[j];
                let d = nearest_image(pi.xyz - pj.xyz, params);
                let r_sum = pi.w + pj.w;
                let dist = sqrt(dot(d, d));
                let n = d / dist;
                let overlap = r_sum - dist;
                let r_eff = pi.w * pj.w / r_sum;
                let m_eff = 1.0 / (vi.w + vj.w);
                let lever_i = -(pi.w - 0.5 * overlap) * n;
                let lever_j = (pj.w - 0.5 * overlap) * n;
                let v_rel = (vi.xyz + cross(wi.xyz, lever_i)) - (vj.xyz + cross(wj.xyz, lever_j));
                var pp = pp_own;
                if (!SINGLE_MATERIAL) {
                    let mat_j = ident[j].y;
                    if (mat_j != mat_i) {
                        pp = pairs[mat_i * params.n_materials + mat_j];
                    }
                }
                // Without the IN_CONTACT bit, the contact found no free slot.
                let has_slot = (raw & IN_CONTACT) != 0u;
                let slot = (raw >> SLOT_SHIFT) & SLOT_BITS;
                var held = vec4<f32>(0.0);
                var moment = vec3<f32>(0.0);
                if (has_slot) {
                    held = pair_hist_load(orig_i, slot, 0u);
                    if (EPSD) {
                        moment = pair_hist_load(orig_i, slot, 1u).xyz;
                    }
                }
                let c = hertz_mindlin(pp, n, overlap, r_eff, m_eff, v_rel, held.xyz, dt);
                force += c.force;
                torque += cross(lever_i, c.force);
                if (EPSD) {
                    let rolling = rolling_epsd(pp.rolling_friction, c.normal_force, c.normal_stiffness, r_eff, n,
                                               wi.xyz - wj.xyz, moment, dt);
                    torque += rolling;
                    if (has_slot) {
                        pair_hist_store(orig_i, slot, 1u, vec4<f32>(rolling, 0.0));
                    }
                } else if (CDT) {
                    // the elastic part of the normal force, 2/3 S_n delta, as LIGGGHTS' kn deltan
                    torque += rolling_cdt(pp.rolling_friction, (2.0 / 3.0) * c.normal_stiffness * overlap, r_eff, n,
                                          wi.xyz - wj.xyz);
                } else {
                    let b = rolling_constant_torque(pp.rolling_friction, c.normal_force, length(lever_i));
                    braking += b;
                    if (RELATIVE_SPIN) {
                        partner_spin += b * wj.xyz;
                    }
                }
                if (has_slot) {
                    // w keeps the partner's original id
                    pair_hist_store(orig_i, slot, 0u, vec4<f32>(c.tangential, held.w));
                }
            }
        }
        if (touching > CONTACT_SLOTS) {
            atomicMax(&control[world_of_particle(i, params)].contact_slot_overflow, touching);
        }
        if (slots != masks.x) {
            slot_mask[orig_i].x = slots;
        }
        let base = load_base(i);
        load[base] = vec4<f32>(force, braking);
        load[base + 1u] = vec4<f32>(torque, 0.0);
        if (RELATIVE_SPIN) {
            load[base + 2u] = vec4<f32>(partner_spin, 0.0);
        }
    }
}
