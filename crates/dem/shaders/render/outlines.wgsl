// Snapshot outlines: one instance per polyline segment, drawn as an
// antialiased capsule (a quad around the segment, round ends so that joints
// close). Positions and widths are in pixels of the target (origin top left,
// y down).

#import view

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) p0: vec2<f32>,
    @location(1) @interpolate(flat) p1: vec2<f32>,
    @location(2) @interpolate(flat) half_width: f32,
    @location(3) @interpolate(flat) colour: vec4<f32>,
}

@vertex
fn vs_main(
    @builtin(vertex_index) corner: u32,
    @location(0) p0: vec2<f32>,
    @location(1) p1: vec2<f32>,
    @location(2) half_width: f32,
    @location(3) colour: vec4<f32>,
) -> VsOut {
    // (along, across) of the quad's corners: along 0 at p0, 1 at p1
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let c = corners[corner % 6u];
    let seg = p1 - p0;
    let len = length(seg);
    var dir = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        dir = seg / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    // one pixel beyond the half width for the antialiased edge
    let e = half_width + 1.0;
    let p = p0 + dir * (c.x * (len + 2.0 * e) - e) + normal * (c.y * e);
    var out: VsOut;
    out.clip = to_clip(p);
    out.p0 = p0;
    out.p1 = p1;
    out.half_width = half_width;
    out.colour = colour;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let q = in.clip.xy - in.p0;
    let seg = in.p1 - in.p0;
    let len2 = dot(seg, seg);
    var h = 0.0;
    if len2 > 1e-12 {
        h = clamp(dot(q, seg) / len2, 0.0, 1.0);
    }
    let d = length(q - seg * h);
    let coverage = clamp(in.half_width - d + 0.5, 0.0, 1.0);
    if coverage <= 0.0 {
        discard;
    }
    return vec4<f32>(in.colour.rgb, in.colour.a * coverage);
}
