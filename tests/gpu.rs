//! GPU stages on the software adapter: exact density, the lighting's occlusion against the
//! seed's ray march (on the GPU, itself checked on the CPU) at every texel class, GPU marching
//! cubes against the CPU reference, a closed mesh, roaming on Y, a golden picture, and bad
//! input.
//!
//! These tests need a GPU adapter (lavapipe: `apt-get install mesa-vulkan-drivers`); they fail,
//! never skip, when there is none.

mod common;

use cascades::compile;
use cascades::gpu::{
    poisson_directions, Drawing, OcclusionMarch, RenderTarget, Scene, SceneConfig, StageTuning,
    Work, MAX_MESHER_ROWS,
};
use cascades::graph::{self, Graph, PortRef};
use cascades::nodes::ParamValue;
use cascades::volume::mc::{cpu_marching_cubes, Vertex};
use cascades::volume::Volume;
use common::*;
use std::collections::BTreeMap;

fn scene_for(g: &Graph) -> Scene {
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(g, &reg, &lib).unwrap();
    let params = c.layout.fill(g, &reg, 0.0);
    Scene::new(ctx(), &c, &lib, SceneConfig::new(g.settings.dims), &params).unwrap()
}

/// The seed's basis shapes, summed, with non-default params.
fn basis_graph(dims: [u32; 3]) -> Graph {
    let mut g = Graph::new("basis");
    g.settings.dims = dims;
    let p1 = g.add("pillar");
    let p2 = g.add("pillar");
    let ch = g.add("negative_channel");
    let wall = g.add("outer_wall");
    let hx = g.add("helix");
    let sh = g.add("shelves");
    let set = |g: &mut Graph, n, k: &str, v: ParamValue| {
        g.nodes.get_mut(&n).unwrap().params.insert(k.into(), v);
    };
    set(&mut g, p1, "center", ParamValue::Vector(vec![0.5, 0.1]));
    set(&mut g, p1, "roam", ParamValue::Scalar(0.3));
    set(&mut g, p2, "center", ParamValue::Vector(vec![-0.4, -0.3]));
    set(&mut g, p2, "phase", ParamValue::Scalar(1.5));
    set(&mut g, hx, "freq", ParamValue::Scalar(1.7));
    set(&mut g, sh, "freq", ParamValue::Scalar(2.5));
    set(&mut g, sh, "strength", ParamValue::Scalar(0.6));
    let mut acc = PortRef::new(p1, "d");
    for n in [p2, ch, wall, hx, sh] {
        let a = g.add("add");
        g.connect(acc, PortRef::new(a, "a"));
        g.connect(PortRef::new(n, "d"), PortRef::new(a, "b"));
        acc = PortRef::new(a, "sum");
    }
    let out = g.add("density_output");
    g.connect(acc, PortRef::new(out, "density"));
    g
}

/// The same field, written out by hand from the seed's formulas.
fn basis_reference(p: [f32; 3]) -> f32 {
    let [x, y, z] = p;
    let pillar = |cx: f32, cz: f32, roam: f32, freq: f32, phase: f32| {
        let c = (
            cx + roam * (y * freq + phase).sin(),
            cz + roam * (y * freq * 0.73 + phase * 1.7).cos(),
        );
        1.0 / ((x - c.0).hypot(z - c.1)).max(1e-3) - 1.0
    };
    let r = x.hypot(z);
    pillar(0.5, 0.1, 0.3, 0.7, 0.0) + pillar(-0.4, -0.3, 0.25, 0.7, 1.5)
        - (1.0 / r.max(1e-3) - 1.0)
        - r.powf(3.0)
        + (y * 1.7).cos() * x
        + (y * 1.7).sin() * z
        + 0.6 * (y * 2.5).cos()
}

#[test]
fn gpu_density_matches_the_seeds_formulas() {
    let g = basis_graph([32, 48, 32]);
    let s = scene_for(&g);
    let vol = s.read_density(ctx()).unwrap();
    let [nx, ny, nz] = vol.dims;
    let mut worst = 0.0f32;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let p = [
                    vol.origin[0] + x as f32 * vol.voxel_size,
                    vol.origin[1] + y as f32 * vol.voxel_size,
                    vol.origin[2] + z as f32 * vol.voxel_size,
                ];
                let want = basis_reference(p);
                let got = vol.at(x.into(), y.into(), z.into());
                let err = (got - want).abs() / want.abs().max(1.0);
                worst = worst.max(err);
                assert!(err < 1e-4, "at {p:?}: GPU {got}, reference {want}");
            }
        }
    }
    eprintln!(
        "worst relative error {worst:e} over {} samples",
        nx * ny * nz
    );
}

/// The seed's occlusion at texel (x, y, z) of `vol` (y counted from the window's first slice),
/// marched on the CPU: the fraction of `rays` rays, `samples` trilinear samples each over
/// `length` texels, that see no positive density; rays leaving the window on Y see air.
fn cpu_occlusion(vol: &Volume, c: [i64; 3], dirs: &[[f32; 4]], samples: u32, length: f32) -> f32 {
    if vol.at(c[0], c[1], c[2]) > 0.0 {
        return 0.0;
    }
    let p = glam::Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
    let step = length / samples as f32;
    let top = (vol.dims[1] - 1) as f32;
    let origin = glam::Vec3::from(vol.origin);
    let escaped = dirs
        .iter()
        .filter(|dir| {
            (1..=samples).all(|i| {
                let q = p + glam::Vec3::new(dir[0], dir[1], dir[2]) * step * i as f32;
                q.y < 0.0 || q.y > top || vol.trilinear(origin + q * vol.voxel_size) <= 0.0
            })
        })
        .count();
    escaped as f32 / dirs.len() as f32
}

/// Chebyshev distance in texels from every texel of `vol` to the nearest rock texel (0 at rock),
/// capped at `cap`: separable, one axis at a time.
fn rock_distance(vol: &Volume, cap: i64) -> Vec<i64> {
    let [nx, ny, nz] = vol.dims.map(i64::from);
    let at = |x: i64, y: i64, z: i64| ((z * ny + y) * nx + x) as usize;
    let mut d: Vec<i64> = vol
        .data
        .iter()
        .map(|v| if *v > 0.0 { 0 } else { cap })
        .collect();
    let axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    for a in axes {
        let n = [nx, ny, nz];
        let len = (0..3).map(|k| a[k] * n[k]).sum::<i64>();
        let prev = d.clone();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = [x, y, z];
                    let pos = (0..3).map(|k| a[k] * c[k]).sum::<i64>();
                    let mut best = prev[at(x, y, z)];
                    for k in 1..cap.min(len) {
                        for s in [pos - k, pos + k] {
                            if (0..len).contains(&s) {
                                let q = [0, 1, 2].map(|i| if a[i] == 1 { s } else { c[i] });
                                best = best.min(prev[at(q[0], q[1], q[2])].max(k));
                            }
                        }
                    }
                    d[at(x, y, z)] = best;
                }
            }
        }
    }
    d
}

#[test]
fn the_reference_occlusion_is_the_seeds_ray_march() {
    let g = basis_graph([24, 32, 24]);
    let s = scene_for(&g);
    let cfg = s.config().clone();
    let vol = s.read_density(ctx()).unwrap();
    let reference = s.reference_occlusion(ctx(), &shaders()).unwrap();
    let dirs = poisson_directions(cfg.rays as usize);
    let length = cfg.ray_fraction * (cfg.dims[0] - 1) as f32;
    let [nx, ny, nz] = cfg.dims.map(i64::from);
    let mut errors = Vec::new();
    for z in (0..nz).step_by(2) {
        for x in (0..nx).step_by(2) {
            for y in 0..ny {
                let want = cpu_occlusion(&vol, [x, y, z], &dirs, cfg.samples, length);
                errors.push((reference[((z * ny + y) * nx + x) as usize] - want).abs());
            }
        }
    }
    errors.sort_by(f32::total_cmp);
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    // At most a grazing sample differs between the texture unit and the CPU's arithmetic.
    assert!(
        errors[errors.len() * 99 / 100] <= 1.0 / 32.0 + 1e-6,
        "p99 {}",
        errors[errors.len() * 99 / 100]
    );
    assert!(mean < 0.002, "mean {mean}");
}

