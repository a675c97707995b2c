//! Issue 5's proof list on the embedded Panda with a table: box grasps along
//! face normals closing on the smallest side, table and wall rejections, a box
//! too wide for the hand, an unreachable goal, ranking and determinism.
mod common;
use common::*;

use grasp_gen::{
    evaluate, generate, Candidate, Context, EvalOptions, GenerateOptions, Hand, Strategy,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn axis_of(v: &Vector3<f64>) -> Option<usize> {
    (0..3).find(|&k| v[k].abs() > 1.0 - 1e-6)
}

#[test]
fn box_grasps_approach_along_face_normals_and_close_on_the_smallest_side() {
    let hand = Hand::franka();
    let sq = cracker(); // 0.16 x 0.06 x 0.21: smallest side along y
    let c = generate(
        &hand,
        &sq,
        &GenerateOptions {
            tilt: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    let mut on_faces = [0usize; 3];
    for cand in &c {
        let r = cand.nominal.rotation;
        let z = r * Vector3::z();
        let x = r * Vector3::x();
        // samples in the flat part of a face: the approach is the inward face normal
        let p = cand.nominal.translation.vector - z * 0.02; // back on the surface
        let Some(k) = axis_of(&z) else { continue };
        assert!(
            (p[k].abs() - sq.scale[k]).abs() < 1e-3,
            "face sample on face {k}"
        );
        on_faces[k] += 1;
        assert!(z[k] * p[k] < 0.0, "approach points into the object");
        // x: the smallest side (y), or the next smallest (x) on the y faces
        let want = if k == 1 { 0 } else { 1 };
        assert_eq!(axis_of(&x), Some(want), "closing axis on face {k}");
        match cand.closure {
            Ok(cl) => {
                assert_ne!(k, 1, "0.16 m does not fit a 0.08 m hand");
                assert!((cl.width - 0.06).abs() < 2e-3, "width {}", cl.width);
            }
            Err(e) => {
                if k == 1 {
                    assert!(matches!(e, grasp_gen::CloseFailure::TooWide { .. }));
                }
            }
        }
    }
    assert!(on_faces.iter().all(|&n| n > 10), "{on_faces:?}");
    // the face-interior candidates on the x and z faces close (the rest are edges)
    let closes = c
        .iter()
        .filter(|c| {
            let z = c.nominal.rotation * Vector3::z();
            matches!(axis_of(&z), Some(0) | Some(2)) && c.width().is_some()
        })
        .count();
    assert!(closes * 10 >= (on_faces[0] + on_faces[2]) * 8, "{closes}");
}

/// A side grasp on the −x face (the robot's side) of the cracker box standing
/// on the table, TCP `h` above the table top.
fn side_grasp(hand: &Hand, h: f64) -> Candidate {
    let sq = cracker();
    // z = x_obj, x = y_obj, y = z × x = z_obj
    let rot = UnitQuaternion::from_basis_unchecked(&[Vector3::y(), Vector3::z(), Vector3::x()]);
    let pose = Isometry3::from_parts(Translation3::new(-0.08 + 0.02, 0.0, h - 0.106), rot);
    Candidate::from_pose(0, hand, &sq, &pose, 0.003)
}

#[test]
fn a_grasp_whose_palm_enters_the_table_is_rejected() {
    let hand = Hand::franka();
    let sq = cracker();
    let w = world(&[]);
    let obj = resting(0.5, 0.0, 0.105);
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: obj,
        object_goal: obj,
    };
    // palm half height 0.033: at 0.03 above the table its lower edge is below it,
    // while the fingers (half width 0.011) are not (nor is the arm asked: the
    // hand check comes first)
    let low = side_grasp(&hand, 0.03);
    assert!(low.width().is_some());
    let parts = hand.geometry(low.width().unwrap());
    let finger_bottom = (obj * low.object_to_tcp * parts[1].0).translation.z - 0.011;
    assert!(finger_bottom > 0.0);
    let set = evaluate(&[low], &hand, &sq, &ctx, &cracker_opts()).unwrap();
    assert!(set.is_empty());
    assert_eq!(set.rejected.hand_collision_goal, 1, "{}", set.summary());
    assert_eq!(set.rejected.obstacles_hit.get("table"), Some(&1));
    // the same grasp higher up is kept
    let high = side_grasp(&hand, 0.18);
    let set = evaluate(&[high], &hand, &sq, &ctx, &cracker_opts()).unwrap();
    assert_eq!(set.len(), 1, "{}", set.summary());
    // and no kept grasp of the full set puts a hand part below the table top
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let set = evaluate(&c, &hand, &sq, &ctx, &cracker_opts()).unwrap();
    assert!(set.len() > 20, "{}", set.summary());
    assert!(
        set.rejected
            .obstacles_hit
            .get("table")
            .copied()
            .unwrap_or(0)
            > 0
    );
    for g in &set.grasps {
        for (pose, geom) in hand.geometry(g.width) {
            let kinematics::Geometry::Box { half_extents: h } = geom else {
                unreachable!()
            };
            let world = obj * g.object_to_tcp * pose;
            for corner in 0..8 {
                let s = |b: usize| if corner >> b & 1 == 1 { 1.0 } else { -1.0 };
                let p = world * nalgebra::Point3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z);
                assert!(p.z > -1e-9, "grasp {} part below the table", g.index);
            }
        }
    }
}

#[test]
fn a_box_wider_than_the_hand_on_every_axis_has_no_grasp_and_says_why() {
    let hand = Hand::franka();
    let sq = boxy([0.1, 0.12, 0.15]);
    let w = world(&[]);
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: resting(0.5, 0.2, 0.075),
        object_goal: resting(0.5, -0.2, 0.075),
    };
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    assert!(c.len() > 300);
    let set = evaluate(&c, &hand, &sq, &ctx, &EvalOptions::default()).unwrap();
    assert!(set.is_empty());
    assert_eq!(set.rejected.aperture(), c.len());
    assert!(set.rejected.too_wide > c.len() / 2, "{}", set.summary());
    let narrowest = set.rejected.narrowest_too_wide.unwrap();
    assert!(narrowest > hand.max_aperture);
    let text = set.summary();
    assert!(text.contains("too wide"), "{text}");
    assert!(text.starts_with(&format!("0 of {} candidates kept", c.len())));
}

