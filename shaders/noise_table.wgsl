// The density stage's table of the noise volumes' values (shared/noise_lattice_table): the
// first NOISE_TABLE_VOLUMES volumes of 16^3 values under the graph's seed, volume-major, then
// Z, Y, X. Run before a density dispatch that reads it whenever the params' seed is not the
// one it was last filled under (src/gpu/scene/encode.rs).

//#import shared/noise_hash
//#import shared/graph_params

// The graph's parameter buffer, as far as this stage reads it: slot 0 holds the seed. The
// pipeline is built for both bindings of it (`FixedPipelines::noise_table`).
struct GraphParams {
    slots: array<vec4<f32>, 1>,
}

@group(0) @binding(0) var<storage, read_write> noise_table: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= NOISE_TABLE_VOLUMES * 4096u {
        return;
    }
    let w = vec3<u32>(id.x & 15u, (id.x >> 4u) & 15u, (id.x >> 8u) & 15u);
    noise_table[id.x] = noise_value(w, id.x >> 12u, u32(graph_params.slots[0].x));
}
