//! Planner behaviour on real test geometry (point among walls, planar 3-link arm).

mod common;

use birrt::{check_path, plan, straight_line, Error, Goal, Limit, PlannerOptions, Space, Stop};
use common::{PlanarArm, PointWorld, Rect, RectSampler};
use std::time::Duration;

fn opts() -> PlannerOptions {
    PlannerOptions {
        step: 0.05,
        ..Default::default()
    }
}

/// Finer re-check resolution used by the tests: 4× the planner's.
fn fine(o: &PlannerOptions) -> f64 {
    o.resolution / 4.0
}

fn assert_ends(p: &birrt::Plan, start: &[f64], goal: &[f64]) {
    assert_eq!(p.path.first().unwrap().as_slice(), start);
    assert_eq!(p.path.last().unwrap().as_slice(), goal);
    assert_eq!(p.raw_path.first().unwrap().as_slice(), start);
    assert_eq!(p.raw_path.last().unwrap().as_slice(), goal);
    assert_eq!(p.waypoints.first().unwrap().as_slice(), start);
    assert_eq!(p.waypoints.last().unwrap().as_slice(), goal);
}

#[test]
fn straight_line_through_wall_fails_and_planner_goes_around() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let (s, g) = ([0.1, 0.1], [0.9, 0.1]);
    let o = opts();
    match straight_line(&space, &w, &s, &g, o.resolution) {
        Err(Error::SegmentBlocked { t, reason }) => {
            assert!(t > 0.0 && t < 1.0);
            assert_eq!(reason.as_deref(), Some("point vs wall 0"));
        }
        other => panic!("expected SegmentBlocked, got {other:?}"),
    }
    assert!(check_path(&space, &w, &[s.to_vec(), g.to_vec()], o.resolution).is_err());
    let p = plan(&space, &w, &s, Goal::Configuration(g.to_vec()), &o).unwrap();
    assert_ends(&p, &s, &g);
    check_path(&space, &w, &p.path, fine(&o)).unwrap();
    check_path(&space, &w, &p.waypoints, o.resolution).unwrap();
    check_path(&space, &w, &p.raw_path, o.resolution).unwrap();
    // It went over the wall's top, through the gap.
    assert!(p
        .path
        .iter()
        .any(|q| q[1] > 0.8 && (0.45..=0.55).contains(&q[0])));
    // Around is longer than through.
    assert!(
        p.length > 2.0 * (0.35f64.hypot(0.7)) + 0.1 - 1e-9,
        "length {}",
        p.length
    );
    assert_eq!(p.goal_index, 0);
    assert!(p.iterations > 0 && p.tree_sizes.0 >= 1 && p.tree_sizes.1 >= 1);
}

#[test]
fn straight_line_returns_the_checked_states() {
    let space = PointWorld::space();
    let w = PointWorld::new(vec![]);
    let l = straight_line(&space, &w, &[0.1, 0.1], &[0.3, 0.1], 0.01).unwrap();
    // 0.2 / (0.01 · √2) = 14.14 → 15 segments.
    assert_eq!(l.len(), 16);
    assert_eq!(l[0], vec![0.1, 0.1]);
    assert_eq!(l[15], vec![0.3, 0.1]);
    for q in &l {
        assert!((q[1] - 0.1).abs() < 1e-15);
    }
    assert!(matches!(
        straight_line(&space, &w, &[0.1, 0.1], &[1.3, 0.1], 0.01),
        Err(Error::InvalidInput(_))
    ));
    assert!(matches!(
        straight_line(&space, &w, &[0.1, 0.1], &[0.3, 0.1], 0.0),
        Err(Error::InvalidOptions(_))
    ));
}

