//! The program carries what it ships: the binary, copied away from the source tree and run in an
//! empty folder, lists the built-in node library, checks and renders shipped presets (`@name`),
//! and loads the user's own node types over the shipped ones.

mod common;

use cascades::compile::shaders::ShaderLibrary;
use cascades::nodes::NodeRegistry;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// An installed copy: the binary in a folder of its own, an empty working folder, and a home
/// folder for the user's data.
struct Installed {
    base: PathBuf,
    bin: PathBuf,
    work: PathBuf,
    home: PathBuf,
}

impl Installed {
    fn new(name: &str) -> Self {
        let base = temp_dir(&format!("install-{name}"));
        let bin_dir = base.join("bin");
        let work = base.join("work");
        let home = base.join("home");
        for d in [&bin_dir, &work, &home] {
            std::fs::create_dir_all(d).unwrap();
        }
        let bin = bin_dir.join("cascades");
        // A hard link where the file system allows (a debug binary is hundreds of MB).
        if std::fs::hard_link(env!("CARGO_BIN_EXE_cascades"), &bin).is_err() {
            std::fs::copy(env!("CARGO_BIN_EXE_cascades"), &bin).unwrap();
        }
        Installed {
            base,
            bin,
            work,
            home,
        }
    }

    /// The user's node folder (`$XDG_DATA_HOME/cascades-studio/nodes`).
    fn user_nodes(&self) -> PathBuf {
        self.home.join("data/cascades-studio/nodes")
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new(&self.bin)
            .args(args)
            .current_dir(&self.work)
            .env("HOME", &self.home)
            .env("XDG_DATA_HOME", self.home.join("data"))
            .env_remove("CASCADES_HOME")
            .env_remove("RUST_LOG")
            .output()
            .expect("cascades runs")
    }
}

