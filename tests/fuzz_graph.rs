//! Mutation fuzzing of the graph file loader, the validator and the compiler: the shipped
//! presets' text with bytes flipped, spans deleted or duplicated, numbers replaced by NaN, 1e39,
//! -0 or huge integers, strings replaced by hostile strings. Whatever the input, nothing
//! panics, every error renders to a message without Rust debug text, and a graph that loads
//! writes back to text that loads to the same text.
//!
//! 2,000 cases by default (a few seconds); `PROPTEST_CASES=100000 cargo test --release --test
//! fuzz_graph` for a longer run. Inputs worth keeping live in `tests/fixtures/fuzz/` and are
//! replayed by `fuzz_corpus_never_panics`.

mod common;

use cascades::compile::{self, shaders::ShaderLibrary};
use cascades::graph;
use cascades::nodes::NodeRegistry;
use common::*;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

const HOSTILE_NUMBERS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "-0",
    "-0.0",
    "1e-45",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999999999999999999999",
    "-1",
    "-2147483649",
    "0x10",
    "1_000",
    "1.",
    ".5",
    "()",
    "\"1\"",
];

fn hostile_strings() -> Vec<String> {
    vec![
        String::new(),
        "\\n".into(),
        "\\u{0}".into(),
        "*/ fn evil() {} /*".into(),
        "x\\nalias injected = f32;\\n//".into(),
        "\\\"".into(),
        "滝 🌊 \\u{202e}".into(),
        "density_output".into(),
        "sphere".into(),
        "p".into(),
        "d".into(),
        "a".repeat(70_000),
        "\\n".repeat(40_000),
    ]
}

/// One edit of a preset's text.
#[derive(Debug, Clone)]
enum Mutation {
    FlipBit { at: usize, bit: u8 },
    Delete { at: usize, len: usize },
    Duplicate { at: usize, len: usize, to: usize },
    Number { which: usize, with: usize },
    Str { which: usize, with: usize },
    Insert { at: usize, token: usize },
}

