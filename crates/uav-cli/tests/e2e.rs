//! The workspace's end-to-end tests (its `tests/` folder): they run the real `uav` binary,
//! whose path cargo gives only to this package's tests. The module list is written by
//! `build.rs` from the folder's files.

include!(concat!(env!("OUT_DIR"), "/e2e_tests.rs"));
