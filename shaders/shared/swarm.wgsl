// The dragonfly swarm's shared records: one Dragonfly per fly in the ping-pong buffers, the
// SwarmConfig uniform every swarm stage reads, the mesh vertex of the three LOD meshes, and the
// world -> texel mapping of the roaming volume. Keep in sync with src/gpu/swarm.rs
// (Dragonfly, SwarmConfig, MeshVertex).

struct Dragonfly {
    position: vec3<f32>,
    // Wing-beat phase, radians in [0, 2 pi).
    phase: f32,
    velocity: vec3<f32>,
    id: u32,
}

struct SwarmConfig {
    // World positions of the two attractors (xyz).
    attractors: array<vec4<f32>, 2>,
    // xyz: low corner of the volume's box; w: world size of one cell.
    lo: vec4<f32>,
    // xyz: high corner of the box; w: time step in seconds.
    hi: vec4<f32>,
    // xyz: camera position (LOD choice); w: time in seconds.
    eye: vec4<f32>,
    dims: vec3<u32>,
    window_first: i32,
    count: u32,
    seed: u32,
    step: u32,
    // Entries per LOD instance list (= count).
    list_capacity: u32,
    // Top speed, world units per second.
    speed: f32,
    // Body length, world units.
    size: f32,
    // LOD 0 below this distance, LOD 1 below lod_far, else LOD 2.
    lod_near: f32,
    lod_far: f32,
    // First vertex of LOD 1 and of LOD 2 in the mesh buffer; vertices in all.
    lod_vertices: vec4<u32>,
}

// One vertex of a dragonfly mesh in body space (length 1 along +z, head forward, +y up).
struct MeshVertex {
    // xyz position; w: part (0 body, 1 fore wing, 2 hind wing).
    position: vec4<f32>,
    // xyz normal; w: unused.
    normal: vec4<f32>,
}

// Texel-space point (x, world slice, z) of a world position.
fn swarm_texel(p: vec3<f32>, lo: vec4<f32>) -> vec3<f32> {
    return vec3<f32>((p.x - lo.x) / lo.w, p.y / lo.w, (p.z - lo.z) / lo.w);
}

// Which LOD a dragonfly at distance `d` from the camera is drawn with.
fn swarm_lod(d: f32, near: f32, far: f32) -> u32 {
    return select(select(2u, 1u, d < far), 0u, d < near);
}
