//! The collision world on the embedded Panda (primitives) and the example-robot-data
//! Panda (STL meshes as convex hulls).
mod common;
use common::*;
use kinematics::{
    CollisionOptions, CollisionWorld, Error, Geometry, Model, Obstacle, PackageRoots,
    RobotDescription,
};
use nalgebra::{Isometry3, Vector3};
use serde_json::Value;
use std::sync::Arc;

fn embedded() -> (Arc<Model>, String) {
    let urdf = std::fs::read_to_string(repo("assets/robots/panda_arm.urdf")).unwrap();
    let srdf = std::fs::read_to_string(repo("assets/robots/panda_arm.srdf")).unwrap();
    (
        Arc::new(Model::from_urdf_str(&urdf, "panda_link0", "panda_hand_tcp").unwrap()),
        srdf,
    )
}

fn table() -> Obstacle {
    // table top at z = 0 in front of the robot, 5 cm thick
    Obstacle {
        name: "table".into(),
        pose: Isometry3::translation(0.6, 0.0, -0.025),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.4, 0.6, 0.025),
        },
    }
}

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

#[test]
fn home_pose_is_free_with_srdf_pairs_and_table() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    let mut d = w.data();
    assert_eq!(w.check(&mut d, &READY), None);
    assert!(w.is_free(&mut d, &READY));
}

#[test]
fn configuration_through_the_table_is_caught() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m.clone(),
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    let mut d = w.data();
    // the ready pose's hand pushed 5 cm below the table top, solved by IK
    let mut dk = m.data();
    let ready = m.fk(&mut dk, &READY).unwrap();
    let below = Isometry3::from_parts(
        nalgebra::Translation3::new(0.45, 0.0, -0.05),
        ready.rotation,
    );
    let q = m
        .ik(
            &mut dk,
            &below,
            Some(&READY),
            &kinematics::IkOptions::default(),
        )
        .unwrap()
        .q;
    let c = w.check(&mut d, &q).expect("through the table");
    assert_eq!(c.b, "table");
    assert!(!w.is_free(&mut d, &q));
    // the same pose with the table removed is free of the table
    let mut w2 = w.clone();
    assert_eq!(w2.remove_obstacle("table"), 1);
    assert!(w2.check(&mut d, &q).is_none_or(|c| c.b != "table"));
}

#[test]
fn segment_crossing_an_obstacle_is_caught_between_free_ends() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m.clone(),
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    // a thin post beside the robot, swept by joint 1
    let mut dk = m.data();
    let p = m.fk(&mut dk, &READY).unwrap();
    let post_xy =
        nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.0) * p.translation.vector;
    w.add_obstacle(Obstacle {
        name: "post".into(),
        pose: Isometry3::translation(post_xy.x, post_xy.y, 0.5),
        geometry: Geometry::Capsule {
            radius: 0.03,
            half_length: 0.5,
        },
    })
    .unwrap();
    let mut d = w.data();
    let mut a = READY;
    a[0] = -1.0;
    let mut b = READY;
    b[0] = 1.0;
    assert!(w.is_free(&mut d, &a) && w.is_free(&mut d, &b));
    let mut buf = Vec::new();
    let (t, c) = w
        .check_segment(&mut d, &a, &b, 0.01, &mut buf)
        .expect("the sweep hits the post");
    assert!(t > 0.0 && t < 1.0);
    assert_eq!(c.b, "post");
    // a segment that stays on one side is free
    let mut c2 = READY;
    c2[0] = -0.8;
    assert!(w.check_segment(&mut d, &a, &c2, 0.01, &mut buf).is_none());
}

#[test]
fn self_collision_agrees_with_coal_on_500_configurations() {
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(repo("tests/fixtures/coal_self_collision_panda_arm.json"))
            .unwrap(),
    )
    .unwrap();
    let (m, srdf) = embedded();
    let w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    let mut d = w.data();
    let mut disagree = Vec::new();
    let samples = v["samples"].as_array().unwrap();
    for (i, s) in samples.iter().enumerate() {
        let q: Vec<f64> = s["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let expected = s["in_collision"].as_bool().unwrap();
        let close = s["min_distance"].as_f64().is_some_and(|d| d < 1e-5);
        if w.is_free(&mut d, &q) == expected && !close {
            disagree.push(i);
        }
    }
    assert!(
        disagree.is_empty(),
        "{} of {} disagree: {:?}",
        disagree.len(),
        samples.len(),
        &disagree[..disagree.len().min(10)]
    );
}

