//! The water stage on the software adapter: capacity, rock collisions, sliding on the surface,
//! mist that stays mist, wetness rising and drying, a graph recompile, a picture, bad input.
//!
//! These tests need a GPU adapter (lavapipe: `apt-get install mesa-vulkan-drivers`); they fail,
//! never skip, when there is none.

mod common;

use cascades::compile;
use cascades::gpu::water::{self, Particle, ParticleKind, Water, WaterConfig, MAX_RATE};
use cascades::gpu::{Layer, RenderTarget, Scene, SceneConfig, STEP_S};
use cascades::graph::{self, Graph, Waterfall};
use cascades::volume::{self, Volume};
use common::*;
use glam::Vec3;
use std::collections::HashSet;

const DIMS: [u32; 3] = [32, 48, 32];

fn cascades_graph() -> Graph {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = DIMS;
    g
}

fn scene_for(g: &Graph) -> Scene {
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(g, &reg, &lib).unwrap();
    let params = c.layout.fill(g, &reg, 0.0);
    Scene::new(ctx(), &c, &lib, SceneConfig::new(g.settings.dims), &params).unwrap()
}

/// A waterfall a few cells above the first rock below, in the air column nearest (x, z) whose
/// top is open and whose rock is at least a few cells down.
fn waterfall_over(vol: &Volume, scene: &Scene, x: f32, z: f32, rate: f32) -> Waterfall {
    let (_, hi) = scene.bounds();
    let vs = vol.voxel_size;
    let start_y = hi.y - 5.0 * vs;
    let mut best: Option<(f32, Vec3)> = None;
    for j in -10..=10 {
        for i in -10..=10 {
            let c = Vec3::new(x + i as f32 * vs, start_y, z + j as f32 * vs);
            if volume::sample_density(vol, c) > -0.05 {
                continue;
            }
            let Some(hit) = volume::pick(vol, c, Vec3::NEG_Y) else {
                continue;
            };
            if start_y - hit.y < 8.0 * vs {
                continue;
            }
            let dist = (i * i + j * j) as f32;
            if best.is_none_or(|(d, _)| dist < d) {
                best = Some((dist, hit));
            }
        }
    }
    let (_, hit) = best.expect("an open column with rock below");
    let mut w = Waterfall::at((hit + Vec3::Y * 4.0 * vs).to_array());
    w.rate = rate;
    w
}

struct Setup {
    scene: Scene,
    water: Water,
    vol: Volume,
}

fn setup(capacity: u32, rate: f32) -> Setup {
    let scene = scene_for(&cascades_graph());
    let vol = scene.read_density(ctx()).unwrap();
    let cfg = WaterConfig {
        capacity,
        ..Default::default()
    };
    let mut water = Water::new(ctx(), &scene, &shaders(), cfg).unwrap();
    let falls = [
        waterfall_over(&vol, &scene, 0.45, 0.5, rate),
        waterfall_over(&vol, &scene, -0.3, -0.4, rate),
    ];
    let notes = water.set_waterfalls(ctx(), &scene, &falls);
    assert!(notes.is_empty(), "{notes:?}");
    Setup { scene, water, vol }
}

fn steps(s: &mut Setup, n: u32) {
    for _ in 0..n {
        s.water.step(ctx(), &s.scene, STEP_S, false);
    }
}

fn of_kind(ps: &[Particle], k: ParticleKind) -> Vec<Particle> {
    ps.iter().filter(|p| p.kind() == Some(k)).copied().collect()
}

#[test]
fn particle_count_stays_within_capacity() {
    let mut s = setup(3000, 4000.0);
    let mut peak = 0;
    for _ in 0..6 {
        steps(&mut s, 25);
        let st = s.water.stats(ctx()).unwrap();
        assert!(st.particles <= 3000, "{st:?}");
        peak = peak.max(st.particles);
    }
    let st = s.water.stats(ctx()).unwrap();
    assert!(peak > 2500, "the buffer should fill: {st:?}");
    assert!(
        st.dropped > 0,
        "particles past the capacity are dropped: {st:?}"
    );
    assert_eq!(
        s.water.read_particles(ctx()).unwrap().len() as u32,
        st.particles
    );
}

