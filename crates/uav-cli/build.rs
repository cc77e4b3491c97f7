//! Finds the end-to-end tests: every `*.rs` file in the workspace's `tests/` folder becomes a
//! module of the one test target `e2e` (`tests/e2e.rs` of this package includes the list
//! written here), so a new test file runs without being declared anywhere; every folder
//! with a `mod.rs` (`common/`) is a module the tests share (`use crate::common;`).

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let dir = manifest.join("../../tests").canonicalize().expect("the workspace has a tests/ folder");
    // The list names this checkout's files. Checkouts of the same workspace that share a
    // build directory (each with its own target directory) share this script's output too,
    // so the target directory is part of what makes it run again.
    println!("cargo:rerun-if-changed={}", dir.display());
    println!("cargo:rerun-if-env-changed=CARGO_TARGET_DIR");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/ can be read")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    files.sort();
    let mut shared: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/ can be read")
        .filter_map(|e| e.ok().map(|e| e.path().join("mod.rs")))
        .filter(|p| p.is_file())
        .collect();
    shared.sort();
    let mut out = String::new();
    for m in &shared {
        let name = m.parent().and_then(|p| p.file_name()).and_then(|s| s.to_str()).expect("folder names are UTF-8");
        out.push_str(&format!("#[path = {:?}]\nmod {name};\n", m.display().to_string()));
    }
    for f in &files {
        let stem = f.file_stem().and_then(|s| s.to_str()).expect("test file names are UTF-8");
        out.push_str(&format!("#[path = {:?}]\nmod {stem};\n", f.display().to_string()));
    }
    // What the list was written from, for the test that checks it against this checkout.
    let names: Vec<String> = files
        .iter()
        .map(|f| format!("{:?}", f.file_stem().and_then(|s| s.to_str()).expect("test file names are UTF-8")))
        .collect();
    out.push_str(&format!("const LISTED_FROM: &str = {:?};\n", dir.display().to_string()));
    out.push_str(&format!("const LISTED: &[&str] = &[{}];\n", names.join(", ")));
    let path = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("e2e_tests.rs");
    std::fs::write(&path, out).expect("OUT_DIR is writable");
}
