// Uniform grid helpers. Cell coordinates are clamped to the grid: the clamp is
// monotone and never increases distances, so the 27-cell stencil stays exact
// even for particles outside the grid (they only cost efficiency).

fn cell_coord(p: vec3<f32>, params: SimParams) -> vec3<i32> {
    let c = floor((p - params.grid_origin.xyz) / params.grid_origin.w);
    let hi = vec3<f32>(params.grid_dims.xyz) - vec3<f32>(1.0);
    return vec3<i32>(clamp(c, vec3<f32>(0.0), hi));
}

fn cell_index(c: vec3<i32>, params: SimParams) -> u32 {
    let d = params.grid_dims;
    return u32(c.x) + d.x * (u32(c.y) + d.y * u32(c.z));
}
