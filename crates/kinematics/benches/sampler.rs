//! The IK sampler (`m_g`) and the collision query in a table scene, for issue 4.
//!
//! Robot: example-robot-data `panda_collision.urdf` (the capsule Panda of the
//! OMPL peer, same kinematics as `panda.urdf`, fingers held at 0) with
//! `panda.srdf`, chain `panda_link0 → panda_hand_tcp`. Scene: the OMPL peer's
//! table plus three boxes standing on it (one rotated), via the public
//! [`CollisionWorld`] API.
//!
//! `cargo bench -p goalgrasp-kinematics --bench sampler -- --noplot`
//!
//! - `mg_sampler/situated_manipulability_1thread`: one `situated_manipulability`
//!   call, `SamplerOptions::default()` (100 solutions), a hand-down grasp pose above
//!   the table, inside a one-thread rayon pool (target < 2 ms).
//! - `mg_sampler/situated_manipulability_1thread_full100`: the same on the first pose
//!   of the batch grid where all 100 strata have a solution (the full load).
//! - `mg_sampler/situated_manipulability_batch500_2threads`: the batch form over 500
//!   poses (a grid over the table, some out of reach or inside a box) in a
//!   two-thread pool (target < 500 ms).
//! - `collision_scene/is_free_random`, `is_free_free_only`, `check_random`: one query
//!   per call cycling over 5000 seeded random configurations, one thread.
//!
//! Side outputs, in `$BENCH_COLLISION_OUT` (default `target/bench/collision`):
//! `configs.json` (the scene, the 5000 configurations and our verdict and first
//! contact for each, and 1000 near-contact configurations with our verdicts: the
//! input of `scripts/peer_collision_pinocchio.py`) and
//! `sampler_stats.json` (solution counts of the timed calls).
#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn

use criterion::{criterion_group, criterion_main, Criterion};
use kinematics::{
    CollisionOptions, CollisionWorld, Geometry, Model, Obstacle, PackageRoots, RobotDescription,
    SamplerOptions,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::json;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

mod common;

/// The capsule Panda of the peers (bench_ompl.py).
const PANDA_COLLISION_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data/robots/panda_description/urdf/panda_collision.urdf"
);
const PANDA_SRDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data/robots/panda_description/srdf/panda.srdf"
);
const N_CONFIGS: usize = 5000;
const CONFIG_SEED: u64 = 4;
/// Free/colliding pairs bisected to the contact boundary for the agreement check.
const N_BOUNDARY_PAIRS: usize = 500;
const SAMPLER_SEED: u64 = 0;

/// (name, full size x y z in m, centre, yaw about z in rad). The table is the OMPL
/// peer's (top at z = 0); the boxes stand on it.
const BOXES: [(&str, [f64; 3], [f64; 3], f64); 4] = [
    ("table", [0.6, 1.2, 0.1], [0.65, 0.0, -0.05], 0.0),
    ("box_a", [0.1, 0.1, 0.2], [0.5, 0.3, 0.1], 0.0),
    ("box_b", [0.15, 0.08, 0.12], [0.75, -0.25, 0.06], 0.5),
    ("box_c", [0.06, 0.06, 0.3], [0.8, 0.15, 0.15], 0.0),
];

fn out_dir() -> PathBuf {
    std::env::var_os("BENCH_COLLISION_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../target/bench/collision"
            ))
        })
}

fn model() -> Arc<Model> {
    let mut roots = PackageRoots::default();
    roots.dirs.push(common::ERD.into());
    let m = RobotDescription::from_urdf_file(PANDA_COLLISION_URDF, &roots)
        .and_then(|d| d.chain("panda_link0", "panda_hand_tcp"))
        .unwrap_or_else(|e| panic!("cannot load {PANDA_COLLISION_URDF}: {e}"));
    Arc::new(m)
}

fn box_pose(centre: [f64; 3], yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(centre[0], centre[1], centre[2]),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

fn world(model: Arc<Model>) -> CollisionWorld {
    let srdf = std::fs::read_to_string(PANDA_SRDF).unwrap_or_else(|e| panic!("{PANDA_SRDF}: {e}"));
    let opts = CollisionOptions {
        srdf: Some(srdf),
        ..Default::default()
    };
    let mut w = CollisionWorld::new(model, &opts).expect("collision world");
    for (name, size, centre, yaw) in BOXES {
        w.add_obstacle(Obstacle {
            name: name.into(),
            pose: box_pose(centre, yaw),
            geometry: Geometry::Box {
                half_extents: Vector3::new(size[0], size[1], size[2]) * 0.5,
            },
        })
        .expect("obstacle");
    }
    w
}

/// Tool pose with the hand pointing down (tool z = −world z), rotated `yaw`
/// about the vertical and tilted `tilt` about the tool y axis.
fn grasp_pose(p: [f64; 3], yaw: f64, tilt: f64) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * down
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt);
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), r)
}

