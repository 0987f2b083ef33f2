// Per particle (new cell order): list every particle within r_i + r_j + skin
// from the 27 surrounding cells. List rows: [count, entry...], an entry being
// the partner's index, and for a pair that touched on the last step the
// IN_CONTACT bit and the contact's slot in this particle's history table.
// That table is keyed by original id, so it survives the sort; the build
// finds each touching pair's slot by the partner's original id. Two
// components of one clump never interact: they are one rigid body.
#import types
#import grid
#import pair_history

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> cell_start: array<u32>;
@group(0) @binding(4) var<storage, read> cell_fill: array<u32>;
@group(0) @binding(5) var<storage, read_write> nbr_list: array<u32>;
// (the pair histories, contact_hist: see pair_history.wgsl)
@group(0) @binding(7) var<storage, read_write> slot_mask: array<vec2<u32>>;
// ident.x: original id; ident.z: the clump (NO_CLUMP for a free sphere)
@group(0) @binding(8) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(9) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    if (i >= params.n_particles) {
        return;
    }
    let world = world_of_particle(i, params);
    if (worlds[world].rebuild == 0u) {
        return;
    }
    let first_cell = world_first_cell(world, params);
    let shift = worlds[world].sort_shift;
    let k_max = params.max_neighbours;
    let row = i * (k_max + 1u);
    let pi = pos[i];
    let id_i = ident[i];
    let clump_i = id_i.z;
    let masks = slot_mask[id_i.x];
    // slots whose contact is in the new list; the others are released
    var kept = 0u;
    let skin = params.domain_min.w;
    let c = cell_coord(pi.xyz, params);
    let dims = vec3<i32>(params.grid_dims.xyz);
    var count = 0u;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let cc = wrap_cell(c + vec3<i32>(dx, dy, dz), params);
                if (any(cc < vec3<i32>(0)) || any(cc >= dims)) {
                    continue;
                }
                let cell = first_cell + cell_index(cc, params);
                let start = cell_start[cell] + shift;
                let end = start + cell_fill[cell];
                for (var j = start; j < end; j++) {
                    if (j == i || (clump_i != NO_CLUMP && ident[j].z == clump_i)) {
                        continue;
                    }
                    let pj = pos[j];
                    let d = nearest_image(pi.xyz - pj.xyz, params);
                    let reach = pi.w + pj.w + skin;
                    if (dot(d, d) >= reach * reach) {
                        continue;
                    }
                    if (count < k_max) {
                        var entry = j;
                        var open = masks.x & ~kept;
                        if (open != 0u) {
                            let orig_j = ident[j].x;
                            while (open != 0u) {
                                let s = firstTrailingBit(open);
                                open &= open - 1u;
                                // the partner's id is stored as f32 bits: compared as bits
                                if (bitcast<u32>(pair_hist_load(id_i.x, s, 0u).w) == orig_j) {
                                    entry = j | IN_CONTACT | (s << SLOT_SHIFT);
                                    kept |= 1u << s;
                                    break;
                                }
                            }
                        }
                        nbr_list[row + 1u + count] = entry;
                    }
                    count++;
                }
            }
        }
    }
    nbr_list[row] = min(count, k_max);
    if (kept != masks.x) {
        slot_mask[id_i.x] = vec2<u32>(kept, masks.y);
    }
    atomicMax(&control[world].max_neighbours_seen, count);
}
