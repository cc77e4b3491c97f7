//! The workspace's end-to-end tests (its `tests/` folder): they run the real `uav` binary,
//! whose path cargo gives only to this package's tests. The module list is written by
//! `build.rs` from the folder's files.

include!(concat!(env!("OUT_DIR"), "/e2e_tests.rs"));

/// The list is this checkout's, complete: two checkouts that share a build directory share
/// the build script's output too, and a list written for the other one would run its files
/// and silently skip a file new here.
#[test]
fn every_file_of_tests_is_compiled_from_this_checkout() {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests").canonicalize().unwrap();
    assert_eq!(
        LISTED_FROM,
        here.to_str().unwrap(),
        "the list of end-to-end tests was written for another checkout: touch crates/uav-cli/build.rs"
    );
    let mut on_disk: Vec<String> = std::fs::read_dir(&here)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect();
    on_disk.sort();
    assert_eq!(LISTED, on_disk, "tests/ changed since the list was written: touch crates/uav-cli/build.rs");
}
