// The seed's noise volumes: each volume is 16^3 random values in [-1, 1], sampled trilinearly
// and repeating (texture space: one unit spans the whole volume). The values come from a hash of
// the lattice point, the volume index and the graph seed, so volumes are generated
// deterministically from the seed without any texture binding.

//#import shared/noise_lattice

fn graph_seed() -> u32 {
    return u32(graph_params.slots[0].x);
}

// One trilinear sample of random volume `volume` at texture-space coordinate `uvw`.
fn noise_volume(uvw: vec3<f32>, volume: u32) -> f32 {
    let t = uvw * 16.0;
    let c = floor(t);
    let f = t - c;
    let i = vec3<i32>(c);
    let n000 = noise_lattice(i, volume);
    let n100 = noise_lattice(i + vec3<i32>(1, 0, 0), volume);
    let n010 = noise_lattice(i + vec3<i32>(0, 1, 0), volume);
    let n110 = noise_lattice(i + vec3<i32>(1, 1, 0), volume);
    let n001 = noise_lattice(i + vec3<i32>(0, 0, 1), volume);
    let n101 = noise_lattice(i + vec3<i32>(1, 0, 1), volume);
    let n011 = noise_lattice(i + vec3<i32>(0, 1, 1), volume);
    let n111 = noise_lattice(i + vec3<i32>(1, 1, 1), volume);
    let x00 = mix(n000, n100, f.x);
    let x10 = mix(n010, n110, f.x);
    let x01 = mix(n001, n101, f.x);
    let x11 = mix(n011, n111, f.x);
    return mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z);
}

// Three decorrelated samples (for warps and colour noise).
fn noise_volume3(uvw: vec3<f32>, volume: u32) -> vec3<f32> {
    return vec3<f32>(
        noise_volume(uvw, volume),
        noise_volume(uvw + vec3<f32>(0.37, 0.11, 0.73), volume + 1u),
        noise_volume(uvw + vec3<f32>(0.61, 0.83, 0.29), volume + 2u),
    );
}
