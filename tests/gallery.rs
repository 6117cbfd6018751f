//! The presets' pictures on the software adapter: every shipped preset, from its own default
//! camera, draws a picture unlike every other preset's (the gallery shows eight scenes, not
//! one scene eight times), each matches its golden picture (`tests/golden/presets/`), and every
//! preset names a default camera.
//!
//! These tests need a GPU adapter (lavapipe: `apt-get install mesa-vulkan-drivers`); they fail,
//! never skip, when there is none.

mod common;

use cascades::bake::{render_image, Bake, Picture, View};
use cascades::gpu::{GpuContext, Quality};
use cascades::graph;
use common::*;

/// The share of pixels whose colour differs clearly (by more than 32 of 255 in a channel):
/// unlike a mean over the picture, the sky two pictures share does not hide the rock.
fn share_differing(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 32))
        .count();
    differing as f64 / f64::from(a.width() * a.height())
}

#[test]
fn every_preset_has_a_default_camera() {
    for path in presets() {
        let g = graph::load(&path).unwrap();
        assert!(g.camera.is_some(), "{} has no camera", path.display());
    }
}

#[test]
fn the_presets_pictures_differ_substantially_from_each_other() {
    let ctx = GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    let (reg, lib) = (registry(), shaders());
    let picture = Picture {
        size: [96, 54],
        quality: Quality::Low,
        steps: 30,
        water: true,
        swarm: false,
        view: View::default(),
    };
    let mut pictures = Vec::new();
    for path in presets() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut g = graph::load(&path).unwrap();
        // Half the samples per axis: the same world box, drawn quickly.
        let [x, y, z] = g.settings.dims;
        g.settings.dims = [x.div_ceil(2), y.div_ceil(2), z.div_ceil(2)];
        let bake = Bake::new(&g, &reg, &lib, &name).unwrap();
        let (img, _) = render_image(&ctx, &bake, &g, &picture).unwrap();
        pictures.push((name, img));
    }
    assert!(pictures.len() >= 8, "{} presets", pictures.len());
    for (i, (a, ia)) in pictures.iter().enumerate() {
        for (b, ib) in &pictures[i + 1..] {
            let d = share_differing(ia, ib);
            eprintln!("{a} vs {b}: {:.0}% of pixels differ", d * 100.0);
            assert!(
                d > 0.1,
                "{a} and {b} look alike: only {:.0}% of pixels differ",
                d * 100.0
            );
        }
    }
}

#[test]
fn every_preset_matches_its_golden_picture_from_its_camera() {
    // CASCADES_UPDATE_GOLDEN=1 writes the pictures instead of comparing.
    let update = std::env::var_os("CASCADES_UPDATE_GOLDEN").is_some();
    let ctx = GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    let (reg, lib) = (registry(), shaders());
    // No water and no swarm: the rock alone is the same picture every run.
    let picture = Picture {
        size: [128, 72],
        quality: Quality::Medium,
        steps: 0,
        water: false,
        swarm: false,
        view: View::default(),
    };
    let dir = root().join("tests/golden/presets");
    for path in presets() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut g = graph::load(&path).unwrap();
        let [x, y, z] = g.settings.dims;
        g.settings.dims = [x.div_ceil(2), y.div_ceil(2), z.div_ceil(2)];
        let bake = Bake::new(&g, &reg, &lib, &name).unwrap();
        let (img, _) = render_image(&ctx, &bake, &g, &picture).unwrap();
        let file = dir.join(format!("{name}.png"));
        if update {
            std::fs::create_dir_all(&dir).unwrap();
            img.save(&file).unwrap();
            continue;
        }
        let golden = image::open(&file)
            .unwrap_or_else(|e| {
                panic!(
                    "{}: {e} (CASCADES_UPDATE_GOLDEN=1 writes it)",
                    file.display()
                )
            })
            .to_rgba8();
        let err = mean_abs_error(&img, &golden);
        eprintln!("{name}: mean abs error vs golden {err:.2} / 255");
        assert!(
            err < 4.0,
            "{name} differs from {} by {err:.2} per channel (CASCADES_UPDATE_GOLDEN=1 refreshes it)",
            file.display()
        );
    }
}
