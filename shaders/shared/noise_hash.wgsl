// The value of the seed's noise volumes at a lattice point: a hash of the point (each axis
// 0..15), the volume index and the graph seed, in [-1, 1] (shared/noise).

//#import shared/hash

fn noise_value(w: vec3<u32>, volume: u32, seed: u32) -> f32 {
    let h = pcg3d(vec3<u32>(w.x | (volume << 4u), w.y | (seed << 4u), w.z));
    return unorm24(h.x) * 2.0 - 1.0;
}

// Volumes the density stage reads from its table of these values (shaders/noise_table.wgsl,
// shared/noise_lattice_table): the Noise Octave node's 16.
const NOISE_TABLE_VOLUMES: u32 = 16u;
