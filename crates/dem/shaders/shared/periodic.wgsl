// Periodic boundaries (LIGGGHTS' `boundary p`, EDEM's periodic domains):
// along a periodic axis the domain's two faces are one, a particle leaving
// through one re-enters through the other, and two particles meet through
// the nearest of their images. The period is the domain's extent on that
// axis; positions are kept in [min, min + period).
//
// Specialised per world when the pipeline is built (src/engine/world.rs):
// bit a set when axis a is periodic. A branch on a constant costs nothing,
// so a world with no periodic axis runs the same code as before to the bit.
override PERIODIC_AXES: u32 = 0u;

fn periodic_axis(a: u32) -> bool {
    return (PERIODIC_AXES & (1u << a)) != 0u;
}

fn domain_period(params: SimParams) -> vec3<f32> {
    return params.domain_max.xyz - params.domain_min.xyz;
}

// The separation d = p_i - p_j of two positions inside the domain, taken to
// the nearest image along each periodic axis (|d_a| <= period_a / 2).
fn nearest_image(d: vec3<f32>, params: SimParams) -> vec3<f32> {
    var e = d;
    if (PERIODIC_AXES != 0u) {
        let l = domain_period(params);
        for (var a = 0u; a < 3u; a++) {
            if (periodic_axis(a)) {
                if (e[a] > 0.5 * l[a]) {
                    e[a] -= l[a];
                } else if (e[a] < -0.5 * l[a]) {
                    e[a] += l[a];
                }
            }
        }
    }
    return e;
}

// A position moved back into [min, min + period) along each periodic axis
// (a particle moves far less than a period in one step).
fn wrap_position(x: vec3<f32>, params: SimParams) -> vec3<f32> {
    var y = x;
    if (PERIODIC_AXES != 0u) {
        let l = domain_period(params);
        let lo = params.domain_min.xyz;
        for (var a = 0u; a < 3u; a++) {
            if (periodic_axis(a)) {
                if (y[a] >= lo[a] + l[a]) {
                    y[a] -= l[a];
                } else if (y[a] < lo[a]) {
                    y[a] += l[a];
                }
            }
        }
    }
    return y;
}

// The image of position p nearest, along each periodic axis, to the span
// [lo, hi] of a mesh triangle: the one image that can touch it when the
// triangle spans at most the period less twice the reach, and p itself
// when p lies within the span (a mesh that spans the whole period, a floor
// say, tiles with its images). The scene's check refuses meshes between.
fn image_near(p: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>, params: SimParams) -> vec3<f32> {
    var y = p;
    if (PERIODIC_AXES != 0u) {
        let l = domain_period(params);
        for (var a = 0u; a < 3u; a++) {
            if (periodic_axis(a)) {
                let below = lo[a] - p[a];
                let above = p[a] - hi[a];
                let here = max(max(below, above), 0.0);
                let back = max(max(below + l[a], above - l[a]), 0.0);
                let on = max(max(below - l[a], above + l[a]), 0.0);
                if (back < here && back <= on) {
                    y[a] = p[a] - l[a];
                } else if (on < here) {
                    y[a] = p[a] + l[a];
                }
            }
        }
    }
    return y;
}