#[test]
fn planar_arm_folds_under_the_box() {
    let arm = PlanarArm::three_link();
    let space = arm.space();
    let (s, g) = ([-1.2, 0.0, 0.0], [1.2, 0.0, 0.0]);
    let o = PlannerOptions {
        resolution: 0.005,
        ..opts()
    };
    assert!(straight_line(&space, &arm, &s, &g, o.resolution).is_err());
    for seed in 0..10 {
        let o = PlannerOptions { seed, ..o.clone() };
        let p = plan(&space, &arm, &s, Goal::Configuration(g.to_vec()), &o).unwrap();
        assert_ends(&p, &s, &g);
        check_path(&space, &arm, &p.path, fine(&o))
            .unwrap_or_else(|e| panic!("seed {seed}: {e:?}"));
        // Somewhere the arm is bent (a straight arm cannot pass the box).
        assert!(p.path.iter().any(|q| q[1].abs() + q[2].abs() > 0.5));
    }
}

#[test]
fn every_edge_valid_at_finer_resolution_over_many_seeds() {
    // Corners and narrow gaps: the edges that graze corners are where a coarse check misses.
    let w = PointWorld::new(vec![
        Rect::new(0.2, 0.0, 0.25, 0.7),
        Rect::new(0.4, 0.3, 0.45, 1.0),
        Rect::new(0.6, 0.0, 0.65, 0.7),
        Rect::new(0.8, 0.3, 0.85, 1.0),
    ]);
    let space = PointWorld::space();
    let (s, g) = ([0.05, 0.05], [0.95, 0.95]);
    for seed in 0..40 {
        let o = PlannerOptions { seed, ..opts() };
        let p = plan(&space, &w, &s, Goal::Configuration(g.to_vec()), &o).unwrap();
        assert_ends(&p, &s, &g);
        check_path(&space, &w, &p.waypoints, o.resolution).unwrap();
        check_path(&space, &w, &p.path, fine(&o)).unwrap_or_else(|e| panic!("seed {seed}: {e:?}"));
        check_path(&space, &w, &p.raw_path, o.resolution).unwrap();
        // Path steps: every segment of the resampled path is at most one step long.
        let step = o.step * space.extent();
        let steps: usize = p
            .waypoints
            .windows(2)
            .map(|e| (space.distance(&e[0], &e[1]) / step).ceil() as usize)
            .sum();
        assert_eq!(p.steps, steps);
        assert!(p.path.len() - 1 <= steps);
        assert!(p.path.len() > p.waypoints.len());
        // Every path vertex lies on a waypoint edge, consecutive ones at most one step apart
        // (unless a whole waypoint edge was kept).
        let long = p
            .path
            .windows(2)
            .filter(|e| space.distance(&e[0], &e[1]) > step * (1.0 + 1e-12))
            .count();
        assert!(long < p.waypoints.len());
        if long == 0 {
            assert_eq!(p.path.len() - 1, steps);
        }
        assert!((p.length - birrt::path_length(&space, &p.path)).abs() < 1e-12);
    }
}

#[test]
fn verification_cuts_the_tree_and_finds_a_valid_path() {
    // Walls thinner than the planner's resolution (0.05 · √2 ≈ 0.07) but thicker than the
    // verification resolution (0.0177): coarse checks skip through them, verification must not.
    let w = PointWorld::new(vec![
        Rect::new(0.3, 0.0, 0.33, 0.75),
        Rect::new(0.6, 0.25, 0.63, 1.0),
    ]);
    let space = PointWorld::space();
    let (s, g) = ([0.1, 0.5], [0.9, 0.5]);
    let (mut coarse_failures, mut cuts) = (0, 0);
    for seed in 0..20 {
        let o = PlannerOptions {
            seed,
            resolution: 0.05,
            step: 0.1,
            ..Default::default()
        };
        let p = plan(&space, &w, &s, Goal::Configuration(g.to_vec()), &o).unwrap();
        assert_ends(&p, &s, &g);
        check_path(&space, &w, &p.path, fine(&o)).unwrap_or_else(|e| panic!("seed {seed}: {e:?}"));
        check_path(&space, &w, &p.waypoints, o.resolution).unwrap();
        check_path(&space, &w, &p.raw_path, o.resolution).unwrap();
        let unverified = PlannerOptions {
            verify_subdivision: 0,
            ..o.clone()
        };
        let q = plan(&space, &w, &s, Goal::Configuration(g.to_vec()), &unverified).unwrap();
        if check_path(&space, &w, &q.path, fine(&unverified)).is_err() {
            coarse_failures += 1;
        }
        if p.raw_path != q.raw_path {
            // Same seed, same search up to the first connection: the verified run found that
            // raw path invalid at the fine resolution, cut it out and searched on.
            assert!(check_path(&space, &w, &q.raw_path, fine(&o)).is_err());
            check_path(&space, &w, &p.raw_path, fine(&o)).unwrap();
            assert!(
                p.iterations > q.iterations,
                "seed {seed}: {} vs {}",
                p.iterations,
                q.iterations
            );
            cuts += 1;
        }
    }
    // Without verification the coarse planner does return paths through the thin walls, and
    // the verified runs did exercise the cut-and-continue path.
    assert!(coarse_failures > 0 && cuts > 0, "{coarse_failures} {cuts}");
}

