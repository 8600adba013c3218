//! The fuzzers' property for this crate's loaders: any bytes, loaded as a scenario (with
//! the world it names) or a world, give a value or an error, never a panic. Run by
//! `fuzz/fuzz_targets/loaders.rs` and, over the kept corpus, by tests/suite/fuzz_corpus.rs.

use std::path::Path;

/// Loads `data` from a file in `dir`: after its first byte, as a scenario if that byte is
/// even, else as a world.
pub fn load_any(dir: &Path, data: &[u8]) {
    let Some((&which, text)) = data.split_first() else { return };
    let scenario = which % 2 == 0;
    let p = dir.join(if scenario { "scenario.toml" } else { "world.toml" });
    if std::fs::write(&p, text).is_err() {
        return;
    }
    if scenario {
        let _ = crate::Scenario::load(&p).map(|s| s.load_world());
    } else {
        let _ = crate::World::load(&p);
    }
}
