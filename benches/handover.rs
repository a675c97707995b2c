//! A handover on the demo robot (issue 22: a handover plan, fit excluded,
//! ≤ 200 ms median on 2 threads): the study's box from the far right
//! (0.6, −0.75) to the far left (0.6, 0.75) of its 2 m table, grasps
//! generated and the handover searched, planned and timed every iteration.
//!
//! `cargo bench --bench handover`
#![allow(missing_docs)] // criterion_group! defines an undocumented `pub fn`

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use goalgrasp::handover::study::{HandoverStudy, HandoverStudyOptions};
use goalgrasp::handover::{plan_handover, HandoverOptions, HandoverProblem};
use goalgrasp::motion::{object_shapes, MIN_CLEARANCE};
use goalgrasp::Validation;

fn bench(c: &mut Criterion) {
    let study = HandoverStudy::demo(HandoverStudyOptions::default()).unwrap();
    let s = study.scene();
    let worlds = s.arm_worlds().unwrap();
    let mut g = c.benchmark_group("handover");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for (k, o) in study.options().objects.iter().enumerate() {
        let sq = o.superquadric().unwrap();
        let shapes = object_shapes(&sq, MIN_CLEARANCE).unwrap();
        let tasks: Vec<_> = s
            .arms
            .iter()
            .map(|a| s.task(a, shapes.clone(), 0))
            .collect();
        let (start, goal) = (
            study.resting(k, [0.6, -0.75]),
            study.resting(k, [0.6, 0.75]),
        );
        g.bench_function(
            format!(
                "{}: far right -> far left, {} threads",
                o.name,
                rayon::current_num_threads()
            ),
            |b| {
                b.iter(|| {
                    let candidates = goalgrasp::grasp_gen::generate(
                        &s.hand,
                        &sq,
                        &s.spec.options.generate_options(),
                    )
                    .unwrap();
                    let p = HandoverProblem {
                        scene: s,
                        worlds: &worlds,
                        tasks: &tasks,
                        candidates: &candidates,
                        object: &sq,
                        start,
                        goal,
                        seed: 0,
                        validation: Validation::Full,
                    };
                    plan_handover(&p, &HandoverOptions::default()).unwrap()
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