/// Holds the lighting volume's occlusion of `g` at `dims` against the seed's 32 x 16 march at
/// every texel ([`Scene::reference_occlusion`]), by class: surface (air next to rock: what the
/// mesh and the sliding water read), near (within a ray length of rock) and far.
fn occlusion_within_the_seeds_by_class(g: &mut Graph, dims: [u32; 3]) {
    g.settings.dims = dims;
    let s = scene_for(g);
    let cfg = s.config().clone();
    let vol = s.read_density(ctx()).unwrap();
    let lighting = s.read_lighting(ctx()).unwrap();
    let reference = s.reference_occlusion(ctx(), &shaders()).unwrap();
    let length = (cfg.ray_fraction * (cfg.dims[0] - 1) as f32).ceil() as i64;
    let distance = rock_distance(&vol, length + 2);
    let mut classes: [Vec<f32>; 3] = Default::default();
    let mut worst = Vec::new();
    for (i, ((l, want), d)) in lighting.iter().zip(&reference).zip(&distance).enumerate() {
        let got = f32::from(l[3]) / 255.0;
        if *d == 0 {
            assert_eq!(got, 0.0, "rock texel {i} has occlusion {got}");
            continue;
        }
        let class = match d {
            1 => 0,
            d if *d <= length => 1,
            _ => 2,
        };
        classes[class].push((got - want).abs());
    }
    for (name, e) in ["surface", "near", "far"].iter().zip(&mut classes) {
        if e.is_empty() {
            continue;
        }
        e.sort_by(f32::total_cmp);
        let mean = e.iter().sum::<f32>() / e.len() as f32;
        let p95 = e[e.len() * 95 / 100];
        eprintln!(
            "{} at {dims:?}: {name}: {} texels, mean {mean:.4}, p95 {p95:.4}",
            g.name,
            e.len()
        );
        if mean > 0.02 {
            worst.push(format!("{name} texels: mean error {mean} (p95 {p95})"));
        }
    }
    assert!(worst.is_empty(), "{}: {worst:?}", g.name);
}

#[test]
fn occlusion_is_within_the_seeds_at_every_texel_class() {
    occlusion_within_the_seeds_by_class(&mut basis_graph([40, 48, 40]), [40, 48, 40]);
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    occlusion_within_the_seeds_by_class(&mut g, [48, 64, 48]);
}

/// The noise table is filled under the params' seed: again after a param edit of the seed,
/// not after one that keeps it (the density is then the same as a fresh scene's).
/// A topology edit's pipelines, built away from the frame with the density stage run once
/// (as the editor's software preview asks), are built and warmed without a validation error,
/// the noise table bound either way; on GL (staging buffers) the warm-up is not run.
/// New pipelines built for a software adapter's scene run their density stage and draw their
/// rock renderer once (as the scene draws: here with back faces culled) before they are handed
/// over; where volumes go through staging buffers (GL) they do not.
#[test]
fn new_pipelines_warm_up_their_density_stage_and_rock_renderer() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [24, 40, 24];
    let reg = registry();
    let lib = shaders();
    let compiled = compile::compile(&g, &reg, &lib).unwrap();
    for noise_table in [false, true] {
        let cfg = SceneConfig {
            tuning: Some(StageTuning {
                noise_table,
                ..StageTuning::for_adapter(ctx().is_software(), ctx().float32_filterable, 1.0)
            }),
            ..SceneConfig::new(g.settings.dims)
        };
        let mut s = scene_at(&g, cfg);
        s.cull_back_faces = noise_table;
        let built = s
            .prepare_graph(ctx(), &compiled, &lib)
            .warmed()
            .build()
            .unwrap();
        let staging = ctx().info.backend == wgpu::Backend::Gl;
        assert_eq!(built.warmed, !staging, "noise table {noise_table}");
    }
}

#[test]
fn the_noise_table_follows_the_seed() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [32, 48, 32];
    let cfg = SceneConfig {
        tuning: Some(StageTuning {
            noise_table: true,
            ..StageTuning::for_adapter(false, true, 1.0)
        }),
        ..SceneConfig::new(g.settings.dims)
    };
    let mut reseeded = g.clone();
    reseeded.settings.seed = g.settings.seed + 7;
    let reg = registry();
    let c = compile::compile(&g, &reg, &shaders()).unwrap();
    let want = scene_at(&reseeded, cfg.clone())
        .read_density(ctx())
        .unwrap()
        .data;
    let mut s = scene_at(&g, cfg);
    let first = s.read_density(ctx()).unwrap().data;
    assert_ne!(first, want, "the seed changes the rock");
    let bits = |d: &[f32]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for (what, graph, want) in [
        ("the new seed", &reseeded, &want),
        ("the same seed again", &reseeded, &want),
        ("the first seed", &g, &first),
    ] {
        s.write_params(ctx(), &c.layout.fill(graph, &reg, 0.0));
        s.rebuild(ctx());
        let got = s.read_density(ctx()).unwrap().data;
        assert!(bits(&got) == bits(want), "{what}: the density differs");
    }
}

/// A scene's triangles as the bits of their vertices, sorted (the order of a mesh's triangles
/// is the order its workgroups reserved them in).
fn sorted_triangles(s: &Scene) -> Vec<Vec<u32>> {
    let mesh = s.read_mesh(ctx()).unwrap();
    let mut t: Vec<Vec<u32>> = mesh
        .chunks(3)
        .map(|tri| {
            tri.iter()
                .flat_map(|v| v.position.iter().chain(&v.normal).chain([&v.occlusion]))
                .map(|f| f.to_bits())
                .collect()
        })
        .collect();
    t.sort();
    t
}

/// The mesh is the same triangles however many cell rows a mesher thread takes (CPU adapters
/// take sixteen, GPUs four), whether it writes a vertex or a triangle at a time and whether it
/// runs beside the occlusion march (its vertices' occlusion stored by a pass after the lighting
/// stage, or, with a GPU's tuning, whose occlusion stage lights the texels beside rock, in the
/// fill's dispatch), also after a scroll remeshes the chunks it brings in (a window that does
/// not start on a chunk's first row); a row count out of range is refused.
#[test]
fn the_mesh_is_the_same_however_many_rows_a_mesher_thread_takes() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [40, 96, 40];
    let tuned =
        |(mesher_rows, mesher_triangles, mesher_beside_march, gpu): (u32, bool, bool, bool)| {
            SceneConfig {
                tuning: Some(StageTuning {
                    mesher_rows,
                    mesher_triangles,
                    mesher_beside_march,
                    ..StageTuning::for_adapter(
                        ctx().is_software() && !gpu,
                        ctx().float32_filterable,
                        1.0,
                    )
                }),
                ..SceneConfig::new(g.settings.dims)
            }
        };
    let cfg = |mesher_rows| tuned((mesher_rows, false, false, false));
    // (rows, triangles, beside the march, a GPU's tuning)
    let mut scenes: Vec<((u32, bool, bool, bool), Scene)> = [
        (1, false, false, false),
        (1, true, false, false),
        (2, false, false, false),
        (4, false, false, false),
        (4, true, false, false),
        (8, true, false, false),
        (MAX_MESHER_ROWS, false, false, false),
        (MAX_MESHER_ROWS, true, false, false),
        (1, false, true, false),
        (4, false, true, false),
        (MAX_MESHER_ROWS, true, true, false),
        (4, false, true, true),
        (4, false, false, true),
    ]
    .into_iter()
    .map(|t| (t, scene_at(&g, tuned(t))))
    .collect();
    let to = scenes[0].1.window_first() + 5;
    for scrolled in [false, true] {
        if scrolled {
            for (_, s) in &mut scenes {
                s.scroll_to(ctx(), to);
            }
        }
        let want = sorted_triangles(&scenes[0].1);
        assert!(want.len() > 1000, "only {} triangles", want.len());
        // Each chunk's draw: all of its vertices, from its slot's first.
        let want_draws = scenes[0].1.chunk_draws(ctx()).unwrap();
        let drawn: usize = want_draws.iter().map(|d| d[0] as usize).sum();
        assert_eq!(drawn, 3 * want.len(), "{want_draws:?}");
        for (rows, s) in &scenes[1..] {
            let draws = s.chunk_draws(ctx()).unwrap();
            assert_eq!(draws, want_draws, "{rows:?} (scrolled {scrolled})");
            let got = sorted_triangles(s);
            assert!(
                got == want,
                "(rows, triangles, beside the march, GPU) {rows:?} (scrolled {scrolled}): {} triangles against {}",
                got.len(),
                want.len()
            );
        }
    }
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    for rows in [0, MAX_MESHER_ROWS + 1] {
        let e = Scene::new(ctx(), &c, &lib, cfg(rows), &c.layout.fill(&g, &reg, 0.0))
            .err()
            .expect("a row count out of range is refused")
            .to_string();
        assert!(e.contains("cell rows"), "{e}");
    }
}

