// The volume stages' shared configuration and the roaming-Y addressing: the volume holds world
// slices [window_first, window_first + dims.y); world slice s lives in texel row s mod dims.y.
// Keep VolumeConfig in sync with src/gpu/stages.rs (VolumeConfig).

struct VolumeConfig {
    // Texels along X, Y, Z (texels sit at cell corners).
    dims: vec3<u32>,
    // Lowest world slice the volume holds.
    window_first: i32,
    // World size of one cell, the same along every axis.
    voxel_size: f32,
    // First world slice (density, lighting) or first world cell row (mesher) of this dispatch.
    first: i32,
    // Number of slices or cell rows of this dispatch.
    count: u32,
    // Mesher: cell rows per mesh chunk; chunk c is written to slot c mod `slots`.
    chunk_rows: u32,
    // Lighting: occlusion ray length in texels.
    ray_length: f32,
    // Lighting: samples per ray.
    samples: u32,
    // Lighting: number of rays.
    rays: u32,
    // Mesher: the largest chunk slot's capacity (each slot's own is in the mesher's slot_ranges).
    vertex_capacity: u32,
    // Mesher: number of chunk slots.
    slots: u32,
    // Mesher: cell rows per thread (divides chunk_rows; at most MAX_ROWS_PER_THREAD).
    rows_per_thread: u32,
    // Lighting: 1 to march the air texels face to face with rock, 0 to interpolate them from
    // the occlusion lattice like the rest.
    march_surface: u32,
    // Lighting: threads that march one texel's rays together (shared/march_list).
    ray_lanes: u32,
}

// Threads of a workgroup of the volume stages (density, occlusion, lighting) along X, world
// slices and Z. Keep in sync with VOLUME_WORKGROUP in src/gpu/stages.rs.
const VOLUME_WORKGROUP_X: u32 = 8u;
const VOLUME_WORKGROUP_Y: u32 = 4u;
const VOLUME_WORKGROUP_Z: u32 = 8u;
const VOLUME_WORKGROUP_THREADS: u32 = VOLUME_WORKGROUP_X * VOLUME_WORKGROUP_Y * VOLUME_WORKGROUP_Z;

// The global invocation id of thread `local` (its local invocation index) of workgroup `group`.
fn volume_thread(group: vec3<u32>, local: u32) -> vec3<u32> {
    let l = vec3<u32>(
        local % VOLUME_WORKGROUP_X,
        (local / VOLUME_WORKGROUP_X) % VOLUME_WORKGROUP_Y,
        local / (VOLUME_WORKGROUP_X * VOLUME_WORKGROUP_Y),
    );
    return group * vec3<u32>(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z) + l;
}

// floor(a / b): a float division corrected to exact (any |a| < 2^24). Integer / and % do not
// vectorise on CPU adapters and dominated the mesher there.
fn floor_div(a: i32, b: u32) -> i32 {
    let r = i32(b);
    var q = i32(floor(f32(a) / f32(b)));
    let m = a - q * r;
    q = select(q, q + 1, m >= r);
    q = select(q, q - 1, m < 0);
    return q;
}

// slice mod rows, in [0, rows).
fn wrap_row(slice: i32, rows: u32) -> u32 {
    return u32(slice - i32(rows) * floor_div(slice, rows));
}

// Density texel (x, world slice, z) of a volume holding `dims` texels from world slice
// `window_first`, clamped to the volume and the held window.
fn load_window(tex: texture_3d<f32>, c: vec3<i32>, dims: vec3<u32>, window_first: i32) -> f32 {
    let s = clamp(c.y, window_first, window_first + i32(dims.y) - 1);
    let t = vec3<i32>(clamp(c.x, 0, i32(dims.x) - 1), i32(wrap_row(s, dims.y)), clamp(c.z, 0, i32(dims.z) - 1));
    return textureLoad(tex, t, 0).x;
}

// Central-difference density gradient at texel c (spanning two texels), as `load_window`.
fn window_gradient(tex: texture_3d<f32>, c: vec3<i32>, dims: vec3<u32>, window_first: i32) -> vec3<f32> {
    let dx = vec3<i32>(1, 0, 0);
    let dy = vec3<i32>(0, 1, 0);
    let dz = vec3<i32>(0, 0, 1);
    return vec3<f32>(
        load_window(tex, c + dx, dims, window_first) - load_window(tex, c - dx, dims, window_first),
        load_window(tex, c + dy, dims, window_first) - load_window(tex, c - dy, dims, window_first),
        load_window(tex, c + dz, dims, window_first) - load_window(tex, c - dz, dims, window_first),
    );
}

