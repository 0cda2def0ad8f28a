// Lit instanced meshes: spheres, cylinders, cones and boxes of the scene, opaque
// or translucent (friction cones). Colours are linear; the target encodes sRGB.

struct View {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,       // xyz: eye position, mm
    light: vec4<f32>,     // xyz: unit direction towards the key light; w: ambient
    viewport: vec4<f32>,  // width px, height px, pixel scale, unused
};

@group(0) @binding(0) var<uniform> view: View;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    // Columns of the normal matrix; n0.w = 1 draws the instance unlit.
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) unlit: f32,
};

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let model = mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
    let nmat = mat3x3<f32>(i.n0.xyz, i.n1.xyz, i.n2.xyz);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = view.view_proj * world;
    out.world = world.xyz;
    out.normal = nmat * v.normal;
    out.color = i.color;
    out.unlit = i.n0.w;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    if (in.unlit > 0.5) {
        return in.color;
    }
    var n = normalize(in.normal);
    let to_eye = normalize(view.eye.xyz - in.world);
    // Two-sided: cones are seen from inside too.
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let l = normalize(view.light.xyz);
    let key = max(dot(n, l), 0.0);
    let head = max(dot(n, to_eye), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.25;
    let ambient = view.light.w;
    let shade = ambient + 0.5 * key + 0.35 * head;
    return vec4<f32>(in.color.rgb * shade + vec3<f32>(spec), in.color.a);
}
