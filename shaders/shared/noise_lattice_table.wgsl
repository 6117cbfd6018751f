// The density stage's stand-in for shared/noise_lattice where its pipeline reads the table
// (gpu::StageTuning::noise_table): the first NOISE_TABLE_VOLUMES volumes read from the table
// shaders/noise_table.wgsl fills just before from the same hash (one load where a hash takes
// a dozen integer multiplies and shifts); the other volumes hashed as everywhere else. The
// same values either way.

//#import shared/noise_hash

@group(0) @binding(2) var<storage, read> noise_table: array<f32>;

fn noise_lattice(i: vec3<i32>, volume: u32) -> f32 {
    let w = bitcast<vec3<u32>>(i) & vec3<u32>(15u);
    if volume < NOISE_TABLE_VOLUMES {
        return noise_table[((volume * 16u + w.z) * 16u + w.y) * 16u + w.x];
    }
    return noise_value(w, volume, graph_seed());
}
