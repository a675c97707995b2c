//! Forward kinematics, Jacobian and manipulability of the Panda arm, per call,
//! cycling through a fixed batch of 2000 random configurations (as the
//! Pinocchio peer scripts do).
//!
//! `cargo bench -p goalgrasp-kinematics --bench fk -- --noplot`
//!
//! Comparable peer figure: Pinocchio C++ "FK + updateFramePlacement +
//! computeFrameJacobian" vs `fk_jacobian/unchecked` here.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

mod common;

fn bench_fk(c: &mut Criterion) {
    let model = common::panda();
    let qs = common::random_qs(&model, common::BATCH, 0);
    let mut data = model.data();
    let mut g = c.benchmark_group("panda");

    // Each iteration is one call on the next q of the batch.
    macro_rules! per_call {
        ($name:expr, |$d:ident, $q:ident| $body:expr) => {{
            let mut i = 0usize;
            g.bench_function($name, |b| {
                b.iter(|| {
                    let $q = black_box(qs[i].as_slice());
                    i = if i + 1 == qs.len() { 0 } else { i + 1 };
                    let $d = &mut data;
                    black_box($body)
                })
            });
        }};
    }

    per_call!("fk/unchecked", |d, q| {
        model.fk_unchecked(d, q);
        d.tool.p.x
    });
    per_call!("fk/isometry", |d, q| model
        .fk(d, q)
        .map(|p| p.translation.x));
    per_call!("fk_jacobian/unchecked", |d, q| {
        model.fk_unchecked(d, q);
        model.jacobian_from_fk(d);
        d.jacobian[(0, 0)]
    });
    per_call!("fk_jacobian/checked", |d, q| model
        .jacobian(d, q)
        .map(|j| j[(0, 0)]));
    per_call!("fk_jacobian_manipulability/unchecked", |d, q| {
        model.fk_unchecked(d, q);
        model.jacobian_from_fk(d);
        kinematics::manipulability_of(&d.jacobian)
    });
    per_call!("fk_jacobian_manipulability/checked", |d, q| model
        .manipulability(d, q));
    g.finish();
}

criterion_group!(benches, bench_fk);
criterion_main!(benches);
