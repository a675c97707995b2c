//! Inverse kinematics of the Panda arm on FK-generated (hence reachable) poses,
//! per solve, cycling through 1000 targets; each solve starts from the middle of
//! the joint ranges, as the TRAC-IK peer's "mid-range seed" runs do.
//!
//! `cargo bench -p goalgrasp-kinematics --bench ik -- --noplot`
//!
//! Criterion reports the mean (and the median of its sample means); the
//! per-solve median, p90/p99 and the solve rate come from
//! `cargo run --release -p goalgrasp-kinematics --example ik_stats`.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn

use criterion::{criterion_group, criterion_main, Criterion};
use kinematics::{Frame, IkOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

mod common;

const N_TARGETS: usize = 1000;

fn bench_ik(c: &mut Criterion) {
    let model = common::panda();
    let mut data = model.data();
    let targets: Vec<_> = common::random_qs(&model, N_TARGETS, 1)
        .iter()
        .map(|q| model.fk(&mut data, q).expect("finite q"))
        .collect();
    let opts = IkOptions::default();
    let solved = targets
        .iter()
        .enumerate()
        .filter(|(i, t)| {
            let o = IkOptions {
                seed: *i as u64,
                ..opts.clone()
            };
            model.ik(&mut data, t, None, &o).is_ok()
        })
        .count();
    eprintln!(
        "ik: {solved}/{N_TARGETS} solved ({:.1}%) with the default IkOptions",
        100.0 * solved as f64 / N_TARGETS as f64
    );

    let mut g = c.benchmark_group("panda");
    let mut i = 0usize;
    g.bench_function("ik/mid_seed", |b| {
        b.iter(|| {
            let t = &targets[i];
            let o = IkOptions {
                seed: i as u64,
                ..opts.clone()
            };
            i = (i + 1) % targets.len();
            black_box(model.ik(&mut data, black_box(t), None, &o).is_ok())
        })
    });

    // The allocation-free core, as the IK sampler calls it.
    let frames: Vec<Frame> = targets.iter().map(Frame::from_isometry).collect();
    let mid = model.mid_configuration();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut i = 0usize;
    g.bench_function("ik_into/mid_seed", |b| {
        b.iter(|| {
            let t = &frames[i];
            i = (i + 1) % frames.len();
            black_box(
                model
                    .ik_into(&mut data, black_box(t), &mid, &mut rng, &opts)
                    .converged,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench_ik);
criterion_main!(benches);
