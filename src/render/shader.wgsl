// glovetwin's scene shader: Lambert + a weak Blinn highlight under one directional light with a
// filtered shadow map, a hemispheric ambient, a procedural floor grid and unlit overlays.
//
// One fragment entry point per material (fs_lit, fs_floor, fs_unlit) rather than a branch on
// it: llvmpipe runs both sides of a branch under a mask, so a branch would make every pixel
// pay for the floor's grid and the lit parts' highlight.

// Pipeline constants, so that what a frame does not use is compiled out (llvmpipe would run a
// branch on a uniform anyway): the shadow lookups, and the sRGB encode where the target's
// store encodes.
override SHADOWS: bool = true;
override ENCODE: bool = false;

struct Globals {
    clip_from_world: mat4x4<f32>,
    light_clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: unit vector towards the light; w: unused.
    light_dir: vec4<f32>,
    // rgb: light intensity; a: ambient strength.
    light_color: vec4<f32>,
    // x: grid spacing (m); y: shadow-map texel size (uv); zw: unused.
    misc: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(1) @binding(0) var shadow_map: texture_depth_2d;
@group(1) @binding(1) var shadow_sampler: sampler_comparison;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) color: vec4<f32>,
    // x: material (0 lit, 1 floor grid, 2 unlit).
    @location(10) params: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // One colour per instance: flat, not interpolated.
    @location(2) @interpolate(flat) color: vec4<f32>,
    // The light's view: shadow-map uv and depth (affine in the world, so interpolated exactly).
    @location(3) light: vec3<f32>,
};

fn world_from_mesh(i: InstanceIn) -> mat4x4<f32> {
    return mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
}

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let world = world_from_mesh(i) * vec4<f32>(v.position, 1.0);
    let normal_from_mesh = mat3x3<f32>(i.n0.xyz, i.n1.xyz, i.n2.xyz);
    var out: VertexOut;
    out.clip = g.clip_from_world * world;
    out.world = world.xyz;
    out.normal = normal_from_mesh * v.normal;
    out.color = i.color;
    let light = g.light_clip_from_world * world;
    out.light = vec3<f32>(light.x * 0.5 + 0.5, 0.5 - light.y * 0.5, light.z);
    return out;
}

@vertex
fn vs_shadow(v: VertexIn, i: InstanceIn) -> @builtin(position) vec4<f32> {
    return g.light_clip_from_world * world_from_mesh(i) * vec4<f32>(v.position, 1.0);
}

// The lit fraction at `light` (the shadow map's uv and depth): one bilinear comparison tap, a
// 2×2-texel PCF. At about a texel per pixel (see `targets::shadow_size`) its penumbra looks
// like a 3×3 PCF's, whose four bilinear taps cost 1.2× the whole frame on llvmpipe (nine
// point taps 1.4×).
fn lit_fraction(light: vec3<f32>) -> f32 {
    if !SHADOWS {
        return 1.0;
    }
    if any(light.xy < vec2<f32>(0.0)) || any(light.xy > vec2<f32>(1.0)) || light.z > 1.0 {
        return 1.0;
    }
    return textureSampleCompareLevel(shadow_map, shadow_sampler, light.xy, light.z);
}

// Lambert, ambient and shadow for a surface of `albedo` facing `n`.
fn diffuse_lit(n: vec3<f32>, albedo: vec3<f32>, shadow: f32) -> vec3<f32> {
    let diffuse = max(dot(n, g.light_dir.xyz), 0.0) * shadow;
    let sky = mix(0.55, 1.0, n.z * 0.5 + 0.5);
    return albedo * (g.light_color.a * sky + diffuse * g.light_color.rgb);
}

// The robot, the table and the ball: Lambert and a weak Blinn highlight (exponent 48, by
// squaring: llvmpipe's pow is an exp2 and a log2 per channel).
@fragment
fn fs_lit(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let shadow = lit_fraction(in.light);
    let v = normalize(g.eye.xyz - in.world);
    let x = max(dot(n, normalize(g.light_dir.xyz + v)), 0.0);
    let x2 = x * x;
    let x4 = x2 * x2;
    let x16 = x4 * x4 * x4 * x4;
    let specular = x16 * x16 * x16 * 0.08 * shadow;
    return encode(diffuse_lit(n, in.color.rgb, shadow) + vec3<f32>(specular));
}

// The floor: matte, facing up (the scene's floor is a level quad), with grid lines a pixel wide
// at any distance.
@fragment
fn fs_floor(in: VertexOut) -> @location(0) vec4<f32> {
    let cell = in.world.xy / g.misc.x;
    let d = abs(fract(cell - 0.5) - 0.5) / max(fwidth(cell), vec2<f32>(1e-6));
    let line = 1.0 - min(min(d.x, d.y), 1.0);
    let albedo = mix(in.color.rgb, in.color.rgb * 0.55, line);
    return encode(diffuse_lit(vec3<f32>(0.0, 0.0, 1.0), albedo, lit_fraction(in.light)));
}

// Overlays: their colour as is.
@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    return encode(in.color.rgb);
}

// ENCODE: the target is not sRGB, so encode here, with the sRGB curve an sRGB target's store
// applies (so that every backend draws the same pixels).
fn encode(rgb: vec3<f32>) -> vec4<f32> {
    if ENCODE {
        let c = clamp(rgb, vec3<f32>(0.0), vec3<f32>(1.0));
        let curve = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
        return vec4<f32>(select(curve, 12.92 * c, c <= vec3<f32>(0.0031308)), 1.0);
    }
    return vec4<f32>(rgb, 1.0);
}