#[test]
fn falling_water_stays_out_of_rock_and_sliding_water_on_it() {
    let mut s = setup(1 << 16, 1500.0);
    steps(&mut s, 200);
    let ps = s.water.read_particles(ctx()).unwrap();
    let vs = s.vol.voxel_size;
    let falling = of_kind(&ps, ParticleKind::Falling);
    let sliding = of_kind(&ps, ParticleKind::Sliding);
    assert!(
        falling.len() > 100 && sliding.len() > 100,
        "falling {} sliding {}",
        falling.len(),
        sliding.len()
    );
    let tolerance = 0.05;
    let inside: Vec<f32> = falling
        .iter()
        .map(|p| volume::sample_density(&s.vol, Vec3::from(p.position)))
        .filter(|d| *d > tolerance)
        .collect();
    assert!(
        inside.is_empty(),
        "{} of {} falling particles inside rock: {:?}",
        inside.len(),
        falling.len(),
        &inside[..inside.len().min(10)]
    );
    // Every sliding particle has rock within one cell and is not itself buried.
    let mut far = 0;
    for p in &sliding {
        let c = Vec3::from(p.position);
        assert!(
            volume::sample_density(&s.vol, c) <= tolerance,
            "sliding particle inside rock at {c:?}"
        );
        let mut near_rock = false;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = c + Vec3::new(dx as f32, dy as f32, dz as f32) * vs;
                    near_rock |= volume::sample_density(&s.vol, q) > 0.0;
                }
            }
        }
        far += usize::from(!near_rock);
    }
    assert_eq!(
        far,
        0,
        "{far} of {} sliding particles are more than a cell from the rock",
        sliding.len()
    );
}

#[test]
fn mist_never_becomes_water() {
    let mut s = setup(1 << 16, 2000.0);
    let mut mist_ids: HashSet<u32> = HashSet::new();
    let mut ids: HashSet<u32> = HashSet::new();
    for _ in 0..6 {
        steps(&mut s, 30);
        let ps = s.water.read_particles(ctx()).unwrap();
        ids.clear();
        for p in &ps {
            assert!(ids.insert(p.id), "ids are unique: {} twice", p.id);
            let k = p.kind().expect("a known type");
            if k.is_mist() {
                mist_ids.insert(p.id);
            } else if k.is_water() {
                assert!(
                    !mist_ids.contains(&p.id),
                    "mist particle {} turned into water",
                    p.id
                );
            }
        }
    }
    assert!(
        mist_ids.len() > 20,
        "mist is born ({} seen)",
        mist_ids.len()
    );
}

#[test]
fn wetness_rises_under_a_waterfall_and_dries_when_it_is_removed() {
    let mut s = setup(1 << 16, 1500.0);
    steps(&mut s, 150);
    let wet = water::read_wetness(ctx(), &s.scene).unwrap();
    let max = wet.iter().copied().fold(0.0f32, f32::max);
    let wet_cells = wet.iter().filter(|w| **w > 0.1).count();
    assert!(
        max > 0.5 && wet_cells > 10,
        "max wetness {max}, {wet_cells} wet texels"
    );
    assert!(wet.iter().all(|w| (0.0..=1.0).contains(w)));
    let notes = s.water.set_waterfalls(ctx(), &s.scene, &[]);
    assert!(notes.is_empty());
    // Particles live at most 7 s; a soaked texel dries in 4 s.
    steps(&mut s, 720);
    let st = s.water.stats(ctx()).unwrap();
    assert_eq!(st.particles, 0, "{st:?}");
    let wet = water::read_wetness(ctx(), &s.scene).unwrap();
    let max = wet.iter().copied().fold(0.0f32, f32::max);
    assert_eq!(max, 0.0, "the rock dries");
}

