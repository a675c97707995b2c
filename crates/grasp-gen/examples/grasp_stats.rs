//! Cracker box on the table, embedded Panda: candidate counts, rejection
//! reasons, timings, and how stable the m_g ranking of the cheap ranking
//! sampler is against the default 100-solution sampler.
//!
//! `cargo run --release -p goalgrasp-grasp-gen --example grasp_stats`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use grasp_gen::{evaluate, generate, Context, EvalOptions, GenerateOptions, Hand, Strategy};
use kinematics::SamplerOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let hand = Hand::franka();
    let sq = common::cracker();
    let world = common::world(&[]);
    let ctx = Context {
        start: &world,
        goal: &world,
        object_start: common::resting(0.45, 0.25, 0.105),
        object_goal: common::resting(0.55, -0.1, 0.105),
    };
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let mut gopts = GenerateOptions::default();
    if let Some(s) = env("SPACING") {
        gopts.spacing = s;
    }
    let mut opts = EvalOptions::default();
    if let Some(v) = env("RANK_SOLUTIONS") {
        opts.sampler.solutions = v as usize;
    }
    if let Some(v) = env("RANK_SEEDS") {
        opts.sampler.branch_seeds = v as usize;
    }
    if let Some(v) = env("RANK_ITERS") {
        opts.sampler.ik.max_iterations = v as usize;
    }
    if let Some(v) = env("RANK_PER") {
        opts.sampler.ik.iterations_per_start = v as usize;
    }
    println!("ranking sampler: {:?}", opts.sampler);
    // warm up
    let c = generate(&hand, &sq, &gopts)?;
    let _ = evaluate(&c, &hand, &sq, &ctx, &opts)?;
    let reps = 10;
    let t = Instant::now();
    let mut n = 0;
    for _ in 0..reps {
        let c = generate(&hand, &sq, &gopts)?;
        n = c.len();
    }
    let t_gen = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(sq.sample(gopts.spacing));
    }
    println!(
        "sample() alone {:.2} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let t = Instant::now();
    let mut set = None;
    for _ in 0..reps {
        let c = generate(&hand, &sq, &gopts)?;
        set = Some(evaluate(&c, &hand, &sq, &ctx, &opts)?);
    }
    let t_all = t.elapsed().as_secs_f64() / reps as f64;
    let set = set.unwrap();
    println!(
        "threads {}  candidates {n}  generate {:.2} ms  generate+evaluate {:.2} ms",
        rayon::current_num_threads(),
        t_gen * 1e3,
        t_all * 1e3
    );
    println!("{}", set.summary());

    // rank stability vs the default sampler
    let t = Instant::now();
    let full = evaluate(
        &c,
        &hand,
        &sq,
        &ctx,
        &EvalOptions {
            sampler: SamplerOptions::default(),
            strategy: Strategy::MgGoal,
            seed: 0,
            ..EvalOptions::default()
        },
    )?;
    println!(
        "default sampler (100 solutions): {:.1} ms, {} kept",
        t.elapsed().as_secs_f64() * 1e3,
        full.len()
    );
    let cheap = evaluate(&c, &hand, &sq, &ctx, &opts)?;
    let mg = |s: &grasp_gen::GraspSet| {
        let mut m = std::collections::HashMap::new();
        for g in &s.grasps {
            m.insert(g.index, g.m_g_goal);
        }
        m
    };
    let (a, b) = (mg(&cheap), mg(&full));
    let common_idx: Vec<usize> = a.keys().filter(|k| b.contains_key(k)).copied().collect();
    let rank_of = |m: &std::collections::HashMap<usize, f64>| {
        let mut v: Vec<usize> = common_idx.clone();
        v.sort_by(|x, y| m[y].total_cmp(&m[x]).then(x.cmp(y)));
        let mut r = std::collections::HashMap::new();
        for (i, k) in v.iter().enumerate() {
            r.insert(*k, i as f64);
        }
        r
    };
    let (ra, rb) = (rank_of(&a), rank_of(&b));
    let n = common_idx.len() as f64;
    let d2: f64 = common_idx.iter().map(|k| (ra[k] - rb[k]).powi(2)).sum();
    let rho = 1.0 - 6.0 * d2 / (n * (n * n - 1.0));
    let top = |r: &std::collections::HashMap<usize, f64>, k: usize| {
        let mut v: Vec<usize> = common_idx.clone();
        v.sort_by(|x, y| r[x].total_cmp(&r[y]));
        v.truncate(k);
        v
    };
    let t10a = top(&ra, 10);
    let t10b = top(&rb, 10);
    let overlap = t10a.iter().filter(|k| t10b.contains(k)).count();
    let best_full = t10b[0];
    println!(
        "kept by both {}  (cheap only {}, full only {})  Spearman rho {:.3}  top-10 overlap {}/10  \
         full's best is cheap's #{}  cheap's best is full's #{}",
        common_idx.len(),
        a.len() - common_idx.len(),
        b.len() - common_idx.len(),
        rho,
        overlap,
        ra[&best_full] as usize + 1,
        rb[&t10a[0]] as usize + 1
    );
    let rel: Vec<f64> = common_idx
        .iter()
        .map(|k| (a[k] - b[k]).abs() / b[k])
        .collect();
    let mean_rel = rel.iter().sum::<f64>() / rel.len() as f64;
    println!("mean |m_g cheap - m_g full| / m_g full = {:.3}", mean_rel);
    Ok(())
}
