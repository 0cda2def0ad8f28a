// Point clouds (workspaces) and markers as screen-facing round sprites: three
// vertices a sprite, expanded in clip space so that a sprite keeps its size in
// pixels. Clouds take their colour from a 256-entry colour map; markers carry
// their own colour and are drawn on top of everything.

struct View {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    viewport: vec4<f32>,  // width px, height px, pixel scale, unused
};

struct Cloud {
    // x: value at colour 0, y: 1 / (value range), z: sprite diameter px, w: unused
    range: vec4<f32>,
    lut: array<vec4<f32>, 256>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(1) @binding(0) var<uniform> cloud: Cloud;

struct SpriteOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) color: vec4<f32>,
};

// One triangle a sprite, circumscribing the unit disc: half the triangles of a
// quad, which is what a software rasterizer pays for with tiny sprites.
fn corner_of(index: u32) -> vec2<f32> {
    var corners = array<vec2<f32>, 3>(
        vec2<f32>(0.0, 2.0), vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0),
    );
    return corners[index];
}

fn expand(position: vec3<f32>, corner: vec2<f32>, diameter_px: f32) -> vec4<f32> {
    var clip = view.view_proj * vec4<f32>(position, 1.0);
    let size = diameter_px * view.viewport.z;
    clip.x += corner.x * size / view.viewport.x * clip.w;
    clip.y += corner.y * size / view.viewport.y * clip.w;
    return clip;
}

@vertex
fn vs_cloud(@builtin(vertex_index) vi: u32, @location(0) position: vec3<f32>, @location(1) value: f32) -> SpriteOut {
    // Clouds are plain vertex lists, each point three times (software
    // rasterizers run instanced draws an instance at a time).
    let corner = corner_of(vi % 3u);
    var out: SpriteOut;
    out.clip = expand(position, corner, cloud.range.z);
    let t = clamp((value - cloud.range.x) * cloud.range.y, 0.0, 1.0);
    out.color = cloud.lut[u32(round(t * 255.0))];
    out.corner = corner;
    return out;
}

@fragment
fn fs_cloud(in: SpriteOut) -> @location(0) vec4<f32> {
    let r2 = dot(in.corner, in.corner);
    if (r2 > 1.0) {
        discard;
    }
    // A little relief: darker towards the rim.
    let shade = 0.7 + 0.3 * sqrt(1.0 - r2);
    return vec4<f32>(in.color.rgb * shade, 1.0);
}

@vertex
fn vs_marker(@builtin(vertex_index) vi: u32, @location(0) position: vec3<f32>, @location(1) diameter_px: f32, @location(2) color: vec4<f32>) -> SpriteOut {
    let corner = corner_of(vi);
    var out: SpriteOut;
    out.clip = expand(position, corner, diameter_px);
    out.color = color;
    out.corner = corner;
    return out;
}

@fragment
fn fs_marker(in: SpriteOut) -> @location(0) vec4<f32> {
    if (dot(in.corner, in.corner) > 1.0) {
        discard;
    }
    return in.color;
}