impl Drop for Installed {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.base);
    }
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn an_installed_binary_lists_the_built_in_node_library_from_an_empty_folder() {
    let inst = Installed::new("nodes");
    let o = inst.run(&["nodes", "--json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let listed: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(listed.len(), registry().len(), "{err}");
    assert!(out.contains("\"negate\""));
    assert!(std::fs::read_dir(&inst.work).unwrap().next().is_none());
}

#[test]
fn an_installed_binary_checks_every_shipped_preset_by_name() {
    let inst = Installed::new("check");
    let names: Vec<String> = presets()
        .iter()
        .map(|p| format!("@{}", p.file_stem().unwrap().to_string_lossy()))
        .collect();
    let mut args = vec!["check"];
    args.extend(names.iter().map(String::as_str));
    let o = inst.run(&args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok ")).count(),
        names.len(),
        "{out}"
    );
    assert!(out.contains("ok    @cascades: "), "{out}");

    let o = inst.run(&["export", "@caves", "--target", "wgsl", "--out", "out"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(inst.work.join("out/caves.density.wgsl").is_file(), "{out}");

    let o = inst.run(&["check", "@nope"]);
    let (out, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        out.contains("no shipped preset 'nope' (there are: arches, "),
        "{out}{err}"
    );
}

#[test]
fn an_installed_binary_renders_a_shipped_preset() {
    let inst = Installed::new("render");
    let o = inst.run(&[
        "render",
        "@cascades",
        "-o",
        "x.png",
        "--size",
        "64x64",
        "--dims",
        "32,32,32",
        "--frames",
        "4",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let png = std::fs::read(inst.work.join("x.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "{out}");
}

const USER_NODE: &str = r#"(
    id: "double",
    title: "Double",
    category: "math",
    doc: "2a.",
    inputs: [(name: "a", ty: Scalar)],
    outputs: [(name: "doubled", ty: Scalar)],
    body: "return 2.0 * a;",
)"#;

/// The user's folder: a new node type, one replacing the shipped `negate`, a file that does
/// not parse (line 3) and one that is inconsistent.
fn write_user_nodes(dir: &Path) {
    std::fs::create_dir_all(dir.join("math")).unwrap();
    std::fs::create_dir_all(dir.join("mine")).unwrap();
    std::fs::write(dir.join("math/double.ron"), USER_NODE).unwrap();
    let negate = std::fs::read_to_string(root().join("nodes/math/negate.ron"))
        .unwrap()
        .replace("-a (turns", "User negate: -a (turns");
    std::fs::write(dir.join("math/negate.ron"), negate).unwrap();
    std::fs::write(
        dir.join("mine/broken.ron"),
        "(\n  id: \"broken\",\n  title: 3,\n)",
    )
    .unwrap();
    std::fs::write(
        dir.join("mine/misnamed.ron"),
        USER_NODE.replace("\"math\"", "\"mine\""),
    )
    .unwrap();
}

#[test]
fn user_node_types_load_over_the_shipped_ones_and_bad_files_are_reported() {
    let inst = Installed::new("user");
    write_user_nodes(&inst.user_nodes());
    let o = inst.run(&["nodes", "--json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let listed: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    assert_eq!(listed.len(), registry().len() + 1, "{err}");
    let doc = |id: &str| {
        listed
            .iter()
            .find(|d| d["id"] == id)
            .map(|d| d["doc"].as_str().unwrap().to_owned())
    };
    assert_eq!(doc("double").as_deref(), Some("2a."));
    assert!(doc("negate").unwrap().starts_with("User negate"));
    let broken = inst.user_nodes().join("mine/broken.ron");
    assert!(
        err.contains(&format!("{}:3:", broken.display())),
        "no file:line:col: {err}"
    );
    assert!(err.contains("misnamed.ron"), "{err}");
}

#[test]
fn overlay_replaces_with_a_notice_and_keeps_loading_past_bad_files() {
    let dir = temp_dir("overlay");
    write_user_nodes(&dir);
    let mut reg = registry();
    let shipped = reg.len();
    let overlay = reg.overlay_dir(&dir);
    assert_eq!(reg.len(), shipped + 1);
    assert_eq!(overlay.overridden.len(), 1);
    assert_eq!(overlay.overridden[0].id, "negate");
    assert_eq!(
        overlay.overridden[0].replaced,
        root().join("nodes/math/negate.ron")
    );
    assert_eq!(overlay.problems.len(), 2, "{:?}", overlay.problems);
    let msg = overlay.problems[0].to_string();
    assert!(
        msg.starts_with(&format!("{}:3:", dir.join("mine/broken.ron").display())),
        "{msg}"
    );
    assert!(reg.get("double").is_some());
    assert!(reg.overlay_dir(&dir.join("missing")).problems.is_empty());

    let sources = cascades::LibrarySources {
        nodes_dir: None,
        shaders_dir: None,
        user_nodes_dirs: vec![dir.clone()],
    };
    let loaded = cascades::load_nodes(&sources).unwrap();
    assert_eq!(loaded.overrides.len(), 1);
    assert!(
        loaded.overrides[0].contains("'negate' replaces the one of nodes/math/negate.ron"),
        "{:?}",
        loaded.overrides
    );
    assert_eq!(loaded.problems.len(), 2);
}

#[test]
fn the_built_in_copies_equal_the_source_tree() {
    let embedded = NodeRegistry::load_embedded(cascades::shipped_nodes()).unwrap();
    let disk = registry();
    let ids = |r: &NodeRegistry| r.iter().map(|d| d.id.clone()).collect::<Vec<_>>();
    assert_eq!(
        ids(&embedded),
        ids(&disk),
        "the built-in copy is stale: a file was added or removed (touch src/lib.rs)"
    );
    for d in disk.iter() {
        let e = embedded.get(&d.id).unwrap();
        assert_eq!(e.body, d.body, "{}", d.id);
        assert_eq!(
            e.source,
            Path::new("nodes").join(d.source.strip_prefix(root().join("nodes")).unwrap())
        );
    }
    let emb = ShaderLibrary::embedded();
    let on_disk = shaders();
    assert!(emb.names().eq(on_disk.names()));
    for p in presets() {
        let name = p.file_stem().unwrap().to_str().unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(cascades::preset_text(name), Some(text.as_str()), "{name}");
    }
}

#[test]
fn the_shipped_set_is_loaded_strictly() {
    // A user folder is lenient; the shipped library is not: its first broken file is the error.
    let dir = temp_dir("strict");
    write_user_nodes(&dir);
    let err = NodeRegistry::load_dir(&dir).unwrap_err();
    assert!(err.to_string().contains(":3:"), "{err}");
    let sources = cascades::LibrarySources {
        nodes_dir: Some(dir),
        shaders_dir: None,
        user_nodes_dirs: Vec::new(),
    };
    assert!(cascades::load_nodes(&sources).is_err());
}

#[test]
fn a_preset_argument_names_the_source_tree_file_here_and_the_built_in_copy_elsewhere() {
    // Tests run in the source tree.
    assert_eq!(cascades::source_tree(), Some(PathBuf::new()));
    assert_eq!(
        cascades::graph_source(Path::new("@caves")),
        cascades::GraphSource::File(PathBuf::from("graphs/caves.ron"))
    );
    assert_eq!(
        cascades::graph_source(Path::new("x/caves.ron")),
        cascades::GraphSource::File(PathBuf::from("x/caves.ron"))
    );
    let g = cascades::load_graph(Path::new("@caves")).unwrap();
    assert!(!g.nodes.is_empty());
    assert!(cascades::preset_names().iter().any(|n| n == "cascades"));
    assert_eq!(
        cascades::GraphSource::Preset("caves".into()).stem(),
        "caves"
    );
    assert_eq!(
        cascades::GraphSource::Preset("caves".into()).to_string(),
        "@caves"
    );
}

#[test]
fn the_editor_watches_and_reloads_the_user_node_folder() {
    let user = temp_dir("editor-user");
    std::fs::create_dir_all(user.join("math")).unwrap();
    let config = cascades::editor::EditorConfig {
        state_dir: temp_dir("editor-user-state"),
        nodes_dir: PathBuf::new(),
        shaders_dir: PathBuf::new(),
        user_nodes_dirs: vec![user.clone()],
    };
    assert_eq!(config.watched_dirs(), vec![user.as_path()]);
    let mut hot = cascades::editor::HotReload::new(&config.watched_dirs(), || {}).unwrap();
    // The built-in library, as an installed binary has it.
    let mut st = cascades::editor::EditorState::open_startup(config, None).unwrap();
    assert_eq!(st.registry.len(), registry().len());
    std::fs::write(user.join("math/double.ron"), USER_NODE).unwrap();
    let start = std::time::Instant::now();
    let mut due = false;
    while start.elapsed() < std::time::Duration::from_secs(5) && !due {
        std::thread::sleep(std::time::Duration::from_millis(50));
        due = hot.poll().0;
    }
    assert!(due, "the watcher saw the new user file");
    st.reload_library();
    assert!(st.registry.get("double").is_some());
    assert!(st.library_error.is_none());
    // A bad user file is named and skipped; the rest stays.
    std::fs::write(
        user.join("math/bad.ron"),
        "(\n  id: \"bad\",\n  title: 3,\n)",
    )
    .unwrap();
    st.reload_library();
    assert!(st.registry.get("double").is_some());
    let notice = st.current_notice().unwrap_or_default().to_owned();
    assert!(notice.contains("bad.ron:3:"), "{notice}");
}

#[test]
fn a_shipped_preset_opens_without_a_file_so_save_asks_where() {
    let config = cascades::editor::EditorConfig {
        state_dir: temp_dir("editor-preset-state"),
        nodes_dir: PathBuf::new(),
        shaders_dir: PathBuf::new(),
        user_nodes_dirs: Vec::new(),
    };
    let mut st = cascades::editor::EditorState::open_startup(config, None).unwrap();
    let text = cascades::preset_text(cascades::editor::DEFAULT_PRESET).unwrap();
    let g = cascades::graph::parse(text, Path::new("graphs/cascades.ron")).unwrap();
    st.set_preset(cascades::editor::DEFAULT_PRESET, g);
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
    assert_eq!(st.file_label(), "cascades.ron (shipped preset)");
    assert_eq!(st.file_stem(), "cascades");
    assert!(st.path.is_none());
    // Save has no file to write: the app asks for one (save as).
    assert!(!st.save().unwrap());
    let dest = temp_dir("editor-preset").join("mine.ron");
    st.save_as(&dest).unwrap();
    assert_eq!(st.file_label(), "mine.ron");
    assert!(dest.is_file());
    assert!(cascades::editor::default_graph_dir().is_dir());
}