#[test]
fn bimanual_self_collision_agrees_with_coal() {
    // Two chains of one URDF: each arm's chain carries the other arm at its neutral values,
    // so here we check the left arm's own pairs through a 14-joint view: the left chain with
    // the right arm held still is not what coal sampled; instead check via the left chain
    // only on samples whose colliding pairs are all within the left arm.
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(repo("tests/fixtures/coal_self_collision_bimanual.json")).unwrap(),
    )
    .unwrap();
    let urdf = std::fs::read_to_string(repo("assets/robots/bimanual.urdf")).unwrap();
    let srdf = std::fs::read_to_string(repo("assets/robots/bimanual.srdf")).unwrap();
    let desc = RobotDescription::from_urdf_str(&urdf, &PackageRoots::default()).unwrap();
    let m = Arc::new(desc.chain("torso", "left_panda_hand_tcp").unwrap());
    let w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    let mut d = w.data();
    let mut checked = 0;
    for s in v["samples"].as_array().unwrap() {
        let pairs = s["pairs"].as_array().unwrap();
        let left_only = pairs.iter().all(|p| {
            p[0].as_str().unwrap().starts_with("left_")
                && p[1].as_str().unwrap().starts_with("left_")
        });
        if !left_only || s["min_distance"].as_f64().is_some_and(|d| d < 1e-5) {
            continue;
        }
        let q: Vec<f64> = s["q"]
            .as_array()
            .unwrap()
            .iter()
            .take(7)
            .map(|x| x.as_f64().unwrap())
            .collect();
        let free = w.check(&mut d, &q);
        let left_hit = free
            .as_ref()
            .is_some_and(|c| c.a.starts_with("left_") && c.b.starts_with("left_"));
        if s["in_collision"].as_bool().unwrap() {
            assert!(
                left_hit || free.is_some(),
                "coal says {pairs:?}, we say free"
            );
        }
        checked += 1;
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn mesh_robot_uses_convex_hulls_and_ready_is_free() {
    let d = panda_description();
    let m = Arc::new(d.chain("panda_link0", "panda_hand_tcp").unwrap());
    let srdf = std::fs::read_to_string(shared(
        "robots/example-robot-data/robots/panda_description/srdf/panda.srdf",
    ))
    .unwrap();
    let w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    let mut cd = w.data();
    assert_eq!(w.check(&mut cd, &READY), None);
    // folded onto itself: the hand hits the base links
    let q = [0.0, 1.76, 0.0, -3.07, 0.0, 0.0, 0.0];
    assert!(w.check(&mut cd, &q).is_some());
}

#[test]
fn missing_mesh_is_an_error_naming_the_link() {
    let text = std::fs::read_to_string(shared(
        "robots/example-robot-data/robots/panda_description/urdf/panda.urdf",
    ))
    .unwrap();
    let d = RobotDescription::from_urdf_str(&text, &PackageRoots::default()).unwrap();
    let m = Arc::new(d.chain("panda_link0", "panda_hand_tcp").unwrap());
    match CollisionWorld::new(m, &CollisionOptions::default()).unwrap_err() {
        Error::Mesh { link, .. } => assert!(link.starts_with("panda_"), "{link}"),
        e => panic!("{e}"),
    }
}

#[test]
fn sampled_pairs_work_without_srdf() {
    let (m, _) = embedded();
    let w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: None,
            sample_disabled_pairs: 1000,
            ..Default::default()
        },
    )
    .unwrap();
    let mut d = w.data();
    assert!(w.check(&mut d, &READY).is_none());
    assert!(w.self_pair_count() > 0);
}

#[test]
fn attached_object_moves_with_the_hand_and_may_touch_it() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m.clone(),
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    let mut d = w.data();
    let mut dk = m.data();
    let tool = m.fk(&mut dk, &READY).unwrap();
    let mut held = w.clone();
    // a box between the fingers, reaching 0.05 m beyond the TCP; allowed to touch the hand and fingers
    let obj = Geometry::Box {
        half_extents: Vector3::new(0.03, 0.03, 0.06),
    };
    held.attach(
        "object",
        &obj,
        &Isometry3::translation(0.0, 0.0, 0.0),
        &["panda_hand", "panda_leftfinger", "panda_rightfinger"],
    )
    .unwrap();
    assert!(held.check(&mut held.data(), &READY).is_none());
    // lower the hand (IK, top-down) until the object, 6 cm below the TCP, touches the table
    let mut hit = false;
    let mut q = READY.to_vec();
    for k in 0..60 {
        let z = tool.translation.z - 0.01 * k as f64;
        let target = Isometry3::from_parts(
            nalgebra::Translation3::new(tool.translation.x, tool.translation.y, z),
            tool.rotation,
        );
        q = m
            .ik(
                &mut dk,
                &target,
                Some(&q),
                &kinematics::IkOptions::default(),
            )
            .unwrap()
            .q;
        if let Some(c) = held.check(&mut held.data(), &q) {
            hit = c.a == "object" && c.b == "table";
            assert!(z < 0.07 && z > 0.03, "touched at tcp z = {z}: {c}");
            // the robot alone is still free there
            assert!(w.check(&mut d, &q).is_none(), "{c}");
            break;
        }
    }
    assert!(hit);
}

