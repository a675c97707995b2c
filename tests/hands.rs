//! Hands collide as their hand file says, on any robot (issue 21): the
//! three-finger hand on the bimanual Panda is its own palm, not the Franka
//! hand's box; a hand body given as the real Franka hand's collision mesh is
//! read, mounted and planned with; a body inside the wrist is refused; and
//! `hand_links = []` keeps the robot's own hand.
use std::path::{Path, PathBuf};

use goalgrasp::io::{read_cloud_bytes, CloudFormat, ReadOptions};
use goalgrasp::kinematics::{CollisionOptions, CollisionWorld, Geometry, Obstacle, Shape};
use goalgrasp::{Pipeline, Scene};
use nalgebra::{Isometry3, Point3};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn shared(rel: &str) -> PathBuf {
    repo("../shared/data").join(rel)
}

/// The demo scene with `hand = ...` replaced (and more TOML after it).
fn demo_with_hand(hand: &str, extra_arm_keys: &str) -> String {
    let text = goalgrasp::assets::DEMO_SCENE_TOML.replace(
        "hand = \"embedded:franka_hand\"",
        &format!("hand = \"{hand}\""),
    );
    assert!(text.contains(hand));
    if extra_arm_keys.is_empty() {
        return text;
    }
    // every [[robot.arms]] table gets the keys
    text.replace(
        "[[robot.arms]]\n",
        &format!("[[robot.arms]]\n{extra_arm_keys}\n"),
    )
}

fn right(scene: &Scene) -> &goalgrasp::scene::Arm {
    scene.arms.iter().find(|a| a.name == "right").unwrap()
}

/// The right arm's hand TCP in the world, the arm at home.
fn tcp_at_home(scene: &Scene) -> Isometry3<f64> {
    let arm = right(scene);
    let mut d = arm.model.data();
    arm.model.fk(&mut d, &arm.home).unwrap() * scene.hand.tcp_in_tool(&arm.model).unwrap()
}

/// Whether a 2 mm ball at `p_tcp` (in the hand's TCP frame, the arm at home)
/// meets the arm.
fn touches_at_home(scene: &Scene, p_tcp: Point3<f64>) -> bool {
    let arm = right(scene);
    let p = tcp_at_home(scene) * p_tcp;
    let mut world = CollisionWorld::new(arm.model.clone(), &CollisionOptions::default()).unwrap();
    world
        .add_obstacle(Obstacle {
            name: "probe".into(),
            pose: Isometry3::translation(p.x, p.y, p.z),
            geometry: Geometry::Sphere { radius: 0.002 },
        })
        .unwrap();
    let mut cd = world.data();
    !world.is_free(&mut cd, &arm.home)
}

#[test]
fn the_three_finger_hand_collides_as_itself_on_the_bimanual_robot() {
    let franka = Scene::from_toml_str(goalgrasp::assets::DEMO_SCENE_TOML, Path::new(".")).unwrap();
    let sdh =
        Scene::from_toml_str(&demo_with_hand("embedded:schunk_sdh", ""), Path::new(".")).unwrap();
    let arm = right(&sdh);
    assert_eq!(arm.hand_link, "right_panda_hand");
    for l in &arm.model.links {
        if l.name.contains("finger") {
            assert!(l.collisions.is_empty(), "{} keeps its shapes", l.name);
        }
    }
    let hand = arm
        .model
        .links
        .iter()
        .find(|l| l.name == "right_panda_hand")
        .unwrap();
    let [c] = hand.collisions.as_slice() else {
        panic!("{:?}", hand.collisions)
    };
    let Shape::Box { half_extents } = &c.shape else {
        panic!("{:?}", c.shape)
    };
    let mut h: Vec<f64> = half_extents.iter().copied().collect();
    h.sort_by(f64::total_cmp);
    // the SDH palm, 0.14 x 0.10 x 0.09 m (assets/hands/schunk_sdh.toml)
    for (got, want) in h.iter().zip([0.045, 0.05, 0.07]) {
        assert!((got - want).abs() < 1e-12, "{h:?}");
    }
    // 45 mm to the side of the SDH's closing plane, 75 mm out from the flange:
    // inside the SDH palm (±50 mm, 0…90 mm), beside the Franka hand's palm
    // (0…58.4 mm) and its closed fingers.
    let probe_sdh = Point3::new(0.0, 0.045, 0.075 - 0.21);
    assert!(touches_at_home(&sdh, probe_sdh));
    let world_point = tcp_at_home(&sdh) * probe_sdh;
    assert!(!touches_at_home(
        &franka,
        tcp_at_home(&franka).inverse() * world_point
    ));
}

