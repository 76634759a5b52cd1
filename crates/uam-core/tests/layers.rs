//! The house keeps its architecture: the core's modules form layers, each importing only
//! from the layers below it (no import circle), and no source file of the workspace's
//! crates is longer than about 700 lines without a reason stated at its top ("long
//! because …" in its first 25 lines, as `tests/test_architecture.py` asks).

use std::fs;
use std::path::{Path, PathBuf};

/// The core's top-level modules, bottom up; a module may use only those before it.
const LAYERS: [&[&str]; 8] = [
    &["error", "real", "rng"],
    &["vehicle"],
    &["environment"],
    &["control"],
    &["gp"],
    &["estimation"],
    &["compensator"],
    &["sim"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a file without its comments (line comments and doc comments: what the
/// compiler resolves, not what the prose mentions).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn core_modules_form_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut wrong = Vec::new();
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_str()
            .unwrap();
        let top = top.trim_end_matches(".rs");
        let Some(own) = layer_of(top) else {
            continue; // lib.rs: the module table
        };
        let text = code(&fs::read_to_string(file).unwrap());
        for (at, _) in text.match_indices("crate::") {
            let name: String = text[at + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if let Some(used) = layer_of(&name) {
                if used > own {
                    wrong.push(format!("{} uses crate::{name}", rel.display()));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the layers: {wrong:#?}");
    assert!(files.len() > 20, "the core's sources were not found");
}

#[test]
fn no_long_file_without_a_reason() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    rust_files(&crates, &mut files);
    let mut long = Vec::new();
    for file in &files {
        if file.components().any(|c| c.as_os_str() == "target") {
            continue;
        }
        let text = fs::read_to_string(file).unwrap();
        let lines = text.lines().count();
        let head = text.lines().take(25).collect::<Vec<_>>().join("\n");
        if lines > 700 && !head.to_lowercase().contains("long because") {
            long.push(format!("{} ({lines} lines)", file.display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over 700 lines without a reason at the top: {long:#?}"
    );
}
