//! Timing (spline + TOPP-RA + sampling + limit verification) of a realistic 7-dof
//! pick-and-place path of 60 waypoints under the Panda's limits.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub function

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use trajectory::{time_parameterize, time_parameterize_checked, AccelLimit, Limits, TimingOptions};

/// A tiny deterministic generator (no rand dependency for one bench).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Free-space moves (a shortcut planner's sparse waypoints) alternating with dense
/// near-collinear runs (straight Cartesian approach, lift, lowering, retreat): 60 waypoints.
fn pick_and_place() -> Vec<Vec<f64>> {
    let mut rng = Lcg(7);
    let mut q = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let mut path = vec![q.clone()];
    // (waypoints, dense?) per phase: reach, approach, lift, transport, lowering, retreat.
    for (n, dense) in [
        (8, false),
        (12, true),
        (10, true),
        (12, false),
        (10, true),
        (7, true),
    ] {
        let dir: Vec<f64> = (0..7).map(|_| rng.next()).collect();
        let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
        for _ in 0..n {
            for j in 0..7 {
                q[j] += if dense {
                    0.02 * dir[j] / norm + 0.001 * rng.next()
                } else {
                    0.35 * rng.next()
                };
            }
            path.push(q.clone());
        }
    }
    path
}

fn bench(c: &mut Criterion) {
    let path = pick_and_place();
    assert_eq!(path.len(), 60);
    let limits = Limits::new(
        vec![2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61],
        AccelLimit::PerJoint(vec![15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]),
    );
    let opts = TimingOptions::default();
    let traj = time_parameterize(&path, &limits, &opts).expect("timed");
    eprintln!(
        "pick_and_place_60: duration {:.3} s, {} samples",
        traj.duration(),
        traj.len()
    );
    let mut g = c.benchmark_group("timing");
    g.bench_function("pick_and_place_60", |b| {
        b.iter(|| black_box(time_parameterize(black_box(&path), &limits, &opts).unwrap()))
    });
    // With the re-check (a free validity callback: the cost of the dense sampling and of the
    // deviation-driven insertions, not of collision checking).
    g.bench_function("pick_and_place_60_checked", |b| {
        b.iter(|| {
            black_box(
                time_parameterize_checked(black_box(&path), &limits, &opts, |_| true, 0.01)
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