/// A param edit's rebuild in pieces, one submission each (the density and the lighting in two
/// bands, the mesh's chunks in two runs: how a software adapter's preview runs every rebuild
/// and a card's one after a long one), gives the density and mesh of the rebuild in one, on a
/// CPU adapter's tuning and on a GPU's.
#[test]
fn a_rebuild_in_pieces_is_the_rebuild_in_one() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [40, 96, 40];
    let mut edited = g.clone();
    let helix = edited
        .nodes
        .iter()
        .find(|(_, n)| n.kind == "helix")
        .map(|(id, _)| *id)
        .expect("the preset has a helix");
    edited
        .apply(graph::Command::SetParam {
            node: helix,
            name: "strength".into(),
            value: Some(ParamValue::Scalar(0.5)),
        })
        .unwrap();
    let reg = registry();
    let lib = shaders();
    let params = compile::compile(&edited, &reg, &lib)
        .unwrap()
        .layout
        .fill(&edited, &reg, 0.0);
    // Halves of a range of slices, at a multiple of four (the stages' workgroup height).
    let halves = |r: std::ops::Range<i32>| {
        let mid = r.start + (r.end - r.start) / 8 * 4;
        [r.start..mid, mid..r.end]
    };
    for gpu in [false, true] {
        let cfg = SceneConfig {
            tuning: Some(StageTuning::for_adapter(
                ctx().is_software() && !gpu,
                ctx().float32_filterable,
                1.0,
            )),
            ..SceneConfig::new(g.settings.dims)
        };
        let whole = scene_at(&g, cfg.clone());
        let pieces = scene_at(&g, cfg);
        whole.write_params(ctx(), &params);
        pieces.write_params(ctx(), &params);
        whole.submit(ctx(), &whole.full_work(), false);
        let full = pieces.full_work();
        let mut works = Vec::new();
        for d in halves(full.density.clone().unwrap()) {
            works.push(Work {
                density: Some(d),
                ..Default::default()
            });
        }
        for r in &full.lighting {
            for l in halves(r.clone()) {
                works.push(Work {
                    lighting: vec![l],
                    ..Default::default()
                });
            }
        }
        let (a, b) = full.chunks.split_at(full.chunks.len() / 2);
        for chunks in [a, b] {
            works.push(Work {
                chunks: chunks.to_vec(),
                ..Default::default()
            });
        }
        for w in &works {
            pieces.submit(ctx(), w, false);
        }
        assert!(
            pieces.read_density(ctx()).unwrap().data == whole.read_density(ctx()).unwrap().data,
            "GPU tuning {gpu}: the density"
        );
        let want = sorted_triangles(&whole);
        assert!(want.len() > 1000, "only {} triangles", want.len());
        assert!(
            sorted_triangles(&pieces) == want,
            "GPU tuning {gpu}: the mesh"
        );
    }
}

/// The preview's lighting (`march_surface` off: the texels beside rock interpolated from the
/// lattice, by the lighting pass without its march list) is the full one's everywhere but
/// beside rock, on a CPU adapter's tuning and on a GPU's (whose occlusion stage marches those
/// texels when they are marched, and whose march reads no rock-block flags); at an odd width
/// too, and at widths of each remainder by four (the pass lights two or four texels a thread
/// along X).
#[test]
fn the_preview_interpolates_only_the_texels_beside_rock() {
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let gpu = StageTuning {
        ray_lanes: 16,
        noise_table: true,
        march: OcclusionMarch::Batches,
        surface_with_lattice: true,
        uniform_params: true,
        mesher_rows: 4,
        mesher_triangles: false,
        fill_in_lighting: true,
        interpolate_quads: false,
        mesher_beside_march: true,
    };
    for (tuning, dims) in [
        (None, [40, 96, 40]),
        (Some(gpu), [40, 96, 40]),
        (None, [41, 80, 37]),
        (None, [39, 64, 38]),
        (Some(gpu), [37, 80, 41]),
        (
            Some(StageTuning {
                interpolate_quads: true,
                ..gpu
            }),
            [38, 64, 39],
        ),
    ] {
        let cfg = |march_surface| SceneConfig {
            tuning,
            march_surface,
            ..SceneConfig::new(dims)
        };
        let full = scene_at(&g, cfg(true));
        let preview = scene_at(&g, cfg(false));
        let distance = rock_distance(&full.read_density(ctx()).unwrap(), 2);
        let want = full.read_lighting(ctx()).unwrap();
        let got = preview.read_lighting(ctx()).unwrap();
        let mut beside = Vec::new();
        for (i, ((w, p), d)) in want.iter().zip(&got).zip(&distance).enumerate() {
            if *d == 1 {
                beside.push((f32::from(w[3]) - f32::from(p[3])).abs() / 255.0);
            } else {
                assert_eq!(w, p, "{tuning:?}: texel {i} (rock distance {d}) differs");
            }
        }
        let differ = beside.iter().filter(|e| **e > 0.0).count();
        let mean = beside.iter().sum::<f32>() / beside.len() as f32;
        eprintln!(
            "{tuning:?}: {differ} of {} beside rock differ, mean {mean:.4}",
            beside.len()
        );
        assert!(
            differ > beside.len() / 4,
            "{tuning:?}: only {differ} of {} texels beside rock interpolated",
            beside.len()
        );
        assert!(
            mean < 0.05,
            "{tuning:?}: interpolated {mean} from the marched on average"
        );
    }
}

#[test]
fn the_volumes_are_the_same_however_the_stages_are_tuned() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [40, 96, 40];
    // (texels beside rock marched with the lattice, params read as a uniform, the lattice
    // filled in by the lighting pass, four texels a thread where the lighting pass interpolates)
    let cfg =
        |ray_lanes,
         noise_table,
         march,
         (surface_with_lattice, uniform_params, fill_in_lighting, interpolate_quads)| {
            SceneConfig {
                tuning: Some(StageTuning {
                    ray_lanes,
                    noise_table,
                    march,
                    surface_with_lattice,
                    uniform_params,
                    mesher_rows: 4,
                    mesher_triangles: false,
                    fill_in_lighting,
                    interpolate_quads,
                    mesher_beside_march: false,
                }),
                ..SceneConfig::new(g.settings.dims)
            }
        };
    use OcclusionMarch::{Batches, BatchesSkippingBlocks, BlockExits};
    let mut first = scene_at(&g, cfg(1, false, BlockExits, (false, true, false, false)));
    assert_eq!(first.params_binding_name(), "uniform");
    let density = first.read_density(ctx()).unwrap().data;
    let want = first.read_lighting(ctx()).unwrap();
    let shaded = want.iter().filter(|l| l[3] > 0 && l[3] < 255).count();
    assert!(shaded > 5000, "only {shaded} texels partly occluded");
    // The rock renderer reads the params too: the same picture from params read as storage.
    let storage = scene_at(&g, cfg(1, false, BlockExits, (false, false, false, true)));
    assert_eq!(storage.params_binding_name(), "storage");
    let target = RenderTarget::new(ctx(), [96, 128]).unwrap();
    let camera = first.framing_camera();
    let picture = |s: &Scene| target.render_image(ctx(), s, &camera).unwrap();
    assert!(
        picture(&first) == picture(&storage),
        "the params' binding changes the picture"
    );
    // 64 is more lanes than rays.
    let mut tuned = Vec::new();
    for (lanes, table, march, passes) in [
        (1, true, BlockExits, (false, true, true, false)),
        (1, false, BlockExits, (true, false, false, true)),
        (2, false, BlockExits, (false, true, false, false)),
        (3, true, BlockExits, (true, false, true, true)),
        (4, true, BlockExits, (false, true, false, false)),
        (8, false, BlockExits, (true, true, true, true)),
        (64, true, BlockExits, (false, false, false, false)),
        (1, false, Batches, (false, true, true, true)),
        (3, false, Batches, (true, false, false, false)),
        (8, true, Batches, (false, true, true, true)),
        (8, true, Batches, (true, false, false, false)),
        (16, true, Batches, (true, true, true, true)),
        (16, true, Batches, (false, true, false, false)),
        (64, false, Batches, (true, true, false, true)),
        (1, false, BatchesSkippingBlocks, (false, false, true, false)),
        (8, true, BatchesSkippingBlocks, (true, true, true, true)),
        (16, true, BatchesSkippingBlocks, (false, true, false, false)),
    ] {
        let s = scene_at(&g, cfg(lanes, table, march, passes));
        let binding = if passes.1 { "uniform" } else { "storage" };
        assert_eq!(s.params_binding_name(), binding);
        let what = format!(
            "{lanes} lanes a texel, noise table {table}, {march:?}, (texels beside rock marched \
             with the lattice, params as a uniform, lattice filled in lighting, four texels a thread \
             interpolating) {passes:?}"
        );
        let d = s.read_density(ctx()).unwrap().data;
        let differ = d
            .iter()
            .zip(&density)
            .filter(|(a, b)| a.to_bits() != b.to_bits());
        assert_eq!(differ.count(), 0, "{what}: density texels differ");
        let got = s.read_lighting(ctx()).unwrap();
        let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{what}: {differ} lighting texels differ");
        if (8..=16).contains(&lanes) && march != BlockExits {
            tuned.push((what, s));
        }
    }
    // A scroll re-lights two ranges of slices in one submission, rays leaving the window.
    let start = first.window_first();
    for to in [start + 5, start - 7] {
        first.scroll_to(ctx(), to);
        let want = first.read_lighting(ctx()).unwrap();
        for (what, s) in &mut tuned {
            s.scroll_to(ctx(), to);
            let got = s.read_lighting(ctx()).unwrap();
            let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
            assert_eq!(
                differ, 0,
                "{what}, scrolled to {to}: {differ} lighting texels differ"
            );
        }
    }
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    for lanes in [0, 257] {
        let e = Scene::new(
            ctx(),
            &c,
            &lib,
            cfg(lanes, false, BlockExits, (false, true, false, true)),
            &c.layout.fill(&g, &reg, 0.0),
        )
        .err()
        .expect("a lane count out of range is refused")
        .to_string();
        assert!(e.contains("1..=256 threads a texel"), "{e}");
    }
}

