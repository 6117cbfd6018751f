//! The dragonfly swarm on the software adapter: flies stay in air and inside the box, follow
//! their attractors in two flocks, fly the same way for the same seed, land in exactly one LOD
//! list, and show up in the picture.
//!
//! These tests need a GPU adapter (lavapipe: `apt-get install mesa-vulkan-drivers`); they fail,
//! never skip, when there is none.

mod common;

use cascades::compile;
use cascades::gpu::swarm::{density_at, lod_distances, Dragonfly, Swarm, LODS};
use cascades::gpu::{Camera, Layer, RenderTarget, Scene, SceneConfig};
use cascades::graph::{self, Graph};
use common::*;
use glam::Vec3;

const DT: f32 = 1.0 / 30.0;

/// The seed's rock in a small volume.
fn rock(dims: [u32; 3]) -> Graph {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = dims;
    g
}

fn scene_for(g: &Graph) -> Scene {
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(g, &reg, &lib).unwrap();
    let params = c.layout.fill(g, &reg, 0.0);
    Scene::new(ctx(), &c, &lib, SceneConfig::new(g.settings.dims), &params).unwrap()
}

fn swarm_settings(count: u32) -> graph::Swarm {
    graph::Swarm {
        count,
        ..Default::default()
    }
}

fn pos(f: &Dragonfly) -> Vec3 {
    Vec3::from(f.position)
}

#[test]
fn dragonflies_stay_out_of_the_rock_and_inside_the_box() {
    let g = rock([40, 48, 40]);
    let scene = scene_for(&g);
    let vol = scene.read_density(ctx()).unwrap();
    let rock_texels = vol.data.iter().filter(|d| **d > 0.0).count();
    assert!(
        rock_texels > vol.data.len() / 5,
        "too little rock to be a test"
    );
    let (lo, hi) = scene.bounds();
    let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &swarm_settings(600)).unwrap();
    let mut worst = f32::MIN;
    for round in 0..4 {
        swarm.run(ctx(), &scene, 60, DT);
        let flies = swarm.read_flies(ctx()).unwrap();
        assert_eq!(flies.len(), 600);
        for f in &flies {
            let p = pos(f);
            assert!(
                p.cmpge(lo).all() && p.cmple(hi).all(),
                "round {round}: fly {} at {p} is outside {lo}..{hi}",
                f.id
            );
            let d = density_at(&vol, p);
            worst = worst.max(d);
            assert!(
                d <= 0.0,
                "round {round}: fly {} at {p} is inside rock (density {d})",
                f.id
            );
            let speed = Vec3::from(f.velocity).length();
            assert!(
                speed <= swarm.settings().speed * 1.001 && speed.is_finite(),
                "speed {speed}"
            );
        }
    }
    eprintln!("highest density at a fly after 240 steps: {worst}");
}

fn mean_distance_to_nearer_attractor(flies: &[Dragonfly], a: [Vec3; 2]) -> (f32, [usize; 2]) {
    let mut sum = 0.0;
    let mut flock = [0usize; 2];
    for f in flies {
        let (d0, d1) = (pos(f).distance(a[0]), pos(f).distance(a[1]));
        sum += d0.min(d1);
        flock[usize::from(d1 < d0)] += 1;
    }
    (sum / flies.len() as f32, flock)
}

#[test]
fn the_swarm_follows_its_attractors_in_two_flocks() {
    let g = rock([40, 64, 40]);
    let scene = scene_for(&g);
    let (lo, hi) = scene.bounds();
    let diagonal = (hi - lo).length();
    let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &swarm_settings(800)).unwrap();
    let mut means = Vec::new();
    for _ in 0..8 {
        swarm.run(ctx(), &scene, 30, DT);
        let flies = swarm.read_flies(ctx()).unwrap();
        let (mean, flock) = mean_distance_to_nearer_attractor(&flies, swarm.attractors(&scene));
        eprintln!(
            "t = {:.1} s: mean distance {mean:.3}, flocks {flock:?}",
            swarm.time_s()
        );
        means.push(mean);
        assert!(
            flock.iter().all(|n| *n >= 800 / 10),
            "two flocks, each with at least a tenth of the swarm: {flock:?}"
        );
    }
    let worst = means.iter().copied().fold(0.0, f32::max);
    assert!(
        worst < 0.2 * diagonal,
        "the mean distance to the nearer attractor reached {worst:.3} (box diagonal {diagonal:.3}): {means:?}"
    );
}

