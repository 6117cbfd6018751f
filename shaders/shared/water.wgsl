// The water stage's shared types and helpers: the particle record, the per-step parameters, the
// seed's per-frame random number generator (urand), and density / normal look-ups in the roaming
// volume with textureLoad and manual trilinear filtering (r32float need not be filterable).
// Keep Particle and WaterParams in sync with src/gpu/water.rs.

//#import shared/volume
//#import shared/hash

const EMITTER: u32 = 0u;
const SLIDING: u32 = 1u;
const FALLING: u32 = 2u;
const FALLING_MIST: u32 = 3u;
const COLLISION_MIST: u32 = 4u;

struct Particle {
    position: vec3<f32>,
    // Low 8 bits: the type above; bits 8..: emitters' waterfall generation.
    kind: u32,
    // Emitters: x = spread (world units), y = particles per second.
    velocity: vec3<f32>,
    // Seconds lived; emitters: the fraction of a particle still owed.
    age: f32,
    // Fixed and unique for the particle's life.
    id: u32,
    // Sliding water: the rock normal it lies on (pack4x8snorm).
    normal: u32,
    // 0 falling .. 1 sliding: drives the billboard's smooth turn from the camera to the rock.
    blend: f32,
    // Seconds it may live.
    life: f32,
}

struct WaterParams {
    // Density texels along X, Y, Z.
    dims: vec3<u32>,
    window_first: i32,
    // Wetness texels along X, Y, Z (half resolution).
    wet_dims: vec3<u32>,
    voxel_size: f32,
    gravity: f32,
    dt: f32,
    time: f32,
    // Changed by the application every step (the seed's RandomCB).
    random_seed: f32,
    capacity: u32,
    generation: u32,
    inject_count: u32,
    frame: u32,
    // Wetness lost per step, and gained per water particle per step.
    dry_per_step: f32,
    wet_per_particle: f32,
    pad0: u32,
    pad1: u32,
}

// Wetness is accumulated in fixed point (u32 atomics), this many units per 1.0.
const WET_SCALE: f32 = 65536.0;

fn particle_type(p: Particle) -> u32 {
    return p.kind & 0xffu;
}

// A fixed random number in [0, 1] from a particle's id (speed, mist chance, size, texture).
fn particle_rand(id: u32, salt: u32) -> f32 {
    return unorm24(pcg3d(vec3<u32>(id, salt, 0x9e37u)).x);
}

var<private> random_seed: f32;

// The seed's generator: the application's per-frame seed times frac(pi * per-particle seed).
fn seed_random(seed: f32, frame_seed: f32) {
    random_seed = frame_seed * fract(3.14159265358979 * seed);
}

fn urand() -> f32 {
    random_seed = (((7271.2651132 * (random_seed + 0.12345678945687)) % 671.0) + 1.0) / 671.0;
    return random_seed;
}

fn not_finite(v: f32) -> bool {
    return (bitcast<u32>(v) & 0x7f800000u) == 0x7f800000u;
}

fn bad_vec(v: vec3<f32>) -> bool {
    return not_finite(v.x) || not_finite(v.y) || not_finite(v.z);
}

// Texel-space point (x, world slice, z) of a world position.
fn to_texel(p: vec3<f32>, voxel_size: f32) -> vec3<f32> {
    return vec3<f32>((p.x + 1.0) / voxel_size, p.y / voxel_size, (p.z + 1.0) / voxel_size);
}

// Index of wetness texel (x, world half-slice s, z) in the wrapped wetness buffer.
fn wet_index(dims: vec3<u32>, x: i32, s: i32, z: i32) -> u32 {
    let cx = u32(clamp(x, 0, i32(dims.x) - 1));
    let cz = u32(clamp(z, 0, i32(dims.z) - 1));
    return (cz * dims.y + wrap_row(s, dims.y)) * dims.x + cx;
}
