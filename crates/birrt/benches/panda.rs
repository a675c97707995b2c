//! The OMPL peer benchmark's problems (peers/bench_ompl.py: Panda, table + wall, start and
//! goal hands on opposite sides, straight line blocked) with this planner and the collision
//! world of `goalgrasp-kinematics`. Prints per-problem medians (search = OMPL's solve time,
//! smoothing = its `simplifySolution`) and the joint-space length of the output path, then
//! criterion times a plan cycling over the problems.
//!
//! With `BIRRT_PROBLEMS_JSON=FILE` the problems are also written to `FILE`
//! (`{"resolution": r, "problems": [{"start": [...], "goal": [...], "birrt_length": l,
//! "birrt_ms": t}, ...]}`, with this planner's joint path length and search + smoothing time
//! with the default options) for `scripts/peer_ompl_paths.py`, which solves the same problems
//! with OMPL and compares on the problems both could take.
#![allow(missing_docs)] // criterion_group! generates an undocumented pub function

#[path = "../tests/common/mod.rs"]
mod common;

use birrt::{plan, Goal, PlannerOptions, Space, Validity};
use common::panda;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn pct(mut v: Vec<f64>, p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 * p) as usize).min(v.len() - 1)]
}

/// The problems and this planner's results with the default options (joint path length,
/// search + smoothing time in ms), for `scripts/peer_ompl_paths.py`.
fn write_problems(file: &str, problems: &[(Vec<f64>, Vec<f64>)], len: &[f64], ms: &[f64]) {
    let list: Vec<String> = problems
        .iter()
        .zip(len.iter().zip(ms))
        .map(|((s, g), (l, t))| {
            format!("{{\"start\": {s:?}, \"goal\": {g:?}, \"birrt_length\": {l:?}, \"birrt_ms\": {t:?}}}")
        })
        .collect();
    let json = format!(
        "{{\"resolution\": {:?}, \"problems\": [\n{}\n]}}\n",
        PlannerOptions::default().resolution,
        list.join(",\n")
    );
    std::fs::write(file, json).unwrap_or_else(|e| panic!("{file}: {e}"));
    eprintln!("wrote {} problems to {file}", problems.len());
}

fn bench(c: &mut Criterion) {
    let m = panda::model();
    let w = panda::world(m.clone());
    let space = Space::from_model(&m).unwrap();
    let problems = panda::problems(&m, &w, 50, 1);

    // Cost of one validity check on random configurations.
    let mut sc = w.scratch();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
    let qs: Vec<Vec<f64>> = (0..5000)
        .map(|_| {
            let mut q = vec![0.0; 7];
            space.sample_uniform(&mut rng, &mut q);
            q
        })
        .collect();
    let t = Instant::now();
    let valid = qs.iter().filter(|q| w.is_valid(&mut sc, q)).count();
    let per_check = t.elapsed().as_secs_f64() / qs.len() as f64;
    let t = Instant::now();
    let clear = qs
        .iter()
        .filter(|q| w.is_valid_with_clearance(&mut sc, q, 0.01))
        .count();
    let per_clear = t.elapsed().as_secs_f64() / qs.len() as f64;
    let t = Instant::now();
    let dist: f64 = qs
        .iter()
        .map(|q| w.clearance(&mut sc, q, f64::INFINITY))
        .sum();
    let per_dist = t.elapsed().as_secs_f64() / qs.len() as f64;
    eprintln!(
        "validity check: {:.2} us/call on 5000 random q ({:.1}% valid); with 1 cm clearance \
         {:.2} us ({:.1}% clear); exact clearance {:.2} us (mean {:.3} m); extent {:.2} rad",
        per_check * 1e6,
        100.0 * valid as f64 / qs.len() as f64,
        per_clear * 1e6,
        100.0 * clear as f64 / qs.len() as f64,
        per_dist * 1e6,
        dist / qs.len() as f64,
        space.extent()
    );

    for (name, o) in [
        (
            "default (step 0.2, resolution 0.01, verify 4x, converging partial shortcuts, tightening)",
            PlannerOptions::default(),
        ),
        (
            "no tightening",
            PlannerOptions {
                tighten_sweeps: 0,
                ..Default::default()
            },
        ),
        (
            "old smoothing (one pass of 20 full shortcuts, no clearance, no tightening)",
            PlannerOptions {
                shortcut_iterations: 20,
                shortcut_passes: 1,
                clearance: 0.0,
                partial_shortcuts: 0.0,
                tighten_sweeps: 0,
                ..Default::default()
            },
        ),
        (
            "no verification",
            PlannerOptions {
                verify_subdivision: 0,
                ..Default::default()
            },
        ),
        (
            "resolution 0.002",
            PlannerOptions {
                resolution: 0.002,
                ..Default::default()
            },
        ),
    ] {
        let (mut st, mut tt, mut sck, mut ck, mut steps, mut it) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        let (mut sm, mut ss, mut len, mut raw) = (vec![], vec![], vec![], vec![]);
        for (k, (s, g)) in problems.iter().enumerate() {
            let o = PlannerOptions {
                seed: k as u64,
                ..o.clone()
            };
            let p = plan(&space, &w, s, Goal::Configuration(g.clone()), &o).unwrap();
            st.push(p.search_time.as_secs_f64() * 1e3);
            tt.push(p.time.as_secs_f64() * 1e3);
            sck.push(p.search_checks as f64);
            ck.push(p.validity_checks as f64);
            steps.push(p.steps as f64);
            it.push(p.iterations as f64);
            sm.push(p.smooth_time.as_secs_f64() * 1e3);
            ss.push((p.search_time + p.smooth_time).as_secs_f64() * 1e3);
            len.push(p.length);
            raw.push(p.raw_length);
        }
        if name.starts_with("default") {
            if let Ok(file) = std::env::var("BIRRT_PROBLEMS_JSON") {
                write_problems(&file, &problems, &len, &ss);
            }
        }
        eprintln!(
            "{name}: 50/50 solved; search median {:.3} ms (p90 {:.3}, max {:.3}); total median {:.3} ms (p90 {:.3}); \
             checks median search {:.0} / total {:.0}; iterations median {:.0}; path steps median {:.0}",
            median(st.clone()),
            pct(st.clone(), 0.9),
            pct(st, 1.0),
            median(tt.clone()),
            pct(tt, 0.9),
            median(sck),
            median(ck),
            median(it),
            median(steps)
        );
        eprintln!(
            "    joint path length median {:.3} rad (p90 {:.3}; raw median {:.3}); smoothing median \
             {:.3} ms (p90 {:.3}); search + smoothing median {:.3} ms (p90 {:.3})",
            median(len.clone()),
            pct(len, 0.9),
            median(raw),
            median(sm.clone()),
            pct(sm, 0.9),
            median(ss.clone()),
            pct(ss, 0.9)
        );
    }

    let mut g = c.benchmark_group("panda_wall");
    let mut k = 0usize;
    g.bench_function("plan_default", |b| {
        b.iter(|| {
            k += 1;
            let (s, goal) = &problems[k % problems.len()];
            let o = PlannerOptions {
                seed: k as u64,
                ..Default::default()
            };
            black_box(plan(&space, &w, s, Goal::Configuration(goal.clone()), &o).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