#[test]
fn the_same_seed_gives_the_same_flight() {
    let g = rock([32, 40, 32]);
    let scene = scene_for(&g);
    let fly = |seed: u32| {
        let mut s = swarm_settings(300);
        s.seed = seed;
        let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &s).unwrap();
        swarm.run(ctx(), &scene, 60, DT);
        swarm.read_flies(ctx()).unwrap()
    };
    let (a, b) = (fly(5), fly(5));
    assert_eq!(a, b, "two runs with seed 5");
    let c = fly(6);
    let moved = a
        .iter()
        .zip(&c)
        .filter(|(x, y)| x.position != y.position)
        .count();
    assert!(
        moved > 250,
        "another seed flies elsewhere: only {moved} differ"
    );
}

#[test]
fn lod_compaction_puts_every_dragonfly_in_exactly_one_list_by_the_pixels_it_spans() {
    let g = rock([32, 40, 32]);
    let scene = scene_for(&g);
    // Small flies, so the LOD distances fall inside the box.
    let mut s = swarm_settings(1000);
    s.size = 0.005;
    let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &s).unwrap();
    swarm.run(ctx(), &scene, 20, DT);
    let (lo, hi) = scene.bounds();
    // The eye at the first fly: the near lists are never empty, the other flock is far.
    let mut camera = Camera::framing(lo, hi);
    let first = pos(&swarm.read_flies(ctx()).unwrap()[0]);
    camera.target += first - camera.eye();
    let flies = swarm.read_flies(ctx()).unwrap();
    let eye = camera.eye();
    // A picture half as high shows each fly at half the pixels: the LOD distances halve.
    let mut lod0 = Vec::new();
    for height in [900, 450] {
        let (near, far) = lod_distances(s.size, camera.fov_y, height);
        let mut enc = ctx().device.create_command_encoder(&Default::default());
        swarm.prepare(ctx(), &mut enc, &scene, &camera, [2 * height, height]);
        ctx().queue.submit([enc.finish()]);
        let lists = swarm.read_lod_lists(ctx()).unwrap();
        let mut seen = vec![0u32; flies.len()];
        for (lod, list) in lists.iter().enumerate() {
            assert!(
                !list.is_empty(),
                "LOD {lod} is empty at {height} px: {:?}",
                lists.each_ref().map(Vec::len)
            );
            for &i in list {
                seen[i as usize] += 1;
                let d = pos(&flies[i as usize]).distance(eye);
                let want = if d < near {
                    0
                } else if d < far {
                    1
                } else {
                    2
                };
                // Flies within float noise of a threshold may go either way.
                if (d - near).abs() > 1e-4 && (d - far).abs() > 1e-4 {
                    assert_eq!(lod, want, "fly {i} at distance {d}, {height} px");
                }
            }
        }
        assert_eq!(lists.iter().map(Vec::len).sum::<usize>(), flies.len());
        assert!(seen.iter().all(|n| *n == 1), "each fly in exactly one list");
        lod0.push(lists[0].len());
    }
    assert!(
        lod0[1] < lod0[0],
        "fewer detailed flies in the smaller picture: {lod0:?}"
    );
    // The 24 and 8.5 pixels are 50 and 140 body lengths at 870 pixels.
    let (near, far) = lod_distances(1.0, camera.fov_y, 870);
    assert!(
        (near - 50.0).abs() < 0.5 && (far - 140.0).abs() < 1.0,
        "{near} {far}"
    );
    assert_eq!(LODS, 3);
}

fn differing_pixels(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 8))
        .count()
}

