//! Planning on the test spaces (point among walls, planar 3-link arm). The Panda-vs-OMPL bench
//! comes with the collision world.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub function

#[path = "../tests/common/mod.rs"]
mod common;

use birrt::{plan, Goal, PlannerOptions};
use common::{PlanarArm, PointWorld, Rect};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    let walls = PointWorld::new(vec![
        Rect::new(0.2, 0.0, 0.25, 0.7),
        Rect::new(0.4, 0.3, 0.45, 1.0),
        Rect::new(0.6, 0.0, 0.65, 0.7),
        Rect::new(0.8, 0.3, 0.85, 1.0),
    ]);
    let space = PointWorld::space();
    let mut seed = 0u64;
    for (name, step) in [
        ("point_4walls_step0.05", 0.05),
        ("point_4walls_step0.2", 0.2),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                let o = PlannerOptions {
                    seed,
                    step,
                    ..Default::default()
                };
                black_box(
                    plan(
                        &space,
                        &walls,
                        &[0.05, 0.05],
                        Goal::Configuration(vec![0.95, 0.95]),
                        &o,
                    )
                    .unwrap(),
                )
            })
        });
    }
    let arm = PlanarArm::three_link();
    let aspace = arm.space();
    g.bench_function("planar_arm_3link", |b| {
        b.iter(|| {
            seed += 1;
            let o = PlannerOptions {
                seed,
                ..Default::default()
            };
            black_box(
                plan(
                    &aspace,
                    &arm,
                    &[-1.2, 0.0, 0.0],
                    Goal::Configuration(vec![1.2, 0.0, 0.0]),
                    &o,
                )
                .unwrap(),
            )
        })
    });
    g.bench_function("planar_arm_3link_no_smoothing", |b| {
        b.iter(|| {
            seed += 1;
            let o = PlannerOptions {
                seed,
                shortcut_iterations: 0,
                ..Default::default()
            };
            black_box(
                plan(
                    &aspace,
                    &arm,
                    &[-1.2, 0.0, 0.0],
                    Goal::Configuration(vec![1.2, 0.0, 0.0]),
                    &o,
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
