//! The IK sampler and situated manipulability on the embedded and the
//! example-robot-data Panda, with a table.
mod common;
use common::*;
use kinematics::{CollisionOptions, CollisionWorld, Geometry, Model, Obstacle, SamplerOptions};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;

fn table() -> Obstacle {
    Obstacle {
        name: "table".into(),
        pose: Isometry3::translation(0.6, 0.0, -0.025),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.4, 0.6, 0.025),
        },
    }
}

fn embedded_world() -> CollisionWorld {
    let urdf = std::fs::read_to_string(repo("assets/robots/panda_arm.urdf")).unwrap();
    let srdf = std::fs::read_to_string(repo("assets/robots/panda_arm.srdf")).unwrap();
    let m = Arc::new(Model::from_urdf_str(&urdf, "panda_link0", "panda_hand_tcp").unwrap());
    let mut w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    w
}

fn erd_world() -> CollisionWorld {
    let m = Arc::new(panda());
    let srdf = std::fs::read_to_string(shared(
        "robots/example-robot-data/robots/panda_description/srdf/panda.srdf",
    ))
    .unwrap();
    let mut w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    w
}

/// Hand pointing down at (x, y, z).
fn top_down(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    )
}

#[test]
fn solutions_are_valid_distinct_and_spread() {
    let w = embedded_world();
    let m = w.model().clone();
    let pose = top_down(0.5, 0.0, 0.2);
    let set = w
        .ik_solutions(&pose, &SamplerOptions::default(), 1)
        .unwrap();
    assert!(set.len() >= 30, "only {} solutions", set.len());
    let mut d = m.data();
    let mut cd = w.data();
    for q in &set.solutions {
        assert!(m.within_limits(q, 0.0));
        let p = m.fk(&mut d, q).unwrap();
        assert!((p.translation.vector - pose.translation.vector).norm() < 1e-5);
        assert!(p.rotation.angle_to(&pose.rotation) < 1e-4);
        assert!(w.check(&mut cd, q).is_none());
    }
    // uniform in the free (last) joint over the feasible range: no gap wider than
    // two and a half strata (100 strata over the joint's range)
    let mut q7: Vec<f64> = set.solutions.iter().map(|q| q[6]).collect();
    q7.sort_by(f64::total_cmp);
    let width = (m.joints[6].upper - m.joints[6].lower) / 100.0;
    let gap = q7.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap < 2.5 * width, "gap {gap} vs stratum {width}");
    assert!(q7[q7.len() - 1] - q7[0] > 1.0);
    for (i, a) in set.solutions.iter().enumerate() {
        for b in &set.solutions[i + 1..] {
            assert!(a.iter().zip(b).any(|(x, y)| (x - y).abs() >= 1e-3));
        }
    }
    assert!(
        (set.mean_manipulability() - set.manipulability.iter().sum::<f64>() / set.len() as f64)
            .abs()
            < 1e-15
    );
}

#[test]
fn same_seed_same_set_with_one_or_many_threads() {
    let w = embedded_world();
    let pose = top_down(0.45, 0.15, 0.15);
    let opts = SamplerOptions::default();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| w.ik_solutions(&pose, &opts, 9).unwrap());
    let many = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap()
        .install(|| w.ik_solutions(&pose, &opts, 9).unwrap());
    assert_eq!(one, many);
    let other = w.ik_solutions(&pose, &opts, 10).unwrap();
    assert_ne!(one.solutions, other.solutions);
    // the batch form equals pose-by-pose calls with the batch's seeds
    let poses = [pose, top_down(0.5, -0.1, 0.1)];
    let batch = w.ik_solutions_batch(&poses, &opts, 3).unwrap();
    for (i, p) in poses.iter().enumerate() {
        assert_eq!(
            batch[i],
            w.ik_solutions(p, &opts, kinematics::pose_seed(3, i))
                .unwrap()
        );
    }
}

