// Tri-planar texturing of the rock texture sets: three projections of a set (along X, Y and Z)
// blended by the normal with the seed's narrowed weights. A set is read through
// `rock_texture(uv, duv_dx, duv_dy, set)` (rgb colour, a height) and
// `rock_bump(uv, duv_dx, duv_dy, set)` (d height / d uv), which shared/rock evaluates
// procedurally and shared/rock_sampled reads from the textures baked from it at start-up; a
// module imports one of the two. One texture repeat spans one unit of uv. With displacement on,
// each projection first marches the eye ray into its own height map (the seed's displacement
// mapping) and reads colour and bump where the ray meets the relief.

// The screen-space footprint of the shaded point (dpdx and dpdy of its world position), which
// picks the sampled textures' mip level; zero (the finest level) unless a fragment shader sets it.
var<private> rock_footprint: mat2x3<f32>;
// Displacement mapping (the rock renderer turns it on at --quality high, up close): the unit
// direction from the shaded point to the eye, and whether to displace.
var<private> rock_eye: vec3<f32>;
var<private> rock_displace: bool;

// The detail set: one for all rock, for the renderer's detail maps (sets 0 to 3 are the rock
// texture sets nodes pick).
const ROCK_DETAIL_SET: u32 = 4u;

// Depth of the relief in world units: height 1 lies on the surface, height 0 this far below.
const ROCK_RELIEF_DEPTH: f32 = 0.02;

// The seed's displacement: 10 steps along the eye ray down through the relief until the ray
// passes under the height map, then 5 bisection steps; the uv where it meets the relief.
// `eye_uv` and `eye_depth` are the eye direction along the projection's uv axes and along
// its axis.
fn displaced_uv(uv: vec2<f32>, eye_uv: vec2<f32>, eye_depth: f32, scale: f32, duv_dx: vec2<f32>, duv_dy: vec2<f32>, tex_set: u32) -> vec2<f32> {
    let step = -eye_uv / max(eye_depth, 0.2) * (ROCK_RELIEF_DEPTH * scale * 0.1);
    // At step i the ray is 0.1 * i of the relief depth down; the relief at uv, 1 - height.
    var hit = 0.0;
    for (var i = 1; i <= 10; i++) {
        let h = rock_texture(uv + step * f32(i), duv_dx, duv_dy, tex_set).a;
        if 0.1 * f32(i) >= 1.0 - h {
            hit = f32(i);
            break;
        }
    }
    if hit == 0.0 {
        return uv + step * 10.0;
    }
    var lo = hit - 1.0;
    var hi = hit;
    for (var i = 0; i < 5; i++) {
        let mid = 0.5 * (lo + hi);
        let h = rock_texture(uv + step * mid, duv_dx, duv_dy, tex_set).a;
        if 0.1 * mid >= 1.0 - h {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return uv + step * hi;
}

// The uv a projection reads for plane coordinate q: displaced when displacement is on.
fn projection_uv(q: vec2<f32>, eye_uv: vec2<f32>, eye_depth: f32, scale: f32, duv_dx: vec2<f32>, duv_dy: vec2<f32>, tex_set: u32) -> vec2<f32> {
    if rock_displace {
        return displaced_uv(q, eye_uv, eye_depth, scale, duv_dx, duv_dy, tex_set);
    }
    return q;
}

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
    let e = rock_eye;
    var acc = vec4<f32>(0.0);
    // Dynamic branches skip projections whose weight is zero, as the seed does.
    if w.x > 0.0 {
        let uv = projection_uv(p.yz * scale, e.yz, abs(e.x), scale, fx.yz, fy.yz, tex_set);
        acc += w.x * rock_texture(uv, fx.yz, fy.yz, tex_set);
    }
    if w.y > 0.0 {
        let uv = projection_uv(p.zx * scale, e.zx, abs(e.y), scale, fx.zx, fy.zx, tex_set);
        acc += w.y * rock_texture(uv, fx.zx, fy.zx, tex_set);
    }
    if w.z > 0.0 {
        let uv = projection_uv(p.xy * scale, e.xy, abs(e.z), scale, fx.xy, fy.xy, tex_set);
        acc += w.z * rock_texture(uv, fx.xy, fy.xy, tex_set);
    }
    return acc;
}

// World-space gradient of the tri-planar height of `rock_triplanar` (each projection's bump map
// carried back along its two axes).
fn rock_triplanar_gradient(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec3<f32> {
    let w = triplanar_weights(n);
    let fx = rock_footprint[0] * scale;
    let fy = rock_footprint[1] * scale;
    let e = rock_eye;
    var g = vec3<f32>(0.0);
    if w.x > 0.0 {
        let uv = projection_uv(p.yz * scale, e.yz, abs(e.x), scale, fx.yz, fy.yz, tex_set);
        let b = rock_bump(uv, fx.yz, fy.yz, tex_set);
        g += w.x * vec3<f32>(0.0, b.x, b.y);
    }
    if w.y > 0.0 {
        let uv = projection_uv(p.zx * scale, e.zx, abs(e.y), scale, fx.zx, fy.zx, tex_set);
        let b = rock_bump(uv, fx.zx, fy.zx, tex_set);
        g += w.y * vec3<f32>(b.y, 0.0, b.x);
    }
    if w.z > 0.0 {
        let uv = projection_uv(p.xy * scale, e.xy, abs(e.z), scale, fx.xy, fy.xy, tex_set);
        let b = rock_bump(uv, fx.xy, fy.xy, tex_set);
        g += w.z * vec3<f32>(b.x, b.y, 0.0);
    }
    return g * scale;
}
