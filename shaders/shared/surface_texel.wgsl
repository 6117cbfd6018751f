// The air texels face to face with rock, where the mesh's vertices and the sliding water read
// the occlusion and where it changes fastest: each marched itself (shared/occlusion_march)
// unless `cfg.march_surface` is SURFACE_INTERPOLATED or it is a lattice texel the occlusion
// stage marched already (the same march). Where they are marched is the adapter's choice
// (`StageTuning::surface_with_lattice` in src/gpu/stages.rs): by the lighting pass
// (shaders/lighting.wgsl), or by the occlusion stage (shaders/occlusion.wgsl) in the dispatch
// that marches the lattice, so that a GPU has both marches in flight at once. Also what the
// lighting volume stores at a texel. The importing stage declares `cfg: VolumeConfig` and what
// shared/occlusion_march needs (`density_tex` among it).

//#import shared/volume
//#import shared/lighting_out
//#import shared/occlusion_march

// Values of `cfg.march_surface`: not marched (every texel interpolates the lattice), marched
// by the lighting pass, or by the occlusion stage. Keep in sync with src/gpu/stages.rs.
const SURFACE_INTERPOLATED: u32 = 0u;
const SURFACE_IN_LIGHTING: u32 = 1u;
const SURFACE_WITH_LATTICE: u32 = 2u;

// The densities of the 6 face neighbours of a texel: at it minus and plus each axis.
struct FaceNeighbours {
    lo: vec3<f32>,
    hi: vec3<f32>,
}

// The density at texel c (x, world slice, z), clamped as `load_window` clamps.
fn window_density(c: vec3<i32>) -> f32 {
    return load_window(density_tex, c, cfg.dims, cfg.window_first);
}

// The densities of the 6 face neighbours of texel c, from the density texture.
fn window_face_neighbours(c: vec3<i32>) -> FaceNeighbours {
    let dx = vec3<i32>(1, 0, 0);
    let dy = vec3<i32>(0, 1, 0);
    let dz = vec3<i32>(0, 0, 1);
    return FaceNeighbours(
        vec3<f32>(window_density(c - dx), window_density(c - dy), window_density(c - dz)),
        vec3<f32>(window_density(c + dx), window_density(c + dy), window_density(c + dz)),
    );
}

// Whether one of the face neighbours is rock.
fn next_to_rock(n: FaceNeighbours) -> bool {
    return any(max(n.lo, n.hi) > vec3<f32>(0.0));
}

// Whether air texel c (density d, face neighbours n) is a lattice texel that the occlusion
// stage marched (its value there is this texel's march: the same rays from the same point),
// as `lattice_marched` decides there from the same density and central differences.
fn marched_on_lattice(c: vec3<i32>, d: f32, n: FaceNeighbours) -> bool {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let on_lattice = !between_lattice(c.x, 0, last.x)
        && !between_lattice(c.y, cfg.window_first, cfg.window_first + last.y)
        && !between_lattice(c.z, 0, last.z);
    let g = n.hi - n.lo;
    return on_lattice && !beyond_rays(d, g) && lattice_marched(d, g, c);
}

// Whether air texel c (density d, face neighbours n) marches its own rays.
fn marches_itself(c: vec3<i32>, d: f32, n: FaceNeighbours) -> bool {
    return cfg.march_surface != SURFACE_INTERPOLATED && next_to_rock(n) && !marched_on_lattice(c, d, n);
}

// Whether the occlusion stage stores the lighting texel of air texel c (face neighbours n)
// itself, the lighting pass then leaving it as it is: with SURFACE_WITH_LATTICE every texel
// beside rock, those it marches as lattice texels too (with the value the lighting pass would
// give them, `air_mean` of their own lattice value), so that the surface's lighting is done
// with that stage's march (the mesher's occlusion pass may read it then, shaders/occlusion.wgsl
// `fill_and_mesh_occlusion`).
fn stored_with_lattice(n: FaceNeighbours) -> bool {
    return cfg.march_surface == SURFACE_WITH_LATTICE && next_to_rock(n);
}

// The mean of the values that are air (not negative) among the lattice neighbours 0 to 3 (a)
// and 4 to 7 (b), summed in that order; 0 when every one is rock.
fn air_mean(a: vec4<f32>, b: vec4<f32>) -> f32 {
    var sum = 0.0;
    var n = 0.0;
    for (var k = 0; k < 8; k++) {
        let v = select(b[k & 3], a[k & 3], k < 4);
        if v >= 0.0 {
            sum += v;
            n += 1.0;
        }
    }
    return select(0.0, sum / max(n, 1.0), n > 0.0);
}

// The normal from a texel's face neighbours: minus the density gradient (central
// differences, as `window_gradient`), normalised (straight up where it is 0).
fn texel_normal(n: FaceNeighbours) -> vec3<f32> {
    let g = n.hi - n.lo;
    let len = length(g);
    return select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-12);
}

// Texel (x, world slice, z) of thread `id` of a dispatch over the lighting slices.
fn lighting_texel(id: vec3<u32>) -> vec3<i32> {
    return vec3<i32>(i32(id.x), cfg.first + i32(id.y), i32(id.z));
}

// Stores texel c (thread id of a dispatch over the lighting slices) with the normal from its
// face neighbours `n` and its occlusion.
fn store_texel(id: vec3<u32>, c: vec3<i32>, n: FaceNeighbours, occlusion: f32) {
    let row = wrap_row(c.y, cfg.dims.y);
    store_lighting(vec3<u32>(id.x, row, id.z), cfg.dims, vec4<f32>(texel_normal(n) * 0.5 + 0.5, occlusion));
}
