// The rock-block flags: the density volume in blocks of BLOCK^3 texels (texel rows, so world
// slices wrap into them as they do into the rows), a block flagged when a trilinear sample whose
// lower corner lies in it can see a positive density (shaders/rock_blocks.wgsl). An occlusion
// ray crosses a clear block without sampling it: the same hits as sampling every step, at a
// load per block. Block b is texel b of an r32uint volume of block_dims(dims) texels
// (shared/volume). The importing stage declares `cfg: VolumeConfig` and
// `rock_blocks: texture_3d<u32>`.

// The texel (x, row, z) at the lower corner of the trilinear sample at texel-space point q
// (x, world slice, z; in the held window), clamped on X and Z as the sampler clamps.
fn sample_corner(q: vec3<f32>) -> vec3<i32> {
    let f = floor(q);
    return vec3<i32>(
        clamp(i32(f.x), 0, i32(cfg.dims.x) - 1),
        i32(wrap_row(i32(f.y), cfg.dims.y)),
        clamp(i32(f.z), 0, i32(cfg.dims.z) - 1),
    );
}

// Whether block b's flag is set: a sample whose lower corner lies in it may see rock.
fn block_may_hold_rock(b: vec3<u32>) -> bool {
    return textureLoad(rock_blocks, vec3<i32>(b), 0).x != 0u;
}

// Whether the trilinear sample at q may see rock: the flag of the block `ray_block` looks up.
fn sample_may_see_rock(q: vec3<f32>) -> bool {
    return block_may_hold_rock(vec3<u32>(sample_corner(q)) / BLOCK);
}

// Where a ray from p (texel space: x, world slice, z) in steps of `ray_step` stands at sample
// i, whose position q lies in the held window: .x = whether q's block is clear of rock, .y =
// the first sample index at or after which the ray may have left the block (at least i + 1,
// never past the block's true exit).
fn ray_block(p: vec3<f32>, ray_step: vec3<f32>, q: vec3<f32>, i: u32) -> vec2<u32> {
    let f = floor(q);
    let c = sample_corner(q);
    let b = vec3<u32>(c) / BLOCK;
    let n = block_dims(cfg.dims);
    let clear = !block_may_hold_rock(b);
    // The block's extent in texel space; the blocks on the X and Z faces reach on outwards
    // (the sampler clamps there), the rows' block is placed at q's world slice.
    let lo_c = vec3<f32>(b * BLOCK);
    let hi_c = min(lo_c + f32(BLOCK), vec3<f32>(cfg.dims));
    let big = 1e30;
    let y0 = f.y - f32(c.y) + lo_c.y;
    let lo = vec3<f32>(select(lo_c.x, -big, b.x == 0u), y0, select(lo_c.z, -big, b.z == 0u));
    let hi = vec3<f32>(
        select(hi_c.x, big, b.x + 1u >= n.x),
        y0 + hi_c.y - lo_c.y,
        select(hi_c.z, big, b.z + 1u >= n.z),
    );
    // Steps until the ray leaves the box on each axis; the smallest, less a margin for
    // rounding, rounded up.
    let inv = 1.0 / select(ray_step, vec3<f32>(1e-30), ray_step == vec3<f32>(0.0));
    let to_face = select((lo - p) * inv, (hi - p) * inv, ray_step > vec3<f32>(0.0));
    let t = select(to_face, vec3<f32>(big), ray_step == vec3<f32>(0.0));
    let exit = min(min(t.x, t.y), min(t.z, 1e6));
    let next = max(u32(max(ceil(exit - 1e-3), 0.0)), i + 1u);
    return vec2<u32>(select(0u, 1u, clear), next);
}
