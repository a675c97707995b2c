//! The paper's simulation study (`goalgrasp::study`, its CSV and the
//! `goalgrasp experiment paper` command) on a handful of
//! scenarios, and the paper's constrained goals (open box, far raised platform).
use std::process::Command;

use goalgrasp::grasp_gen::Strategy;
use goalgrasp::study::{household_objects, summarize, Study, StudyOptions};
use goalgrasp_app::experiment::{trial_row, CSV_HEADER};

const STRATEGIES: [goalgrasp::Strategy; 5] = goalgrasp::Strategy::ALL;
use goalgrasp::kinematics::{Geometry, Obstacle};
use nalgebra::{Isometry3, Translation3, Vector3};

fn study(objects: &[&str], rotations: bool, arms: &[&str], runs: usize) -> Study {
    let objects = household_objects()
        .into_iter()
        .filter(|o| objects.contains(&o.name.as_str()))
        .collect();
    Study::demo(StudyOptions {
        rotations,
        runs,
        objects,
        arms: arms.iter().map(|s| s.to_string()).collect(),
        ..StudyOptions::default()
    })
    .unwrap()
}

fn approach_at_goal(goal: &Isometry3<f64>, g: &goalgrasp::grasp_gen::RankedGrasp) -> Vector3<f64> {
    (goal * g.object_to_tcp).rotation * Vector3::z()
}

#[test]
fn scenarios_lie_on_the_table_and_rest_on_it() {
    let s = study(&["box", "can"], true, &["right"], 1);
    let sc = s.scenarios();
    assert_eq!(sc.len(), 2 * 280);
    assert_eq!(study(&["box"], false, &["right"], 1).scenarios().len(), 35);
    let t = s.scene().spec.table.clone().unwrap();
    let objs = &s.options().objects;
    for (k, c) in sc.iter().enumerate() {
        assert_eq!(c.index, k);
        let p = c.object_start.translation.vector;
        let r = objs[c.object].scale.x.max(objs[c.object].scale.y);
        // the whole footprint (any yaw) is on the table
        assert!(p.x - r > t.center[0] - t.size[0] / 2.0 && p.x + r < t.center[0] + t.size[0] / 2.0);
        assert!(p.y - r > t.center[1] - t.size[1] / 2.0 && p.y + r < t.center[1] + t.size[1] / 2.0);
        // resting on the top, upright
        assert!((p.z - objs[c.object].scale.z - t.top()).abs() < 1e-12);
        let up = c.object_start.rotation * Vector3::z();
        assert!((up.z - 1.0).abs() < 1e-12);
        let goal = c.object_goal.translation.vector;
        assert!((goal.x - 0.7).abs() < 1e-12 && goal.y.abs() < 1e-12);
        assert!((c.yaw() - c.yaw_step as f64 * std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }
    // 0.1 m apart, centred on the table: x 0.5…0.9, y −0.3…0.3
    let xs: Vec<f64> = sc[..35]
        .iter()
        .map(|c| c.object_start.translation.x)
        .collect();
    let ys: Vec<f64> = sc[..35]
        .iter()
        .map(|c| c.object_start.translation.y)
        .collect();
    let (minx, maxx) = xs
        .iter()
        .fold((9.0f64, -9.0f64), |a, &x| (a.0.min(x), a.1.max(x)));
    let (miny, maxy) = ys
        .iter()
        .fold((9.0f64, -9.0f64), |a, &y| (a.0.min(y), a.1.max(y)));
    assert!((minx - 0.5).abs() < 1e-9 && (maxx - 0.9).abs() < 1e-9);
    assert!((miny + 0.3).abs() < 1e-9 && (maxy - 0.3).abs() < 1e-9);
    // one cell is the goal itself
    assert_eq!(
        sc[..35]
            .iter()
            .filter(
                |c| (c.object_start.translation.vector - c.object_goal.translation.vector).norm()
                    < 1e-9
            )
            .count(),
        1
    );
}

#[test]
fn strategies_order_the_union_of_both_arms_by_their_own_score() {
    let s = study(&["can"], false, &["left", "right"], 1);
    let sc = &s.scenarios()[3]; // x 0.5, y 0.0: both arms reach it
    let grasps = s
        .evaluate(sc.object, &sc.object_start, &sc.object_goal)
        .unwrap();
    assert!(grasps.iter().any(|g| g.arm == 0) && grasps.iter().any(|g| g.arm == 1));
    let key = |st: Strategy, g: &goalgrasp::study::ArmGrasp| match st {
        Strategy::MgGoal => g.grasp.m_g_goal,
        Strategy::MgStart => g.grasp.m_g_start,
        _ => 0.5 * (g.grasp.m_g_goal + g.grasp.m_g_start),
    };
    for st in [Strategy::MgGoal, Strategy::MgStart, Strategy::MgMean] {
        let order = s.order(&grasps, st);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..grasps.len()).collect::<Vec<_>>(), "a permutation");
        for w in order.windows(2) {
            assert!(key(st, &grasps[w[0]]) >= key(st, &grasps[w[1]]));
        }
    }
    // the random control: a seeded permutation, another seed another order
    let a = s.order(&grasps, Strategy::Random(1));
    assert_eq!(a, s.order(&grasps, Strategy::Random(1)));
    assert_ne!(a, s.order(&grasps, Strategy::Random(2)));
}

