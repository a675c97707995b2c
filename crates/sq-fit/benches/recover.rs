//! Preprocessing + symmetry completion + fit of a ~3,000-point single-view cloud,
//! one thread: `cargo bench -p goalgrasp-sq-fit --bench recover`.
#![allow(missing_docs)] // criterion's macros generate undocumented items
use criterion::{criterion_group, criterion_main, Criterion};
use sq_fit::synthetic::{make_case, CaseOptions};
use sq_fit::{recover, RecoverOptions};

fn bench(c: &mut Criterion) {
    let copts = CaseOptions {
        table_every: 0,
        ..CaseOptions::default()
    };
    // a case whose object-only cloud has about 3,000 points
    let (case, n) = (0..50)
        .map(|i| {
            let c = make_case(i, 7, &copts);
            let n = c.points.len();
            (c, n)
        })
        .min_by_key(|(_, n)| n.abs_diff(3000))
        .unwrap();
    let mut opts = RecoverOptions::default();
    opts.fit.parallel = false;
    opts.cloud.known_table = Some(case.table);
    let cam = case.camera.position();
    c.bench_function(&format!("recover_{n}_points"), |b| {
        b.iter(|| recover(&case.points, cam, &opts).unwrap())
    });
    opts.mirror = false;
    c.bench_function(&format!("recover_{n}_points_no_mirror"), |b| {
        b.iter(|| recover(&case.points, cam, &opts).unwrap())
    });
}

criterion_group! { name = benches; config = Criterion::default().sample_size(30); targets = bench }
criterion_main!(benches);
