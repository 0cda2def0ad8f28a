// Lines (ground grid, axis ticks, object edges): each segment a screen-space
// quad of two triangles, as a plain vertex list (six vertices a segment, each
// carrying both ends), so that a line is `width` px wide at a 720-px-high view
// and proportionally wider in a larger picture. Depth tested.

struct View {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    viewport: vec4<f32>,  // width px, height px, pixel scale, unused
};

@group(0) @binding(0) var<uniform> view: View;

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) a: vec3<f32>,
    @location(1) b: vec3<f32>,
    @location(2) color: vec4<f32>,
    // x: 0 at a, 1 at b; y: −1 or +1, the side; z: width px at 720 px.
    @location(3) corner: vec3<f32>,
) -> LineOut {
    let ca = view.view_proj * vec4<f32>(a, 1.0);
    let cb = view.view_proj * vec4<f32>(b, 1.0);
    let size = view.viewport.xy;
    // Screen direction of the segment (ends behind the eye clamped forward).
    let wa = max(ca.w, 1e-4);
    let wb = max(cb.w, 1e-4);
    let sa = ca.xy / wa * size;
    let sb = cb.xy / wb * size;
    var d = sb - sa;
    if (dot(d, d) < 1e-12) {
        d = vec2<f32>(1.0, 0.0);
    }
    let n = normalize(vec2<f32>(-d.y, d.x));
    var clip = select(ca, cb, corner.x > 0.5);
    let half = 0.5 * corner.z * max(view.viewport.z, 1.0);
    // Two px of clip space per viewport px (NDC spans 2).
    clip.x += n.x * corner.y * half * 2.0 / size.x * clip.w;
    clip.y += n.y * corner.y * half * 2.0 / size.y * clip.w;
    var out: LineOut;
    out.clip = clip;
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: LineOut) -> @location(0) vec4<f32> {
    return in.color;
}
