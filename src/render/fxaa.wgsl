// A light FXAA: find edges by the luma contrast of the four neighbours and blend across them.
// Reads the frame as stored (sRGB-encoded bytes through a non-sRGB view), the way FXAA expects.

@group(0) @binding(0) var frame: texture_2d<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.299, 0.587, 0.114));
}

@fragment
fn fs_fxaa(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(frame));
    let p = vec2<i32>(pos.xy);
    let hi = size - vec2<i32>(1);
    let c = textureLoad(frame, p, 0).rgb;
    let n = textureLoad(frame, clamp(p + vec2<i32>(0, -1), vec2<i32>(0), hi), 0).rgb;
    let s = textureLoad(frame, clamp(p + vec2<i32>(0, 1), vec2<i32>(0), hi), 0).rgb;
    let e = textureLoad(frame, clamp(p + vec2<i32>(1, 0), vec2<i32>(0), hi), 0).rgb;
    let w = textureLoad(frame, clamp(p + vec2<i32>(-1, 0), vec2<i32>(0), hi), 0).rgb;
    let lc = luma(c);
    let ln = luma(n);
    let ls = luma(s);
    let le = luma(e);
    let lw = luma(w);
    let lo = min(lc, min(min(ln, ls), min(le, lw)));
    let hi_l = max(lc, max(max(ln, ls), max(le, lw)));
    let contrast = hi_l - lo;
    if contrast < max(0.05, hi_l * 0.125) {
        return vec4<f32>(c, 1.0);
    }
    // Blend towards the side across the edge, by how much the centre stands out.
    let vertical = abs(ln + ls - 2.0 * lc);
    let horizontal = abs(le + lw - 2.0 * lc);
    let average = (ln + ls + le + lw) * 0.25;
    let amount = clamp(abs(average - lc) / contrast, 0.0, 1.0) * 0.5;
    var other: vec3<f32>;
    if vertical >= horizontal {
        other = select(s, n, abs(ln - lc) >= abs(ls - lc));
    } else {
        other = select(w, e, abs(le - lc) >= abs(lw - lc));
    }
    return vec4<f32>(mix(c, other, amount), 1.0);
}
