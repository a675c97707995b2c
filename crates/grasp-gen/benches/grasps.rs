//! Generation + validation + MgGoal ranking on the embedded Panda: the YCB
//! cracker box (0.16 x 0.06 x 0.21 m, ε = 0.1) standing on the table at a
//! start and a goal pose, Franka hand, ≥ 300 candidates before filtering.
//!
//! `cargo bench -p goalgrasp-grasp-gen --bench grasps`
#![allow(missing_docs)] // criterion_group! defines an undocumented `pub fn`

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_gen::{evaluate, generate, Context, EvalOptions, GenerateOptions, Hand};
use kinematics::SamplerOptions;

fn bench(c: &mut Criterion) {
    let hand = Hand::franka();
    let sq = common::cracker();
    let world = common::world(&[]);
    let ctx = Context {
        start: &world,
        goal: &world,
        object_start: common::resting(0.45, 0.25, 0.105),
        object_goal: common::resting(0.55, -0.1, 0.105),
    };
    let opts = common::cracker_opts();
    for spacing in [0.03, 0.02] {
        let gopts = GenerateOptions {
            spacing,
            ..Default::default()
        };
        let cands = generate(&hand, &sq, &gopts).unwrap();
        assert!(cands.len() >= 300, "{} candidates", cands.len());
        let set = evaluate(&cands, &hand, &sq, &ctx, &opts).unwrap();
        eprintln!(
            "spacing {spacing}: {} candidates, {}",
            cands.len(),
            set.summary()
        );
        let n = cands.len();
        c.bench_function(&format!("generate/{n}"), |b| {
            b.iter(|| generate(&hand, &sq, &gopts).unwrap())
        });
        let mut g = c.benchmark_group("ranking sampler");
        g.sample_size(10);
        g.bench_function(format!("generate+evaluate+rank (MgGoal)/{n}"), |b| {
            b.iter(|| {
                let cands = generate(&hand, &sq, &gopts).unwrap();
                evaluate(&cands, &hand, &sq, &ctx, &opts).unwrap()
            })
        });
        g.finish();
    }
    // the full validation: the straight moves of the task at both ends (issue 16's
    // budget: within 1.3x of the paper's validation, the group above)
    let local = sq_fit::Superquadric {
        pose: nalgebra::Isometry3::identity(),
        ..sq
    };
    let shape = kinematics::Geometry::Box {
        half_extents: local.scale.add_scalar(0.002),
    };
    let full = EvalOptions {
        checks: grasp_gen::Checks::Full(Box::new(grasp_gen::moves::Task {
            hand: hand.clone(),
            object: shape.clone(),
            surface: shape,
            touch_links: vec!["panda_hand".into(), "panda_hand_tcp".into()],
            finger_links: vec!["panda_leftfinger".into(), "panda_rightfinger".into()],
            moves: Default::default(),
        })),
        ..common::cracker_opts()
    };
    let gopts = GenerateOptions {
        spacing: 0.02,
        ..Default::default()
    };
    let cands = generate(&hand, &sq, &gopts).unwrap();
    let set = evaluate(&cands, &hand, &sq, &ctx, &full).unwrap();
    eprintln!("full validation, spacing 0.02: {}", set.summary());
    let n = cands.len();
    let mut g = c.benchmark_group("full validation");
    g.sample_size(10);
    g.bench_function(format!("generate+evaluate+rank (MgGoal)/{n}"), |b| {
        b.iter(|| {
            let cands = generate(&hand, &sq, &gopts).unwrap();
            evaluate(&cands, &hand, &sq, &ctx, &full).unwrap()
        })
    });
    g.finish();
    // the open fingers against the seen points: the box's own surface at 4 mm
    // (about what a Kinect's 640 x 480 sees of it, and more), so no candidate is
    // refused and every one runs over every point: the screen's worst case
    let seen: Vec<nalgebra::Point3<f64>> = local.sample(0.004).iter().map(|s| s.point).collect();
    let surface = grasp_gen::seen::SeenSurface::new(&seen);
    let sopts = grasp_gen::seen::SeenOptions::default();
    let mut screened = cands.clone();
    let refused = grasp_gen::seen::screen(&mut screened, &hand, &surface, &sopts);
    eprintln!(
        "seen screen: {} points, {} candidates ({} closing), {refused} refused",
        surface.len(),
        n,
        cands.iter().filter(|c| c.closure.is_ok()).count()
    );
    let mut g = c.benchmark_group("seen screen");
    g.bench_function(format!("{} points/{n}", surface.len()), |b| {
        b.iter_batched_ref(
            || cands.clone(),
            |cs| grasp_gen::seen::screen(cs, &hand, &surface, &sopts),
            criterion::BatchSize::SmallInput,
        )
    });
    g.finish();
    // the paper's setting: the default 100-solution sampler
    let gopts = GenerateOptions {
        spacing: 0.03,
        ..Default::default()
    };
    let paper = EvalOptions {
        sampler: SamplerOptions::default(),
        ..common::cracker_opts()
    };
    let mut g = c.benchmark_group("default sampler");
    g.sample_size(10);
    g.bench_function("generate+evaluate+rank (MgGoal, 100 solutions)", |b| {
        b.iter(|| {
            let cands = generate(&hand, &sq, &gopts).unwrap();
            evaluate(&cands, &hand, &sq, &ctx, &paper).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