#[test]
fn a_goal_in_a_narrow_open_box_keeps_only_grasps_from_above() {
    let hand = Hand::franka();
    let sq = cracker();
    let (gx, gy) = (0.55, -0.15);
    let walls = open_box(gx, gy, [0.2, 0.14], 0.2);
    let goal_world = world(&walls);
    let start_world = world(&[]);
    let ctx = Context {
        start: &start_world,
        goal: &goal_world,
        object_start: resting(0.45, 0.25, 0.105),
        object_goal: resting(gx, gy, 0.105),
    };
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let set = evaluate(&c, &hand, &sq, &ctx, &cracker_opts()).unwrap();
    assert!(!set.is_empty(), "{}", set.summary());
    let wall_hits: usize = set
        .rejected
        .obstacles_hit
        .iter()
        .filter(|(k, _)| k.starts_with("wall"))
        .map(|(_, v)| v)
        .sum();
    assert!(wall_hits > 50, "{}", set.summary());
    for g in &set.grasps {
        let approach = ctx.object_goal.rotation * g.object_to_tcp.rotation * Vector3::z();
        assert!(
            approach.z < -0.5,
            "grasp {} approaches along {approach:?}",
            g.index
        );
    }
    // without the walls there are side grasps too
    let open = Context {
        goal: &start_world,
        ..ctx
    };
    let set = evaluate(&c, &hand, &sq, &open, &cracker_opts()).unwrap();
    let side = set
        .grasps
        .iter()
        .filter(|g| {
            (ctx.object_goal.rotation * g.object_to_tcp.rotation * Vector3::z())
                .z
                .abs()
                < 0.1
        })
        .count();
    assert!(side > 10, "{}", set.summary());
}