#[test]
fn bad_obstacles_are_errors() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m,
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    let flat = Geometry::Convex {
        points: vec![
            nalgebra::Point3::new(0.0, 0.0, 0.0),
            nalgebra::Point3::new(1.0, 0.0, 0.0),
            nalgebra::Point3::new(0.0, 1.0, 0.0),
            nalgebra::Point3::new(1.0, 1.0, 0.0),
        ],
    };
    assert!(w
        .add_obstacle(Obstacle {
            name: "flat".into(),
            pose: Isometry3::identity(),
            geometry: flat
        })
        .is_err());
    let neg = Geometry::Sphere { radius: -1.0 };
    assert!(w
        .add_obstacle(Obstacle {
            name: "neg".into(),
            pose: Isometry3::identity(),
            geometry: neg
        })
        .is_err());
    let nan_pose = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(w
        .add_obstacle(Obstacle {
            name: "nan".into(),
            pose: nan_pose,
            geometry: Geometry::Sphere { radius: 0.1 }
        })
        .is_err());
    assert!(w.check_checked(&mut w.data(), &[0.0; 3]).is_err());
    assert!(CollisionWorld::new(
        w.model().clone(),
        &CollisionOptions {
            margin: f64::NAN,
            ..Default::default()
        }
    )
    .is_err());
}

#[test]
fn other_arm_is_held_at_given_positions() {
    let urdf = std::fs::read_to_string(repo("assets/robots/bimanual.urdf")).unwrap();
    let desc = RobotDescription::from_urdf_str(&urdf, &PackageRoots::default()).unwrap();
    let right_ready = [0.9065, -1.4471, 0.8835, -2.4599, -0.5975, 1.6931, 1.5246];
    let right = desc.chain("torso", "right_panda_hand_tcp").unwrap();
    let names: Vec<(String, f64)> = right
        .joint_names()
        .iter()
        .zip(right_ready)
        .map(|(n, v)| (n.to_string(), v))
        .collect();
    let left = desc
        .chain_with_positions("torso", "left_panda_hand_tcp", &names)
        .unwrap();
    let mut d = left.data();
    let poses = left
        .link_poses(&mut d, &[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0])
        .unwrap();
    let held = poses
        .iter()
        .find(|(n, _)| n == "right_panda_hand_tcp")
        .unwrap()
        .1;
    let mut dr = right.data();
    let fk = right.fk(&mut dr, &right_ready).unwrap();
    assert!((held.translation.vector - fk.translation.vector).norm() < 1e-12);
    assert!(desc
        .chain_with_positions(
            "torso",
            "left_panda_hand_tcp",
            &[("right_panda_joint1".into(), f64::NAN)]
        )
        .is_err());
}

