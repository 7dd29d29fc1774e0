// glovetwin's scene shader: Lambert + a weak Blinn highlight under one directional light with a
// 3×3 PCF shadow map, a hemispheric ambient, a procedural floor grid and unlit overlays.

struct Globals {
    clip_from_world: mat4x4<f32>,
    light_clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: unit vector towards the light; w: 1 with shadows, 0 without.
    light_dir: vec4<f32>,
    // rgb: light intensity; a: ambient strength.
    light_color: vec4<f32>,
    // x: grid spacing (m); y: shadow-map texel size (uv); z: 1 to sRGB-encode in the shader.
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
    @location(2) color: vec4<f32>,
    @location(3) @interpolate(flat) material: f32,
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
    out.material = i.params.x;
    return out;
}

@vertex
fn vs_shadow(v: VertexIn, i: InstanceIn) -> @builtin(position) vec4<f32> {
    return g.light_clip_from_world * world_from_mesh(i) * vec4<f32>(v.position, 1.0);
}

fn lit_fraction(world: vec3<f32>) -> f32 {
    if g.light_dir.w < 0.5 {
        return 1.0;
    }
    let clip = g.light_clip_from_world * vec4<f32>(world, 1.0);
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || ndc.z > 1.0 {
        return 1.0;
    }
    var sum = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let offset = vec2<f32>(f32(dx), f32(dy)) * g.misc.y;
            sum += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + offset, ndc.z);
        }
    }
    return sum / 9.0;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Derivatives first, in uniform control flow.
    let cell = in.world.xy / g.misc.x;
    let width = fwidth(cell);
    if in.material > 1.5 {
        return encode(in.color.rgb);
    }
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    var albedo = in.color.rgb;
    if in.material > 0.5 {
        let d = abs(fract(cell - 0.5) - 0.5) / max(width, vec2<f32>(1e-6));
        let line = 1.0 - min(min(d.x, d.y), 1.0);
        albedo = mix(albedo, albedo * 0.55, line);
    }
    let l = g.light_dir.xyz;
    let v = normalize(g.eye.xyz - in.world);
    let h = normalize(l + v);
    let shadow = lit_fraction(in.world);
    let diffuse = max(dot(n, l), 0.0) * shadow;
    let specular = pow(max(dot(n, h), 0.0), 48.0) * 0.08 * shadow;
    let sky = mix(0.55, 1.0, n.z * 0.5 + 0.5);
    let ambient = g.light_color.a * sky;
    let rgb = albedo * (ambient + diffuse * g.light_color.rgb) + vec3<f32>(specular);
    return encode(rgb);
}

// misc.z = 1: the target is not sRGB (a post pass follows), so encode here.
fn encode(rgb: vec3<f32>) -> vec4<f32> {
    if g.misc.z > 0.5 {
        return vec4<f32>(pow(clamp(rgb, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2)), 1.0);
    }
    return vec4<f32>(rgb, 1.0);
}