#[test]
fn an_unreachable_goal_gives_an_empty_set_with_counts() {
    let hand = Hand::franka();
    let sq = cracker();
    let w = world(&[]);
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: resting(0.5, 0.0, 0.105),
        object_goal: resting(1.6, 0.0, 0.105),
    };
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let set = evaluate(&c, &hand, &sq, &ctx, &cracker_opts()).unwrap();
    assert!(set.is_empty());
    assert!(set.rejected.no_ik_goal > 100, "{}", set.summary());
    assert_eq!(set.rejected.no_ik_start, 0);
    assert_eq!(set.rejected.total(), c.len());
}

#[test]
fn ranking_is_ordered_deterministic_and_solutions_reach_the_grasp() {
    let hand = Hand::franka();
    let sq = cracker();
    let w = world(&[]);
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: resting(0.45, 0.25, 0.105),
        object_goal: resting(0.55, -0.1, 0.105),
    };
    let c = generate(
        &hand,
        &sq,
        &GenerateOptions {
            spacing: 0.03,
            ..Default::default()
        },
    )
    .unwrap();
    let opts = cracker_opts();
    let set = evaluate(&c, &hand, &sq, &ctx, &opts).unwrap();
    assert!(set.len() > 10, "{}", set.summary());
    assert_eq!(set.len() + set.rejected.total(), c.len());
    for pair in set.grasps.windows(2) {
        assert!(pair[0].m_g_goal >= pair[1].m_g_goal);
    }
    // one thread gives the same result
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let single = pool.install(|| evaluate(&c, &hand, &sq, &ctx, &opts).unwrap());
    let key = |s: &grasp_gen::GraspSet| -> Vec<(usize, f64, f64, usize)> {
        s.grasps
            .iter()
            .map(|g| (g.index, g.m_g_goal, g.m_g_start, g.solutions_goal))
            .collect()
    };
    assert_eq!(key(&set), key(&single));
    // the other strategies are permutations of the same grasps
    let mut ids: Vec<usize> = set.grasps.iter().map(|g| g.index).collect();
    ids.sort_unstable();
    for strategy in [
        Strategy::MgStart,
        Strategy::MgMean,
        Strategy::Random(7),
        Strategy::Generated,
    ] {
        let s = evaluate(
            &c,
            &hand,
            &sq,
            &ctx,
            &EvalOptions {
                strategy,
                ..opts.clone()
            },
        )
        .unwrap();
        let mut other: Vec<usize> = s.grasps.iter().map(|g| g.index).collect();
        match strategy {
            Strategy::Generated => assert!(other.windows(2).all(|p| p[0] < p[1])),
            Strategy::MgStart => assert!(s
                .grasps
                .windows(2)
                .all(|p| p[0].m_g_start >= p[1].m_g_start)),
            Strategy::MgMean => assert!(s
                .grasps
                .windows(2)
                .all(|p| p[0].m_g_start + p[0].m_g_goal >= p[1].m_g_start + p[1].m_g_goal)),
            _ => {}
        }
        other.sort_unstable();
        assert_eq!(ids, other);
    }
    let r1 = evaluate(
        &c,
        &hand,
        &sq,
        &ctx,
        &EvalOptions {
            strategy: Strategy::Random(7),
            ..opts.clone()
        },
    )
    .unwrap();
    let r2 = evaluate(
        &c,
        &hand,
        &sq,
        &ctx,
        &EvalOptions {
            strategy: Strategy::Random(7),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(key(&r1), key(&r2));
    // IK solutions put the tool on the grasp, and the hand TCP on the object's grasp frame
    let m = w.model().clone();
    let mut d = m.data();
    let tcp_in_tool = hand.tcp_in_tool(&m).unwrap();
    for g in set.grasps.iter().take(5) {
        assert_eq!(g.solutions_goal, g.ik_goal.len());
        assert!((g.m_g_goal - g.ik_goal.mean_manipulability()).abs() < 1e-12);
        for (q, object, tool) in [
            (&g.ik_goal.solutions[0], ctx.object_goal, g.tool_goal),
            (&g.ik_start.solutions[0], ctx.object_start, g.tool_start),
        ] {
            let p = m.fk(&mut d, q).unwrap();
            assert!((p.translation.vector - tool.translation.vector).norm() < 1e-4);
            let tcp = p * tcp_in_tool;
            let want = object * g.object_to_tcp;
            assert!((tcp.translation.vector - want.translation.vector).norm() < 1e-4);
            assert!(tcp.rotation.angle_to(&want.rotation) < 1e-3);
        }
    }
}

#[test]
fn hand_tcp_in_the_tool_frame_of_the_embedded_chain() {
    let m = model();
    let f = Hand::franka().tcp_in_tool(&m).unwrap();
    assert!(f.translation.vector.norm() < 1e-12);
    // the hand's closing x is panda_hand's y, the fingers' sliding axis
    assert!((f.rotation * Vector3::x() - Vector3::y()).norm() < 1e-9);
    let s = Hand::schunk_sdh().tcp_in_tool(&m).unwrap();
    assert!((s.translation.vector - Vector3::new(0.0, 0.0, 0.21 - 0.1034)).norm() < 1e-9);
    assert!(s.rotation.angle() < 1e-9);
    // a link the chain does not carry on its last joint, or does not have
    for link in ["panda_link0", "panda_link3", "no_such_link"] {
        let hand = Hand {
            tip_link: link.into(),
            ..Hand::franka()
        };
        assert!(matches!(
            hand.tcp_in_tool(&m),
            Err(grasp_gen::Error::TipLinkNotInChain { .. })
        ));
    }
}

#[test]
fn the_three_finger_hand_grasps_a_wide_box() {
    let hand = Hand::schunk_sdh();
    let sq = boxy([0.12, 0.2, 0.1]);
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let ok: Vec<&Candidate> = c.iter().filter(|c| c.width().is_some()).collect();
    assert!(ok.len() > 20);
    for cand in ok {
        let w = cand.width().unwrap();
        assert!(w <= hand.max_aperture && w >= 0.1 - 2e-3, "{w}");
    }
}

/// The full validation keeps a subset of the paper's, and rejects a grasp for
/// its straight moves: under a shelf 18 cm above the box, the hand fits and has
/// IK at both ends, but a 25 cm lift is blocked; each such grasp is counted as
/// `no_lift_start`, and the result does not depend on the thread count.
#[test]
fn full_checks_reject_what_cannot_be_lifted_and_count_why() {
    use grasp_gen::{Checks, Reason};
    let hand = Hand::franka();
    let sq = common::boxy([0.06, 0.06, 0.12]);
    let start = common::resting(0.5, 0.2, 0.06);
    let goal = common::resting(0.55, -0.15, 0.06);
    let shelf = shelf_over_the_start();
    let world = common::world(&[shelf]);
    let cands = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let ctx = Context {
        start: &world,
        goal: &world,
        object_start: start,
        object_goal: goal,
    };
    let task = lift_task(&hand, &sq);
    let full_opts = EvalOptions {
        checks: Checks::Full(Box::new(task)),
        ..EvalOptions::default()
    };
    let paper = evaluate(&cands, &hand, &sq, &ctx, &EvalOptions::default()).unwrap();
    let full = evaluate(&cands, &hand, &sq, &ctx, &full_opts).unwrap();
    assert!(!paper.is_empty(), "{}", paper.rejected);
    let kept: std::collections::BTreeSet<usize> = paper.grasps.iter().map(|g| g.index).collect();
    assert!(full.grasps.iter().all(|g| kept.contains(&g.index)));
    let moves = [
        Reason::NoApproachStart,
        Reason::NoLiftStart,
        Reason::NoLoweringGoal,
        Reason::NoRetreatGoal,
    ];
    let by_moves: usize = moves.iter().map(|r| full.rejected.count(*r)).sum();
    assert_eq!(paper.len(), full.len() + by_moves, "{}", full.rejected);
    assert!(
        full.rejected.no_lift_start > 0,
        "{} kept by paper; {}",
        paper.len(),
        full.rejected
    );
    assert_eq!(full.rejected.total() + full.len(), cands.len());
    // one by one, the same reasons as the counts, none of them kept
    for r in Reason::ALL {
        let n = full.rejects.iter().filter(|x| x.reason == r).count();
        assert_eq!(n, full.rejected.count(r), "{r:?}");
    }
    let kept_full: std::collections::BTreeSet<usize> =
        full.grasps.iter().map(|g| g.index).collect();
    assert!(full
        .rejects
        .iter()
        .all(|x| !kept_full.contains(&x.index) && x.object_to_tcp == cands[x.index].object_to_tcp));
    let again = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| evaluate(&cands, &hand, &sq, &ctx, &full_opts).unwrap());
    assert_eq!(
        again.grasps.iter().map(|g| g.index).collect::<Vec<_>>(),
        full.grasps.iter().map(|g| g.index).collect::<Vec<_>>()
    );
    assert_eq!(again.rejected, full.rejected);
}