// Trilinear texel of a volume texture at texel-space point t (x, world slice, z), clamped to
// the volume and the held window (edge values extend outwards): the CPU twin is
// `Volume::trilinear`. Callers pick the channel (density .x, normal .xyz, occlusion .w).
fn window_trilinear(tex: texture_3d<f32>, t: vec3<f32>, dims: vec3<u32>, window_first: i32) -> vec4<f32> {
    let first = f32(window_first);
    let top = vec3<f32>(f32(dims.x) - 2.0, first + f32(dims.y) - 2.0, f32(dims.z) - 2.0);
    let c = clamp(floor(t), vec3<f32>(0.0, first, 0.0), top);
    let f = clamp(t - c, vec3<f32>(0.0), vec3<f32>(1.0));
    let i = vec3<i32>(c);
    let r0 = i32(wrap_row(i.y, dims.y));
    let r1 = i32(wrap_row(i.y + 1, dims.y));
    let x00 = mix(textureLoad(tex, vec3<i32>(i.x, r0, i.z), 0), textureLoad(tex, vec3<i32>(i.x + 1, r0, i.z), 0), f.x);
    let x10 = mix(textureLoad(tex, vec3<i32>(i.x, r1, i.z), 0), textureLoad(tex, vec3<i32>(i.x + 1, r1, i.z), 0), f.x);
    let x01 = mix(textureLoad(tex, vec3<i32>(i.x, r0, i.z + 1), 0), textureLoad(tex, vec3<i32>(i.x + 1, r0, i.z + 1), 0), f.x);
    let x11 = mix(textureLoad(tex, vec3<i32>(i.x, r1, i.z + 1), 0), textureLoad(tex, vec3<i32>(i.x + 1, r1, i.z + 1), 0), f.x);
    return mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z);
}

// Texels per row of a volume staging buffer (shared/*_out_buffer): rows are padded to the 256
// bytes a buffer-to-texture copy needs. Keep in sync with src/gpu (STAGING_ROW_TEXELS).
const STAGING_ROW_TEXELS: u32 = 64u;

// Index of texel `at` of a 4-byte-texel volume of `dims` texels in its staging buffer: the
// texture's layout (x fastest, then rows, then slices along z) with padded rows.
fn staging_index(at: vec3<u32>, dims: vec3<u32>) -> u32 {
    let row = (dims.x + STAGING_ROW_TEXELS - 1u) / STAGING_ROW_TEXELS * STAGING_ROW_TEXELS;
    return (at.z * dims.y + at.y) * row + at.x;
}

// World position of texel column x, world slice `slice`, column z.
fn texel_world(x: f32, slice: f32, z: f32, voxel_size: f32) -> vec3<f32> {
    return vec3<f32>(-1.0 + x * voxel_size, slice * voxel_size, -1.0 + z * voxel_size);
}

// The occlusion lattice: along each axis the even texels plus the last one (X and Z: the far
// face; Y: even world slices plus the held window's two end slices). Occlusion is marched only
// there (shaders/occlusion.wgsl) and interpolated to the other texels (shaders/lighting.wgsl).
// It is stored in a texture of dims (x / 2 + 1, y, z / 2 + 1): X and Z compacted, Y in rows.

// Texels of the lattice's texture for a volume of `dims` texels (`lattice_dims` in src/gpu).
fn lattice_dims(dims: vec3<u32>) -> vec3<u32> {
    return vec3<u32>(dims.x / 2u + 1u, dims.y, dims.z / 2u + 1u);
}

// Lattice index of lattice coordinate c along X or Z (even c, or the odd last texel).
fn lattice_index(c: i32) -> i32 {
    return (c + 1) / 2;
}

// The j-th lattice coordinate of [lo, hi]: lo, then the even ones, then hi.
fn lattice_coord(j: u32, lo: i32, hi: i32) -> i32 {
    let g = lo - (lo & 1);
    return clamp(g + 2 * i32(j), lo, hi);
}

// How many lattice coordinates `lattice_coord` walks over [lo, hi]. Keep in sync with
// `lattice_count` in src/gpu/scene.rs.
fn lattice_count(lo: i32, hi: i32) -> u32 {
    let g = lo - (lo & 1);
    return u32((hi - g + 1) / 2 + 1);
}

// Whether coordinate c of [lo, hi] lies between two lattice coordinates (odd and not an end).
fn between_lattice(c: i32, lo: i32, hi: i32) -> bool {
    return (c & 1) == 1 && c != lo && c != hi;
}

// The rock-block flags' blocks (shared/rock_blocks): BLOCK^3 texels each, so many per axis.
const BLOCK: u32 = 4u;

fn block_dims(dims: vec3<u32>) -> vec3<u32> {
    return (dims + vec3<u32>(BLOCK - 1u)) / BLOCK;
}

// The coarse lattice, within the lattice: every fourth texel along each axis plus both ends.
// Away from the surface (beyond about NEAR_TEXELS), occlusion is smooth enough that only the
// coarse lattice is marched; the fine lattice texels there hold NOT_MARCHED until the
// occlusion stage's fill pass interpolates the coarse lattice at them (shaders/occlusion.wgsl).
const NEAR_TEXELS: f32 = 4.0;
const NOT_MARCHED: f32 = -2.0;

fn on_coarse(c: i32, lo: i32, hi: i32) -> bool {
    return (c & 3) == 0 || c == lo || c == hi;
}

// The coarse coordinates of [lo, hi] at or below and at or above c.
fn coarse_below(c: i32, lo: i32, hi: i32) -> i32 {
    return clamp(c - (c & 3), lo, hi);
}

fn coarse_above(c: i32, lo: i32, hi: i32) -> i32 {
    return clamp(c + ((4 - (c & 3)) & 3), lo, hi);
}
