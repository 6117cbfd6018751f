// The mesh's vertex as stored: 16 bytes. The position stays three floats (exact: the CPU
// reference mesher and the exports compare it to 1e-4); the unit normal is octahedral, 12 bits
// per coordinate, and the occlusion 8 bits (the lighting volume's own precision), packed into
// one word: bits 0-11 normal u, 12-23 normal v, 24-31 occlusion. The mesher packs
// (`pack_normal`, `occlusion_byte`), the rock renderer unpacks. Keep in sync with src/volume/mc.rs
// (PackedVertex).

struct PackedVertex {
    position: vec3<f32>,
    normal_occlusion: u32,
}

// Unit vector onto the octahedron, unfolded into [-1, 1]^2.
fn oct_encode(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / max(abs(n.x) + abs(n.y) + abs(n.z), 1e-20);
    let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), p >= vec2<f32>(0.0));
    return select(p, (1.0 - abs(p.yx)) * s, n.z < 0.0);
}

fn oct_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), n.xy >= vec2<f32>(0.0));
    n = vec3<f32>(n.xy - s * t, n.z);
    return normalize(n);
}

// The normal's bits of the packed word (0-23).
fn pack_normal(n: vec3<f32>) -> u32 {
    let e = vec2<u32>(round((oct_encode(n) * 0.5 + 0.5) * 4095.0));
    return min(e.x, 4095u) | (min(e.y, 4095u) << 12u);
}

// The occlusion's 8 bits (bits 24-31 of the packed word, shifted down).
fn occlusion_byte(occlusion: f32) -> u32 {
    return u32(round(clamp(occlusion, 0.0, 1.0) * 255.0));
}

fn unpack_normal(packed: u32) -> vec3<f32> {
    let e = vec2<f32>(f32(packed & 4095u), f32((packed >> 12u) & 4095u)) / 4095.0;
    return oct_decode(e * 2.0 - 1.0);
}

fn unpack_occlusion(packed: u32) -> f32 {
    return f32(packed >> 24u) / 255.0;
}
