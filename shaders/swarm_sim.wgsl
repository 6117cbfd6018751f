// Dragonfly swarm behaviour, one thread per dragonfly, from the `src` buffer into `dst`
// (ping-pong). Each fly steers to the nearer of two attractors, wanders up and down on its own
// sine frequency, and probes the density volume (r32float, wrapped on Y, manual trilinear) in
// several random directions ahead: probes that find rock, or leave the box, push it away much
// harder than the attractors pull, so it turns sharply. Speed stays within [0.3, 1] x top
// speed; a step that would end in rock or outside the box is refused and the velocity is
// reflected off the rock, so a fly that starts in air stays in air. `init` places the flies in
// air near the attractors. Random numbers: pcg3d of (fly id, step, seed), so the same seed gives
// the same flight on the same adapter.

//#import shared/volume
//#import shared/hash
//#import shared/swarm

@group(0) @binding(0) var<uniform> cfg: SwarmConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var<storage, read> src: array<Dragonfly>;
@group(0) @binding(3) var<storage, read_write> dst: array<Dragonfly>;

const PROBES: u32 = 6u;
// Density below which a point counts as clear air (density is positive in rock).
const CLEAR: f32 = -0.02;
const ATTRACT_GAIN: f32 = 1.6;
const WANDER_GAIN: f32 = 1.2;
const AVOID_GAIN: f32 = 14.0;
const TAU: f32 = 6.28318530718;

// Trilinear density at a world position; outside the held window the nearest cell's values.
fn density_at(p: vec3<f32>) -> f32 {
    return window_trilinear(density_tex, swarm_texel(p, cfg.lo), cfg.dims, cfg.window_first).x;
}

// Unit vector out of the rock (minus the density gradient) at p.
fn rock_normal(p: vec3<f32>) -> vec3<f32> {
    let e = cfg.lo.w;
    let g = vec3<f32>(
        density_at(p + vec3<f32>(e, 0.0, 0.0)) - density_at(p - vec3<f32>(e, 0.0, 0.0)),
        density_at(p + vec3<f32>(0.0, e, 0.0)) - density_at(p - vec3<f32>(0.0, e, 0.0)),
        density_at(p + vec3<f32>(0.0, 0.0, e)) - density_at(p - vec3<f32>(0.0, 0.0, e)),
    );
    let len = length(g);
    return select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-12);
}

// The box a fly's centre stays in: the volume's, inset by a body length.
fn inner_lo() -> vec3<f32> {
    return cfg.lo.xyz + vec3<f32>(cfg.size);
}

fn inner_hi() -> vec3<f32> {
    return cfg.hi.xyz - vec3<f32>(cfg.size);
}

fn inside(p: vec3<f32>) -> bool {
    return all(p >= inner_lo()) && all(p <= inner_hi());
}

fn clear_at(p: vec3<f32>) -> bool {
    return inside(p) && density_at(p) <= CLEAR;
}

struct Rng {
    state: vec3<u32>,
}

fn next3(r: ptr<function, Rng>) -> vec3<f32> {
    (*r).state = pcg3d((*r).state);
    let s = (*r).state;
    return vec3<f32>(unorm24(s.x), unorm24(s.y), unorm24(s.z));
}

// A random direction (uniform on the sphere).
fn random_dir(r: ptr<function, Rng>) -> vec3<f32> {
    let u = next3(r);
    let z = u.x * 2.0 - 1.0;
    let a = u.y * TAU;
    let s = sqrt(max(1.0 - z * z, 0.0));
    return vec3<f32>(s * cos(a), s * sin(a), z);
}