#[test]
fn same_seed_same_path_different_seed_different_path() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let run = |seed| {
        let o = PlannerOptions { seed, ..opts() };
        plan(
            &space,
            &w,
            &[0.1, 0.1],
            Goal::Configuration(vec![0.9, 0.1]),
            &o,
        )
        .unwrap()
    };
    let (a, b) = (run(7), run(7));
    let bits =
        |p: &birrt::Plan| -> Vec<u64> { p.path.iter().flatten().map(|x| x.to_bits()).collect() };
    let raw_bits = |p: &birrt::Plan| -> Vec<u64> {
        p.raw_path.iter().flatten().map(|x| x.to_bits()).collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(raw_bits(&a), raw_bits(&b));
    assert_eq!(
        (a.iterations, a.tree_sizes, a.validity_checks),
        (b.iterations, b.tree_sizes, b.validity_checks)
    );
    let others: Vec<_> = (0..5).map(|s| raw_bits(&run(s))).collect();
    assert!(others.iter().any(|o| *o != raw_bits(&a)));
}

#[test]
fn shortcutting_never_lengthens() {
    let space = PointWorld::space();
    let w = PointWorld::new(vec![
        Rect::new(0.2, 0.0, 0.25, 0.7),
        Rect::new(0.4, 0.3, 0.45, 1.0),
        Rect::new(0.6, 0.0, 0.65, 0.7),
        Rect::new(0.8, 0.3, 0.85, 1.0),
    ]);
    let mut shortened = 0;
    for seed in 0..30 {
        for shortcut_iterations in [0, 5, 50] {
            let o = PlannerOptions {
                seed,
                shortcut_iterations,
                ..opts()
            };
            let p = plan(
                &space,
                &w,
                &[0.05, 0.05],
                Goal::Configuration(vec![0.95, 0.95]),
                &o,
            )
            .unwrap();
            let wl = birrt::path_length(&space, &p.waypoints);
            assert!(
                wl <= p.raw_length * (1.0 + 1e-12),
                "seed {seed}: {wl} > {}",
                p.raw_length
            );
            assert!(p.length <= p.raw_length * (1.0 + 1e-12));
            // A full shortcut adds at most one vertex net, a partial one two; the tightening
            // band has at most about 12 edges more than the path it starts from.
            let most = p.raw_path.len() + 2 * shortcut_iterations * o.shortcut_passes + 16;
            assert!(p.waypoints.len() <= most, "{} > {most}", p.waypoints.len());
            if wl < 0.95 * p.raw_length {
                shortened += 1;
            }
        }
    }
    assert!(
        shortened > 30,
        "shortcutting shortened only {shortened} of 90 paths by 5 %"
    );
}