fn quantised_triangles(verts: &[Vertex]) -> Vec<[[i64; 3]; 3]> {
    let q = |v: &Vertex| v.position.map(|c| (c * 1e4).round() as i64);
    let mut tris: Vec<[[i64; 3]; 3]> = verts
        .chunks(3)
        .map(|t| {
            let mut k = [q(&t[0]), q(&t[1]), q(&t[2])];
            // Rotate so the smallest vertex leads (keeps the winding).
            let m = (0..3).min_by_key(|i| k[*i]).unwrap();
            k.rotate_left(m);
            k
        })
        .collect();
    tris.sort();
    tris
}

#[test]
fn gpu_marching_cubes_equals_the_cpu_reference_and_is_closed() {
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let mut g = g;
    g.settings.dims = [40, 56, 40];
    let s = scene_for(&g);
    let gpu = s.read_mesh(ctx()).unwrap();
    let stats = s.mesh_stats(ctx()).unwrap();
    assert_eq!(stats.overflowed_chunks, 0);
    assert_eq!(stats.vertices as usize, gpu.len());
    let vol = s.read_density(ctx()).unwrap();
    let cpu = cpu_marching_cubes(&vol);
    assert!(
        cpu.len() > 3000,
        "too few triangles to be a test: {}",
        cpu.len()
    );
    assert_eq!(gpu.len(), cpu.len(), "triangle count");
    let (a, b) = (quantised_triangles(&gpu), quantised_triangles(&cpu));
    let mismatched = a.iter().zip(&b).filter(|(x, y)| {
        x.iter()
            .flatten()
            .zip(y.iter().flatten())
            .any(|(p, q)| (p - q).abs() > 1)
    });
    assert_eq!(
        mismatched.count(),
        0,
        "GPU and CPU vertices differ by more than 1e-4"
    );
    for v in &gpu {
        let len = v.normal.iter().map(|c| c * c).sum::<f32>().sqrt();
        assert!((len - 1.0).abs() < 1e-3 && (0.0..=1.0).contains(&v.occlusion));
    }

    // Closed away from the boundary: every edge not lying on the volume's faces is shared by
    // exactly two triangles.
    let (lo, hi) = s.bounds();
    let (lo, hi) = (
        lo.to_array().map(|c| (c * 1e4).round() as i64),
        hi.to_array().map(|c| (c * 1e4).round() as i64),
    );
    let on_face =
        |p: &[i64; 3]| (0..3).any(|k| (p[k] - lo[k]).abs() <= 1 || (p[k] - hi[k]).abs() <= 1);
    let mut edges: BTreeMap<([i64; 3], [i64; 3]), u32> = BTreeMap::new();
    for t in &a {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        for i in 0..3 {
            let (p, q) = (t[i], t[(i + 1) % 3]);
            if on_face(&p) && on_face(&q) {
                continue;
            }
            *edges
                .entry(if p < q { (p, q) } else { (q, p) })
                .or_default() += 1;
        }
    }
    let open = edges.values().filter(|n| **n != 2).count();
    assert_eq!(
        open, 0,
        "{open} interior edges are not shared by exactly two triangles"
    );
}

#[test]
fn roaming_generates_only_new_slices_and_matches_a_fresh_volume() {
    let g = basis_graph([24, 40, 24]);
    let mut s = scene_for(&g);
    let start = s.window_first();
    let work = s.scroll_to(ctx(), start + 5);
    let density = work.density.clone().unwrap();
    assert_eq!(
        density.end - density.start,
        5,
        "only the 5 new slices: {work:?}"
    );
    assert!(
        work.chunks.len() < 4,
        "only chunks near the new slices: {work:?}"
    );
    let moved = s.read_density(ctx()).unwrap();
    // A fresh scene whose window starts at the same slice.
    let mut fresh = scene_for(&g);
    fresh.scroll_to(ctx(), start + 5 + 40); // a jump of a whole window regenerates everything
    fresh.scroll_to(ctx(), start + 5);
    let want = fresh.read_density(ctx()).unwrap();
    assert_eq!(moved.origin, want.origin);
    assert_eq!(moved.data, want.data);
    assert_eq!(
        s.read_lighting(ctx()).unwrap(),
        fresh.read_lighting(ctx()).unwrap(),
        "normals and occlusion"
    );
    let (m1, m2) = (s.read_mesh(ctx()).unwrap(), fresh.read_mesh(ctx()).unwrap());
    assert_eq!(quantised_triangles(&m1), quantised_triangles(&m2));
    // And scrolling down again.
    s.scroll_to(ctx(), start - 7);
    fresh.scroll_to(ctx(), start - 7 + 40);
    fresh.scroll_to(ctx(), start - 7);
    assert_eq!(
        s.read_density(ctx()).unwrap().data,
        fresh.read_density(ctx()).unwrap().data
    );
    assert_eq!(
        s.read_lighting(ctx()).unwrap(),
        fresh.read_lighting(ctx()).unwrap()
    );
}

#[test]
fn a_param_edit_rewrites_the_buffer_and_changes_the_rock() {
    let reg = registry();
    let lib = shaders();
    let mut g = basis_graph([24, 24, 24]);
    let c = compile::compile(&g, &reg, &lib).unwrap();
    let mut s = Scene::new(
        ctx(),
        &c,
        &lib,
        SceneConfig::new(g.settings.dims),
        &c.layout.fill(&g, &reg, 0.0),
    )
    .unwrap();
    let before = s.read_density(ctx()).unwrap();
    let shelves = g.nodes.values().find(|n| n.kind == "shelves").unwrap().id;
    g.apply(graph::Command::SetParam {
        node: shelves,
        name: "strength".into(),
        value: Some(ParamValue::Scalar(-0.6)),
    })
    .unwrap();
    s.write_params(ctx(), &c.layout.fill(&g, &reg, 0.0));
    s.rebuild(ctx());
    let after = s.read_density(ctx()).unwrap();
    assert_ne!(before.data, after.data);
    // Still the same pipelines: the density matches the reference with the new value.
    let y = after.origin[1];
    let d0 = after.at(0, 0, 0) - before.at(0, 0, 0);
    assert!((d0 - (-1.2 * (y * 2.5).cos())).abs() < 1e-4, "{d0}");
}