/// 500 poses: x 0.30..0.95 (5) × y −0.55..0.55 (10) × z 0.05..0.65 (5) × {down, tilted 30°}.
/// The far and high corners are out of reach; some poses are inside a box.
fn grid() -> Vec<Isometry3<f64>> {
    let lin = |a: f64, b: f64, n: usize, i: usize| a + (b - a) * i as f64 / (n - 1) as f64;
    let mut out = Vec::with_capacity(500);
    for ix in 0..5 {
        for iy in 0..10 {
            for iz in 0..5 {
                for tilt in [0.0, 30f64.to_radians()] {
                    let p = [
                        lin(0.30, 0.95, 5, ix),
                        lin(-0.55, 0.55, 10, iy),
                        lin(0.05, 0.65, 5, iz),
                    ];
                    out.push(grasp_pose(p, 0.0, tilt));
                }
            }
        }
    }
    out
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool")
}

fn iso_json(p: &Isometry3<f64>) -> serde_json::Value {
    let m = p.to_homogeneous();
    json!((0..4)
        .map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

fn bench(c: &mut Criterion) {
    let m = model();
    let w = world(m.clone());
    let opts = SamplerOptions::default();
    let out = out_dir();
    std::fs::create_dir_all(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));

    // (a) one m_g on one thread
    let pose = grasp_pose([0.55, 0.0, 0.25], 0.0, 0.0);
    let one = pool(1);
    let set = one
        .install(|| w.ik_solutions(&pose, &opts, SAMPLER_SEED))
        .unwrap();
    let mg = one
        .install(|| w.situated_manipulability(&pose, &opts, SAMPLER_SEED))
        .unwrap();
    eprintln!(
        "single pose (0.55, 0, 0.25) hand down: {} solutions, m_g {:.4}, {} IK solves, {} in collision",
        set.len(),
        mg.m_g,
        set.attempts,
        set.in_collision
    );

    // (b) 500 poses on two threads
    let poses = grid();
    let two = pool(2);
    let t = Instant::now();
    let batch = two
        .install(|| w.situated_manipulability_batch(&poses, &opts, SAMPLER_SEED))
        .unwrap();
    let batch_once = t.elapsed();
    let reachable = batch.iter().filter(|s| s.count > 0).count();
    let solutions: usize = batch.iter().map(|s| s.count).sum();
    let full = batch.iter().filter(|s| s.count >= opts.solutions).count();
    eprintln!(
        "batch: {} poses, {reachable} with solutions ({full} with all {}), {solutions} solutions; first call {:.1} ms",
        poses.len(),
        opts.solutions,
        batch_once.as_secs_f64() * 1e3
    );

    // (a') the first grid pose where all 100 strata have a solution, on one thread
    let full_pose = batch
        .iter()
        .position(|s| s.count >= opts.solutions)
        .map(|i| poses[i]);
    let full_set = full_pose.map(|p| {
        one.install(|| w.ik_solutions(&p, &opts, SAMPLER_SEED))
            .unwrap()
    });
    if let (Some(p), Some(s)) = (&full_pose, &full_set) {
        eprintln!(
            "full pose ({:.3}, {:.3}, {:.3}): {} solutions, {} IK solves, {} in collision",
            p.translation.x,
            p.translation.y,
            p.translation.z,
            s.len(),
            s.attempts,
            s.in_collision
        );
    }

    // (c) configurations for both sides
    let qs = common::random_qs(&m, N_CONFIGS, CONFIG_SEED);
    let mut d = w.data();
    let verdicts: Vec<Option<kinematics::Contact>> =
        qs.iter().map(|q| w.check(&mut d, q)).collect();
    let free: Vec<Vec<f64>> = qs
        .iter()
        .zip(&verdicts)
        .filter(|(_, v)| v.is_none())
        .map(|(q, _)| q.clone())
        .collect();
    eprintln!(
        "collision: {} random q, {} free ({:.1}%), {} self-collision body pairs",
        qs.len(),
        free.len(),
        100.0 * free.len() as f64 / qs.len() as f64,
        w.self_pair_count()
    );
    // Near-contact configurations for the agreement check: free q_i and colliding q_j
    // paired in list order, bisected along the joint-space segment until the two ends
    // are 1e-5 rad apart (max joint difference), both ends kept (free side first).
    let colliding: Vec<&Vec<f64>> = qs
        .iter()
        .zip(&verdicts)
        .filter(|(_, v)| v.is_some())
        .map(|(q, _)| q)
        .collect();
    let mut boundary: Vec<Vec<f64>> = Vec::new();
    for (a, b) in free.iter().zip(&colliding).take(N_BOUNDARY_PAIRS) {
        let (mut lo, mut hi) = (a.clone(), (*b).clone());
        let mut mid = vec![0.0; lo.len()];
        while lo
            .iter()
            .zip(&hi)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            > 1e-5
        {
            for k in 0..mid.len() {
                mid[k] = 0.5 * (lo[k] + hi[k]);
            }
            if w.is_free(&mut d, &mid) {
                lo.clone_from(&mid);
            } else {
                hi.clone_from(&mid);
            }
        }
        boundary.push(lo);
        boundary.push(hi);
    }
    let boundary_free: Vec<bool> = boundary.iter().map(|q| w.is_free(&mut d, q)).collect();
    let configs = json!({
        "urdf": std::fs::canonicalize(PANDA_COLLISION_URDF).unwrap(),
        "srdf": std::fs::canonicalize(PANDA_SRDF).unwrap(),
        "package_dir": std::fs::canonicalize(common::ERD).unwrap().parent().unwrap(),
        "base": "panda_link0",
        "tip": "panda_hand_tcp",
        "joint_names": m.joint_names(),
        "seed": CONFIG_SEED,
        "self_body_pairs": w.self_pair_count(),
        "obstacles": BOXES.iter().map(|(name, size, centre, yaw)| json!({
            "name": name, "size": size, "pose": iso_json(&box_pose(*centre, *yaw)),
        })).collect::<Vec<_>>(),
        "q": qs,
        "free": verdicts.iter().map(|v| v.is_none()).collect::<Vec<_>>(),
        "contact": verdicts.iter().map(|v| v.as_ref().map(|c| [c.a.clone(), c.b.clone()])).collect::<Vec<_>>(),
        "boundary_q": boundary,
        "boundary_free": boundary_free,
    });
    let stats = json!({
        "single": {"pose": iso_json(&pose), "solutions": set.len(), "m_g": mg.m_g,
                   "attempts": set.attempts, "in_collision": set.in_collision},
        "batch": {"poses": poses.len(), "with_solutions": reachable, "full": full,
                  "solutions": solutions, "first_call_ms": batch_once.as_secs_f64() * 1e3},
        "full": full_pose.as_ref().zip(full_set.as_ref()).map(|(p, s)| json!({
            "pose": iso_json(p), "solutions": s.len(), "m_g": s.mean_manipulability(),
            "attempts": s.attempts, "in_collision": s.in_collision})),
        "collision": {"configs": qs.len(), "free": free.len()},
        "target_ms": {"single": 2.0, "batch": 500.0},
    });
    for (name, v) in [("configs.json", &configs), ("sampler_stats.json", &stats)] {
        let p = out.join(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap() + "\n")
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }

    let mut g = c.benchmark_group("mg_sampler");
    g.bench_function("situated_manipulability_1thread", |b| {
        b.iter_custom(|iters| {
            one.install(|| {
                let t = Instant::now();
                for _ in 0..iters {
                    black_box(
                        w.situated_manipulability(black_box(&pose), &opts, SAMPLER_SEED)
                            .unwrap(),
                    );
                }
                t.elapsed()
            })
        })
    });
    if let Some(p) = full_pose {
        g.bench_function("situated_manipulability_1thread_full100", |b| {
            b.iter_custom(|iters| {
                one.install(|| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        black_box(
                            w.situated_manipulability(black_box(&p), &opts, SAMPLER_SEED)
                                .unwrap(),
                        );
                    }
                    t.elapsed()
                })
            })
        });
    }
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("situated_manipulability_batch500_2threads", |b| {
        b.iter_custom(|iters| {
            two.install(|| {
                let t = Instant::now();
                for _ in 0..iters {
                    black_box(
                        w.situated_manipulability_batch(black_box(&poses), &opts, SAMPLER_SEED)
                            .unwrap(),
                    );
                }
                t.elapsed()
            })
        })
    });
    g.finish();

    let mut g = c.benchmark_group("collision_scene");
    for (name, set) in [("is_free_random", &qs), ("is_free_free_only", &free)] {
        let mut i = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                let q = black_box(set[i].as_slice());
                i = if i + 1 == set.len() { 0 } else { i + 1 };
                black_box(w.is_free(&mut d, q))
            })
        });
    }
    let mut i = 0usize;
    g.bench_function("check_random", |b| {
        b.iter(|| {
            let q = black_box(qs[i].as_slice());
            i = if i + 1 == qs.len() { 0 } else { i + 1 };
            black_box(w.check(&mut d, q))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