#[test]
fn a_scenario_is_deterministic_and_its_trials_consistent() {
    let s = study(&["box"], false, &["right"], 2);
    let scs = s.scenarios();
    // a near cell, a far cell across the table, and the goal cell
    let pick = [scs[0].clone(), scs[6].clone(), scs[17].clone()];
    let a = s.run(&pick, &|| {}).unwrap();
    let b = s.run(&pick, &|| {}).unwrap();
    let strip = |row: String| {
        // drop the timing column (index 22)
        row.split(',')
            .enumerate()
            .filter(|(i, _)| *i != 22)
            .map(|(_, f)| f.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(CSV_HEADER.split(',').nth(22), Some("plan_time_ms"));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.trials.len(), STRATEGIES.len() * 2);
        assert_eq!(x.feasible, y.feasible);
        for (t, u) in x.trials.iter().zip(&y.trials) {
            assert_eq!(
                strip(trial_row(t, x.feasible)),
                strip(trial_row(u, y.feasible))
            );
        }
        for t in &x.trials {
            // a plan that goes round is passed over for the next grasps, and kept
            // only if none is straighter: the top grasp may plan (the paper's
            // first success) and yet not be kept
            assert!(!t.first_straight || (t.first_success && t.success_rank == Some(0)));
            if t.detours == 0 {
                assert_eq!(t.first_success, t.success_rank == Some(0));
                assert_eq!(t.first_straight, t.first_success);
            }
            assert_eq!(t.success_rank.is_some(), t.plan_time_ms.is_some());
            assert!(t.tried <= s.options().max_grasps_tried);
            if let Some(r) = t.success_rank {
                assert!(t.tried > r);
                if t.detours == 0 {
                    assert_eq!(t.tried, r + 1);
                }
                assert!(t.path_steps.unwrap() > 0);
                assert!(x.feasible);
            } else {
                assert_eq!(t.tried, t.kept.min(s.options().max_grasps_tried));
            }
        }
        // m_g at goal's top grasp is the one with the largest m_g at the goal
        let grasps = s
            .evaluate(
                x.scenario.object,
                &x.scenario.object_start,
                &x.scenario.object_goal,
            )
            .unwrap();
        let best = grasps
            .iter()
            .max_by(|p, q| p.grasp.m_g_goal.total_cmp(&q.grasp.m_g_goal))
            .unwrap();
        for t in x
            .trials
            .iter()
            .filter(|t| t.strategy == goalgrasp::Strategy::MgGoal && t.first_straight)
        {
            assert_eq!(t.grasp, Some(best.grasp.index));
        }
    }
    let sum = summarize(&a);
    for name in STRATEGIES {
        let m = &sum[&name];
        assert_eq!(m.scenarios, 3);
        assert!(m.first_success <= m.any_success && m.any_success <= m.feasible as f64);
    }
    // the same scenario alone gives the same rows (no dependence on the others)
    let alone = s.run(&pick[1..2], &|| {}).unwrap();
    for (t, u) in alone[0].trials.iter().zip(&a[1].trials) {
        assert_eq!(strip(trial_row(t, true)), strip(trial_row(u, true)));
    }
}