#[test]
fn start_in_collision_is_named() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let e = plan(
        &space,
        &w,
        &[0.5, 0.5],
        Goal::Configuration(vec![0.9, 0.1]),
        &opts(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        Error::StartInCollision {
            reason: Some("point vs wall 0".into())
        }
    );
    assert!(e.to_string().contains("point vs wall 0"), "{e}");
    assert!(w.calls() <= 2);
    let arm = PlanarArm::three_link();
    let e = plan(
        &arm.space(),
        &arm,
        &[0.0; 3],
        Goal::Configuration(vec![1.2, 0.0, 0.0]),
        &opts(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        Error::StartInCollision {
            reason: Some("link1 vs box0".into())
        }
    );
}

#[test]
fn goal_in_collision_and_no_valid_goal() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.5, 0.5]),
        &opts(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        Error::GoalInCollision {
            reason: Some("point vs wall 0".into())
        }
    );
    let set = Goal::Set {
        initial: vec![vec![0.5, 0.5], vec![0.46, 0.1]],
        sampler: None,
    };
    let e = plan(&space, &w, &[0.1, 0.1], set, &opts()).unwrap_err();
    assert_eq!(
        e,
        Error::NoValidGoal {
            candidates: 2,
            draws: 0,
            reason: Some("point vs wall 0".into())
        }
    );
    // A sampler that only proposes configurations inside the wall: gives up after max_goal_draws.
    let bad = RectSampler::new(Rect::new(0.46, 0.1, 0.54, 0.7), 0.3);
    let o = PlannerOptions {
        max_goal_draws: 25,
        ..opts()
    };
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Set {
            initial: vec![],
            sampler: Some(&bad),
        },
        &o,
    )
    .unwrap_err();
    match e {
        Error::NoValidGoal {
            candidates: 0,
            draws: 25,
            reason: Some(r),
        } => assert_eq!(r, "point vs wall 0"),
        e => panic!("{e:?}"),
    }
}

/// Four walls round the square (0.65..0.9)²: a goal inside cannot be reached.
fn closed_room() -> Vec<Rect> {
    vec![
        Rect::new(0.6, 0.6, 0.95, 0.65),
        Rect::new(0.6, 0.9, 0.95, 0.95),
        Rect::new(0.6, 0.6, 0.65, 0.95),
        Rect::new(0.9, 0.6, 0.95, 0.95),
    ]
}

#[test]
fn unreachable_goal_exhausts_the_budget_quickly() {
    // The goal is valid but inside a closed room.
    let room = closed_room();
    let w = PointWorld::new(room);
    let space = PointWorld::space();
    let o = PlannerOptions {
        max_iterations: 300,
        ..opts()
    };
    let t = std::time::Instant::now();
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.77, 0.77]),
        &o,
    )
    .unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(5));
    match e {
        Error::BudgetExhausted {
            limit: Limit::Iterations,
            iterations: 300,
            start_tree,
            goal_tree,
            goal_roots: 1,
        } => {
            assert!(start_tree > 10 && goal_tree > 1, "{start_tree} {goal_tree}");
        }
        e => panic!("{e:?}"),
    }
    let o = PlannerOptions {
        max_nodes: 50,
        ..opts()
    };
    match plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.77, 0.77]),
        &o,
    )
    .unwrap_err()
    {
        Error::BudgetExhausted {
            limit: Limit::Nodes,
            start_tree,
            goal_tree,
            ..
        } => {
            assert_eq!(start_tree + goal_tree, 50)
        }
        e => panic!("{e:?}"),
    }
    let o = PlannerOptions {
        max_time: Some(Duration::from_millis(20)),
        max_iterations: usize::MAX,
        ..opts()
    };
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.77, 0.77]),
        &o,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::BudgetExhausted {
                limit: Limit::Time | Limit::Nodes,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("start tree"), "{e}");
}

