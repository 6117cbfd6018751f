// The noise volumes' value at lattice point i of volume `volume`, hashed where it is read
// (shared/noise). The density stage reads most of them from a table instead
// (shared/noise_lattice_table): the same values.

//#import shared/noise_hash

fn noise_lattice(i: vec3<i32>, volume: u32) -> f32 {
    return noise_value(bitcast<vec3<u32>>(i) & vec3<u32>(15u), volume, graph_seed());
}
