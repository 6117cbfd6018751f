// The coarse lattice's occlusion at a fine lattice texel the occlusion stage left NOT_MARCHED
// (shared/volume): where the fill pass writes it (shaders/occlusion.wgsl), or where the
// lighting pass reads such a texel with LATTICE_FILL_IN_LIGHTING (shared/march_kind;
// shaders/lighting.wgsl). The importer defines `lattice_value(q)`: the lattice texel at q
// (x, world slice, z), as that stage reads the lattice.

//#import shared/volume

// Trilinear occlusion of the coarse lattice at fine lattice texel c, rock corners left out;
// 0 when every corner is rock. The coarse texels hold no NOT_MARCHED.
fn coarse_occlusion(c: vec3<i32>) -> f32 {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let hi = vec3<i32>(last.x, cfg.window_first + last.y, last.z);
    let lo = vec3<i32>(0, cfg.window_first, 0);
    let c0 = vec3<i32>(
        coarse_below(c.x, lo.x, hi.x),
        coarse_below(c.y, lo.y, hi.y),
        coarse_below(c.z, lo.z, hi.z),
    );
    let c1 = vec3<i32>(
        coarse_above(c.x, lo.x, hi.x),
        coarse_above(c.y, lo.y, hi.y),
        coarse_above(c.z, lo.z, hi.z),
    );
    let span = vec3<f32>(max(c1 - c0, vec3<i32>(1)));
    let f = vec3<f32>(c - c0) / span;
    var sum = 0.0;
    var weight = 0.0;
    for (var k = 0; k < 8; k++) {
        let pick = vec3<i32>(k & 1, (k >> 1) & 1, (k >> 2) & 1);
        let q = select(c0, c1, pick == vec3<i32>(1));
        let w3 = select(vec3<f32>(1.0) - f, f, pick == vec3<i32>(1));
        let w = w3.x * w3.y * w3.z + 1e-6;
        let v = lattice_value(q);
        if v >= 0.0 {
            sum += w * v;
            weight += w;
        }
    }
    return select(0.0, sum / max(weight, 1e-12), weight > 0.0);
}
