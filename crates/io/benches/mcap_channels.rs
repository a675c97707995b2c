//! Reading an MCAP with 60,000 channels (issue 20): topics are looked up in a
//! hash map, where a search of the topic list per channel made 65,535 channels
//! take over a minute. The file (written by [`SceneRecorder`], about 17 MB):
//! 60,000 topics `/c0 … /c59999`, one `foxglove.PointCloud` (JSON) of two
//! points each, so every channel is a cloud channel the scan must index.
//!
//! `cargo bench -p goalgrasp-io --bench mcap_channels -- --noplot`
//!
//! - `mcap_channels/first_cloud_60000`: `read_cloud_bytes` without a topic.
//! - `mcap_channels/last_topic_60000`: with `--topic /c59999`.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn

use std::io::Cursor;

use criterion::{criterion_group, criterion_main, Criterion};
use goalgrasp_io::{read_cloud_bytes, CloudFormat, ReadOptions, SceneRecorder};
use nalgebra::Point3;

const CHANNELS: usize = 60_000;

fn many_channels(n: usize) -> Vec<u8> {
    let mut rec = SceneRecorder::new(Cursor::new(Vec::new())).unwrap();
    let pts = [Point3::new(0.1, 0.2, 0.3), Point3::new(0.4, 0.5, 0.6)];
    for k in 0..n {
        rec.point_cloud(&format!("/c{k}"), k as u64, "world", &pts)
            .unwrap();
    }
    rec.finish().unwrap().into_inner()
}

fn bench(c: &mut Criterion) {
    let bytes = many_channels(CHANNELS);
    let mut g = c.benchmark_group("mcap_channels");
    g.sample_size(10);
    g.bench_function("first_cloud_60000", |b| {
        b.iter(|| {
            let c = read_cloud_bytes(&bytes, CloudFormat::Mcap, &ReadOptions::default()).unwrap();
            assert_eq!(c.len(), 2);
            c
        })
    });
    let last = ReadOptions {
        topic: Some(format!("/c{}", CHANNELS - 1)),
        ..ReadOptions::default()
    };
    g.bench_function("last_topic_60000", |b| {
        b.iter(|| read_cloud_bytes(&bytes, CloudFormat::Mcap, &last).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