/// Four thin walls, `height` tall, around `center` on the table, `inner` the inside size.
fn open_box(center: [f64; 2], inner: [f64; 2], height: f64, top: f64) -> Vec<Obstacle> {
    let t = 0.01;
    let z = top + height / 2.0;
    let wall = |name: &str, x: f64, y: f64, sx: f64, sy: f64| Obstacle {
        name: name.into(),
        pose: Isometry3::from_parts(Translation3::new(x, y, z), Default::default()),
        geometry: Geometry::Box {
            half_extents: Vector3::new(sx / 2.0, sy / 2.0, height / 2.0),
        },
    };
    let (hx, hy) = (inner[0] / 2.0 + t / 2.0, inner[1] / 2.0 + t / 2.0);
    vec![
        wall(
            "wall_front",
            center[0] - hx,
            center[1],
            t,
            inner[1] + 2.0 * t,
        ),
        wall(
            "wall_back",
            center[0] + hx,
            center[1],
            t,
            inner[1] + 2.0 * t,
        ),
        wall("wall_right", center[0], center[1] - hy, inner[0], t),
        wall("wall_left", center[0], center[1] + hy, inner[0], t),
    ]
}

/// What m_g at the goal picks: the first grasp in its order that plans (seed 0).
fn chosen(s: &Study, start: &Isometry3<f64>, goal: &Isometry3<f64>) -> (Vector3<f64>, usize) {
    let grasps = s.evaluate(0, start, goal).unwrap();
    for (rank, p) in s.order(&grasps, Strategy::MgGoal).into_iter().enumerate() {
        if s.plan(0, start, goal, &grasps[p], 0).is_ok() {
            return (approach_at_goal(goal, &grasps[p].grasp), rank);
        }
    }
    panic!("no grasp of {} plans", grasps.len());
}

fn approaches(s: &Study, start: &Isometry3<f64>, goal: &Isometry3<f64>) -> Vec<Vector3<f64>> {
    s.evaluate(0, start, goal)
        .unwrap()
        .iter()
        .map(|g| approach_at_goal(goal, &g.grasp))
        .collect()
}

const FROM_ABOVE: f64 = -0.7; // approach z below this: within ~45° of straight down
const SIDEWAYS: f64 = 0.5; // |approach z| below this: within 30° of horizontal

#[test]
fn goal_in_an_open_box_takes_grasps_from_above() {
    let free = study(&["box"], false, &["right"], 1);
    let top = free.table_top();
    let start = free.resting(0, [0.55, -0.2], top, 0.0);
    let goal = free.resting(0, [0.7, 0.0], top, 0.0);
    // without the walls, side grasps are kept too
    let a_free = approaches(&free, &start, &goal);
    assert!(a_free.iter().any(|a| a.z.abs() < SIDEWAYS));
    let (pick_free, rank_free) = chosen(&free, &start, &goal);
    println!("no constraint: m_g at goal picks approach {pick_free:?} (rank {rank_free})");
    // the 16 cm box in a 16 × 19 cm open box with 13 cm walls
    let mut boxed = study(&["box"], false, &["right"], 1);
    for o in open_box([0.7, 0.0], [0.16, 0.19], 0.13, top) {
        boxed.add_obstacle(o).unwrap();
    }
    let a_box = approaches(&boxed, &start, &goal);
    assert!(!a_box.is_empty());
    assert!(a_box.len() < a_free.len());
    for a in &a_box {
        assert!(a.z < FROM_ABOVE, "a kept grasp not from above: {a:?}");
    }
    let (pick, rank) = chosen(&boxed, &start, &goal);
    println!("open box: m_g at goal picks approach {pick:?} (rank {rank})");
    assert!(pick.z < FROM_ABOVE);
}