#[test]
fn a_stop_requested_from_another_thread_ends_the_search() {
    // the closed room: without the stop the search would run its whole budget
    let room = closed_room();
    let w = PointWorld::new(room);
    let space = PointWorld::space();
    let stop = Stop::new();
    let o = PlannerOptions {
        max_iterations: usize::MAX,
        max_nodes: usize::MAX >> 33,
        stop: Some(stop.clone()),
        ..opts()
    };
    let e = std::thread::scope(|s| {
        let search = s.spawn(|| {
            plan(
                &space,
                &w,
                &[0.1, 0.1],
                Goal::Configuration(vec![0.77, 0.77]),
                &o,
            )
        });
        std::thread::sleep(Duration::from_millis(30));
        stop.request();
        search.join().unwrap().unwrap_err()
    });
    assert!(
        matches!(
            e,
            Error::BudgetExhausted {
                limit: Limit::Stopped,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("stop request"), "{e}");
    // a found path is no answer once the stop is requested, and a stop never
    // requested changes nothing: the same seed gives the same path
    let free = PointWorld::new(vec![Rect::new(0.4, 0.0, 0.6, 0.7)]);
    let goal = || Goal::Configuration(vec![0.9, 0.1]);
    let unstopped = PlannerOptions {
        stop: Some(Stop::new()),
        ..opts()
    };
    let a = plan(&space, &free, &[0.1, 0.1], goal(), &opts()).unwrap();
    let b = plan(&space, &free, &[0.1, 0.1], goal(), &unstopped).unwrap();
    assert_eq!(a.path, b.path);
    let stopped = Stop::new();
    stopped.request();
    let o = PlannerOptions {
        stop: Some(stopped),
        ..opts()
    };
    assert!(matches!(
        plan(&space, &free, &[0.1, 0.1], goal(), &o),
        Err(Error::BudgetExhausted {
            limit: Limit::Stopped,
            ..
        })
    ));
}

#[test]
fn goal_set_with_several_roots_and_a_sampler() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    // Several valid roots: the path ends exactly at one of them, the one goal_index names.
    let initial = vec![
        vec![0.9, 0.1],
        vec![0.7, 0.3],
        vec![0.5, 0.5],
        vec![0.95, 0.6],
    ];
    for seed in 0..10 {
        let o = PlannerOptions { seed, ..opts() };
        let p = plan(
            &space,
            &w,
            &[0.1, 0.1],
            Goal::Set {
                initial: initial.clone(),
                sampler: None,
            },
            &o,
        )
        .unwrap();
        assert_ne!(p.goal_index, 2, "root in collision used");
        assert_eq!(p.path.last().unwrap(), &initial[p.goal_index]);
        assert_eq!(p.goal, initial[p.goal_index]);
        assert_eq!(p.goal_roots, 3);
        check_path(&space, &w, &p.path, fine(&o)).unwrap();
    }
    // Initial roots unreachable (inside a room) or invalid; only the sampler's goals can be reached.
    let room = vec![
        Rect::new(0.0, 0.6, 0.35, 0.65),
        Rect::new(0.0, 0.9, 0.35, 0.95),
        Rect::new(0.3, 0.6, 0.35, 0.95),
        Rect::new(0.0, 0.6, 0.05, 0.95),
    ];
    let mut walls = room;
    walls.push(Rect::new(0.45, 0.0, 0.55, 0.8));
    let w = PointWorld::new(walls);
    let sampler = RectSampler::new(Rect::new(0.85, 0.05, 0.95, 0.95), 0.5);
    for seed in 0..10 {
        let o = PlannerOptions {
            seed,
            goal_sample_probability: 0.2,
            ..opts()
        };
        let initial = vec![vec![0.2, 0.75], vec![0.5, 0.5]];
        let p = plan(
            &space,
            &w,
            &[0.1, 0.1],
            Goal::Set {
                initial,
                sampler: Some(&sampler),
            },
            &o,
        )
        .unwrap();
        assert!(
            p.goal_index >= 2,
            "seed {seed}: reached initial goal {}",
            p.goal_index
        );
        assert!(p.goal_roots >= 2);
        let g = p.path.last().unwrap();
        assert!(
            (0.85..=0.95).contains(&g[0]) && (0.05..=0.95).contains(&g[1]),
            "{g:?}"
        );
        check_path(&space, &w, &p.path, fine(&o)).unwrap();
    }
    // A sampler alone (no initial goals) works too.
    let o = opts();
    let p = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Set {
            initial: vec![],
            sampler: Some(&sampler),
        },
        &o,
    )
    .unwrap();
    assert!(p.goal[0] >= 0.85);
}

