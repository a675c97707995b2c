#![allow(dead_code, missing_docs)]
//! The test scene: the embedded Panda, a table top at z = 0, objects on it.

use std::sync::Arc;

use kinematics::{CollisionOptions, CollisionWorld, Geometry, Model, Obstacle};
use nalgebra::{Isometry3, Vector3};
use sq_fit::Superquadric;

pub const URDF: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/panda_arm.urdf"
));
pub const SRDF: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/robots/panda_arm.srdf"
));

pub fn model() -> Arc<Model> {
    Arc::new(Model::from_urdf_str(URDF, "panda_link0", "panda_hand_tcp").unwrap())
}

pub fn table() -> Obstacle {
    Obstacle {
        name: "table".into(),
        pose: Isometry3::translation(0.6, 0.0, -0.025),
        geometry: Geometry::Box {
            half_extents: Vector3::new(0.4, 0.6, 0.025),
        },
    }
}

/// The robot with the table (and any extra obstacles).
pub fn world(extra: &[Obstacle]) -> CollisionWorld {
    let mut w = CollisionWorld::new(
        model(),
        &CollisionOptions {
            srdf: Some(SRDF.to_string()),
            ..Default::default()
        },
    )
    .unwrap();
    w.add_obstacle(table()).unwrap();
    for o in extra {
        w.add_obstacle(o.clone()).unwrap();
    }
    w
}

/// A superquadric box (ε = 0.1) with these full sizes, centred in the object frame.
pub fn boxy(size: [f64; 3]) -> Superquadric {
    Superquadric::new(
        Isometry3::identity(),
        Vector3::new(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]),
        [0.1, 0.1],
    )
    .unwrap()
}

/// The YCB cracker box, 0.16 x 0.06 x 0.21 m.
pub fn cracker() -> Superquadric {
    boxy([0.16, 0.06, 0.21])
}

/// The YCB cracker box's mass, kg: 411 g in its 2.0 dm³, a third of what the
/// default density (600 kg/m³) would make it.
pub const CRACKER_MASS: f64 = 0.411;

/// The evaluation defaults with the cracker box's real mass for the holding check.
pub fn cracker_opts() -> grasp_gen::EvalOptions {
    grasp_gen::EvalOptions {
        hold: Some(grasp_gen::hold::HoldOptions {
            mass: Some(CRACKER_MASS),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// Object frame → base for an object of half height `hz` resting on the table at (x, y).
pub fn resting(x: f64, y: f64, hz: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, hz + 1e-3)
}

/// Four thin walls around (x, y) with an opening of `inner` (full, x and y) and this height.
pub fn open_box(x: f64, y: f64, inner: [f64; 2], height: f64) -> Vec<Obstacle> {
    let t = 0.005;
    let (hx, hy) = (0.5 * inner[0], 0.5 * inner[1]);
    let wall = |name: &str, cx: f64, cy: f64, ex: f64, ey: f64| Obstacle {
        name: name.into(),
        pose: Isometry3::translation(cx, cy, 0.5 * height),
        geometry: Geometry::Box {
            half_extents: Vector3::new(ex, ey, 0.5 * height),
        },
    };
    vec![
        wall("wall_px", x + hx + t, y, t, hy + 2.0 * t),
        wall("wall_nx", x - hx - t, y, t, hy + 2.0 * t),
        wall("wall_py", x, y + hy + t, hx, t),
        wall("wall_ny", x, y - hy - t, hx, t),
    ]
}
