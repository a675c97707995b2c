//! Cloud → plan on the demo scene (the embedded bimanual robot and the bundled
//! recording), release, on the machine's threads (issue 9: median < 100 ms on 2
//! cores; the paper's figure is 2–5 s). Prints the per-stage split of the timed
//! runs after criterion's report.
//!
//! `cargo bench --bench plan`
#![allow(missing_docs)] // criterion_group! defines an undocumented `pub fn`

use std::sync::Mutex;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use goalgrasp::io::{read_cloud_bytes, CloudFormat, ReadOptions};
use goalgrasp::{assets, Pipeline, Scene};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench(c: &mut Criterion) {
    let scene = Scene::from_toml_str(assets::DEMO_SCENE_TOML, std::path::Path::new(".")).unwrap();
    let cloud = read_cloud_bytes(
        assets::DEMO_MCAP,
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )
    .unwrap()
    .points;
    let pipeline = Pipeline::new(scene).unwrap();
    let stages: Mutex<Vec<[Duration; 6]>> = Mutex::new(Vec::new());
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(20).measurement_time(Duration::from_secs(10));
    g.bench_function(
        format!(
            "demo cloud ({} points) -> plan, {} threads",
            cloud.len(),
            rayon::current_num_threads()
        ),
        |b| {
            b.iter(|| {
                let plan = pipeline.plan(&cloud).unwrap();
                let t = plan.timings;
                let p = plan.paths().unwrap();
                stages.lock().unwrap().push([
                    t.fit,
                    t.grasps,
                    t.planning,
                    t.total,
                    p.smoothing,
                    p.timing,
                ]);
                plan
            })
        },
    );
    g.finish();
    let s = stages.into_inner().unwrap();
    let col = |k: usize| {
        let mut v: Vec<f64> = s.iter().map(|r| r[k].as_secs_f64() * 1e3).collect();
        median(&mut v)
    };
    println!(
        "per-stage medians over {} plans: fit {:.1} ms, grasps {:.1} ms, planning {:.1} ms, total {:.1} ms",
        s.len(),
        col(0),
        col(1),
        col(2),
        col(3)
    );
    // Issue 17's budget: smoothing and timing of one pick-and-place <= 5 ms on one core.
    let mut both: Vec<f64> = s
        .iter()
        .map(|r| (r[4] + r[5]).as_secs_f64() * 1e3)
        .collect();
    println!(
        "the kept plan's smoothing {:.2} ms + timing {:.2} ms, together {:.2} ms (medians)",
        col(4),
        col(5),
        median(&mut both)
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
