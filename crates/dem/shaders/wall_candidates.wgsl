// Per particle (new cell order): the triangles within r + skin, at list
// builds only, searched among those binned into the particle's cell
// (shared/tri_bins.wgsl) in ascending order, so the list is the one a search
// of every triangle gives. Rows: [count, triangle...]. The wall-contact
// histories are kept by original id and need no carrying.
//
// Per particle: whether it is near a wall (a candidate triangle, a plane
// within r + skin) or still holds a wall contact's history; wall_list lists
// those particles for wall_forces.
#import types
#import contact_law
#import periodic
#import grid

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> ident: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> planes: array<Plane>;
@group(0) @binding(5) var<storage, read> tri_world: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> wall_cand: array<u32>;
@group(0) @binding(7) var<storage, read> slot_mask: array<vec2<u32>>;
@group(0) @binding(8) var<storage, read_write> wall_flag: array<u32>;
@group(0) @binding(9) var<storage, read> tri_cell_start: array<u32>;
@group(0) @binding(10) var<storage, read> tri_binned: array<u32>;
@group(0) @binding(11) var<storage, read> worlds: array<WorldStep>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = linear_index(wid, nwg, lid);
    var world = 0u;
    if (i < params.n_particles) {
        world = world_of_particle(i, params);
    }
    if (i < params.n_particles && worlds[world].rebuild != 0u) {
        let pi = pos[i];
        let reach = pi.w + params.domain_min.w;
        let row = i * (WALL_CANDIDATES + 1u);
        var count = 0u;
        var first = 0u;
        var last = 0u;
        if (params.n_triangles > 0u) {
            let cell = world_first_cell(world, params) + cell_index(cell_coord(pi.xyz, params), params);
            first = tri_cell_start[cell];
            last = tri_cell_start[cell + 1u];
        }
        for (var k = first; k < last; k++) {
            let t = tri_binned[k];
            let a = tri_world[3u * t].xyz;
            let b = tri_world[3u * t + 1u].xyz;
            let c = tri_world[3u * t + 2u].xyz;
            // the particle's image that can meet the triangle (periodic.wgsl)
            let x = image_near(pi.xyz, min(a, min(b, c)), max(a, max(b, c)), params);
            let q = closest_point_triangle(x, a, b, c);
            let d = x - q;
            if (dot(d, d) < reach * reach) {
                if (count < WALL_CANDIDATES) {
                    wall_cand[row + 1u + count] = t;
                }
                count++;
            }
        }
        wall_cand[row] = min(count, WALL_CANDIDATES);
        atomicMax(&control[world].max_wall_candidates_seen, count);
        // Planes are static: a particle farther than r + skin cannot reach one
        // before the next build (that comes once any particle moved skin / 2).
        var near = count > 0u || slot_mask[ident[i].x].y != 0u;
        for (var p = 0u; p < params.n_planes; p++) {
            near = near || dot(pi.xyz - planes[p].point.xyz, planes[p].normal.xyz) < reach;
        }
        wall_flag[i] = select(0u, 1u, near);
    }
}
