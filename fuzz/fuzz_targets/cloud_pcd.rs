//! PCD reader: arbitrary bytes must give a cloud or an error, never a panic,
//! an abort, a hang or an allocation beyond what `max_points` allows.
#![no_main]

use goalgrasp_io::{read_cloud_bytes, CloudFormat, ReadOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = ReadOptions {
        max_points: 1_000_000,
        ..ReadOptions::default()
    };
    if let Ok(cloud) = read_cloud_bytes(data, CloudFormat::Pcd, &opts) {
        assert!(cloud.len() <= opts.max_points);
        let _ = cloud.finite_count();
    }
});