#[test]
fn goal_on_a_far_raised_platform_takes_side_grasps() {
    let mut s = study(&["box"], false, &["right"], 1);
    let top = s.table_top();
    // a 16 × 20 cm platform 45 cm above the table, near its far edge, before the right arm
    let (xy, h) = ([1.0, -0.25], 0.45);
    s.add_obstacle(Obstacle {
        name: "platform".into(),
        pose: Isometry3::from_parts(
            Translation3::new(xy[0], xy[1], top + h / 2.0),
            Default::default(),
        ),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.08, 0.1, h / 2.0),
        },
    })
    .unwrap();
    let start = s.resting(0, [0.55, -0.2], top, 0.0);
    let goal = s.resting(0, xy, top + h, 0.0);
    let kept = approaches(&s, &start, &goal);
    assert!(!kept.is_empty());
    for a in &kept {
        assert!(a.z > FROM_ABOVE, "a grasp from above was kept: {a:?}");
    }
    assert!(kept.iter().filter(|a| a.z.abs() < SIDEWAYS).count() * 2 > kept.len());
    let (pick, rank) = chosen(&s, &start, &goal);
    println!("platform: m_g at goal picks approach {pick:?} (rank {rank})");
    assert!(pick.z.abs() < SIDEWAYS, "{pick:?}");
    // the grasps from above fail for reach: no IK at the goal (their hands are free there)
    let sq = s.options().objects[0].superquadric().unwrap();
    let candidates = goalgrasp::grasp_gen::generate(s.hand(), &sq, &Default::default()).unwrap();
    let above: Vec<_> = candidates
        .into_iter()
        .filter(|c| {
            c.width().is_some() && ((goal * c.object_to_tcp).rotation * Vector3::z()).z < -0.9
        })
        .collect();
    assert!(!above.is_empty());
    let w = s.world(0).unwrap();
    let set = goalgrasp::grasp_gen::evaluate(
        &above,
        s.hand(),
        &sq,
        &goalgrasp::grasp_gen::Context {
            start: w,
            goal: w,
            object_start: start,
            object_goal: goal,
        },
        &Default::default(),
    )
    .unwrap();
    assert!(set.is_empty());
    assert_eq!(set.rejected.hand_collision_goal, 0, "{}", set.rejected);
    assert_eq!(set.rejected.no_ik_goal, above.len(), "{}", set.rejected);
}

#[test]
fn cli_paper_json_and_files() {
    let dir = std::env::temp_dir().join(format!("goalgrasp-exp-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args([
            "experiment",
            "paper",
            "--runs",
            "1",
            "--scenario",
            "0,17",
            "--workers",
            "2",
            "--json",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty(), "no progress bar with --json");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(obj.len(), 5);
    for name in STRATEGIES {
        let m = &v[name.name()];
        assert_eq!(m["scenarios"], 2);
        for k in ["feasible", "first_success", "plan_time_ms", "path_steps"] {
            assert!(m.get(k).is_some(), "{name}.{k}");
        }
    }
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], CSV_HEADER);
    assert_eq!(lines.len(), 1 + 2 * STRATEGIES.len());
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("| Metric Type | Path Steps (paper) | Path Steps (ours)"));
    for f in ["success_box.png", "grid_box.png"] {
        let b = std::fs::read(dir.join(f)).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
    // a bad object is an error, as JSON too
    let bad = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args([
            "experiment",
            "paper",
            "--object",
            "teapot",
            "--json",
            "--no-files",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let e: serde_json::Value = serde_json::from_slice(&bad.stdout).unwrap();
    assert!(e["error"].as_str().unwrap().contains("teapot"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The full validation predicts the planner: on Table I scenarios (all three
/// objects, rotated starts among them), every grasp it keeps plans, every grasp
/// the paper's validation keeps but it rejects fails to plan, and m_g at the
/// goal's top grasp plans in every run.
#[test]
fn full_validation_predicts_the_plan() {
    let objects: Vec<_> = household_objects();
    let s = Study::demo(StudyOptions {
        rotations: true,
        runs: 2,
        objects,
        audit: true,
        ..StudyOptions::default()
    })
    .unwrap();
    let all = s.scenarios();
    // box, can, ovoid: a corner, the middle, a rotated start near the robot
    let picks: Vec<_> = [0, 17, 38, 300, 317, 600, 633]
        .into_iter()
        .map(|k| all[k].clone())
        .collect();
    let out = s.run(&picks, &|| {}).unwrap();
    let mut total = goalgrasp::study::Audit::default();
    for o in &out {
        let a = o.audit.expect("audited");
        assert!(a.full_kept <= a.paper_kept);
        total += a;
        for t in o
            .trials
            .iter()
            .filter(|t| t.strategy == goalgrasp::Strategy::MgGoal)
        {
            assert!(
                t.first_success,
                "scenario {}: {:?}",
                t.scenario, t.first_failure
            );
        }
    }
    assert!(total.paper_kept > total.full_kept, "{total:?}");
    assert_eq!(total.kept_failed, 0, "{total:?}");
    assert_eq!(total.rejected_planned, 0, "{total:?}");
}