/// Only the slots `density_slots` names reach the density: in every preset each other slot (the
/// material's params) rewritten leaves the volume bit for bit, and the same rewrite of the
/// slots it names changes it. So the preview may leave the rock as it is after an edit of the
/// others.
#[test]
fn the_density_reads_only_the_slots_it_names() {
    let reg = registry();
    let lib = shaders();
    let mut shading_slots = 0;
    for path in presets() {
        let g = graph::load(&path).unwrap();
        let c = compile::compile(&g, &reg, &lib).unwrap();
        let params = c.layout.fill(&g, &reg, 0.0);
        let read = |slot: usize| c.density_slots.iter().any(|r| r.contains(&(slot as u32)));
        // The slots the density reads (or all the others) moved, every component.
        let moved = |density: bool| -> Vec<[f32; 4]> {
            let enumerated = params.iter().enumerate();
            enumerated
                .map(|(i, v)| match read(i) == density {
                    true => v.map(|x| x * 1.37 + 0.11),
                    false => *v,
                })
                .collect()
        };
        shading_slots += (0..params.len()).filter(|i| !read(*i)).count();
        let cfg = SceneConfig::new(g.settings.dims).with_resolution(32 * 48 * 32);
        let mut s = Scene::new(ctx(), &c, &lib, cfg, &params).unwrap();
        let before = s.read_density(ctx()).unwrap().data;
        s.write_params(ctx(), &moved(false));
        s.rebuild(ctx());
        let shaded = s.read_density(ctx()).unwrap().data;
        let differ = before
            .iter()
            .zip(&shaded)
            .filter(|(a, b)| a.to_bits() != b.to_bits());
        assert_eq!(
            differ.count(),
            0,
            "{}: the material's params",
            path.display()
        );
        s.write_params(ctx(), &moved(true));
        s.rebuild(ctx());
        let reshaped = s.read_density(ctx()).unwrap().data;
        assert!(
            reshaped != before,
            "{}: the density's params",
            path.display()
        );
    }
    assert!(
        shading_slots > 10,
        "{shading_slots} slots of the material's in the presets"
    );
}

#[test]
fn golden_picture_of_the_cascades_preset() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [48, 96, 48];
    let s = scene_for(&g);
    let target = RenderTarget::new(ctx(), [192, 144]).unwrap();
    let img = target.render_image(ctx(), &s, &s.framing_camera()).unwrap();
    let path = root().join("tests/golden/cascades.png");
    if std::env::var_os("CASCADES_UPDATE_GOLDEN").is_some() || !path.exists() {
        assert!(
            std::env::var_os("CASCADES_REQUIRE_GPU").is_none() || path.exists(),
            "golden image missing in CI"
        );
        img.save(&path).unwrap();
        eprintln!("wrote {}", path.display());
    }
    let golden = image::open(&path).unwrap().to_rgba8();
    let err = mean_abs_error(&img, &golden);
    eprintln!("mean abs error vs golden: {err:.3} / 255");
    assert!(err < 4.0, "picture differs from tests/golden/cascades.png by {err:.2} per channel (CASCADES_UPDATE_GOLDEN=1 to refresh)");
    // The picture is a rock, not an empty sky: a good share of pixels differ from the corners.
    let corner = *img.get_pixel(0, 0);
    let rock = img
        .pixels()
        .filter(|p| p.0.iter().zip(corner.0).any(|(a, b)| a.abs_diff(b) > 30))
        .count();
    assert!(rock > img.pixels().len() / 10, "only {rock} rock pixels");
}

#[test]
fn a_picture_drawn_in_a_guard_band_is_the_picture_drawn_directly() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [32, 64, 32];
    let s = scene_for(&g);
    // Close enough that the rock runs past the picture's sides, where the band matters.
    let mut camera = s.framing_camera();
    camera.distance *= 0.4;
    let size = [96, 72];
    let direct = RenderTarget::with_drawing(ctx(), size, Drawing::Direct).unwrap();
    let banded = RenderTarget::with_drawing(ctx(), size, Drawing::DirectInGuardBand).unwrap();
    assert_eq!(direct.guard_band_px(), [0, 0]);
    assert_eq!(banded.guard_band_px(), [48, 36]);
    let a = direct.render_image(ctx(), &s, &camera).unwrap();
    let b = banded.render_image(ctx(), &s, &camera).unwrap();
    let sky = |img: &image::RgbaImage| {
        let corner = *img.get_pixel(0, 0);
        img.pixels()
            .filter(|p| p.0.iter().zip(corner.0).all(|(x, y)| x.abs_diff(y) <= 30))
            .count()
    };
    assert!(
        sky(&a) < a.pixels().len() / 2,
        "the rock must fill most of the picture"
    );
    // The same view and pixels: only rounding (a triangle clipped at the picture's edge, or
    // not) may tell them apart.
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 3))
        .count();
    let err = mean_abs_error(&a, &b);
    assert!(
        differing * 100 < a.pixels().len() && err < 0.5,
        "{differing} pixels differ, mean {err:.3} / 255"
    );
}

#[test]
fn bad_sizes_are_clear_errors() {
    let reg = registry();
    let lib = shaders();
    let g = basis_graph([16, 16, 16]);
    let c = compile::compile(&g, &reg, &lib).unwrap();
    let p = c.layout.fill(&g, &reg, 0.0);
    for dims in [[1, 16, 16], [16, 0, 16], [100_000, 16, 16]] {
        let e = Scene::new(ctx(), &c, &lib, SceneConfig::new(dims), &p)
            .err()
            .expect("must fail")
            .to_string();
        assert!(e.contains("volume dims"), "{dims:?}: {e}");
    }
    let mut cfg = SceneConfig::new([16, 16, 16]);
    cfg.vertex_capacity = Some(1 << 40);
    let e = Scene::new(ctx(), &c, &lib, cfg, &p)
        .err()
        .expect("must fail")
        .to_string();
    assert!(e.contains("MiB"), "{e}");
    assert!(RenderTarget::new(ctx(), [0, 10]).is_err());
}

#[test]
fn overflow_is_reported_not_silent() {
    let g = basis_graph([24, 24, 24]);
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    let mut cfg = SceneConfig::new(g.settings.dims);
    cfg.vertex_capacity = Some(300);
    let s = Scene::new(ctx(), &c, &lib, cfg, &c.layout.fill(&g, &reg, 0.0)).unwrap();
    let stats = s.mesh_stats(ctx()).unwrap();
    assert!(stats.overflowed_chunks > 0);
    assert!(stats.needed > stats.vertices);
    assert!(stats.vertices <= stats.capacity);
    assert_eq!(s.read_mesh(ctx()).unwrap().len() as u64, stats.vertices);
    // The draws stop at each slot's capacity too.
    let draws = s.chunk_draws(ctx()).unwrap();
    let drawn: u64 = draws.iter().map(|d| u64::from(d[0])).sum();
    assert_eq!(drawn, stats.vertices, "{draws:?}");
    assert!(draws.iter().all(|d| d[0] <= 300 && d[1] == 1), "{draws:?}");
}

#[test]
fn baked_rock_textures_repeat_and_match_their_mips_and_slopes() {
    use cascades::gpu::rock_textures::{SETS, SIZE};
    let s = scene_for(&basis_graph([8, 8, 8]));
    let tex = s.rock_textures();
    let top = tex.read_level(ctx(), 0).unwrap();
    let next = tex.read_level(ctx(), 1).unwrap();
    assert_eq!((top.side, next.side), (SIZE, SIZE / 2));
    let n = SIZE as usize;
    let height = |set: usize, x: usize, y: usize| {
        f32::from(top.color[set * n * n + (y % n) * n + (x % n)][3]) / 255.0
    };
    for set in 0..SETS as usize {
        // Repeating: the step across the wrap (last column to the first) is no bigger than a
        // step between neighbours inside the texture.
        let (mut seam, mut inside) = (0.0f32, 0.0f32);
        for y in 0..n {
            seam += (height(set, n - 1, y) - height(set, 0, y)).abs();
            inside += (height(set, n / 2, y) - height(set, n / 2 + 1, y)).abs();
        }
        assert!(
            seam < 2.0 * inside + 0.5,
            "set {set}: seam {seam}, inside {inside}"
        );
        // The bump map is the height's slope: central differences of the (8-bit) height agree.
        let (mut err, mut mag) = (0.0f32, 0.0f32);
        for y in (0..n).step_by(5) {
            for x in (0..n).step_by(5) {
                let fd = [
                    height(set, x + 1, y) - height(set, x + n - 1, y),
                    height(set, x, y + 1) - height(set, x, y + n - 1),
                ]
                .map(|d| d * n as f32 / 2.0);
                let b = top.bump[set * n * n + y * n + x];
                err += (fd[0] - b[0]).hypot(fd[1] - b[1]);
                mag += b[0].hypot(b[1]);
            }
        }
        assert!(mag > 1.0, "set {set} has relief");
        assert!(err < 0.25 * mag, "set {set}: slope error {err} of {mag}");
        // Level 1 is the mean of 2 x 2 texels of level 0.
        let h = n / 2;
        for (x, y) in [(0, 0), (17, 33), (h - 1, h - 1)] {
            let want: f32 = (0..4)
                .map(|k| height(set, 2 * x + (k & 1), 2 * y + (k >> 1)))
                .sum::<f32>()
                / 4.0;
            let got = f32::from(next.color[set * h * h + y * h + x][3]) / 255.0;
            assert!(
                (got - want).abs() <= 1.5 / 255.0,
                "set {set} mip at ({x}, {y})"
            );
        }
    }
    // The sets differ.
    assert_ne!(top.color[..n * n], top.color[n * n..2 * n * n]);
}

