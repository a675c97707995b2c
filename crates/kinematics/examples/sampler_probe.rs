//! Prints what the IK sampler finds for a few poses on the embedded Panda.
use kinematics::*;
use nalgebra::*;
use std::sync::Arc;
fn main() {
    let urdf = std::fs::read_to_string("assets/robots/panda_arm.urdf").unwrap();
    let srdf = std::fs::read_to_string("assets/robots/panda_arm.srdf").unwrap();
    let m = Arc::new(Model::from_urdf_str(&urdf, "panda_link0", "panda_hand_tcp").unwrap());
    let mut w = CollisionWorld::new(
        m.clone(),
        &CollisionOptions {
            srdf: Some(srdf),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(Obstacle {
        name: "table".into(),
        pose: Isometry3::translation(0.6, 0.0, -0.025),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.4, 0.6, 0.025),
        },
    })
    .unwrap();
    let pose = Isometry3::from_parts(
        Translation3::new(0.5, 0.0, 0.2),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    );
    for (name, ik) in [
        ("default", SamplerOptions::default().ik),
        (
            "bigger",
            IkOptions {
                max_iterations: 600,
                iterations_per_start: 20,
                ..IkOptions::default()
            },
        ),
    ] {
        let opts = SamplerOptions {
            ik,
            ..SamplerOptions::default()
        };
        let t = std::time::Instant::now();
        let s = w.ik_solutions(&pose, &opts, 1).unwrap();
        println!(
            "{name}: {} sols, {} attempts, {} in collision, {:?}",
            s.len(),
            s.attempts,
            s.in_collision,
            t.elapsed()
        );
        let q7: Vec<String> = s.solutions.iter().map(|q| format!("{:.2}", q[6])).collect();
        println!("  q7: {}", q7.join(" "));
    }
    // which pairs collide
    let s = w
        .ik_solutions(
            &pose,
            &SamplerOptions {
                ik: IkOptions {
                    max_iterations: 400,
                    ..IkOptions::default()
                },
                ..Default::default()
            },
            1,
        )
        .unwrap();
    let bare = CollisionWorld::new(m.clone(), &CollisionOptions::default()).unwrap();
    let sb = bare
        .ik_solutions(&pose, &SamplerOptions::default(), 1)
        .unwrap();
    println!(
        "bare world (sampled pairs): {} sols, {} in collision",
        sb.len(),
        sb.in_collision
    );
    let _ = s;
    let mut d = w.data();
    let mut counts = std::collections::BTreeMap::new();
    for q in &sb.solutions {
        if let Some(c) = w.check(&mut d, q) {
            *counts.entry(c.to_string()).or_insert(0) += 1;
        }
    }
    println!("{counts:?}");
}