#[test]
fn bad_input_gives_clear_errors() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let cfg = |q: Vec<f64>| Goal::Configuration(q);
    let o = opts();
    let e = plan(&space, &w, &[1.1, 0.1], cfg(vec![0.9, 0.1]), &o).unwrap_err();
    assert_eq!(
        e,
        Error::StartOutOfLimits {
            joint: 0,
            value: 1.1,
            lower: 0.0,
            upper: 1.0
        }
    );
    assert!(e.to_string().contains("joint 0 = 1.1"), "{e}");
    let e = plan(&space, &w, &[0.1, 0.1], cfg(vec![0.9, -0.1]), &o).unwrap_err();
    assert_eq!(
        e,
        Error::GoalOutOfLimits {
            index: 0,
            joint: 1,
            value: -0.1,
            lower: 0.0,
            upper: 1.0
        }
    );
    let set = Goal::Set {
        initial: vec![vec![0.9, 0.1], vec![0.9, 2.0]],
        sampler: None,
    };
    assert!(matches!(
        plan(&space, &w, &[0.1, 0.1], set, &o),
        Err(Error::GoalOutOfLimits {
            index: 1,
            joint: 1,
            ..
        })
    ));
    let e = plan(&space, &w, &[f64::NAN, 0.1], cfg(vec![0.9, 0.1]), &o).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidInput(m) if m.contains("start") && m.contains("NaN")),
        "{e}"
    );
    let e = plan(&space, &w, &[0.1, 0.1], cfg(vec![0.9, f64::INFINITY]), &o).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidInput(m) if m.contains("goal 0")),
        "{e}"
    );
    let e = plan(&space, &w, &[0.1, 0.1, 0.1], cfg(vec![0.9, 0.1]), &o).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidInput(m) if m.contains("3 values")),
        "{e}"
    );
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Set {
            initial: vec![],
            sampler: None,
        },
        &o,
    )
    .unwrap_err();
    assert_eq!(e, Error::EmptyGoalSet);
    for bad in [
        PlannerOptions {
            step: 0.0,
            ..opts()
        },
        PlannerOptions {
            step: f64::NAN,
            ..opts()
        },
        PlannerOptions {
            resolution: -1.0,
            ..opts()
        },
        PlannerOptions {
            resample_step: Some(0.0),
            ..opts()
        },
        PlannerOptions {
            goal_sample_probability: 1.5,
            ..opts()
        },
        PlannerOptions {
            max_nodes: 1,
            ..opts()
        },
    ] {
        let e = plan(&space, &w, &[0.1, 0.1], cfg(vec![0.9, 0.1]), &bad).unwrap_err();
        assert!(matches!(e, Error::InvalidOptions(_)), "{e:?}");
    }
    let e = plan(
        &space,
        &w,
        &[0.1, 0.1],
        cfg(vec![0.9, 0.1]),
        &PlannerOptions {
            step: 0.0,
            ..opts()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("step"), "{e}");
    assert!(
        matches!(Space::new(vec![0.0, 1.0], vec![1.0, 1.0]), Err(Error::InvalidSpace(m)) if m.contains("joint 1"))
    );
    assert!(matches!(
        Space::new(vec![], vec![]),
        Err(Error::InvalidSpace(_))
    ));
    assert!(matches!(
        Space::new(vec![0.0], vec![f64::NAN]),
        Err(Error::InvalidSpace(_))
    ));
    assert!(matches!(
        Space::with_weights(vec![0.0], vec![1.0], vec![0.0]),
        Err(Error::InvalidSpace(_))
    ));
    assert!(matches!(
        Space::new(vec![0.0], vec![1.0, 2.0]),
        Err(Error::InvalidSpace(_))
    ));
    let broken = Space {
        lower: vec![0.0, 0.0],
        upper: vec![1.0, -1.0],
        weights: vec![1.0, 1.0],
    };
    assert!(matches!(
        plan(&broken, &w, &[0.1, 0.1], cfg(vec![0.9, 0.1]), &o),
        Err(Error::InvalidSpace(_))
    ));
    let r = check_path(&broken, &w, &[vec![0.1, 0.1]], 0.01);
    assert!(matches!(r, Err((0, t)) if t.is_nan()), "{r:?}");
    let r = check_path(&space, &w, &[vec![0.1, 0.1], vec![0.2, 0.1]], 0.0);
    assert!(matches!(r, Err((0, t)) if t.is_nan()), "{r:?}");
    assert_eq!(
        check_path(&space, &w, &[vec![0.1, 0.1], vec![1.2, 0.1]], 0.01),
        Err((0, 1.0))
    );
}

