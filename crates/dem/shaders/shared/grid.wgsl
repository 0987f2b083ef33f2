// Uniform grid helpers. Cell coordinates are clamped to the grid: the clamp is
// monotone and never increases distances, so the 27-cell stencil stays exact
// even for particles outside the grid (they only cost efficiency). Along a
// periodic axis the period is cut into a whole number of cells (at least
// three, each at least one interaction range wide), and the stencil wraps.
#import periodic

fn cell_coord(p: vec3<f32>, params: SimParams) -> vec3<i32> {
    var c = floor((p - params.grid_origin.xyz) / params.grid_origin.w);
    if (PERIODIC_AXES != 0u) {
        let l = domain_period(params);
        for (var a = 0u; a < 3u; a++) {
            if (periodic_axis(a)) {
                c[a] = floor((p[a] - params.domain_min[a]) * (f32(params.grid_dims[a]) / l[a]));
            }
        }
    }
    let hi = vec3<f32>(params.grid_dims.xyz) - vec3<f32>(1.0);
    return vec3<i32>(clamp(c, vec3<f32>(0.0), hi));
}

fn cell_index(c: vec3<i32>, params: SimParams) -> u32 {
    let d = params.grid_dims;
    return u32(c.x) + d.x * (u32(c.y) + d.y * u32(c.z));
}

// Cell c of the stencil moved into the grid along each periodic axis (the
// neighbour of the last cell is the first); other axes as they are.
fn wrap_cell(c: vec3<i32>, params: SimParams) -> vec3<i32> {
    var w = c;
    if (PERIODIC_AXES != 0u) {
        let dims = vec3<i32>(params.grid_dims.xyz);
        for (var a = 0u; a < 3u; a++) {
            if (periodic_axis(a)) {
                if (w[a] < 0) {
                    w[a] += dims[a];
                } else if (w[a] >= dims[a]) {
                    w[a] -= dims[a];
                }
            }
        }
    }
    return w;
}