#[test]
fn each_quality_level_adds_detail_and_displacement_only_up_close() {
    use cascades::gpu::Quality;
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [48, 96, 48];
    let mut s = scene_for(&g);
    let far = s.framing_camera();
    let mut close = far;
    close.zoom(0.25);
    let mut picture = |q: Quality, size: [u32; 2], camera: &cascades::gpu::Camera| {
        s.quality = q;
        let target = RenderTarget::new(ctx(), size).unwrap();
        target.render_image(ctx(), &s, camera).unwrap()
    };
    let size = [256, 192];
    let low = picture(Quality::Low, size, &close);
    let medium = picture(Quality::Medium, size, &close);
    let high = picture(Quality::High, size, &close);
    let (detail, displaced) = (
        mean_abs_error(&low, &medium),
        mean_abs_error(&medium, &high),
    );
    eprintln!("low -> medium {detail:.3}, medium -> high {displaced:.3} per channel");
    assert!(
        detail > 0.5,
        "the detail maps change the picture ({detail})"
    );
    assert!(
        displaced > 0.2,
        "displacement changes the close-up ({displaced})"
    );
    // From afar a pixel covers more than the relief: high draws what medium draws.
    let tiny = [48, 36];
    let (m, h) = (
        picture(Quality::Medium, tiny, &far),
        picture(Quality::High, tiny, &far),
    );
    assert_eq!(mean_abs_error(&m, &h), 0.0);
}

/// The scene of `g` at `cfg`.
fn scene_at(g: &Graph, cfg: SceneConfig) -> Scene {
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(g, &reg, &lib).unwrap();
    Scene::new(ctx(), &c, &lib, cfg, &c.layout.fill(g, &reg, 0.0)).unwrap()
}

#[test]
fn the_draft_covers_the_graphs_world_and_takes_its_waterfalls() {
    use cascades::editor::live_scene::draft_config;
    use cascades::gpu::water::{Water, WaterConfig};
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let full = scene_at(&g, SceneConfig::new(g.settings.dims));
    let draft_cfg = draft_config(g.settings.dims);
    let draft = scene_at(&g, draft_cfg.clone());
    let [x, y, z] = draft_cfg.dims;
    assert!(x >= 48 && x == z && y > 2 * x, "{:?}", draft_cfg.dims);
    assert!(
        u64::from(x * y * z) < 96 * 256 * 96 / 2,
        "a draft is coarser: {:?}",
        draft_cfg.dims
    );
    let cell = draft.voxel_size();
    let ((lo, hi), (dlo, dhi)) = (full.bounds(), draft.bounds());
    assert!(
        (lo - dlo).abs().max_element() <= cell && (hi - dhi).abs().max_element() <= cell,
        "graph box {lo}..{hi}, draft box {dlo}..{dhi}, cell {cell}"
    );
    assert_eq!(draft.bounds(), draft_cfg.bounds());
    let (f, d) = (full.framing_camera(), draft.framing_camera());
    assert!((f.target - d.target).length() <= cell, "{f:?} {d:?}");
    assert!((f.distance - d.distance).abs() <= 3.0 * cell, "{f:?} {d:?}");
    // The seed's three waterfalls sit high on the rock: all inside the draft's box.
    assert_eq!(g.waterfalls.len(), 3);
    let mut water = Water::new(ctx(), &draft, &shaders(), WaterConfig::default()).unwrap();
    let notes = water.set_waterfalls(ctx(), &draft, &g.waterfalls);
    assert!(
        !notes.iter().any(|n| n.contains("outside the volume")),
        "{notes:?}"
    );
    assert_eq!(water.waterfalls().len(), 3, "{notes:?}");
}

#[test]
fn the_footprint_is_what_the_scene_allocates() {
    let g = basis_graph([24, 40, 24]);
    let mut small = SceneConfig::new([17, 40, 20]);
    small.vertex_capacity = Some(301);
    for cfg in [SceneConfig::new(g.settings.dims), small] {
        let fp = cfg.footprint(&ctx().device.limits()).unwrap();
        let s = scene_at(&g, cfg.clone());
        let stats = s.mesh_stats(ctx()).unwrap();
        // The default mesh buffer is sized to the surface after the first rebuild; a given
        // capacity stays as given.
        let mesh_bytes = stats.capacity * cascades::gpu::VERTEX_BYTES;
        assert_eq!(
            fp.total_bytes() - fp.vertex_bytes + mesh_bytes,
            s.memory_bytes() - s.staging_bytes(),
            "{cfg:?}: {fp:?}"
        );
        if cfg.vertex_capacity.is_some() {
            assert_eq!(fp.vertex_capacity(), stats.capacity, "{cfg:?}");
        } else {
            assert_eq!(stats.overflowed_chunks, 0, "grown to fit");
            assert!(stats.capacity >= stats.needed, "{stats:?}");
        }
    }
}

#[test]
fn the_mesh_buffer_grows_to_the_surface_and_no_further() {
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [48, 96, 48];
    let s = scene_for(&g);
    let stats = s.mesh_stats(ctx()).unwrap();
    assert_eq!(stats.overflowed_chunks, 0);
    // Sized by the surface present (the fullest chunk plus a quarter, in every slot), not by
    // the worst case.
    assert!(stats.capacity <= 2 * stats.needed + 4096, "{stats:?}");
    let texels: u64 = s.config().dims.iter().map(|d| u64::from(*d)).product();
    let per_voxel = s.rock_bytes() as f64 / texels as f64;
    eprintln!("{stats:?}: {per_voxel:.2} bytes per voxel");
}

