// Water simulation, one step: `begin` appends newly placed emitters and writes the indirect
// dispatch for the particles alive; `simulate` updates every particle of the five types in one
// pass and appends the survivors (and newborns) to the other buffer through an atomic counter;
// `finish` clamps the count to the capacity and writes the indirect draw (6 vertices each).
// Emitters output themselves plus new falling water; falling water (gravity, air resistance)
// collides with the rock through the density volume and turns into sliding water, sometimes
// bursting into collision mist; sliding water follows gravity projected on the rock (the
// lighting volume's normal) with friction, is kept on the surface and falls again over edges;
// falling water sheds falling mist at random; mist moves like falling water, dies sooner, and
// never turns back into water. Non-finite particles are culled. Water splats wetness.

//#import shared/water

struct Control {
    // Particles in the source buffer this step.
    count: u32,
    // Particles appended to the destination buffer (may exceed the capacity: those are dropped).
    appended: atomic<u32>,
    // The next unused particle id.
    next_id: atomic<u32>,
    // Particles dropped for want of capacity (running total).
    dropped: atomic<u32>,
    // Emitters that sat inside rock this step (they emit nothing).
    blocked: atomic<u32>,
    // Non-finite particles culled (running total).
    culled: atomic<u32>,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: WaterParams;
@group(0) @binding(1) var<storage, read_write> control: Control;
@group(0) @binding(2) var<storage, read_write> src: array<Particle>;
@group(0) @binding(3) var<storage, read_write> dst: array<Particle>;
@group(0) @binding(4) var<storage, read> emitters: array<Particle>;
@group(0) @binding(5) var density_tex: texture_3d<f32>;
@group(0) @binding(6) var lighting_tex: texture_3d<f32>;
@group(0) @binding(7) var<storage, read_write> wet_accum: array<atomic<u32>>;
// Indirect arguments: [0..3) the simulate dispatch, [4..8) the draw. Not bound in `simulate`.
@group(1) @binding(0) var<storage, read_write> args: array<u32, 8>;

const WORKGROUP: u32 = 64u;
// Most new water particles one emitter makes per step.
const MAX_EMIT: u32 = 32u;
const AIR_DRAG: f32 = 0.35;
const MIST_DRAG: f32 = 2.2;
const SLIDE_FRICTION: f32 = 1.2;

// Density at a world position; air (-1) outside the held window on Y.
fn density_at(p: vec3<f32>) -> f32 {
    let q = to_texel(p, params.voxel_size);
    let lo = f32(params.window_first);
    if q.y < lo || q.y > lo + f32(params.dims.y - 1u) {
        return -1.0;
    }
    return window_trilinear(density_tex, q, params.dims, params.window_first).x;
}

// The rock's outward normal near p (lighting volume, trilinear), or zero where it is undefined.
fn normal_at(p: vec3<f32>) -> vec3<f32> {
    let q = to_texel(p, params.voxel_size);
    let n = window_trilinear(lighting_tex, q, params.dims, params.window_first).xyz * 2.0 - 1.0;
    let len = length(n);
    if len < 0.2 {
        return vec3<f32>(0.0);
    }
    return n / len;
}

fn inside_box(p: vec3<f32>) -> bool {
    let lo_y = f32(params.window_first) * params.voxel_size;
    let hi_x = -1.0 + f32(params.dims.x - 1u) * params.voxel_size;
    let hi_z = -1.0 + f32(params.dims.z - 1u) * params.voxel_size;
    return p.x >= -1.0 && p.x <= hi_x && p.z >= -1.0 && p.z <= hi_z && p.y >= lo_y;
}

fn emit(p: Particle) {
    let i = atomicAdd(&control.appended, 1u);
    if i < params.capacity {
        dst[i] = p;
    } else {
        atomicAdd(&control.dropped, 1u);
    }
}

fn new_id() -> u32 {
    return atomicAdd(&control.next_id, 1u);
}

fn splat(p: vec3<f32>, amount: f32) {
    let q = to_texel(p, params.voxel_size * 2.0);
    let c = vec3<i32>(round(q));
    let d = vec3<i32>(params.wet_dims);
    if c.x < 0 || c.z < 0 || c.x >= d.x || c.z >= d.z {
        return;
    }
    atomicAdd(&wet_accum[wet_index(params.wet_dims, c.x, c.y, c.z)], u32(amount * WET_SCALE));
}

fn random_dir() -> vec3<f32> {
    let z = urand() * 2.0 - 1.0;
    let a = urand() * 6.2831853;
    let r = sqrt(max(1.0 - z * z, 0.0));
    return vec3<f32>(r * cos(a), z, r * sin(a));
}

fn mist(position: vec3<f32>, velocity: vec3<f32>, kind: u32, life: f32) -> Particle {
    return Particle(position, kind, velocity, 0.0, new_id(), 0u, 0.0, life);
}

@compute @workgroup_size(1)
fn begin() {
    var n = control.count;
    for (var i = 0u; i < params.inject_count; i++) {
        if n >= params.capacity {
            atomicAdd(&control.dropped, params.inject_count - i);
            break;
        }
        var e = emitters[i];
        e.id = new_id();
        src[n] = e;
        n += 1u;
    }
    control.count = n;
    atomicStore(&control.appended, 0u);
    atomicStore(&control.blocked, 0u);
    args[0] = (n + WORKGROUP - 1u) / WORKGROUP;
    args[1] = 1u;
    args[2] = 1u;
}

fn update_emitter(e_in: Particle) {
    var e = e_in;
    if (e.kind >> 8u) != params.generation {
        return; // its waterfall was removed or replaced
    }
    if density_at(e.position) > 0.0 {
        atomicAdd(&control.blocked, 1u);
        emit(e);
        return;
    }
    let spread = e.velocity.x;
    let owed = e.age + e.velocity.y * params.dt;
    let n = min(u32(floor(owed)), MAX_EMIT);
    e.age = min(owed - f32(n), 1.0);
    emit(e);
    for (var k = 0u; k < n; k++) {
        let a = urand() * 6.2831853;
        let r = sqrt(urand()) * spread;
        let offset = vec3<f32>(cos(a) * r, -urand() * params.voxel_size, sin(a) * r);
        let v = vec3<f32>(offset.x, 0.0, offset.z) * 2.0 + vec3<f32>(0.0, -0.15 - 0.2 * urand(), 0.0);
        let life = 5.0 + 2.0 * urand();
        emit(Particle(e.position + offset, FALLING, v, 0.0, new_id(), 0u, 0.0, life));
    }
}

// Falling water and both mists: gravity, air resistance, collisions sub-stepped so a fast
// particle does not tunnel through thin rock.
fn update_falling(p_in: Particle, kind: u32) {
    var p = p_in;
    let is_mist = kind != FALLING;
    let g = vec3<f32>(0.0, -params.gravity, 0.0) * select(1.0, 0.3, is_mist);
    var v = (p.velocity + g * params.dt) * exp(-select(AIR_DRAG, MIST_DRAG, is_mist) * params.dt);
    let step = v * params.dt;
    let subs = u32(clamp(ceil(length(step) / (0.5 * params.voxel_size)), 1.0, 8.0));
    var pos = p.position;
    var hit = false;
    for (var s = 0u; s < subs; s++) {
        let next = pos + step / f32(subs);
        if density_at(next) > 0.0 {
            hit = true;
            break;
        }
        pos = next;
    }
    if !inside_box(pos) {
        return;
    }
    p.blend = max(p.blend - 4.0 * params.dt, 0.0);
    if hit {
        if is_mist {
            return; // mist that meets the rock is gone
        }
        var n = normal_at(pos);
        if dot(n, n) == 0.0 {
            n = -normalize(v + vec3<f32>(0.0, 1e-6, 0.0));
        }
        let speed = length(v);
        if urand() < 0.5 * saturate(speed / 1.5) {
            let bounce = reflect(v, n) * 0.35;
            let count = 1u + u32(urand() * 2.0);
            for (var k = 0u; k < count; k++) {
                let mv = bounce + random_dir() * 0.25 * speed;
                emit(mist(pos, mv, COLLISION_MIST, 0.4 + 0.5 * urand()));
            }
        }
        p.kind = SLIDING;
        p.velocity = (v - n * dot(v, n)) * 0.6;
        p.normal = pack4x8snorm(vec4<f32>(n, 0.0));
        p.position = pos;
        splat(pos, params.wet_per_particle);
        emit(p);
        return;
    }
    p.position = pos;
    p.velocity = v;
    if !is_mist {
        let chance = (0.002 + 0.01 * particle_rand(p.id, 3u)) * saturate(length(v));
        if urand() < chance {
            let mv = v * 0.6 + random_dir() * 0.15;
            emit(mist(pos, mv, FALLING_MIST, 0.8 + 0.8 * urand()));
        }
        if density_at(pos - vec3<f32>(0.0, 1.5 * params.voxel_size, 0.0)) > 0.0 {
            splat(pos, 0.5 * params.wet_per_particle);
        }
    } else if kind == COLLISION_MIST {
        splat(pos, 0.1 * params.wet_per_particle);
    }
    emit(p);
}

// Sliding water: gravity projected on the rock, friction, a Newton step back onto the surface
// (density = 0 along the normal); over an edge or under an overhang it falls again.
fn update_sliding(p_in: Particle) {
    var p = p_in;
    let n = normal_at(p.position);
    let vs = params.voxel_size;
    let g = vec3<f32>(0.0, -params.gravity, 0.0);
    var v = p.velocity;
    if dot(n, n) > 0.0 {
        v += (g - n * dot(g, n)) * params.dt;
        v -= n * dot(v, n);
    } else {
        v += g * params.dt;
    }
    let friction = SLIDE_FRICTION * (0.6 + 0.8 * particle_rand(p.id, 5u));
    v *= exp(-friction * params.dt);
    let moved = p.position + v * params.dt;
    p.blend = min(p.blend + 5.0 * params.dt, 1.0);
    if !inside_box(moved) {
        return;
    }
    var falls = dot(n, n) == 0.0 || n.y < -0.6;
    var next = moved;
    if !falls {
        let d = density_at(moved);
        let slope = (density_at(moved - n * vs) - density_at(moved + n * vs)) / (2.0 * vs);
        if slope <= 1e-4 {
            falls = true;
        } else {
            let dist = d / slope;
            if dist < -1.0 * vs {
                falls = true; // the rock fell away beneath it: over an edge
            } else {
                next = moved + n * (dist + 0.25 * vs);
                let n2 = normal_at(next);
                if dot(n2, n2) > 0.0 {
                    p.normal = pack4x8snorm(vec4<f32>(n2, 0.0));
                }
                if density_at(next) > 0.0 {
                    next = p.position;
                }
            }
        }
    }
    if falls {
        p.kind = FALLING;
        if density_at(moved) <= 0.0 {
            p.position = moved;
        }
        p.velocity = v;
        emit(p);
        return;
    }
    p.position = next;
    p.velocity = v;
    splat(next, params.wet_per_particle);
    emit(p);
}

@compute @workgroup_size(64)
fn simulate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= control.count {
        return;
    }
    var p = src[i];
    if bad_vec(p.position) || bad_vec(p.velocity) || not_finite(p.age) || not_finite(p.blend) {
        atomicAdd(&control.culled, 1u);
        return;
    }
    seed_random(f32(i % 65521u) + particle_rand(p.id, 1u) * 0.999 + 1.0, params.random_seed);
    let kind = particle_type(p);
    if kind == EMITTER {
        update_emitter(p);
        return;
    }
    p.age += params.dt;
    if p.age > p.life || kind > COLLISION_MIST {
        return;
    }
    if kind == SLIDING {
        update_sliding(p);
    } else {
        update_falling(p, kind);
    }
}

@compute @workgroup_size(1)
fn finish() {
    let n = min(atomicLoad(&control.appended), params.capacity);
    control.count = n;
    args[4] = n * 3u;
    args[5] = 1u;
    args[6] = 0u;
    args[7] = 0u;
}