#[test]
fn clearance_is_the_signed_distance_to_the_obstacles() {
    let (m, srdf) = embedded();
    let mut w = CollisionWorld::new(
        m.clone(),
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    let mut dk = m.data();
    let tcp = m.fk(&mut dk, &READY).unwrap().translation.vector;
    // A ball of radius 2 cm held at the TCP (reaching below the fingertips; it may touch the
    // hand) and a 20 cm box whose top is 10 cm below the ball, right under it: nothing else is
    // as close.
    w.attach(
        "ball",
        &Geometry::Sphere { radius: 0.02 },
        &Isometry3::identity(),
        &[
            "panda_hand",
            "panda_leftfinger",
            "panda_rightfinger",
            "panda_link7",
            "panda_link6",
        ],
    )
    .unwrap();
    let top = tcp.z - 0.02 - 0.1;
    let boxed = |name: &str, top: f64| Obstacle {
        name: name.into(),
        pose: Isometry3::translation(tcp.x, tcp.y, top - 0.1),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.1, 0.1, 0.1),
        },
    };
    w.add_obstacle(boxed("block", top)).unwrap();
    let mut d = w.data();
    let c = w.clearance(&mut d, &READY, f64::INFINITY);
    assert!((c - 0.1).abs() < 1e-9, "clearance {c}");
    // With a smaller `up_to` the pairs farther than it need not be measured exactly.
    assert!(w.clearance(&mut d, &READY, 0.05) >= 0.05);
    // Raised into the ball by 1 cm: minus the depth (or deeper, if a fingertip reaches in
    // too), and a contact.
    let mut deep = w.clone();
    deep.remove_obstacle("block");
    deep.add_obstacle(boxed("block", tcp.z - 0.01)).unwrap();
    let c = deep.clearance(&mut d, &READY, f64::INFINITY);
    assert!(c <= -0.01 + 1e-9 && c > -0.05, "clearance {c}");
    assert!(deep.check(&mut d, &READY).is_some());
    // On random configurations, a free one has a non-negative clearance and a negative
    // clearance is a contact (with the table, which the arm often reaches into).
    let mut w = w;
    w.add_obstacle(table()).unwrap();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
    let mut q = vec![0.0; 7];
    let (mut free, mut negative) = (0, 0);
    for _ in 0..300 {
        m.random_configuration(&mut rng, &mut q);
        let c = w.clearance(&mut d, &q, f64::INFINITY);
        if w.is_free(&mut d, &q) {
            free += 1;
            assert!(c >= 0.0, "{q:?}: free with clearance {c}");
        }
        if c < 0.0 {
            negative += 1;
            assert!(!w.is_free(&mut d, &q), "{q:?}: clearance {c}");
        }
    }
    assert!(
        free > 10 && negative > 10,
        "free {free}, negative {negative}"
    );
}

/// Points of the superquadric with semi-axes `a` and exponents `e` on an
/// n × n (η, ω) grid.
fn superquadric_points(a: [f64; 3], e: [f64; 2], n: usize) -> Vec<nalgebra::Point3<f64>> {
    let f = |c: f64, p: f64| c.signum() * c.abs().powf(p);
    let mut out = Vec::new();
    for i in 0..n {
        let eta = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
        for j in 0..n {
            let w = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            out.push(nalgebra::Point3::new(
                a[0] * f(eta.cos(), e[0]) * f(w.cos(), e[1]),
                a[1] * f(eta.cos(), e[0]) * f(w.sin(), e[1]),
                a[2] * f(eta.sin(), e[0]),
            ));
        }
    }
    out
}

#[test]
fn the_hull_deficit_is_the_exact_distance_of_the_farthest_point_outside() {
    use parry3d_f64::math::Vector;
    use parry3d_f64::query::PointQuery;
    use parry3d_f64::shape::ConvexPolyhedron;
    for (a, e) in [
        ([0.03, 0.04, 0.06], [1.0, 1.0]),
        ([0.035, 0.035, 0.05], [0.2, 1.0]),
        ([0.05, 0.03, 0.02], [1.6, 1.4]),
        ([0.04, 0.04, 0.04], [0.35, 0.35]),
    ] {
        for n in [12, 16] {
            let coarse = superquadric_points(a, e, n);
            let mut fine = superquadric_points(a, e, 60);
            // points well inside count nothing
            let inner: Vec<_> = fine.iter().map(|p| p * 0.5).collect();
            fine.extend(inner);
            // the reference: projection on the convex polyhedron, point by point
            let c = coarse.iter().map(|p| p.coords).sum::<Vector3<f64>>() / coarse.len() as f64;
            let v = |p: &nalgebra::Point3<f64>| Vector::new(p.x - c.x, p.y - c.y, p.z - c.z);
            let poly =
                ConvexPolyhedron::from_convex_hull(&coarse.iter().map(v).collect::<Vec<_>>())
                    .unwrap();
            let want = fine
                .iter()
                .map(|p| {
                    let pr = poly.project_local_point(v(p), true);
                    if pr.is_inside {
                        0.0
                    } else {
                        (pr.point - v(p)).length()
                    }
                })
                .fold(0.0, f64::max);
            let got = kinematics::hull_deficit(&coarse, &fine).unwrap();
            assert!(
                want > 1e-5,
                "{a:?} {e:?} {n}: the fine points leave the hull"
            );
            assert!(
                (got - want).abs() < 1e-9,
                "{a:?} {e:?} {n}: {got} vs {want}"
            );
        }
    }
    // all inside: nothing
    let coarse = superquadric_points([0.03, 0.03, 0.03], [1.0, 1.0], 12);
    let inside: Vec<_> = coarse.iter().map(|p| p * 0.9).collect();
    assert_eq!(kinematics::hull_deficit(&coarse, &inside).unwrap(), 0.0);
}
