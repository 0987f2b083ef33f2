// The grid cells a mesh triangle is binned into at a list build: every cell
// that a point within TRI_BIN_REACH (the largest radius plus the skin) of the
// triangle can lie in, as the particles' cells are found (clamped to the grid;
// wrapped along a periodic axis), less the cells whose every point is farther
// than that from the triangle. A particle's candidate triangles are then the
// ones binned into its own cell, so a triangle within r + skin of it is never
// missed (the clamp is monotone) and the search costs the triangles near the
// particle, not all of them. Count and scatter take the same cells, by the
// same arithmetic.
#import grid
#import contact_law

override TRI_BIN_REACH: f32 = 0.0;

// The first cell of a triangle's box (unwrapped) and its cells per axis.
struct CellBox {
    lo: vec3<i32>,
    n: vec3<i32>,
}

fn axis_cell(x: f32, a: u32, params: SimParams) -> i32 {
    if (periodic_axis(a)) {
        let l = domain_period(params)[a];
        return i32(floor((x - params.domain_min[a]) * (f32(params.grid_dims[a]) / l)));
    }
    let hi = f32(params.grid_dims[a]) - 1.0;
    return i32(clamp(floor((x - params.grid_origin[a]) / params.grid_origin.w), 0.0, hi));
}

fn tri_cell_box(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, params: SimParams) -> CellBox {
    let lo = min(a, min(b, c)) - vec3<f32>(TRI_BIN_REACH);
    let hi = max(a, max(b, c)) + vec3<f32>(TRI_BIN_REACH);
    var box: CellBox;
    for (var k = 0u; k < 3u; k++) {
        let c0 = axis_cell(lo[k], k, params);
        let c1 = axis_cell(hi[k], k, params);
        box.lo[k] = c0;
        // a periodic box wider than the period takes each cell once
        box.n[k] = min(c1 - c0 + 1, i32(params.grid_dims[k]));
    }
    return box;
}

fn box_size(box: CellBox) -> u32 {
    return u32(box.n.x * box.n.y * box.n.z);
}

// Cell `k` of the box (x fastest) before wrapping.
fn box_cell(box: CellBox, k: u32) -> vec3<i32> {
    let nx = u32(box.n.x);
    let ny = u32(box.n.y);
    return box.lo + vec3<i32>(i32(k % nx), i32((k / nx) % ny), i32(k / (nx * ny)));
}

// The cell's centre and half diagonal in space, the unwrapped cell along a
// periodic axis taken where it lies next to the triangle.
fn cell_centre(c: vec3<i32>, params: SimParams) -> vec4<f32> {
    var centre: vec3<f32>;
    var half: vec3<f32>;
    for (var a = 0u; a < 3u; a++) {
        if (periodic_axis(a)) {
            let w = domain_period(params)[a] / f32(params.grid_dims[a]);
            centre[a] = params.domain_min[a] + (f32(c[a]) + 0.5) * w;
            half[a] = 0.5 * w;
        } else {
            let w = params.grid_origin.w;
            centre[a] = params.grid_origin[a] + (f32(c[a]) + 0.5) * w;
            half[a] = 0.5 * w;
        }
    }
    return vec4<f32>(centre, length(half));
}

// Whether the triangle can come within TRI_BIN_REACH of a point of cell c
// of its box. An edge cell of a non-periodic axis holds every point beyond it
// too (the clamp), and a box around a whole period meets each cell at more
// than one image: both are kept without the distance test.
fn cell_reaches(box: CellBox, c: vec3<i32>, a: vec3<f32>, b: vec3<f32>, t: vec3<f32>,
                params: SimParams) -> bool {
    for (var k = 0u; k < 3u; k++) {
        let d = i32(params.grid_dims[k]);
        if (periodic_axis(k)) {
            if (box.n[k] == d) {
                return true;
            }
        } else if (c[k] == 0 || c[k] == d - 1) {
            return true;
        }
    }
    let cc = cell_centre(c, params);
    let q = closest_point_triangle(cc.xyz, a, b, t);
    let d = cc.xyz - q;
    let r = TRI_BIN_REACH + cc.w;
    // a margin for rounding: binning more is safe, fewer is not
    return dot(d, d) <= r * r * 1.0001 + 1e-12;
}

// The cell's index in the grid (wrapped along periodic axes).
fn box_cell_index(c: vec3<i32>, params: SimParams) -> u32 {
    var w = c;
    for (var a = 0u; a < 3u; a++) {
        if (periodic_axis(a)) {
            let d = i32(params.grid_dims[a]);
            w[a] = ((w[a] % d) + d) % d;
        }
    }
    return cell_index(w, params);
}

// What count and scatter both ask of box cell k of triangle (a, b, c): the
// grid index of the cell the triangle is binned into, or NOT_BINNED. One
// function, so that the two kernels take the same cells.
const NOT_BINNED: u32 = 0xffffffffu;

fn binned_cell(box: CellBox, k: u32, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>,
               params: SimParams) -> u32 {
    let cell = box_cell(box, k);
    if (cell_reaches(box, cell, a, b, c, params)) {
        return box_cell_index(cell, params);
    }
    return NOT_BINNED;
}