#[test]
fn wetness_of_the_slices_a_scroll_drops_does_not_reappear_on_the_new_ones() {
    let mut s = setup(1 << 16, 1500.0);
    steps(&mut s, 150);
    let [wx, wy, wz] = s.scene.wetness_dims().map(|d| d as usize);
    // Wetness of the rows that will hold the slices a scroll up by `by` brings in: the rows
    // of the lowest slices, where the water pools.
    let by = s.scene.config().dims[1] as i32 / 4;
    let end = s.scene.window_first() + s.scene.config().dims[1] as i32;
    let rows: Vec<usize> = (end..end + by)
        .map(|slice| slice.div_euclid(2).rem_euclid(wy as i32) as usize)
        .collect();
    let wet_in_rows = |wet: &[f32]| {
        let mut n = 0;
        for z in 0..wz {
            for &r in &rows {
                n += wet[(z * wy + r) * wx..(z * wy + r + 1) * wx]
                    .iter()
                    .filter(|w| **w > 0.0)
                    .count();
            }
        }
        n
    };
    let before = water::read_wetness(ctx(), &s.scene).unwrap();
    assert!(
        wet_in_rows(&before) > 10,
        "the low rows are wet before the scroll"
    );
    let first = s.scene.window_first();
    s.scene.scroll_to(ctx(), first + by);
    let after = water::read_wetness(ctx(), &s.scene).unwrap();
    assert_eq!(wet_in_rows(&after), 0, "the new slices start dry");
    let kept = after.iter().filter(|w| **w > 0.1).count();
    assert!(
        kept > 0,
        "the rows that stay in the window keep their wetness"
    );
}

#[test]
fn water_survives_a_graph_recompile() {
    let mut s = setup(1 << 16, 1500.0);
    steps(&mut s, 90);
    let before = s.water.read_particles(ctx()).unwrap();
    assert!(before.len() > 100);
    // A topology change: one more node on the material side (new WGSL, new pipelines).
    let mut g = cascades_graph();
    g.add("sphere");
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    s.scene.set_graph(ctx(), &c, &lib).unwrap();
    s.scene.write_params(ctx(), &c.layout.fill(&g, &reg, 0.0));
    s.scene.rebuild(ctx());
    steps(&mut s, 1);
    let after = s.water.read_particles(ctx()).unwrap();
    let old: HashSet<u32> = before.iter().map(|p| p.id).collect();
    let kept = after.iter().filter(|p| old.contains(&p.id)).count();
    assert!(
        kept * 10 > before.len() * 9,
        "{kept} of {} particles kept",
        before.len()
    );
    let target = RenderTarget::new(ctx(), [64, 48]).unwrap();
    let layers: [&dyn Layer; 1] = [&s.water];
    target
        .render_image_layers(ctx(), &s.scene, &s.scene.framing_camera(), &layers)
        .unwrap();
}

#[test]
fn a_picture_with_water_differs_from_one_without() {
    let mut s = setup(1 << 16, 3000.0);
    steps(&mut s, 150);
    let target = RenderTarget::new(ctx(), [160, 120]).unwrap();
    let cam = s.scene.framing_camera();
    let layers: [&dyn Layer; 1] = [&s.water];
    let with = target
        .render_image_layers(ctx(), &s.scene, &cam, &layers)
        .unwrap();
    let without = target.render_image(ctx(), &s.scene, &cam).unwrap();
    let changed = with
        .pixels()
        .zip(without.pixels())
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0.iter())
                .map(|(x, y)| x.abs_diff(*y) as u32)
                .sum::<u32>()
                > 24
        })
        .count();
    let frac = changed as f64 / (160.0 * 120.0);
    assert!(frac > 0.01, "only {:.2}% of pixels changed", frac * 100.0);
}

