// Copies the 3D viewport's texture into egui's render pass, one texel per
// pixel, with no filtering, no blending and no colour arithmetic. egui's own
// image shader (a filtered sample, a colour multiply, dithering and blending)
// costs a software rasterizer about as much per pixel as a filled panel, and
// the viewport is half the window.
//
// `fs_encode` is for a gamma (non-sRGB) window on a device that cannot give the
// sRGB texture a plain view (GL: no view formats): it reads the decoded value
// and encodes it again, which gives back the stored byte.
//
// The render pass's viewport is the 3D view's rectangle: one triangle covers
// it, and `uv` runs over 0..1 across it.

@group(0) @binding(0) var src: texture_2d<f32>;

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    // (0, 0), (2, 0), (0, 2) in uv: a triangle over the whole viewport.
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    var o: Out;
    o.pos = vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
    o.uv = vec2<f32>(x, y);
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(src));
    let texel = clamp(floor(in.uv * size), vec2<f32>(0.0), size - vec2<f32>(1.0));
    return textureLoad(src, vec2<i32>(texel), 0);
}

fn encode(c: f32) -> f32 {
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

@fragment
fn fs_encode(in: Out) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(src));
    let texel = clamp(floor(in.uv * size), vec2<f32>(0.0), size - vec2<f32>(1.0));
    let c = textureLoad(src, vec2<i32>(texel), 0);
    return vec4<f32>(encode(c.r), encode(c.g), encode(c.b), c.a);
}
