//! Replays the fuzz corpus (`fuzz/corpus/TARGET/`, minimised by `cargo fuzz cmin`, with
//! every input that once crashed a target) through the same parsers the fuzz targets call,
//! so that a parser that panics on one of them again fails the normal test suite.

use std::path::Path;

#[test]
fn every_corpus_input_of_every_target_is_parsed_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    for (name, parse) in uav_run::inputs::TARGETS {
        let dir = root.join(name);
        let mut inputs: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        inputs.sort();
        assert!(!inputs.is_empty(), "{}: no corpus", dir.display());
        let mut accepted = 0;
        for path in &inputs {
            let bytes = std::fs::read(path).unwrap();
            let ok = std::panic::catch_unwind(|| parse(&bytes))
                .unwrap_or_else(|_| panic!("target {name} panics on {}", path.display()));
            accepted += usize::from(ok);
        }
        // The seeds are real files of their kind, which must still be read: a parser that
        // refused everything would pass the loop above.
        assert!(accepted > 0, "target {name}: none of {} inputs is accepted", inputs.len());
    }
}