/// The same candidates evaluated first without and then with a shelf over the
/// start, the IK remembered from the first ([`EvalOptions::ik_memo`]): the
/// second evaluation equals one made from scratch, the full checks and the
/// holding check included, and the shelf does reject grasps.
#[test]
fn an_evaluation_from_remembered_ik_equals_one_from_scratch() {
    use grasp_gen::Checks;
    let hand = Hand::franka();
    let sq = common::boxy([0.06, 0.06, 0.12]);
    let start = common::resting(0.5, 0.2, 0.06);
    let goal = common::resting(0.55, -0.15, 0.06);
    let shelf = shelf_over_the_start();
    let (bare, shelved) = (common::world(&[]), common::world(&[shelf]));
    let cands = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    let task = lift_task(&hand, &sq);
    let plain = EvalOptions {
        checks: Checks::Full(Box::new(task)),
        ..EvalOptions::default()
    };
    let memo = std::sync::Arc::new(kinematics::IkMemo::new());
    let remembering = EvalOptions {
        ik_memo: Some(memo.clone()),
        ..plain.clone()
    };
    let ctx = |w| Context {
        start: w,
        goal: w,
        object_start: start,
        object_goal: goal,
    };
    let first = evaluate(&cands, &hand, &sq, &ctx(&bare), &remembering).unwrap();
    let held = memo.len();
    assert!(held > 0);
    let again = evaluate(&cands, &hand, &sq, &ctx(&shelved), &remembering).unwrap();
    assert_eq!(memo.len(), held, "the shelved world solved IK again");
    let scratch = evaluate(&cands, &hand, &sq, &ctx(&shelved), &plain).unwrap();
    assert_eq!(format!("{again:?}"), format!("{scratch:?}"));
    assert!(
        scratch.len() < first.len(),
        "the shelf rejects nothing: {} and {}",
        scratch.len(),
        first.len()
    );
}

/// The moves' task for a box `sq` held by `hand` on the embedded Panda, with a
/// 25 cm lift.
fn lift_task(hand: &Hand, sq: &sq_fit::Superquadric) -> grasp_gen::moves::Task {
    use grasp_gen::moves::{MoveOptions, Task};
    let shape = kinematics::Geometry::Box {
        half_extents: sq.scale,
    };
    Task {
        hand: hand.clone(),
        object: shape.clone(),
        surface: shape,
        touch_links: vec!["panda_hand".into(), "panda_hand_tcp".into()],
        finger_links: vec!["panda_leftfinger".into(), "panda_rightfinger".into()],
        moves: MoveOptions {
            lift: 0.25,
            ..MoveOptions::default()
        },
    }
}

/// A shelf 18 cm above the 12 cm box standing at (0.5, 0.2): too low for its
/// 25 cm lift.
fn shelf_over_the_start() -> kinematics::Obstacle {
    kinematics::Obstacle {
        name: "shelf".into(),
        pose: Isometry3::translation(0.5, 0.2, 0.121 + 0.18 + 0.005),
        geometry: kinematics::Geometry::Box {
            half_extents: Vector3::new(0.1, 0.1, 0.005),
        },
    }
}