#[test]
fn bad_input_is_refused_or_clamped_without_faults() {
    let scene = scene_for(&cascades_graph());
    let vol = scene.read_density(ctx()).unwrap();
    let mut w = Water::new(ctx(), &scene, &shaders(), WaterConfig::default()).unwrap();
    let good = waterfall_over(&vol, &scene, 0.45, 0.5, 1000.0);
    let mut huge = good;
    huge.rate = 1.0e6;
    let mut zero = good;
    zero.rate = 0.0;
    let mut nan = good;
    nan.position[0] = f32::NAN;
    let outside = Waterfall::at([5.0, 0.0, 0.0]);
    // Buried: a point where the density is clearly positive.
    let mut buried = None;
    'find: for z in 0..DIMS[2] as i64 {
        for y in 0..DIMS[1] as i64 {
            for x in 0..DIMS[0] as i64 {
                if vol.at(x, y, z) > 1.0 {
                    let p = Vec3::from(vol.origin)
                        + Vec3::new(x as f32, y as f32, z as f32) * vol.voxel_size;
                    buried = Some(Waterfall::at(p.to_array()));
                    break 'find;
                }
            }
        }
    }
    let buried = buried.expect("some rock");
    assert!(volume::inside_rock(&vol, buried.position.into()));
    let notes = w.set_waterfalls(ctx(), &scene, &[huge, zero, nan, outside, buried]);
    let all = notes.join("\n");
    assert!(all.contains("clamped to"), "{all}");
    assert!(all.contains("rate 0"), "{all}");
    assert!(
        all.contains("waterfall 2 refused") && all.contains("finite"),
        "{all}"
    );
    assert!(
        all.contains("waterfall 3 refused") && all.contains("outside the volume"),
        "{all}"
    );
    assert_eq!(w.waterfalls().len(), 3);
    assert_eq!(w.waterfalls()[0].rate, MAX_RATE);
    for _ in 0..20 {
        w.step(ctx(), &scene, STEP_S, false);
    }
    // Bad time steps do nothing harmful.
    w.step(ctx(), &scene, f32::NAN, false);
    w.step(ctx(), &scene, 1.0e9, false);
    let st = w.stats(ctx()).unwrap();
    assert!(
        st.blocked_emitters >= 1,
        "the buried emitter is counted: {st:?}"
    );
    let ps = w.read_particles(ctx()).unwrap();
    assert!(ps
        .iter()
        .all(|p| p.position.iter().chain(&p.velocity).all(|c| c.is_finite())));
    // NaN particles are culled.
    let mut load: Vec<Particle> = ps.clone();
    let n = load.len();
    for p in load.iter_mut().take(10) {
        p.position[1] = f32::NAN;
    }
    w.load_particles(ctx(), &load);
    w.step(ctx(), &scene, STEP_S, false);
    let st = w.stats(ctx()).unwrap();
    assert!(st.culled >= 10, "{st:?}");
    assert!(st.particles as usize <= n + 2000);
    // Capacity outside the stated bounds is refused with a message.
    let err = Water::new(
        ctx(),
        &scene,
        &shaders(),
        WaterConfig {
            capacity: 0,
            ..Default::default()
        },
    )
    .err()
    .expect("zero capacity refused")
    .to_string();
    assert!(err.contains("capacity"), "{err}");
}

#[test]
fn pick_finds_the_first_rock_along_a_ray() {
    let scene = scene_for(&cascades_graph());
    let vol = scene.read_density(ctx()).unwrap();
    let cam = scene.framing_camera();
    let eye = cam.eye();
    let hit = volume::pick(&vol, eye, cam.target - eye).expect("the camera looks at rock");
    assert!(volume::sample_density(&vol, hit) > 0.0);
    // Just before the hit is air, all the way back to the eye.
    let dir = (cam.target - eye).normalize();
    let back = hit - dir * 0.5 * vol.voxel_size;
    assert!(volume::sample_density(&vol, back) <= 0.0);
    let t = (hit - eye).length();
    let mut d = 0.0;
    while d < t - vol.voxel_size {
        assert!(
            volume::sample_density(&vol, eye + dir * d) <= 0.0,
            "rock before the hit at {d}"
        );
        d += 0.25 * vol.voxel_size;
    }
    assert!(
        volume::pick(&vol, eye, eye - cam.target).is_none(),
        "looking away misses"
    );
    assert!(volume::pick(&vol, eye, Vec3::ZERO).is_none());
    let w = volume::waterfall_source(&vol, eye, cam.target - eye).unwrap();
    assert!(!volume::inside_rock(&vol, w));
}