#[test]
fn a_body_from_the_real_franka_hand_mesh_is_mounted_and_planned_with() {
    let mesh =
        shared("robots/example-robot-data/robots/panda_description/meshes/collision/hand.stl");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hands-mesh");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(&mesh, dir.join("meshes/hand.stl")).unwrap();
    // the mesh is in panda_hand's frame: the flange at its origin, z forward;
    // the TCP frame is that turned +pi/2 about z and 0.1034 m out
    let hand = format!(
        "{}\n[[body]]\nname = \"franka hand mesh\"\nmesh = \"meshes/hand.stl\"\nxyz = [0.0, 0.0, -0.1034]\nrpy = [0.0, 0.0, -1.5707963267948966]\n",
        std::fs::read_to_string(repo("assets/hands/franka_hand.toml")).unwrap()
    );
    std::fs::write(dir.join("franka_mesh.toml"), hand).unwrap();
    let scene_text = demo_with_hand("franka_mesh.toml", "");
    let scene = Scene::from_toml_str(&scene_text, &dir).unwrap();
    let arm = right(&scene);
    let link = arm
        .model
        .links
        .iter()
        .find(|l| l.name == arm.hand_link)
        .unwrap();
    let [c] = link.collisions.as_slice() else {
        panic!("{:?}", link.collisions)
    };
    let Shape::Mesh {
        vertices: Some(v), ..
    } = &c.shape
    else {
        panic!("{:?}", c.shape)
    };
    // in panda_hand's own frame again: the STL's extent, 0.2 m across, up to
    // the finger mounts
    let p: Vec<Point3<f64>> = v.iter().map(|p| c.origin.to_isometry() * p).collect();
    let span = |k: usize| {
        p.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max)
            - p.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min)
    };
    assert!((0.19..0.22).contains(&span(1)), "y span {}", span(1));
    assert!((0.04..0.08).contains(&span(0)), "x span {}", span(0));
    let zmax = p.iter().map(|q| q.z).fold(f64::NEG_INFINITY, f64::max);
    assert!((0.055..0.08).contains(&zmax), "z max {zmax}");
    // and the demo still plans with it
    let cloud = read_cloud_bytes(
        goalgrasp::assets::DEMO_MCAP,
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )
    .unwrap();
    let plan = Pipeline::new(scene).unwrap().plan(&cloud.points).unwrap();
    assert!(plan.paths().is_some());
}

#[test]
fn a_hand_whose_body_is_inside_the_wrist_does_not_fit() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hands-misfit");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // a body reaching 0.3 m back from the SDH's flange, through the wrist
    let hand = format!(
        "{}\n[[body]]\nname = \"sleeve\"\nbox = [0.12, 0.12, 0.3]\nxyz = [0.0, 0.0, -0.36]\n",
        goalgrasp::assets::embedded("embedded:schunk_sdh", goalgrasp::assets::HANDS)
            .unwrap()
            .unwrap()
    );
    std::fs::write(dir.join("sleeve.toml"), hand).unwrap();
    let e = Scene::from_toml_str(&demo_with_hand("sleeve.toml", ""), &dir)
        .unwrap_err()
        .to_string();
    assert!(e.contains("hand `schunk_sdh` does not fit arm"), "{e}");
    assert!(e.contains("panda_link"), "{e}");
}

#[test]
fn hand_links_choose_what_the_hand_file_replaces() {
    // none: the URDF's Franka hand box stays, and the body is added on the tip link
    let keep = Scene::from_toml_str(
        &demo_with_hand("embedded:franka_hand", "hand_links = []"),
        Path::new("."),
    )
    .unwrap();
    let arm = right(&keep);
    assert_eq!(arm.hand_link, "right_panda_hand_tcp");
    let urdf_hand = arm
        .model
        .links
        .iter()
        .find(|l| l.name == "right_panda_hand")
        .unwrap();
    let [c] = urdf_hand.collisions.as_slice() else {
        panic!()
    };
    let Shape::Box { half_extents } = &c.shape else {
        panic!()
    };
    // assets/robots/bimanual.urdf: <box size="0.066 0.21 0.094"/>
    assert!((half_extents.z - 0.047).abs() < 1e-12, "{half_extents:?}");
    // a name the robot does not have
    let e = Scene::from_toml_str(
        &demo_with_hand("embedded:franka_hand", "hand_links = [\"gripper_base\"]"),
        Path::new("."),
    )
    .and_then(|s| Ok(goalgrasp::limits::check_scene(&s).map(|_| s)?))
    .unwrap_err()
    .to_string();
    assert!(e.contains("hand_links"), "{e}");
    assert!(e.contains("gripper_base"), "{e}");
}
