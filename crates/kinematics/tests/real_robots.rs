//! FK, Jacobian, manipulability and IK on the real example-robot-data Panda and UR5.
mod common;
use common::*;
use kinematics::{Error, IkOptions, Model, RobotDescription, Shape};
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn panda_loads_with_meshes_and_chain() {
    let d = panda_description();
    let m = d.chain("panda_link0", "panda_hand_tcp").unwrap();
    assert_eq!(m.dof(), 7);
    assert_eq!(
        m.joint_names(),
        [
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    // collision meshes resolved through package:// and read
    let link1 = d.links.iter().find(|l| l.name == "panda_link1").unwrap();
    match &link1.collisions[0].shape {
        Shape::Mesh {
            vertices,
            load_error,
            ..
        } => {
            assert!(load_error.is_none(), "{load_error:?}");
            assert!(vertices.as_ref().unwrap().len() > 10);
        }
        s => panic!("expected a mesh, got {s:?}"),
    }
    // fingers hang off the hand and are carried by the chain
    assert!(m.links.iter().any(|l| l.name == "panda_leftfinger"));
    let chains = d.movable_chains();
    assert!(
        chains
            .iter()
            .any(|(_, tip, n)| tip == "panda_hand_tcp" && *n == 7),
        "{chains:?}"
    );
}

#[test]
fn panda_manipulability_at_ready_matches_pinocchio() {
    let m = panda();
    let mut d = m.data();
    let q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let w = m.manipulability(&mut d, &q).unwrap();
    // value from Pinocchio (shared/peers/README.md)
    assert!((w - 0.080165).abs() < 5e-6, "{w}");
}

fn fd_check(m: &Model, seed: u64) {
    let mut d = m.data();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = vec![0.0; m.dof()];
    for _ in 0..200 {
        m.random_configuration(&mut rng, &mut q);
        let j = m.jacobian(&mut d, &q).unwrap().clone();
        let p0 = m.fk(&mut d, &q).unwrap();
        let h = 1e-7;
        for k in 0..m.dof() {
            let mut qp = q.clone();
            qp[k] += h;
            let p1 = m.fk(&mut d, &qp).unwrap();
            let dp = (p1.translation.vector - p0.translation.vector) / h;
            let dr = (p1.rotation * p0.rotation.inverse()).scaled_axis() / h;
            for r in 0..3 {
                assert!(
                    (dp[r] - j[(r, k)]).abs() < 1e-5,
                    "lin {r} {k}: {} vs {}",
                    dp[r],
                    j[(r, k)]
                );
                assert!((dr[r] - j[(r + 3, k)]).abs() < 1e-5, "ang {r} {k}");
            }
        }
    }
}

#[test]
fn panda_jacobian_matches_finite_differences() {
    fd_check(&panda(), 1);
}

#[test]
fn ur5_loads_and_jacobian_matches_finite_differences() {
    let dir = shared("robots/example-robot-data/robots/ur_description/urdf");
    let file = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|e| e == "urdf"))
        .unwrap();
    let d = RobotDescription::from_urdf_file(&file, &erd_roots()).unwrap();
    let m = d.chain("base_link", "tool0").unwrap();
    assert_eq!(m.dof(), 6);
    fd_check(&m, 2);
}

#[test]
fn panda_ik_round_trip_on_random_reachable_poses() {
    let m = panda();
    let mut d = m.data();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut q = vec![0.0; 7];
    let n = 2000;
    let mut solved = 0;
    for i in 0..n {
        m.random_configuration(&mut rng, &mut q);
        let target: Isometry3<f64> = m.fk(&mut d, &q).unwrap();
        let opts = IkOptions {
            seed: i as u64,
            ..IkOptions::default()
        };
        match m.ik(&mut d, &target, None, &opts) {
            Ok(sol) => {
                assert!(m.within_limits(&sol.q, 0.0));
                let reached = m.fk(&mut d, &sol.q).unwrap();
                assert!((reached.translation.vector - target.translation.vector).norm() < 1e-5);
                assert!(reached.rotation.angle_to(&target.rotation) < 1e-4);
                solved += 1;
            }
            Err(Error::IkNotReached { .. }) => {}
            Err(e) => panic!("{e}"),
        }
    }
    let rate = solved as f64 / n as f64;
    assert!(rate >= 0.995, "solve rate {rate}");
}

/// Local IK of poses whose solution has a joint at its limit, from a guess
/// 0.2 rad off: held at the limit (the active set) the other joints take up
/// the motion; clamped, the step crawls along the limit. Within the limits the
/// two are the same solve.
#[test]
fn panda_local_ik_holding_the_limits_converges_where_clamping_crawls() {
    let d = panda_description();
    let m = d.chain("panda_link0", "panda_hand_tcp").unwrap();
    let mut data = m.data();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let local = |hold: bool| IkOptions {
        max_iterations: 100,
        iterations_per_start: 100,
        stall_window: 10,
        restarts: false,
        hold_limits: hold,
        ..IkOptions::default()
    };
    let (mut held, mut clamped, mut n) = (0, 0, 0);
    let mut q = vec![0.0; 7];
    for k in 0..300 {
        m.random_configuration(&mut rng, &mut q);
        // one joint (of 2, 4, 6: the elbow-like ones) at a limit
        let j = [1, 3, 5][k % 3];
        let jt = &m.joints[j];
        q[j] = if k % 2 == 0 { jt.lower } else { jt.upper };
        let pose = m.fk(&mut data, &q).unwrap();
        let guess: Vec<f64> = q
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        let mut guess = guess;
        m.clamp(&mut guess);
        n += 1;
        for (hold, count) in [(true, &mut held), (false, &mut clamped)] {
            if let Ok(s) = m.ik(&mut data, &pose, Some(&guess), &local(hold)) {
                assert!(m.within_limits(&s.q, 0.0));
                assert_eq!(s.restarts, 0);
                *count += 1;
            }
        }
    }
    assert!(held as f64 >= 0.9 * n as f64, "held {held} of {n}");
    assert!(
        held > clamped + n / 10,
        "held {held}, clamped {clamped} of {n}"
    );
    // inside the limits: the same solve, bit for bit
    for _ in 0..50 {
        m.random_configuration(&mut rng, &mut q);
        let mid: Vec<f64> = m.joints.iter().map(|j| 0.5 * (j.lower + j.upper)).collect();
        let q: Vec<f64> = q.iter().zip(&mid).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
        let pose = m.fk(&mut data, &q).unwrap();
        let guess: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
        let a = m.ik(&mut data, &pose, Some(&guess), &local(true)).unwrap();
        let b = m.ik(&mut data, &pose, Some(&guess), &local(false)).unwrap();
        assert_eq!((a.q, a.iterations), (b.q, b.iterations));
    }
}