@compute @workgroup_size(64)
fn init(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= cfg.count {
        return;
    }
    var rng = Rng(vec3<u32>(i, 0x1b873593u, cfg.seed));
    let home = cfg.attractors[i % 2u].xyz;
    var p = clamp(home, inner_lo(), inner_hi());
    var found = false;
    for (var k = 0u; k < 48u && !found; k++) {
        // The first half of the tries near the fly's attractor, the rest anywhere in the box.
        var q: vec3<f32>;
        if k < 24u {
            q = home + random_dir(&rng) * (0.1 + 0.6 * next3(&rng).x);
        } else {
            q = mix(inner_lo(), inner_hi(), next3(&rng));
        }
        q = clamp(q, inner_lo(), inner_hi());
        if density_at(q) <= CLEAR * 4.0 {
            p = q;
            found = true;
        }
    }
    let u = next3(&rng);
    dst[i] = Dragonfly(p, u.x * TAU, random_dir(&rng) * cfg.speed * 0.5, i);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= cfg.count {
        return;
    }
    let fly = src[i];
    let dt = cfg.hi.w;
    let time = cfg.eye.w;
    let p = fly.position;
    var v = fly.velocity;
    var rng = Rng(vec3<u32>(fly.id, cfg.step, cfg.seed ^ 0x68e31da4u));
    let own = pcg3d(vec3<u32>(fly.id, 0x5741u, cfg.seed));

    // Drawn to the nearer attractor: this is what splits the swarm into two flocks.
    let a0 = cfg.attractors[0].xyz;
    let a1 = cfg.attractors[1].xyz;
    let goal = select(a1, a0, distance(p, a0) <= distance(p, a1));
    let to_goal = goal - p;
    let desired = to_goal / max(length(to_goal), 1e-4) * cfg.speed;
    var acc = (desired - v) * ATTRACT_GAIN;

    // Up-and-down wander, each fly on its own sine frequency, plus a little jitter.
    let wander_hz = 0.3 + 0.9 * unorm24(own.x);
    let wander_phase = unorm24(own.y) * TAU;
    acc.y += sin(time * wander_hz * TAU + wander_phase) * cfg.speed * WANDER_GAIN;
    acc += random_dir(&rng) * cfg.speed * 0.6;

    // Look for rock (and the walls of the box) in random directions ahead.
    let speed = length(v);
    let fwd = select(vec3<f32>(0.0, 0.0, 1.0), v / speed, speed > 1e-5);
    let reach = max(cfg.size * 3.0, speed * 0.3);
    var avoid = vec3<f32>(0.0);
    var hits = 0u;
    for (var k = 0u; k < PROBES; k++) {
        let d = normalize(fwd + random_dir(&rng) * 0.7 + vec3<f32>(1e-5));
        let dist = reach * (0.35 + 0.65 * next3(&rng).x);
        let q = p + d * dist;
        let closeness = 1.0 - dist / (reach * 1.01);
        if !inside(q) {
            avoid -= d * (1.0 + closeness);
            hits++;
        } else if density_at(q) > CLEAR {
            avoid += (rock_normal(q) - d) * (1.0 + closeness);
            hits++;
        }
    }
    if hits > 0u {
        // Much stronger than the attractors: sharp turns away from the rock.
        acc = acc * 0.25 + normalize(avoid + vec3<f32>(0.0, 1e-4, 0.0)) * cfg.speed * AVOID_GAIN;
    }

    v += acc * dt;
    let s = length(v);
    let lo_speed = cfg.speed * 0.3;
    if s < 1e-6 {
        v = fwd * lo_speed;
    } else {
        v = v / s * clamp(s, lo_speed, cfg.speed);
    }

    var np = p + v * dt;
    let was_clear = clear_at(p);
    if !clear_at(np) {
        if was_clear {
            // Refuse the step; bounce off the rock or the wall instead.
            np = p;
            var n = rock_normal(p + v * dt);
            let out_lo = (p + v * dt) < inner_lo();
            let out_hi = (p + v * dt) > inner_hi();
            if any(out_lo) || any(out_hi) {
                n = select(vec3<f32>(0.0), vec3<f32>(1.0), out_lo) - select(vec3<f32>(0.0), vec3<f32>(1.0), out_hi);
                n = normalize(n);
            }
            if dot(v, n) < 0.0 {
                v = reflect(v, n);
            }
        } else {
            // Started in rock or outside (the window moved): climb out along the normal.
            np = clamp(p + rock_normal(p) * cfg.lo.w, inner_lo(), inner_hi());
        }
    }

    let beat_hz = 3.0 + 2.0 * unorm24(own.z);
    let phase = fract((fly.phase + dt * beat_hz * TAU) / TAU) * TAU;
    dst[i] = Dragonfly(np, phase, v, fly.id);
}
