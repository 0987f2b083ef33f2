// Snapshot discs: one instance per particle cut by the section plane, drawn
// as an antialiased disc of its cut radius with a thin darker rim.
// Positions and radii are in pixels of the target (origin top left, y down).

#import view

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) centre: vec2<f32>,
    @location(1) @interpolate(flat) radius: f32,
    @location(2) @interpolate(flat) colour: vec4<f32>,
}

@vertex
fn vs_main(
    @builtin(vertex_index) corner: u32,
    @location(0) centre: vec2<f32>,
    @location(1) radius: f32,
    @location(2) colour: vec4<f32>,
) -> VsOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    // one pixel beyond the radius for the antialiased edge
    let p = centre + corners[corner % 6u] * (radius + 1.0);
    var out: VsOut;
    out.clip = to_clip(p);
    out.centre = centre;
    out.radius = radius;
    out.colour = colour;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    // in.clip.xy is the pixel centre in target pixels
    let d = distance(in.clip.xy, in.centre);
    let coverage = clamp(in.radius - d + 0.5, 0.0, 1.0);
    if coverage <= 0.0 {
        discard;
    }
    let rim = min(view.rim_px, 0.3 * in.radius);
    let t = clamp(d - (in.radius - rim) + 0.5, 0.0, 1.0);
    let rgb = mix(in.colour.rgb, in.colour.rgb * view.rim_shade, t);
    return vec4<f32>(rgb, coverage);
}
