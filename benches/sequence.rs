//! Three objects, three tasks on the demo robot (issue 22: a three-object
//! sequence ≤ 500 ms): every arrangement of `goalgrasp experiment sequence`
//! that plans (all but `swap`, refused before planning), each rendered once
//! by the virtual camera; every iteration surveys, fits every object,
//! chooses the order and plans the three tasks (and the written order, as
//! far as it plans, to report it). `goal-on-later-object`'s written order
//! places the box where the can stands; `independent`'s and
//! `goal-beside-later-object`'s are planned in full besides the order kept.
//! Prints the split of the timed runs after criterion's report.
//!
//! `cargo bench --bench sequence [-- NAME]`
#![allow(missing_docs)] // criterion_group! defines an undocumented `pub fn`

use std::sync::Mutex;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use goalgrasp::sequence::arrangements;
use goalgrasp::{assets, Pipeline, Scene};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench(c: &mut Criterion) {
    let base = Scene::from_toml_str(assets::DEMO_SCENE_TOML, std::path::Path::new(".")).unwrap();
    let mut g = c.benchmark_group("sequence");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    let mut splits = Vec::new();
    for a in arrangements().into_iter().filter(|a| a.name != "swap") {
        let scene = a.scene(&base);
        let cloud = a.cloud(&scene, 7);
        let pipeline = Pipeline::new(scene).unwrap();
        let po = pipeline.default_options();
        let stages: Mutex<Vec<[Duration; 4]>> = Mutex::new(Vec::new());
        g.bench_function(
            format!(
                "{} ({} points) -> three tasks planned, {} threads",
                a.name,
                cloud.len(),
                rayon::current_num_threads()
            ),
            |b| {
                b.iter(|| {
                    let s = pipeline.plan_sequence(&cloud, &po).unwrap();
                    let t = s.timings;
                    stages
                        .lock()
                        .unwrap()
                        .push([t.fit, t.ordering, t.planning, t.total]);
                    s
                })
            },
        );
        let s = stages.into_inner().unwrap();
        if !s.is_empty() {
            splits.push((a.name, s));
        }
    }
    g.finish();
    for (name, s) in splits {
        let col = |k: usize| {
            let mut v: Vec<f64> = s.iter().map(|r| r[k].as_secs_f64() * 1e3).collect();
            median(&mut v)
        };
        println!(
            "{name}: medians of {} runs (ms): survey + fits {:.1}, first grasps + order {:.1}, planning {:.1}, total {:.1}",
            s.len(),
            col(0),
            col(1),
            col(2),
            col(3)
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
