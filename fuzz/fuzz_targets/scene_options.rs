//! Scene options → grasps on the demo: whatever the `[options]` table holds,
//! the scene is refused on load with the key, value and range, or its grasps
//! are computed within the fuzzer's time and memory limits (the ranges of
//! `goalgrasp::limits` and its IK-work check are what keeps them there). The
//! input is the text of the options table, put into the embedded demo scene.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use nalgebra::Point3;

use goalgrasp::io::{read_cloud_bytes, CloudFormat, ReadOptions};
use goalgrasp::{Pipeline, Scene};

fn cloud() -> &'static [Point3<f64>] {
    static C: OnceLock<Vec<Point3<f64>>> = OnceLock::new();
    C.get_or_init(|| {
        read_cloud_bytes(
            goalgrasp::assets::DEMO_MCAP,
            CloudFormat::Mcap,
            &ReadOptions::default(),
        )
        .expect("embedded demo cloud")
        .points
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(options) = std::str::from_utf8(data) else {
        return;
    };
    // Paths and other tables belong to the `scene` target.
    if options.contains('[') || options.contains("/dev") || options.contains("/proc") {
        return;
    }
    let text = goalgrasp::assets::DEMO_SCENE_TOML
        .replacen("[options]\n", &format!("[options]\n{options}\n"), 1);
    let Ok(scene) = Scene::from_toml_str(&text, Path::new(".")) else {
        return;
    };
    let Ok(pipeline) = Pipeline::new(scene) else {
        return;
    };
    let po = pipeline.default_options();
    let _ = pipeline.grasps_with(cloud(), &po);
});
