//! The planner on the embedded Panda with the collision world of `goalgrasp-kinematics`, in
//! the OMPL peer benchmark's table-and-wall scene.

mod common;

use birrt::{check_path, plan, straight_line, Error, Goal, IkGoal, PlannerOptions, Space};
use common::panda;

#[test]
fn panda_plans_around_the_wall_and_paths_pass_a_finer_check() {
    let m = panda::model();
    let w = panda::world(m.clone());
    let space = Space::from_model(&m).unwrap();
    let o = PlannerOptions::default();
    for (k, (s, g)) in panda::problems(&m, &w, 8, 1).into_iter().enumerate() {
        // The straight line is blocked (at a fine resolution: ~1 mrad between checks).
        assert!(matches!(
            straight_line(&space, &w, &s, &g, 1e-4),
            Err(Error::SegmentBlocked {
                reason: Some(_),
                ..
            })
        ));
        let o = PlannerOptions {
            seed: k as u64,
            ..o.clone()
        };
        let p = plan(&space, &w, &s, Goal::Configuration(g.clone()), &o)
            .unwrap_or_else(|e| panic!("problem {k}: {e}"));
        assert_eq!(p.path.first().unwrap(), &s);
        assert_eq!(p.path.last().unwrap(), &g);
        check_path(&space, &w, &p.path, o.resolution / 4.0)
            .unwrap_or_else(|e| panic!("problem {k}: {e:?}"));
        check_path(&space, &w, &p.waypoints, o.resolution).unwrap();
    }
}

#[test]
fn panda_reaches_an_ik_goal_pose_and_names_contacts() {
    let m = panda::model();
    let w = panda::world(m.clone());
    let space = Space::from_model(&m).unwrap();
    let (s, g) = panda::problems(&m, &w, 1, 5).remove(0);
    let mut kd = m.data();
    let target = m.fk(&mut kd, &g).unwrap();
    let ik = IkGoal::new(&m, &target).unwrap();
    let o = PlannerOptions {
        seed: 3,
        ..Default::default()
    };
    let p = plan(
        &space,
        &w,
        &s,
        Goal::Set {
            initial: vec![],
            sampler: Some(&ik),
        },
        &o,
    )
    .unwrap();
    let reached = m.fk(&mut kd, p.path.last().unwrap()).unwrap();
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-4);
    assert!(reached.rotation.angle_to(&target.rotation) < 1e-3);
    assert!(p.goal_roots >= 1 && p.goal_index < p.goal_roots);
    check_path(&space, &w, &p.path, o.resolution / 4.0).unwrap();
    // Same seed, same plan, with IK in the loop.
    let q = plan(
        &space,
        &w,
        &s,
        Goal::Set {
            initial: vec![],
            sampler: Some(&ik),
        },
        &o,
    )
    .unwrap();
    assert_eq!(p.path, q.path);

    // A start in the table or the wall: the error names the pair.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
    let mut scratch = birrt::Validity::scratch(&w);
    let mut bad = vec![0.0; 7];
    let expected = loop {
        space.sample_uniform(&mut rng, &mut bad);
        if let Some(r) = birrt::Validity::explain(&w, &mut scratch, &bad) {
            if r.ends_with("vs table") || r.ends_with("vs wall") {
                break r;
            }
        }
    };
    let e = plan(&space, &w, &bad, Goal::Configuration(g.clone()), &o).unwrap_err();
    assert_eq!(
        e,
        Error::StartInCollision {
            reason: Some(expected.clone())
        }
    );
    assert!(e.to_string().contains(&expected), "{e}");
    // A goal pose out of reach: no valid goal, quickly.
    let far = nalgebra::Isometry3::translation(3.0, 0.0, 0.5);
    let ik = IkGoal::new(&m, &far).unwrap();
    let o = PlannerOptions {
        max_goal_draws: 20,
        ..o
    };
    let e = plan(
        &space,
        &w,
        &s,
        Goal::Set {
            initial: vec![],
            sampler: Some(&ik),
        },
        &o,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::NoValidGoal {
                candidates: 0,
                draws: 20,
                reason: None
            }
        ),
        "{e:?}"
    );
}

/// The smoothing before issue 17: one pass of 20 full random shortcuts and the deterministic
/// pass, no clearance, no tightening.
fn old_smoothing() -> PlannerOptions {
    PlannerOptions {
        shortcut_iterations: 20,
        shortcut_passes: 1,
        partial_shortcuts: 0.0,
        clearance: 0.0,
        tighten_sweeps: 0,
        ..Default::default()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn panda_paths_are_short_valid_and_reproducible() {
    let m = panda::model();
    let w = panda::world(m.clone());
    let space = Space::from_model(&m).unwrap();
    let (mut new, mut old) = (vec![], vec![]);
    for (k, (s, g)) in panda::problems(&m, &w, 16, 1).into_iter().enumerate() {
        let o = PlannerOptions {
            seed: k as u64,
            ..Default::default()
        };
        let p = plan(&space, &w, &s, Goal::Configuration(g.clone()), &o).unwrap();
        check_path(&space, &w, &p.path, o.resolution / 4.0)
            .unwrap_or_else(|e| panic!("problem {k}: {e:?}"));
        check_path(&space, &w, &p.waypoints, o.resolution).unwrap();
        assert!(p.length <= p.raw_length * (1.0 + 1e-12), "problem {k}");
        assert!(birrt::path_length(&space, &p.waypoints) <= p.raw_length * (1.0 + 1e-12));
        if k < 4 {
            let q = plan(&space, &w, &s, Goal::Configuration(g.clone()), &o).unwrap();
            assert_eq!(p.path, q.path, "problem {k}: not reproducible");
        }
        new.push(p.length);
        let o = PlannerOptions {
            seed: k as u64,
            ..old_smoothing()
        };
        old.push(
            plan(&space, &w, &s, Goal::Configuration(g), &o)
                .unwrap()
                .length,
        );
    }
    let (new, old) = (median(new), median(old));
    eprintln!("median joint path length: {new:.3} rad (old smoothing {old:.3})");
    // The bound sits between the two medians on these 16 problems (the peer's OMPL
    // RRTConnect + simplifySolution gives a median of 6.5 rad on the bench's 50).
    assert!(old > BOUND, "the old smoothing now meets the bound: {old}");
    assert!(new < BOUND, "median length {new} rad, bound {BOUND}");
}

/// Between the medians of the new (5.84 rad) and the old (6.35 rad) smoothing on these problems.
const BOUND: f64 = 6.1;
