//! The house rules that keep the dependency direction honest, and every hand-written shader
//! stage validated by naga against a real compiled graph.

mod common;

use common::*;

fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The modules of `src/` and what each must not import: (module, crate modules, outside crates).
/// A module is `src/<name>.rs` or the folder `src/<name>/`. This is the plan's table, from the
/// bottom of the data flow up; `editor` and `main.rs` may use everything.
const FORBIDDEN: &[(&str, &[&str], &[&str])] = &[
    (
        "files",
        &[
            "nodes", "graph", "compile", "volume", "gpu", "export", "bake", "bench", "editor",
        ],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    (
        "nodes",
        &[
            "graph", "compile", "volume", "gpu", "export", "bake", "bench", "editor",
        ],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    (
        "graph",
        &[
            "compile", "volume", "gpu", "export", "bake", "bench", "editor",
        ],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    (
        "compile",
        &["volume", "gpu", "export", "bake", "bench", "editor"],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    (
        "volume",
        &[
            "nodes", "graph", "compile", "gpu", "export", "bake", "bench", "editor",
        ],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    // gpu reads the graph's scene data (waterfalls, swarm settings) and nothing above it.
    (
        "gpu",
        &["export", "bake", "bench", "editor"],
        &["egui", "eframe", "clap"],
    ),
    (
        "export",
        &["gpu", "bake", "bench", "editor"],
        &["egui", "eframe", "wgpu", "clap"],
    ),
    ("bake", &["bench", "editor"], &["egui", "eframe", "clap"]),
    // The editor-frame bench goes through the editor's own API, never egui itself.
    ("bench", &[], &["egui", "eframe", "clap"]),
];

/// The editor's window-free document state: no GPU, no window.
const WINDOW_FREE_EDITOR: &[&str] = &["state.rs", "error.rs", "files.rs"];

fn module_files(module: &str) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    let dir = root().join("src").join(module);
    if dir.is_dir() {
        rust_files(&dir, &mut files);
    }
    let single = root().join("src").join(format!("{module}.rs"));
    if single.is_file() {
        files.push(single);
    }
    assert!(!files.is_empty(), "src/{module} not found");
    files
}

/// The crate modules a file names: `crate::x`, and each name of `use crate::{x, y::z}`.
fn crate_modules(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let ident = |s: &str| {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect::<String>()
    };
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let group = &group[..group.find('}').unwrap_or(group.len())];
            out.extend(group.split(',').map(|g| ident(g.trim())));
        } else {
            out.push(ident(rest));
        }
    }
    out.retain(|m| !m.is_empty());
    out
}

fn uses_crate(text: &str, name: &str) -> bool {
    text.contains(&format!("{name}::")) || text.contains(&format!("use {name}"))
}

#[test]
fn each_module_imports_only_what_the_plan_allows() {
    for (module, inner, outer) in FORBIDDEN {
        for f in module_files(module) {
            let text = std::fs::read_to_string(&f).unwrap();
            for m in crate_modules(&text) {
                assert!(
                    !inner.contains(&m.as_str()),
                    "{} (module {module}) uses crate::{m}",
                    f.display()
                );
            }
            for word in *outer {
                assert!(
                    !uses_crate(&text, word),
                    "{} (module {module}) uses {word}",
                    f.display()
                );
            }
        }
    }
    for name in WINDOW_FREE_EDITOR {
        let f = root().join("src/editor").join(name);
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            !crate_modules(&text).iter().any(|m| m == "gpu"),
            "{} is window-free editor state and must not use crate::gpu",
            f.display()
        );
        for word in ["egui", "eframe", "wgpu"] {
            assert!(!uses_crate(&text, word), "{} uses {word}", f.display());
        }
    }
}

#[test]
fn clap_lives_only_in_main() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    for f in files {
        if f == root().join("src/main.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(
            !uses_crate(&text, "clap"),
            "{} uses clap; only src/main.rs may",
            f.display()
        );
    }
}

#[test]
fn the_readme_module_table_names_every_module() {
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let table = &readme[readme
        .find("## Architecture")
        .expect("README has an Architecture section")..];
    let modules: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';'))
        .collect();
    assert!(modules.len() >= 8, "{modules:?}");
    for m in modules {
        assert!(
            table.contains(&format!("| `{m}` |")),
            "README's module table has no row for `{m}`"
        );
        assert!(
            module_files(m).iter().any(|f| {
                let text = std::fs::read_to_string(f).unwrap();
                text.starts_with("//!")
            }),
            "src/{m} has no //! doc saying what it owns"
        );
    }
}

#[test]
fn every_stage_shader_validates() {
    let reg = registry();
    let lib = shaders();
    let g = cascades::graph::load(&root().join("graphs/cascades.ron")).unwrap();
    // Every node probed: the probe stage needs `graph_probe`, which only adds to the others.
    let opts = cascades::compile::CompileOptions {
        probes: g.nodes.keys().copied().collect(),
        ..Default::default()
    };
    let compiled = cascades::compile::compile_with(&g, &reg, &lib, &opts).unwrap();
    let stages: Vec<String> = lib
        .names()
        .filter(|n| !n.starts_with("shared/"))
        .map(str::to_owned)
        .collect();
    assert!(!stages.is_empty());
    for stage in stages {
        let text = compiled.stage(&lib, &stage).unwrap();
        if let Err((_, msg)) = cascades::compile::naga_check(&text) {
            panic!("shaders/{stage}.wgsl: {msg}");
        }
        let first = lib.get(&stage).unwrap().lines().next().unwrap_or("");
        assert!(
            first.starts_with("// "),
            "shaders/{stage}.wgsl needs a header comment saying what it computes"
        );
    }
}

#[test]
fn egui_lives_only_in_the_editor_and_one_file_knows_the_graph_widget() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let editor = root().join("src").join("editor");
    let mut widget_users = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let uses = |word: &str| {
            text.contains(&format!("{word}::")) || text.contains(&format!("use {word}"))
        };
        if !f.starts_with(&editor) {
            for word in ["egui", "eframe", "egui_graph_edit"] {
                assert!(
                    !uses(word),
                    "{} uses {word}; only src/editor may",
                    f.display()
                );
            }
        }
        if uses("egui_graph_edit") {
            widget_users.push(f);
        }
    }
    assert_eq!(
        widget_users,
        vec![editor.join("graph_view.rs")],
        "exactly one editor file uses the node-graph widget"
    );
}
