// Tri-planar texturing of the rock texture sets: three projections of a set (along X, Y and Z)
// blended by the normal with the seed's narrowed weights. A set is read through
// `rock_texture(uv, duv_dx, duv_dy, set)` (rgb colour, a height) and
// `rock_bump(uv, duv_dx, duv_dy, set)` (d height / d uv), which shared/rock evaluates
// procedurally and shared/rock_sampled reads from the textures baked from it at start-up; a
// module imports one of the two. One texture repeat spans one unit of uv.

// The screen-space footprint of the shaded point (dpdx and dpdy of its world position), which
// picks the sampled textures' mip level; zero (the finest level) unless a fragment shader sets it.
var<private> rock_footprint: mat2x3<f32>;

// The seed's narrowed tri-planar blend: abs(N) - 0.2, times 7, cubed, clamped, normalised.
fn triplanar_weights(n: vec3<f32>) -> vec3<f32> {
    var w = (abs(n) - 0.2) * 7.0;
    w = max(w * w * w, vec3<f32>(0.0));
    return w / max(dot(w, vec3<f32>(1.0)), 1e-6);
}

// Tri-planar sample of set `tex_set` at world position `p` with normal `n`, `scale` repeats per
// unit: rgb colour, a height.
fn rock_triplanar(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec4<f32> {
    let w = triplanar_weights(n);
    let fx = rock_footprint[0] * scale;
    let fy = rock_footprint[1] * scale;
    var acc = vec4<f32>(0.0);
    // Dynamic branches skip projections whose weight is zero, as the seed does.
    if w.x > 0.0 { acc += w.x * rock_texture(p.yz * scale, fx.yz, fy.yz, tex_set); }
    if w.y > 0.0 { acc += w.y * rock_texture(p.zx * scale, fx.zx, fy.zx, tex_set); }
    if w.z > 0.0 { acc += w.z * rock_texture(p.xy * scale, fx.xy, fy.xy, tex_set); }
    return acc;
}

// World-space gradient of the tri-planar height of `rock_triplanar` (each projection's bump map
// carried back along its two axes).
fn rock_triplanar_gradient(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec3<f32> {
    let w = triplanar_weights(n);
    let fx = rock_footprint[0] * scale;
    let fy = rock_footprint[1] * scale;
    var g = vec3<f32>(0.0);
    if w.x > 0.0 {
        let b = rock_bump(p.yz * scale, fx.yz, fy.yz, tex_set);
        g += w.x * vec3<f32>(0.0, b.x, b.y);
    }
    if w.y > 0.0 {
        let b = rock_bump(p.zx * scale, fx.zx, fy.zx, tex_set);
        g += w.y * vec3<f32>(b.y, 0.0, b.x);
    }
    if w.z > 0.0 {
        let b = rock_bump(p.xy * scale, fx.xy, fy.xy, tex_set);
        g += w.z * vec3<f32>(b.x, b.y, 0.0);
    }
    return g * scale;
}
