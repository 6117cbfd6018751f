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

#[test]
fn pure_modules_use_neither_egui_nor_wgpu() {
    for module in ["graph", "nodes", "compile"] {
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
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for word in ["egui", "eframe", "wgpu"] {
                assert!(
                    !text.contains(&format!("{word}::")) && !text.contains(&format!("use {word}")),
                    "{} mentions {word}",
                    f.display()
                );
            }
        }
    }
}

#[test]
fn every_stage_shader_validates() {
    let reg = registry();
    let lib = shaders();
    let g = cascades::graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let compiled = cascades::compile::compile(&g, &reg, &lib).unwrap();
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