#[test]
fn refused_allocations_are_errors_not_panics() {
    let max = ctx().device.limits().max_texture_dimension_3d;
    let e = ctx()
        .guarded("a test volume", || {
            Ok(ctx().device.create_texture(&wgpu::TextureDescriptor {
                label: Some("too big"),
                size: wgpu::Extent3d {
                    width: max + 1,
                    height: 2,
                    depth_or_array_layers: 2,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: wgpu::TextureFormat::R32Float,
                usage: wgpu::TextureUsages::STORAGE_BINDING,
                view_formats: &[],
            }))
        })
        .expect_err("must fail")
        .to_string();
    assert!(e.contains("a test volume"), "{e}");
    // The device still works after the refusal.
    let s = scene_at(&basis_graph([8, 8, 8]), SceneConfig::new([8, 8, 8]));
    assert!(s.mesh_stats(ctx()).is_ok());
}

#[test]
fn headless_work_sees_a_failing_device_before_it_writes() {
    let ctx = cascades::gpu::GpuContext::headless().unwrap();
    assert!(ctx.healthy().is_ok());
    // An error outside any scope is recorded (not a panic) and reported once.
    let _ = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("too big"),
        size: u64::MAX / 4,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    assert!(ctx.healthy().is_err());
    assert!(ctx.healthy().is_ok());
    ctx.device.destroy();
    let e = ctx.healthy().unwrap_err();
    assert!(e.to_string().to_lowercase().contains("lost"), "{e}");
}

/// A PLY written by `cascades mesh`: its vertex count and its triangles, each as its three
/// corners' bits (position, normal, occlusion) in sorted order, the list sorted.
fn ply_triangles(path: &std::path::Path) -> (usize, Vec<[[u32; 7]; 3]>) {
    let d = std::fs::read(path).unwrap();
    let end = d.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let head = String::from_utf8_lossy(&d[..end]).into_owned();
    let count = |what: &str| -> usize {
        let at = head.find(what).unwrap() + what.len();
        head[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("element vertex "), count("element face "));
    let word = |at: usize| u32::from_le_bytes(d[at..at + 4].try_into().unwrap());
    let vertex = |i: usize| -> [u32; 7] { std::array::from_fn(|k| word(end + i * 31 + 4 * k)) };
    let faces = end + nv * 31;
    let mut tris: Vec<[[u32; 7]; 3]> = (0..nf)
        .map(|f| {
            let at = faces + f * 13;
            assert_eq!(d[at], 3);
            let mut t: [[u32; 7]; 3] =
                std::array::from_fn(|k| vertex(word(at + 1 + 4 * k) as usize));
            t.sort();
            t
        })
        .collect();
    tris.sort();
    (nv, tris)
}

/// The graph's bake to `out` with slabs of `rows` slices (`None`: in one piece).
fn bake_in_slabs(
    g: &Graph,
    kind: cascades::bake::BakeKind,
    out: &std::path::Path,
    rows: Option<u32>,
    watch: &mut dyn cascades::bake::Watch,
) -> Result<cascades::bake::Baked, cascades::bake::BakeError> {
    let mut bake = cascades::bake::Bake::new(g, &registry(), &shaders(), "test").unwrap();
    bake.slab_rows = rows;
    cascades::bake::bake_to_file(ctx(), &bake, kind, out, watch)
}

fn slabs_of(baked: &cascades::bake::Baked) -> usize {
    match baked {
        cascades::bake::Baked::Mesh { slabs, .. } | cascades::bake::Baked::Volume { slabs, .. } => {
            *slabs
        }
    }
}

#[test]
fn a_mesh_baked_in_slabs_is_the_mesh_baked_whole() {
    use cascades::bake::BakeKind;
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [128, 128, 128];
    let dir = temp_dir("slab-mesh");
    let (whole, deep, thin) = (
        dir.join("whole.ply"),
        dir.join("deep.ply"),
        dir.join("thin.ply"),
    );
    assert_eq!(
        slabs_of(&bake_in_slabs(&g, BakeKind::Mesh, &whole, None, &mut ()).unwrap()),
        1
    );
    // Slabs that hold every slice the occlusion rays reach beyond what they write.
    let baked = bake_in_slabs(&g, BakeKind::Mesh, &deep, Some(96), &mut ()).unwrap();
    let cascades::bake::Baked::Mesh { slabs, notes, .. } = &baked else {
        unreachable!()
    };
    assert!(*slabs >= 2 && notes.is_empty(), "{slabs} slabs, {notes:?}");
    let (nv, a) = ply_triangles(&whole);
    let (nv_deep, b) = ply_triangles(&deep);
    assert!(a.len() > 10_000, "{} triangles", a.len());
    assert_eq!(nv, nv_deep, "seam vertices are welded");
    assert!(
        a == b,
        "triangle for triangle, normals and occlusion included"
    );
    // Thinner slabs cut the rays' margin: the same triangles and normals, occlusion near.
    let baked = bake_in_slabs(&g, BakeKind::Mesh, &thin, Some(40), &mut ()).unwrap();
    let cascades::bake::Baked::Mesh { slabs, notes, .. } = &baked else {
        unreachable!()
    };
    assert!(*slabs >= 6 && notes.len() == 1, "{slabs} slabs, {notes:?}");
    let (nv_thin, c) = ply_triangles(&thin);
    assert_eq!(nv, nv_thin);
    let geometry = |t: &[[u32; 7]; 3]| t.map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]]);
    let mut ga: Vec<_> = a.iter().map(geometry).collect();
    let mut gc: Vec<_> = c.iter().map(geometry).collect();
    ga.sort();
    gc.sort();
    assert!(ga == gc, "positions and normals are exact");
    // Occlusion, vertex by vertex through the sorted geometry.
    let occ = |tris: &[[[u32; 7]; 3]]| -> std::collections::HashMap<[u32; 3], f32> {
        tris.iter()
            .flatten()
            .map(|v| ([v[0], v[1], v[2]], f32::from_bits(v[6])))
            .collect()
    };
    let (oa, oc) = (occ(&a), occ(&c));
    let diffs: Vec<f32> = oa.iter().map(|(k, o)| (o - oc[k]).abs()).collect();
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    let max = diffs.iter().cloned().fold(0.0, f32::max);
    eprintln!("occlusion of slabs of 40 against the whole: mean {mean:.4}, max {max:.3}");
    assert!(
        mean > 0.0 && mean < 0.01,
        "mean occlusion difference {mean}"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".ply"))
        .collect();
    assert!(left.is_empty(), "no scratch files stay: {left:?}");
}

#[test]
fn a_volume_baked_in_slabs_is_the_volume_baked_whole_and_a_stopped_bake_leaves_nothing() {
    use cascades::bake::{BakeError, BakeKind, Watch};
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    g.settings.dims = [48, 100, 48];
    let dir = temp_dir("slab-volume");
    for ext in ["npy", "vti"] {
        let (whole, slabs) = (
            dir.join(format!("whole.{ext}")),
            dir.join(format!("slabs.{ext}")),
        );
        bake_in_slabs(&g, BakeKind::Volume, &whole, None, &mut ()).unwrap();
        let baked = bake_in_slabs(&g, BakeKind::Volume, &slabs, Some(30), &mut ()).unwrap();
        assert_eq!(slabs_of(&baked), 4);
        assert!(
            std::fs::read(&whole).unwrap() == std::fs::read(&slabs).unwrap(),
            "{ext}"
        );
    }
    /// Stops after the second slab, as Ctrl+C does.
    struct StopAfter(usize, Vec<u64>);
    impl Watch for StopAfter {
        fn progress(&mut self, p: &cascades::bake::slabs::Progress) {
            self.1.push(p.slices_done);
            assert_eq!(p.slices, 100);
        }
        fn cancelled(&self) -> bool {
            self.1.len() >= self.0
        }
    }
    for (kind, name) in [
        (BakeKind::Volume, "stopped.npy"),
        (BakeKind::Mesh, "stopped.glb"),
    ] {
        let mut stop = StopAfter(2, Vec::new());
        let out = dir.join(name);
        let e = bake_in_slabs(&g, kind, &out, Some(40), &mut stop).unwrap_err();
        assert!(matches!(e, BakeError::Cancelled), "{e}");
        assert!(stop.1.len() == 2 && stop.1[0] < stop.1[1], "{:?}", stop.1);
        assert!(!out.exists());
    }
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["slabs.npy", "slabs.vti", "whole.npy", "whole.vti"]);
}

#[test]
fn a_cut_away_hides_the_rock_on_the_cameras_side_of_its_plane() {
    use cascades::bake::{render_image, Bake, Picture, View};
    let mut g = basis_graph([40, 48, 40]);
    g.camera = None;
    let bake = Bake::new(&g, &registry(), &shaders(), "cut").unwrap();
    let picture = |cut| Picture {
        size: [96, 64],
        quality: cascades::gpu::Quality::Low,
        steps: 0,
        water: false,
        swarm: false,
        view: View {
            cut,
            ..View::default()
        },
    };
    let (whole, _) = render_image(ctx(), &bake, &g, &picture(None)).unwrap();
    let (again, _) = render_image(ctx(), &bake, &g, &picture(None)).unwrap();
    let (half, _) = render_image(ctx(), &bake, &g, &picture(Some((2, 0.5)))).unwrap();
    // The camera looks from +Z: a plane on the volume's far +Z face cuts nothing, one on its
    // -Z face everything.
    let (nothing, _) = render_image(ctx(), &bake, &g, &picture(Some((2, 1.0)))).unwrap();
    let (all, _) = render_image(ctx(), &bake, &g, &picture(Some((2, 0.0)))).unwrap();
    assert_eq!(
        mean_abs_error(&whole, &again),
        0.0,
        "the same picture twice"
    );
    assert_eq!(
        mean_abs_error(&whole, &nothing),
        0.0,
        "nothing between plane and camera"
    );
    let cut = mean_abs_error(&whole, &half);
    let gone = mean_abs_error(&whole, &all);
    assert!(
        cut > 2.0 && gone > cut,
        "cut through the middle {cut}, all of it {gone}"
    );
    assert!(mean_abs_error(&all, &half) > 1.0, "half the rock is left");
}

#[test]
fn another_device_is_on_the_same_adapter_and_works_alone() {
    let first = ctx();
    let other = first.another().expect("a second device on the adapter");
    assert_eq!(other.info.backend, first.info.backend);
    assert_eq!(other.info.name, first.info.name);
    // It computes on its own: the same density as the first device's scene.
    let g = basis_graph([32, 32, 32]);
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    let params = c.layout.fill(&g, &reg, 0.0);
    let cfg = SceneConfig::new(g.settings.dims);
    let on_other = Scene::new(&other, &c, &lib, cfg, &params).unwrap();
    let on_first = scene_for(&g);
    assert_eq!(
        on_other.read_density(&other).unwrap().data,
        on_first.read_density(first).unwrap().data
    );
}

