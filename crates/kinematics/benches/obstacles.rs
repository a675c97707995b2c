//! Building a collision world with 10,000 obstacle boxes (issue 20): the pair
//! lists are built once for the whole batch ([`CollisionWorld::add_obstacles`]),
//! where one box at a time rebuilt them each time (1,000 boxes 1.8 s, 4,000
//! boxes 21 s, 10,000 over a minute). Robot: the embedded Panda arm
//! (`assets/robots/panda_arm.urdf`, primitive shapes) with its SRDF.
//!
//! `cargo bench -p goalgrasp-kinematics --bench obstacles -- --noplot`
//!
//! - `obstacles/add_10000_boxes`: `add_obstacles` of 10,000 boxes on a grid
//!   around the robot, then one `check` at the home configuration.
//! - `obstacles/add_1000_boxes`: the same with 1,000, to see the growth
//!   (linear: about a tenth).
#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use kinematics::{
    CollisionOptions, CollisionWorld, Geometry, Obstacle, PackageRoots, RobotDescription,
};
use nalgebra::{Isometry3, Vector3};

const URDF: &str = include_str!("../../../assets/robots/panda_arm.urdf");
const SRDF: &str = include_str!("../../../assets/robots/panda_arm.srdf");

/// `n` small boxes on a grid 2–4 m from the base, clear of the robot.
fn boxes(n: usize) -> Vec<Obstacle> {
    (0..n)
        .map(|k| {
            let (i, j) = ((k % 100) as f64, (k / 100) as f64);
            Obstacle {
                name: format!("box{k}"),
                pose: Isometry3::translation(2.0 + 0.02 * i, -1.0 + 0.02 * j, 0.1),
                geometry: Geometry::Box {
                    half_extents: Vector3::repeat(0.005),
                },
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = RobotDescription::from_urdf_str(URDF, &PackageRoots::default()).unwrap();
    let model = Arc::new(robot.chain("panda_link0", "panda_hand_tcp").unwrap());
    let base = CollisionWorld::new(
        model.clone(),
        &CollisionOptions {
            srdf: Some(SRDF.to_string()),
            ..CollisionOptions::default()
        },
    )
    .unwrap();
    let home = model.mid_configuration();
    let mut g = c.benchmark_group("obstacles");
    g.sample_size(10);
    for n in [1_000, 10_000] {
        let obstacles = boxes(n);
        g.bench_function(format!("add_{n}_boxes"), |b| {
            b.iter(|| {
                let mut w = base.clone();
                w.add_obstacles(obstacles.iter().cloned()).unwrap();
                let mut d = w.data();
                assert!(w.check(&mut d, &home).is_none());
                w
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
