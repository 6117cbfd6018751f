// Integer hashing: pcg3d (Jarzynski and Olano, "Hash Functions for GPU Rendering", 2020).
// Deterministic on every backend, so the same seed gives the same rock everywhere.

fn pcg3d(v_in: vec3<u32>) -> vec3<u32> {
    var v = v_in * 1664525u + 1013904223u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v ^= v >> vec3<u32>(16u);
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    return v;
}

// The top 24 bits of `h` as a float in [0, 1].
fn unorm24(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777215.0);
}
