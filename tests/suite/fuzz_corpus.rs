//! The loaders' fuzz property over the corpus the fuzzer kept (fuzz/corpus/loaders: the
//! shipped files and what coverage-guided fuzzing grew from them): no input panics.

use crate::common;

#[test]
fn no_kept_fuzz_input_panics_a_loader() {
    let dir = common::scratch("fuzz-corpus");
    let corpus = common::root().join("fuzz/corpus/loaders");
    let mut n = 0;
    for entry in std::fs::read_dir(&corpus).expect("fuzz/corpus/loaders") {
        let data = std::fs::read(entry.unwrap().path()).unwrap();
        // As the fuzz target: first byte 0-1 (mod 4) a scenario or world, 2-3 a robot.
        if data.first().is_some_and(|b| b % 4 < 2) { worlds::fuzzing::load_any(&dir, &data) } else { robots::fuzzing::load_any(&dir, &data) }
        n += 1;
    }
    assert!(n >= 6, "the corpus holds {n} inputs");
}
