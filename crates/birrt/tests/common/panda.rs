//! The OMPL peer benchmark's Panda scene (peers/bench_ompl.py) on the embedded Panda:
//! a table and a 0.7 m wall; start and goal hand positions on opposite sides of the wall,
//! pairs whose straight joint-space line is collision-free rejected.

use birrt::{Space, Validity};
use kinematics::{CollisionOptions, CollisionWorld, Geometry, Model, Obstacle};
use nalgebra::{Isometry3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

fn asset(name: &str) -> String {
    let p = format!("{}/../../assets/robots/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

pub fn model() -> Arc<Model> {
    Arc::new(
        Model::from_urdf_str(&asset("panda_arm.urdf"), "panda_link0", "panda_hand_tcp").unwrap(),
    )
}

fn obstacle_box(name: &str, half: [f64; 3], centre: [f64; 3]) -> Obstacle {
    Obstacle {
        name: name.into(),
        pose: Isometry3::translation(centre[0], centre[1], centre[2]),
        geometry: Geometry::Box {
            half_extents: Vector3::new(half[0], half[1], half[2]),
        },
    }
}

/// Table 0.6 × 1.2 × 0.1 m centred (0.65, 0, −0.05); wall 0.4 × 0.04 × 0.7 m centred
/// (0.6, 0, 0.35).
pub fn world(model: Arc<Model>) -> CollisionWorld {
    let opts = CollisionOptions {
        srdf: Some(asset("panda_arm.srdf")),
        ..Default::default()
    };
    let mut w = CollisionWorld::new(model, &opts).unwrap();
    w.add_obstacle(obstacle_box("table", [0.3, 0.6, 0.05], [0.65, 0.0, -0.05]))
        .unwrap();
    w.add_obstacle(obstacle_box("wall", [0.2, 0.02, 0.35], [0.6, 0.0, 0.35]))
        .unwrap();
    w
}

fn sample_in_region(
    m: &Model,
    w: &CollisionWorld,
    space: &Space,
    rng: &mut ChaCha8Rng,
    ylo: f64,
    yhi: f64,
) -> Vec<f64> {
    let mut kd = m.data();
    let mut cd = w.data();
    let mut q = vec![0.0; 7];
    loop {
        space.sample_uniform(rng, &mut q);
        let p = m.fk(&mut kd, &q).unwrap().translation.vector;
        if (0.45..=0.75).contains(&p.x)
            && (ylo..=yhi).contains(&p.y)
            && (0.05..=0.35).contains(&p.z)
            && w.is_valid(&mut cd, &q)
        {
            return q;
        }
    }
}

/// `n` problems `(start, goal)`, hands on opposite sides of the wall, straight line blocked
/// (checked at 200 samples as the peer script does).
pub fn problems(m: &Model, w: &CollisionWorld, n: usize, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let space = Space::from_model(m).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut cd = w.data();
    let mut out = Vec::new();
    let mut q = vec![0.0; 7];
    while out.len() < n {
        let s = sample_in_region(m, w, &space, &mut rng, 0.10, 0.35);
        let g = sample_in_region(m, w, &space, &mut rng, -0.35, -0.10);
        let free = (0..200).all(|k| {
            birrt::interpolate(&s, &g, k as f64 / 199.0, &mut q);
            w.is_valid(&mut cd, &q)
        });
        if !free {
            out.push((s, g));
        }
    }
    out
}