#[test]
fn the_swarm_shows_in_the_picture() {
    let g = rock([32, 48, 32]);
    let scene = scene_for(&g);
    let mut s = swarm_settings(1500);
    s.size = 0.1;
    let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &s).unwrap();
    swarm.run(ctx(), &scene, 30, DT);
    let target = RenderTarget::new(ctx(), [160, 120]).unwrap();
    let camera = scene.framing_camera();
    let bare = target.render_image(ctx(), &scene, &camera).unwrap();
    let with = target
        .render_image_layers(ctx(), &scene, &camera, &[&swarm as &dyn Layer])
        .unwrap();
    let n = differing_pixels(&bare, &with);
    eprintln!("{n} pixels show dragonflies");
    assert!(n > 40, "only {n} pixels changed");
}

#[test]
fn render_no_swarm_leaves_the_dragonflies_out() {
    let dir = temp_dir("swarm-render");
    let (a, b) = (dir.join("with.png"), dir.join("without.png"));
    let common = ["--dims", "32,48,32", "--size", "160x120", "--frames", "20"];
    for (out, extra) in [(&a, None), (&b, Some("--no-swarm"))] {
        let mut args = vec!["render", "graphs/cascades.ron", "-o", out.to_str().unwrap()];
        args.extend(common);
        args.extend(extra);
        let o = cascades(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout);
        let flies = if extra.is_some() {
            "0 dragonflies"
        } else {
            "2000 dragonflies"
        };
        assert!(text.contains(flies), "{text}");
    }
    let (with, without) = (
        image::open(&a).unwrap().to_rgba8(),
        image::open(&b).unwrap().to_rgba8(),
    );
    let n = differing_pixels(&with, &without);
    assert!(n > 0, "the swarm changed no pixel");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_reports_the_swarm_at_the_default_count_and_at_10k() {
    let o = cascades(&[
        "bench", "--json", "--dims", "32,40,32", "--size", "64x48", "--runs", "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|v: &serde_json::Value| v["stage"] == "swarm")
        .collect();
    let counts: Vec<u64> = lines
        .iter()
        .map(|v| v["dragonflies"].as_u64().unwrap())
        .collect();
    assert_eq!(counts, [2000, 10_000], "{lines:?}");
    for v in &lines {
        assert!(v["ms"].as_f64().unwrap() >= 0.0, "{v}");
        eprintln!("{v}");
    }
}

/// Each fly is drawn with the occlusion of the lighting volume at it, which the LOD pass takes
/// once a fly: against the CPU's trilinear of the volume read back, at every fly.
#[test]
fn the_lod_pass_gives_each_fly_the_lighting_volumes_occlusion_at_it() {
    let g = rock([40, 48, 40]);
    let scene = scene_for(&g);
    let mut swarm = Swarm::new(ctx(), &shaders(), &scene, &swarm_settings(600)).unwrap();
    swarm.run(ctx(), &scene, 60, DT);
    let (lo, hi) = scene.bounds();
    let camera = Camera::framing(lo, hi);
    let mut enc = ctx().device.create_command_encoder(&Default::default());
    swarm.prepare(ctx(), &mut enc, &scene, &camera, [640, 360]);
    ctx().queue.submit([enc.finish()]);
    // The occlusion (.w) as a volume on the density's grid.
    let mut occlusion = scene.read_density(ctx()).unwrap();
    occlusion.data = scene
        .read_lighting(ctx())
        .unwrap()
        .iter()
        .map(|t| f32::from(t[3]) / 255.0)
        .collect();
    let flies = swarm.read_flies(ctx()).unwrap();
    let entries = swarm.read_lod_entries(ctx()).unwrap();
    let mut checked = 0;
    let mut shaded = 0;
    for (i, got) in entries.iter().flatten() {
        let want = occlusion
            .trilinear(pos(&flies[*i as usize]))
            .clamp(0.0, 1.0);
        assert!(
            (got - want).abs() < 1e-4,
            "fly {i}: occlusion {got} against {want}"
        );
        checked += 1;
        shaded += usize::from(want < 0.95);
    }
    assert_eq!(checked, flies.len(), "every fly listed once");
    assert!(shaded > 0, "no fly in the rock's shade: not a test");
}