#[test]
fn culling_back_faces_keeps_a_closed_rock_and_opens_one_cut_by_the_volume() {
    let sphere = {
        let mut g = Graph::new("sphere");
        g.settings.dims = [40, 40, 40];
        let s = g.add("sphere");
        g.nodes
            .get_mut(&s)
            .unwrap()
            .params
            .insert("radius".into(), ParamValue::Scalar(0.6));
        let out = g.add("density_output");
        g.connect(PortRef::new(s, "d"), PortRef::new(out, "density"));
        g
    };
    let pictures = |g: &Graph| {
        let mut s = scene_for(g);
        let target = RenderTarget::new(ctx(), [160, 120]).unwrap();
        let camera = s.framing_camera();
        let drawn = target.render_image(ctx(), &s, &camera).unwrap();
        s.cull_back_faces = true;
        let culled = target.render_image(ctx(), &s, &camera).unwrap();
        (drawn, culled)
    };
    // Every triangle of a closed surface faces out: culling drops only hidden ones.
    let (drawn, culled) = pictures(&sphere);
    assert_eq!(mean_abs_error(&drawn, &culled), 0.0);
    // Rock cut open by the volume's sides shows its inside unless culled.
    let (drawn, culled) = pictures(&basis_graph([40, 40, 40]));
    assert!(mean_abs_error(&drawn, &culled) > 0.0);
}

/// `cascades bench --thumbnails`: a line per graph, every node with a thumbnail probed.
#[test]
fn the_thumbnails_bench_probes_every_node_that_has_a_thumbnail() {
    let lib = cascades::Library {
        nodes: registry(),
        shaders: shaders(),
    };
    let g = basis_graph([32, 48, 32]);
    let with_thumbnail = g
        .nodes
        .values()
        .filter(|n| {
            lib.nodes
                .get(&n.kind)
                .and_then(compile::probe::probe_kind)
                .is_some()
        })
        .count();
    let mut lines: Vec<cascades::bench::Line> = Vec::new();
    cascades::bench::thumbnails(ctx(), &lib, &[("basis".into(), g.clone())], 2, &mut lines)
        .expect("the probe stage runs");
    let [line] = &lines[..] else {
        panic!("{} lines", lines.len())
    };
    let l = serde_json::to_value(line).unwrap();
    assert_eq!(l["stage"], "thumbnails", "{l}");
    assert_eq!(l["nodes"], g.nodes.len(), "{l}");
    assert_eq!(l["probes"], with_thumbnail, "{l}");
    assert!(with_thumbnail > 1 && with_thumbnail <= g.nodes.len());
    for field in ["build_ms", "grid_ms", "row_ms"] {
        assert!(l[field].as_f64().unwrap() > 0.0, "{field}: {l}");
    }
}

#[test]
fn the_stage_bench_times_the_editor_previews_rebuild_on_a_software_adapter() {
    let lib = cascades::Library {
        nodes: registry(),
        shaders: shaders(),
    };
    let g = basis_graph([32, 48, 32]);
    let opts = cascades::bench::Options {
        graphs: Vec::new(),
        dims: Vec::new(),
        size: [8, 8],
        runs: 1,
        quality: cascades::gpu::Quality::Low,
        compile: false,
        editor: false,
        load: false,
        thumbnails: false,
        rock: false,
        ray_lanes: None,
        march: None,
        surface_with_lattice: None,
        uniform_params: None,
        fill_in_lighting: None,
        mesher_triangles: None,
        interpolate_quads: None,
        mesher_beside_march: None,
    };
    let mut lines: Vec<cascades::bench::Line> = Vec::new();
    let (_, triangles) = cascades::bench::rock_stages(ctx(), &lib, &g, "basis", &opts, &mut lines)
        .expect("the stages run");
    assert!(triangles > 0);
    let lines: Vec<serde_json::Value> = lines
        .iter()
        .map(|l| serde_json::to_value(l).unwrap())
        .collect();
    let stages: Vec<&str> = lines.iter().map(|l| l["stage"].as_str().unwrap()).collect();
    let mut expected = vec!["density", "lighting", "mesh", "rebuild"];
    if ctx().is_software() {
        expected.push("preview_rebuild");
    }
    assert_eq!(stages, expected, "on {}", ctx().adapter_name());
    for l in &lines {
        assert_eq!(l["dims"], serde_json::json!([32, 48, 32]), "{l}");
        assert_eq!(l["triangles"], triangles, "{l}");
        assert!(l["ms"].as_f64().unwrap() > 0.0, "{l}");
    }
}

/// The node thumbnails' probe stage gives the material side the surface normal of the rock
/// (minus the density's gradient): a sphere's, radial, read through Slope Moss, against the
/// formula at every point of the grid away from the centre, and the Density Output's probe
/// the sphere's density; for the sphere alone and for the sphere plus a chain of zeros.
#[test]
fn the_probe_stages_surface_normal_is_the_densitys_outward_gradient() {
    for zeros in [0, 60] {
        check_probe_normal(zeros);
    }
}

fn check_probe_normal(zeros: usize) {
    use cascades::gpu::probe::{grid_plane, ProbeJob, PROBE_GRID};
    let reg = registry();
    let lib = shaders();
    let mut g = Graph::new("probe normal");
    g.settings.dims = [32, 32, 32];
    let config = SceneConfig::new(g.settings.dims);
    let (origin, across, up) = grid_plane(&config);
    let half = (PROBE_GRID - 1) as f32 * 0.5;
    let centre: [f32; 3] = std::array::from_fn(|i| origin[i] + half * (across[i] + up[i]));
    let sphere = g.add("sphere");
    let moss = g.add("slope_moss");
    let set = |g: &mut Graph, n, k: &str, v: ParamValue| {
        g.nodes.get_mut(&n).unwrap().params.insert(k.into(), v);
    };
    set(
        &mut g,
        sphere,
        "center",
        ParamValue::Vector(centre.to_vec()),
    );
    set(
        &mut g,
        moss,
        "moss",
        ParamValue::Vector(vec![1.0, 1.0, 1.0]),
    );
    set(&mut g, moss, "threshold", ParamValue::Scalar(0.0));
    set(&mut g, moss, "softness", ParamValue::Scalar(1.0));
    let mut d = PortRef::new(sphere, "d");
    for _ in 0..zeros {
        let add = g.add("add");
        g.connect(d, PortRef::new(add, "a"));
        d = PortRef::new(add, "sum");
    }
    let out = g.add("density_output");
    g.connect(d, PortRef::new(out, "density"));
    // On the material side, so that it sees the rock's normal.
    let material = g.add("material_output");
    g.connect(
        PortRef::new(moss, "color"),
        PortRef::new(material, "albedo"),
    );
    let opts = compile::CompileOptions {
        probes: vec![moss, out],
        ..Default::default()
    };
    let c = compile::compile_with(&g, &reg, &lib, &opts).unwrap();
    assert!(c.code.contains("i < taps"), "the normal's loop");
    // Its bound comes from a storage buffer: lavapipe recompiles, at every dispatch, a shader
    // with a loop bounded by a uniform buffer's value (see src/compile/probe.rs).
    let stage = c
        .stage_with(&lib, "probe", compile::ParamsBinding::Storage.substitutes())
        .unwrap();
    assert!(
        stage.contains("var<storage, read> grid: ProbeGrid"),
        "the grid's buffer"
    );
    let params = c.layout.fill(&g, &reg, 0.0);
    let mut probe = ProbeJob::new(ctx(), c, &lib, &config).build().unwrap();
    probe.write_params(&params).unwrap();
    probe.run_rows(0, PROBE_GRID);
    probe.start_read();
    let values = loop {
        if let Some(v) = probe.try_read() {
            break v.unwrap();
        }
        std::thread::yield_now();
    };
    let smoothstep = |t: f32| {
        let t = ((t + 1.0) / 2.0).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let cells = PROBE_GRID * PROBE_GRID;
    let mut checked = 0;
    for row in 0..PROBE_GRID {
        for col in 0..PROBE_GRID {
            let (dx, dy) = (col as f32 - half, row as f32 - half);
            let r = dx.hypot(dy);
            if r < 2.0 {
                continue;
            }
            // Base colour (0.5, 0.45, 0.4) to white by smoothstep(-1, 1, n.y), n.y = dy / r.
            let want = 0.5 + 0.5 * smoothstep(dy / r);
            let got = values[(row * PROBE_GRID + col) as usize][0];
            assert!(
                (got - want).abs() < 2e-3,
                "{zeros} zeros, at column {col}, row {row}: {got} against {want}"
            );
            // The Density Output's probe: the sphere's radius (0.8) less the distance.
            let offset: [f32; 3] = std::array::from_fn(|i| dx * across[i] + dy * up[i]);
            let want = 0.8 - offset.iter().map(|v| v * v).sum::<f32>().sqrt();
            let got = values[(cells + row * PROBE_GRID + col) as usize][0];
            assert!(
                (got - want).abs() < 1e-4,
                "{zeros} zeros, the density at column {col}, row {row}: {got} against {want}"
            );
            checked += 1;
        }
    }
    assert!(checked > 2000, "{checked} points checked");
}
