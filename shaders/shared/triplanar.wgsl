// Tri-planar texturing of the rock texture sets: three projections of a set (along X, Y and Z)
// blended by the normal with the seed's narrowed weights. A set is read through
// `rock_texture(uv, set)` (rgb colour, a height), `rock_bump(uv, set)` (d height / d uv) and
// `rock_relief(uv, lod, set)` (the height at an explicit mip level, for the displacement
// march), which shared/rock evaluates procedurally and shared/rock_sampled reads from the
// textures baked from it at start-up; a module imports one of the two. One texture repeat spans
// one unit of uv. With displacement on, each projection first marches the eye ray into its own
// height map (the seed's displacement mapping) and reads colour and bump where the ray meets
// the relief. The sampled sets take their mip level from the uv's screen derivatives, so
// `rock_triplanar` and `rock_triplanar_gradient` must be called in uniform control flow of a
// fragment shader (not inside a branch on a value that varies per pixel).

// The screen-space footprint of the shaded point (dpdx and dpdy of its world position), which
// picks the displacement march's mip level; zero (the finest level) unless a fragment shader
// sets it.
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
// `eye_uv` and `eye_depth` are the eye direction along the projection's uv axes and along its
// axis; `lod` the mip level of the heights.
fn displaced_uv(uv: vec2<f32>, eye_uv: vec2<f32>, eye_depth: f32, scale: f32, lod: f32, tex_set: u32) -> vec2<f32> {
    let step = -eye_uv / max(eye_depth, 0.2) * (ROCK_RELIEF_DEPTH * scale * 0.1);
    // At step i the ray is 0.1 * i of the relief depth down; the relief at uv, 1 - height.
    var hit = 0.0;
    for (var i = 1; i <= 10; i++) {
        if 0.1 * f32(i) >= 1.0 - rock_relief(uv + step * f32(i), lod, tex_set) {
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
        if 0.1 * mid >= 1.0 - rock_relief(uv + step * mid, lod, tex_set) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return uv + step * hi;
}

// The uv a projection reads for plane coordinate q: displaced when displacement is on.
// `footprint` is the screen footprint in the projection's plane.
fn projection_uv(q: vec2<f32>, eye_uv: vec2<f32>, eye_depth: f32, footprint: mat2x2<f32>, scale: f32, tex_set: u32) -> vec2<f32> {
    if rock_displace {
        let lod = rock_lod(footprint[0] * scale, footprint[1] * scale);
        return displaced_uv(q, eye_uv, eye_depth, scale, lod, tex_set);
    }
    return q;
}

// The uvs of the three projections (along X: yz, along Y: zx, along Z: xy).
fn triplanar_uvs(p: vec3<f32>, scale: f32, tex_set: u32) -> array<vec2<f32>, 3> {
    let e = rock_eye;
    let f = rock_footprint;
    return array<vec2<f32>, 3>(
        projection_uv(p.yz * scale, e.yz, abs(e.x), mat2x2<f32>(f[0].yz, f[1].yz), scale, tex_set),
        projection_uv(p.zx * scale, e.zx, abs(e.y), mat2x2<f32>(f[0].zx, f[1].zx), scale, tex_set),
        projection_uv(p.xy * scale, e.xy, abs(e.z), mat2x2<f32>(f[0].xy, f[1].xy), scale, tex_set),
    );
}

// The seed's narrowed tri-planar blend: abs(N) - 0.2, times 7, cubed, clamped, normalised.
fn triplanar_weights(n: vec3<f32>) -> vec3<f32> {
    var w = (abs(n) - 0.2) * 7.0;
    w = max(w * w * w, vec3<f32>(0.0));
    return w / max(dot(w, vec3<f32>(1.0)), 1e-6);
}

// Tri-planar sample of set `tex_set` at world position `p` with normal `n`, `scale` repeats per
// unit: rgb colour, a height. Every projection is read, weight zero or not: texture reads are
// cheap next to a branch that breaks the screen derivatives.
fn rock_triplanar(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec4<f32> {
    let w = triplanar_weights(n);
    let uv = triplanar_uvs(p, scale, tex_set);
    return w.x * rock_texture(uv[0], tex_set) + w.y * rock_texture(uv[1], tex_set)
        + w.z * rock_texture(uv[2], tex_set);
}

// World-space gradient of the tri-planar height of `rock_triplanar` (each projection's bump map
// carried back along its two axes).
fn rock_triplanar_gradient(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec3<f32> {
    let w = triplanar_weights(n);
    let uv = triplanar_uvs(p, scale, tex_set);
    let bx = rock_bump(uv[0], tex_set);
    let by = rock_bump(uv[1], tex_set);
    let bz = rock_bump(uv[2], tex_set);
    let g = w.x * vec3<f32>(0.0, bx.x, bx.y) + w.y * vec3<f32>(by.y, 0.0, by.x)
        + w.z * vec3<f32>(bz.x, bz.y, 0.0);
    return g * scale;
}