const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "/*",
    "//",
    "r#\"",
    "'",
    "\\",
    "\n",
    "version: 1,",
    "params: [(\"radius\", 0.5)],",
    "pos: (NaN, 0.0),",
    "\u{feff}",
    "\u{0}",
    "\u{ff}",
    "ä",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    // Weighted towards edits that keep the syntax, so more inputs reach validation and codegen.
    prop_oneof![
        1 => (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        1 => (any::<usize>(), 1usize..64).prop_map(|(at, len)| Mutation::Delete { at, len }),
        2 => (any::<usize>(), 1usize..200, any::<usize>())
            .prop_map(|(at, len, to)| Mutation::Duplicate { at, len, to }),
        4 => (any::<usize>(), 0..HOSTILE_NUMBERS.len())
            .prop_map(|(which, with)| Mutation::Number { which, with }),
        3 => (any::<usize>(), 0usize..13).prop_map(|(which, with)| Mutation::Str { which, with }),
        1 => (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
    ]
}

/// Byte ranges `(start, end)`.
type Ranges = Vec<(usize, usize)>;

/// Byte ranges of number literals and of string literals' contents.
fn spans(text: &[u8]) -> (Ranges, Ranges) {
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        if c == b'"' {
            let start = i + 1;
            i = start;
            while i < text.len() && text[i] != b'"' {
                i += 1;
            }
            strings.push((start, i));
            i += 1;
        } else if c.is_ascii_digit()
            || (c == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            i += 1;
            while i < text.len() && (text[i].is_ascii_digit() || b".eE".contains(&text[i])) {
                i += 1;
            }
            if start == 0 || !text[start - 1].is_ascii_alphanumeric() {
                numbers.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    (numbers, strings)
}

fn apply(text: &mut Vec<u8>, m: &Mutation) {
    if text.is_empty() {
        return;
    }
    let n = text.len();
    match *m {
        Mutation::FlipBit { at, bit } => text[at % n] ^= 1 << bit,
        Mutation::Delete { at, len } => {
            let at = at % n;
            text.drain(at..(at + len).min(n));
        }
        Mutation::Duplicate { at, len, to } => {
            let at = at % n;
            let span = text[at..(at + len).min(n)].to_vec();
            let to = to % (n + 1);
            text.splice(to..to, span);
        }
        Mutation::Number { which, with } => {
            let (numbers, _) = spans(text);
            if let Some(&(a, b)) = numbers.get(which % numbers.len().max(1)) {
                text.splice(a..b, HOSTILE_NUMBERS[with].bytes());
            }
        }
        Mutation::Str { which, with } => {
            let (_, strings) = spans(text);
            if let Some(&(a, b)) = strings.get(which % strings.len().max(1)) {
                text.splice(
                    a..b,
                    hostile_strings()[with % 13].bytes().collect::<Vec<_>>(),
                );
            }
        }
        Mutation::Insert { at, token } => {
            let at = at % (n + 1);
            text.splice(at..at, TOKENS[token].bytes());
        }
    }
}

/// Rust debug text that must never reach a message.
fn debug_text(msg: &str) -> Option<&'static str> {
    [
        "Seq(", "String(", "Number(", "Map(", "Some(", "Value::", "Error {", "kind: ",
    ]
    .into_iter()
    .find(|bad| msg.contains(bad))
}

/// Cases that failed to load, loaded, and compiled (printed every 1,000 cases).
static OUTCOMES: [AtomicUsize; 3] = [
    AtomicUsize::new(0),
    AtomicUsize::new(0),
    AtomicUsize::new(0),
];

fn count(outcome: usize) {
    OUTCOMES[outcome].fetch_add(1, Ordering::Relaxed);
    let total: usize = OUTCOMES.iter().map(|o| o.load(Ordering::Relaxed)).sum();
    if total % 1000 == 0 {
        let [refused, loaded, compiled] = OUTCOMES.each_ref().map(|o| o.load(Ordering::Relaxed));
        eprintln!("fuzz: {total} inputs: {refused} refused on load, {loaded} loaded, {compiled} of them compiled");
    }
}

/// Loads `bytes` as a graph file and, if it loads, validates, compiles and round-trips it.
/// Returns a description of what is wrong, if anything (a panic propagates).
fn check(bytes: &[u8], file: &Path, reg: &NodeRegistry, lib: &ShaderLibrary) -> Result<(), String> {
    std::fs::write(file, bytes).map_err(|e| e.to_string())?;
    let g = match graph::load(file) {
        Ok(g) => g,
        Err(e) => {
            let msg = e.to_string();
            if msg.trim().is_empty() {
                return Err("an empty load error".into());
            }
            if let Some(bad) = debug_text(&msg) {
                return Err(format!("debug text {bad:?} in: {msg}"));
            }
            if std::env::var_os("FUZZ_PRINT_ERRORS").is_some() {
                eprintln!("load error: {msg}");
            }
            count(0);
            return Ok(());
        }
    };
    let diagnostics = graph::validate(&g, reg);
    for d in &diagnostics {
        if d.to_string().trim().is_empty() {
            return Err("an empty diagnostic".into());
        }
    }
    match compile::compile(&g, reg, lib) {
        Err(e) => {
            if e.to_string().trim().is_empty() {
                return Err("an empty compile error".into());
            }
            count(1);
        }
        Ok(_) => count(2),
    }
    let text = graph::to_ron(&g);
    let again = graph::parse(&text, file)
        .map_err(|e| format!("written text does not load: {e}\n{text}"))?;
    let text2 = graph::to_ron(&again);
    if text != text2 {
        return Err(format!(
            "round trip changed the text:\n{text}\n---\n{text2}"
        ));
    }
    Ok(())
}

fn preset_texts() -> Vec<Vec<u8>> {
    presets()
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect()
}

fn scratch_file() -> PathBuf {
    temp_dir(&format!("fuzz-{:?}", std::thread::current().id()).replace(['(', ')'], ""))
        .join("case.ron")
}

thread_local! {
    static SETUP: (NodeRegistry, ShaderLibrary, Vec<Vec<u8>>, PathBuf) =
        (registry(), shaders(), preset_texts(), scratch_file());
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(2_000)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, .. ProptestConfig::default() })]
    #[test]
    fn mutated_presets_never_panic(preset in any::<usize>(), edits in prop::collection::vec(mutation(), 1..4)) {
        SETUP.with(|(reg, lib, texts, file)| {
            let mut text = texts[preset % texts.len()].clone();
            for m in &edits {
                apply(&mut text, m);
            }
            let result = check(&text, file, reg, lib);
            prop_assert!(result.is_ok(), "{}\ninput:\n{}", result.err().unwrap_or_default(), String::from_utf8_lossy(&text));
            Ok(())
        })?;
    }
}

#[test]
fn fuzz_corpus_never_panics() {
    let reg = registry();
    let lib = shaders();
    let file = temp_dir("fuzz-corpus").join("case.ron");
    let dir = root().join("tests/fixtures/fuzz");
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    inputs.sort();
    assert!(
        inputs.len() >= 5,
        "the corpus in {} is missing",
        dir.display()
    );
    for input in inputs {
        let bytes = std::fs::read(&input).unwrap();
        check(&bytes, &file, &reg, &lib).unwrap_or_else(|e| panic!("{}: {e}", input.display()));
    }
    if let Some(dir) = file.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}
