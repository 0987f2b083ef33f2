//! Which module of the study may use which: each top-level module of the
//! library imports only the engine and modules of a lower layer, so the
//! scene format knows nothing of piles, the outputs nothing of the study,
//! and the report sits on top (docs/architecture.md, "Rules of the house").
//! The engine itself is a crate of its own (`crates/dem`), which no import
//! from the study can reach into the other way.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The study's layers, lowest first. The engine's modules (`dem`, `engine`,
/// `gpu`, `physics`, `clump`) are below them all.
const LAYERS: &[&[&str]] = &[
    &["scene"],
    &["error"],
    &["setup", "bucket", "trajectory", "output"],
    &["theory", "runner"],
    &["pile", "simulation", "bench"],
    &["scooping"],
    &["optimise"],
    &["sweep", "calibrate", "report"],
];

const ENGINE: &[&str] = &["dem", "engine", "gpu", "physics", "clump"];

fn layer_of(module: &str) -> Option<usize> {
    // `crate::ScoopError` is the error module's type, re-exported at the root
    let module = if module == "ScoopError" {
        "error"
    } else {
        module
    };
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read src") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a library file without its comments and its unit tests.
fn code_of(text: &str) -> String {
    let code = text
        .find("#[cfg(test)]\nmod tests")
        .map_or(text, |i| &text[..i]);
    code.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level modules each top-level module names as `crate::X`.
fn imports() -> BTreeMap<String, Vec<(String, String)>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut found: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for path in files {
        let rel = path.strip_prefix(&src).expect("under src");
        let first = rel.components().next().expect("a component");
        let top = first
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        let is_tests = rel.file_name().is_some_and(|n| n == "tests.rs");
        if top == "bin" || top == "lib" || is_tests {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&path).expect("read"));
        for (i, _) in code.match_indices("crate::") {
            let before = code[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue; // e.g. `scoop_crate::`
            }
            let rest = &code[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if name != top && !name.is_empty() {
                found
                    .entry(top.clone())
                    .or_default()
                    .push((name, rel.display().to_string()));
            }
        }
    }
    found
}

#[test]
fn every_module_of_the_library_has_a_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    for line in lib.lines() {
        if let Some(name) = line
            .strip_prefix("pub mod ")
            .and_then(|r| r.strip_suffix(';'))
        {
            assert!(
                layer_of(name).is_some(),
                "src/{name} has no layer in tests/layering.rs: add it to LAYERS, above the modules it uses"
            );
        }
    }
}

#[test]
fn no_module_imports_one_of_its_own_layer_or_above() {
    let mut wrong = Vec::new();
    for (module, names) in imports() {
        let Some(own) = layer_of(&module) else {
            wrong.push(format!("{module} has no layer"));
            continue;
        };
        for (name, file) in names {
            if ENGINE.contains(&name.as_str()) {
                continue;
            }
            match layer_of(&name) {
                Some(l) if l < own => {}
                Some(_) => wrong.push(format!("src/{file}: {module} uses crate::{name}")),
                None => wrong.push(format!("src/{file}: crate::{name} has no layer")),
            }
        }
    }
    wrong.sort();
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "imports against the layers (tests/layering.rs):\n{}",
        wrong.join("\n")
    );
}