#[test]
fn trivial_and_direct_problems() {
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    // Start equals goal.
    let p = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.1, 0.1]),
        &opts(),
    )
    .unwrap();
    assert_eq!(p.path, vec![vec![0.1, 0.1], vec![0.1, 0.1]]);
    assert_eq!((p.steps, p.length), (0, 0.0));
    // Free straight line: solved without growing trees; resampled at the step.
    let o = opts();
    let p = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.1, 0.9]),
        &o,
    )
    .unwrap();
    assert_eq!(p.iterations, 0);
    assert_eq!(p.raw_path.len(), 2);
    let n = (0.8 / (o.step * space.extent())).ceil() as usize;
    assert_eq!(p.steps, n);
    assert_eq!(p.path.len(), n + 1);
    assert!((p.length - 0.8).abs() < 1e-12);
    // Without the direct try the trees are grown.
    let p = plan(
        &space,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.1, 0.9]),
        &PlannerOptions {
            try_direct: false,
            ..o
        },
    )
    .unwrap();
    assert!(p.iterations > 0);
    assert!(
        (p.length - 0.8).abs() < 1e-9,
        "shortcut to the straight line: {}",
        p.length
    );
}

#[test]
fn weighted_metric_changes_the_extent_and_distances() {
    let s = Space::with_weights(vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.5]).unwrap();
    assert!((s.extent() - (4.0f64 + 1.0).sqrt()).abs() < 1e-15);
    assert!((s.distance(&[0.0, 0.0], &[1.0, 1.0]) - (4.0f64 + 0.25).sqrt()).abs() < 1e-15);
    let w = PointWorld::new(vec![Rect::new(0.45, 0.0, 0.55, 0.8)]);
    let sp = Space::with_weights(vec![0.0, 0.0], vec![1.0, 1.0], vec![1.0, 3.0]).unwrap();
    let o = opts();
    let p = plan(
        &sp,
        &w,
        &[0.1, 0.1],
        Goal::Configuration(vec![0.9, 0.1]),
        &o,
    )
    .unwrap();
    check_path(&sp, &w, &p.path, fine(&o)).unwrap();
    assert!((p.length - birrt::path_length(&sp, &p.path)).abs() < 1e-12);
}

#[test]
fn closures_as_goal_samplers_and_references_as_validity() {
    use rand::Rng;
    let space = PointWorld::space();
    let w = PointWorld::wall_with_gap();
    let sampler = |rng: &mut dyn rand::RngCore, out: &mut [f64]| {
        out[0] = rng.random_range(0.8..0.9);
        out[1] = rng.random_range(0.1..0.2);
        true
    };
    let o = opts();
    let p = plan(
        &space,
        &&w,
        &[0.1, 0.1],
        Goal::Set {
            initial: vec![],
            sampler: Some(&sampler),
        },
        &o,
    )
    .unwrap();
    let g = &p.goal;
    assert!(
        (0.8..0.9).contains(&g[0]) && (0.1..0.2).contains(&g[1]),
        "{g:?}"
    );
    assert!(
        p.goal_index < p.goal_roots,
        "sampled goals are numbered from 0 when none are given"
    );
    check_path(&space, &w, &p.path, fine(&o)).unwrap();
    let dbg = format!(
        "{:?}",
        Goal::Set {
            initial: vec![vec![0.5]],
            sampler: Some(&sampler)
        }
    );
    assert!(dbg.contains("dyn GoalSampler"), "{dbg}");
}
