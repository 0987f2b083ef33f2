// The snapshot target, shared by the render shaders. Host mirror: the
// `View` uniform written in src/output/snapshot.rs.

struct View {
    // target size in pixels
    size_px: vec2<f32>,
    // width of the darker disc rim in pixels (capped at 0.3 of a disc's radius)
    rim_px: f32,
    // the rim's colour is the fill's times this
    rim_shade: f32,
}

@group(0) @binding(0) var<uniform> view: View;

// Pixels (origin top left, y down) to clip space.
fn to_clip(p: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(p.x / view.size_px.x * 2.0 - 1.0, 1.0 - p.y / view.size_px.y * 2.0, 0.0, 1.0);
}
