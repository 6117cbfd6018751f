//! Helpers shared by the integration tests.
#![allow(
    dead_code,
    reason = "each test binary uses its own part of the shared helpers; `expect` would fail in the ones that use them all"
)]

use cascades::compile::shaders::ShaderLibrary;
use cascades::gpu::GpuContext;
use cascades::nodes::NodeRegistry;
use std::cell::OnceCell;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub fn registry() -> NodeRegistry {
    NodeRegistry::load_dir(&root().join("nodes")).expect("node library loads")
}

pub fn shaders() -> ShaderLibrary {
    ShaderLibrary::load_dir(&root().join("shaders")).expect("shaders load")
}

pub fn presets() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

/// The GPU device of this test. One serves every test thread, except on a device that
/// cannot be shared between threads doing long work (wgpu's GL backend: see
/// `GpuContext::one_thread`), where each test thread has its own, kept to the end of the run
/// (the harness runs each test on a thread of its own). Panics without an adapter: GPU tests
/// fail, never skip.
pub fn ctx() -> &'static GpuContext {
    fn new_device() -> GpuContext {
        GpuContext::headless().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
    }
    static SHARED: OnceLock<GpuContext> = OnceLock::new();
    thread_local! {
        static OWN: OnceCell<&'static GpuContext> = const { OnceCell::new() };
    }
    let shared = SHARED.get_or_init(|| {
        let c = new_device();
        eprintln!("adapter: {}", c.adapter_name());
        c
    });
    if !shared.one_thread() {
        return shared;
    }
    OWN.with(|own| *own.get_or_init(|| Box::leak(Box::new(new_device()))))
}

/// A fresh empty folder for one test's files, under the scratch folder Cargo gives integration
/// tests (`target/tmp`): emptied when a test asks for it again and gone with `cargo clean`, so
/// runs leave nothing in the system's temp folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cascades-test-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the `cascades` binary.
pub fn cascades(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_cascades"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("cascades runs")
}

/// Whether external validators must be present (CI sets this).
pub fn tools_required() -> bool {
    std::env::var_os("CASCADES_REQUIRE_TOOLS").is_some()
}

/// Finds an external tool on PATH (or ~/.cargo/bin); panics in CI when it is missing.
pub fn tool(name: &str) -> Option<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default();
    if let Some(home) = std::env::var_os("HOME") {
        dirs.push(Path::new(&home).join(".cargo/bin"));
    }
    let found = dirs.into_iter().map(|d| d.join(name)).find(|p| p.is_file());
    if found.is_none() {
        assert!(
            !tools_required(),
            "{name} is required (CASCADES_REQUIRE_TOOLS is set) but not installed"
        );
        eprintln!("note: {name} not installed; its check is skipped (set CASCADES_REQUIRE_TOOLS to fail instead)");
    }
    found
}

/// Mean absolute difference per channel of two pictures of one size, in 0..255.
pub fn mean_abs_error(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum();
    sum as f64 / a.as_raw().len() as f64
}