fn middle_beats_edge(w: &CollisionWorld) {
    let opts = SamplerOptions::default();
    let middle = w
        .situated_manipulability(&top_down(0.5, 0.0, 0.25), &opts, 5)
        .unwrap();
    // near the edge of reach: far out and low
    let edge = w
        .situated_manipulability(&top_down(0.8, 0.0, 0.05), &opts, 5)
        .unwrap();
    assert!(middle.count > 0 && edge.count > 0, "{middle:?} {edge:?}");
    assert!(middle.m_g > edge.m_g, "middle {middle:?} edge {edge:?}");
}

#[test]
fn m_g_is_larger_mid_workspace_than_near_the_edge_embedded() {
    middle_beats_edge(&embedded_world());
}

#[test]
fn m_g_is_larger_mid_workspace_than_near_the_edge_example_robot_data() {
    middle_beats_edge(&erd_world());
}

#[test]
fn unreachable_and_bad_poses() {
    let w = embedded_world();
    let opts = SamplerOptions::default();
    let far = w.ik_solutions(&top_down(2.0, 0.0, 0.3), &opts, 1).unwrap();
    assert!(far.is_empty());
    assert!(far.attempts <= 1, "burned {} attempts", far.attempts);
    // inside the reach bound but not reachable with this orientation under the table
    let under = w
        .situated_manipulability(&top_down(0.5, 0.0, -0.2), &opts, 1)
        .unwrap();
    assert_eq!(under.count, 0);
    assert_eq!(under.m_g, 0.0);
    let nan = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(w.ik_solutions(&nan, &opts, 1).is_err());
    assert!(w
        .ik_solutions(
            &top_down(0.5, 0.0, 0.2),
            &SamplerOptions {
                solutions: 0,
                ..opts.clone()
            },
            1
        )
        .is_err());
    // an empty environment works too
    let bare = CollisionWorld::new(w.model().clone(), &CollisionOptions::default()).unwrap();
    assert!(
        bare.situated_manipulability(&top_down(0.5, 0.0, 0.2), &opts, 1)
            .unwrap()
            .count
            > 0
    );
}

#[test]
fn remembered_ik_equals_the_batch_in_every_world_and_skips_the_solves() {
    let opts = SamplerOptions::default();
    let poses = [top_down(0.45, 0.15, 0.15), top_down(0.5, -0.1, 0.1)];
    let bare = embedded_world();
    // the same arm with a post beside the poses: some solutions' elbows hit it
    let mut cluttered = embedded_world();
    cluttered
        .add_obstacle(Obstacle {
            name: "post".into(),
            pose: Isometry3::translation(0.3, 0.25, 0.3),
            geometry: Geometry::Box {
                half_extents: Vector3::new(0.05, 0.05, 0.3),
            },
        })
        .unwrap();
    let memo = kinematics::IkMemo::new();
    let mut rejected_by_the_post = 0;
    for (i, p) in poses.iter().enumerate() {
        for w in [&bare, &cluttered] {
            let want = w.ik_solutions_batch(&[*p], &opts, 7).unwrap().remove(0);
            let got = w.ik_solutions_remembered(p, &opts, 7, &memo).unwrap();
            assert_eq!(got, want, "pose {i}");
            // the bare world solved and remembered it; the cluttered one reused it
            assert_eq!(memo.len(), i + 1);
        }
        let free = bare.ik_solutions_remembered(p, &opts, 7, &memo).unwrap();
        let among = cluttered
            .ik_solutions_remembered(p, &opts, 7, &memo)
            .unwrap();
        rejected_by_the_post += free.len() - among.len();
    }
    assert!(rejected_by_the_post > 0, "the post rejects no solution");
    assert_eq!(memo.len(), poses.len());
    // other options are not served from it: they are solved as asked
    let fewer = SamplerOptions {
        solutions: 24,
        ..SamplerOptions::default()
    };
    let p = &poses[0];
    assert_eq!(
        bare.ik_solutions_remembered(p, &fewer, 7, &memo).unwrap(),
        bare.ik_solutions_batch(&[*p], &fewer, 7).unwrap().remove(0)
    );
    assert_eq!(memo.len(), poses.len());
}
