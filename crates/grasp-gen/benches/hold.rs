//! The holding check of every closing candidate on the YCB cracker box
//! (0.16 x 0.06 x 0.21 m, ε = 0.1) with the Franka hand: contacts from the
//! closing, one SOCP per grasp (weight + the default acceleration envelope),
//! one reused solver on one thread. Issue 19's budget: a few hundred grasps
//! ≤ 5 ms in total.
//!
//! `cargo bench -p goalgrasp-grasp-gen --bench hold`
#![allow(missing_docs)] // criterion_group! defines an undocumented `pub fn`

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_gen::hold::{object_contacts, HoldOptions, HoldSolver};
use grasp_gen::{generate, GenerateOptions, Hand};

fn bench(c: &mut Criterion) {
    let hand = Hand::franka();
    let sq = common::cracker();
    let cands = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let closed: Vec<_> = cands
        .iter()
        .filter_map(|c| c.closure.as_ref().ok().map(|cl| (c.object_to_tcp, *cl)))
        .collect();
    let start = common::resting(0.45, 0.25, 0.105).rotation;
    let goal = common::resting(0.55, -0.1, 0.105).rotation;
    let opts = HoldOptions::default();
    let limit = hand.max_grip_force.unwrap();
    let mut solver = HoldSolver::new(2, &sq, &[start, goal], limit, &opts).unwrap();
    let n = closed.len();
    let run = |solver: &mut HoldSolver| -> usize {
        closed
            .iter()
            .filter(|(pose, cl)| {
                let k = object_contacts(cl, pose);
                solver.solve(&k[..cl.fingers]).unwrap().margin >= opts.min_margin
            })
            .count()
    };
    let held = run(&mut solver);
    eprintln!(
        "{} candidates, {n} close, {held} hold with margin >= {}",
        cands.len(),
        opts.min_margin
    );
    c.bench_function(&format!("hold/{n} grasps (one solver)"), |b| {
        b.iter(|| run(&mut solver))
    });
    c.bench_function("hold/solver setup", |b| {
        b.iter(|| HoldSolver::new(2, &sq, &[start, goal], limit, &opts).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
