//! Scene TOML → `Scene`. Never a panic, whatever the text.
//!
//! Relative paths resolve against the current directory. Inputs naming a
//! device or proc file are skipped: reading `/dev/zero` as a URDF is the
//! user's request, not a parser bug (docs/robustness.md).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if text.contains("/dev") || text.contains("/proc") || text.contains("/sys") {
        return;
    }
    let _ = goalgrasp::Scene::from_toml_str(text, Path::new("."));
});
