//! The recording a person watches in Foxglove (issue 21), read back with the
//! `mcap` crate from the `goalgrasp` binary's real outputs: the robot's URDF
//! and frames (composed, they put the tool where the planner's kinematics
//! does), the candidates by m_g and by rejection reason, failed plans, user
//! URDFs with `package://` meshes, and the layout written beside the file.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_json::Value;

use goalgrasp::Scene;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("recording-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The demo scene with its goal moved to `xy` (out of reach: the plan fails
/// after every candidate was evaluated), written into `dir`.
fn unreachable_goal_scene(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap();
    let want = "goal = { xy = [0.6, -0.1], yaw = 0.6 }";
    assert!(text.contains(want), "the demo's goal line");
    let text = edit(text.replace(want, "goal = { xy = [1.9, 0.0], yaw = 0.6 }"));
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The recording's start (its first log time): after 0, where Foxglove's URDF
/// layer puts the URDF's own zero-position transforms.
fn start(path: &Path) -> u64 {
    let bytes = std::fs::read(path).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().unwrap();
    let t = s.stats.unwrap().message_start_time;
    assert!(t > 0, "the recording starts at 0");
    t
}

/// Every message: (topic, schema name, log time, data).
fn messages(path: &Path) -> Vec<(String, String, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap().name.clone();
            (m.channel.topic.clone(), schema, m.log_time, m.data.to_vec())
        })
        .collect()
}

fn json_of(data: &[u8]) -> Value {
    serde_json::from_slice(data).unwrap()
}

/// The `std_msgs/msg/String` text of a CDR message.
fn ros2_string(data: &[u8]) -> String {
    assert_eq!(&data[..4], &[0, 1, 0, 0], "CDR little-endian");
    let n = u32::from_le_bytes(data[4..8].try_into().unwrap()) as usize;
    assert_eq!(data[8 + n - 1], 0, "NUL-terminated");
    String::from_utf8(data[8..8 + n - 1].to_vec()).unwrap()
}

fn isometry(t: &Value) -> Isometry3<f64> {
    let (p, r) = (&t["translation"], &t["rotation"]);
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    Isometry3::from_parts(
        Translation3::new(f(p, "x"), f(p, "y"), f(p, "z")),
        UnitQuaternion::from_quaternion(Quaternion::new(
            f(r, "w"),
            f(r, "x"),
            f(r, "y"),
            f(r, "z"),
        )),
    )
}

/// The frames of a `foxglove.FrameTransforms` message: child → (parent, pose).
fn frames(m: &Value, into: &mut HashMap<String, (String, Isometry3<f64>)>) {
    for t in m["transforms"].as_array().unwrap() {
        into.insert(
            t["child_frame_id"].as_str().unwrap().into(),
            (t["parent_frame_id"].as_str().unwrap().into(), isometry(t)),
        );
    }
}

/// `link` in the world, composed up the frames.
fn in_world(link: &str, f: &HashMap<String, (String, Isometry3<f64>)>) -> Isometry3<f64> {
    let mut pose = Isometry3::identity();
    let mut at = link.to_string();
    while at != "world" {
        let (parent, p) = &f[&at];
        pose = p * pose;
        at = parent.clone();
    }
    pose
}

/// The layout beside `mcap` names only topics the recording has, follows the
/// world frame, and shows the robot.
fn check_layout(mcap: &Path, topics: &BTreeSet<String>) -> Value {
    let layout_path = mcap.with_extension("foxglove-layout.json");
    let layout = json_of(&std::fs::read(&layout_path).unwrap());
    let three_d = &layout["configById"]["3D!goalgrasp"];
    assert_eq!(three_d["followTf"], "world");
    assert_eq!(three_d["topics"]["/robot_description"]["visible"], true);
    for t in three_d["topics"].as_object().unwrap().keys() {
        assert!(
            topics.contains(t),
            "the layout names {t}, not in the recording"
        );
    }
    layout
}

#[test]
fn a_plan_records_the_robot_moving_as_the_planner_computed_it() {
    let d = tmpdir("plan");
    let mcap = d.join("rec.mcap");
    let (ok, out, err) = run(&[
        "plan",
        "--scene",
        repo("assets/scenes/demo.toml").to_str().unwrap(),
        "--cloud",
        repo("assets/scenes/demo.mcap").to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
        "--json",
    ]);
    assert!(ok, "{err}");
    let plan: Value = serde_json::from_str(out.trim()).unwrap();
    let msgs = messages(&mcap);
    let t0 = start(&mcap);
    let topics: BTreeSet<String> = msgs.iter().map(|m| m.0.clone()).collect();
    // the URDF, once at the start, as ROS 2 publishes it
    let desc: Vec<_> = msgs
        .iter()
        .filter(|m| m.0 == "/robot_description")
        .collect();
    assert_eq!(desc.len(), 1);
    assert_eq!((desc[0].1.as_str(), desc[0].2), ("std_msgs/msg/String", t0));
    let urdf = ros2_string(&desc[0].3);
    let scene = Scene::from_toml_str(
        &std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap(),
        Path::new("."),
    )
    .unwrap();
    let robot = goalgrasp::kinematics::RobotDescription::from_urdf_str(
        &urdf,
        &goalgrasp::kinematics::PackageRoots::default(),
    )
    .unwrap();
    assert_eq!(robot.links.len(), scene.robot.links.len());
    // the tool of the moving arm, composed from /tf_static and /tf, is where
    // the planner's kinematics puts it at every sample of the timed motion
    let arm = scene
        .arms
        .iter()
        .find(|a| a.name == plan["arm"].as_str().unwrap())
        .unwrap();
    let mut q_at: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for p in plan["trajectory"]["phases"].as_array().unwrap() {
        for (t, q) in p["t"]
            .as_array()
            .unwrap()
            .iter()
            .zip(p["q"].as_array().unwrap())
        {
            let q: Vec<f64> = serde_json::from_value(q.clone()).unwrap();
            q_at.insert(t0 + (t.as_f64().unwrap() * 1e9).round() as u64, q);
        }
    }
    let mut f = HashMap::new();
    let mut d_ = arm.model.data();
    let mut stamps = Vec::new();
    for (topic, schema, t, data) in &msgs {
        if topic == "/tf_static" {
            assert_eq!((schema.as_str(), *t), ("foxglove.FrameTransforms", t0));
            frames(&json_of(data), &mut f);
        } else if topic == "/tf" {
            frames(&json_of(data), &mut f);
            let want = arm.model.fk(&mut d_, &q_at[t]).unwrap();
            let got = in_world(&arm.model.tip, &f);
            assert!(
                (got.translation.vector - want.translation.vector).norm() < 1e-9
                    && got.rotation.angle_to(&want.rotation) < 1e-9,
                "tool at {t} ns: {got} against {want}"
            );
            stamps.push(*t);
        }
    }
    // every sample, so at 100 per second
    assert_eq!(stamps, q_at.keys().copied().collect::<Vec<_>>());
    // every link is posed
    for l in &robot.links {
        assert!(
            f.contains_key(&l.name) || l.name == robot.root_name(),
            "{}",
            l.name
        );
    }
    let layout = check_layout(&mcap, &topics);
    let shown = |t: &str| layout["configById"]["3D!goalgrasp"]["topics"][t]["visible"] == true;
    let chosen = arm.name.as_str();
    assert!(shown(&format!("/candidates/{chosen}/kept")));
    let paths = layout["configById"]["Plot!joints"]["paths"]
        .as_array()
        .unwrap();
    assert_eq!(paths.len(), 7);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failed_plan_records_the_robot_at_home_and_the_candidates_by_reason() {
    let d = tmpdir("failed");
    let scene_path = unreachable_goal_scene(&d, |t| t);
    let mcap = d.join("failed.mcap");
    let (ok, _, err) = run(&[
        "plan",
        "--scene",
        scene_path.to_str().unwrap(),
        "--cloud",
        repo("assets/scenes/demo.mcap").to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("no grasp could be planned"), "{err}");
    let msgs = messages(&mcap);
    let t0 = start(&mcap);
    let topics: BTreeSet<String> = msgs.iter().map(|m| m.0.clone()).collect();
    let scene = Scene::from_file(&scene_path).unwrap();
    // the robot at home: every arm's tool where its home puts it
    let mut f = HashMap::new();
    for (topic, _, t, data) in &msgs {
        if topic == "/tf_static" || topic == "/tf" {
            assert_eq!(*t, t0);
            frames(&json_of(data), &mut f);
        }
    }
    for a in &scene.arms {
        let want = a.model.fk(&mut a.model.data(), &a.home).unwrap();
        let got = in_world(&a.model.tip, &f);
        assert!(
            (got.translation.vector - want.translation.vector).norm() < 1e-9,
            "{} at home",
            a.name
        );
    }
    assert!(topics.contains("/robot_description"));
    // every candidate of each arm, by the reason it was rejected, each counted
    // as the error message counts it
    for a in &scene.arms {
        let topic = format!("/candidates/{}/rejected", a.name);
        let m = msgs
            .iter()
            .find(|m| m.0 == topic)
            .expect("the rejected candidates");
        let v = json_of(&m.3);
        let mut by_reason = BTreeMap::new();
        for e in v["entities"].as_array().unwrap() {
            let id = e["id"].as_str().unwrap();
            if let Some(reason) = id.strip_prefix("rejected/") {
                by_reason.insert(reason.to_string(), e["arrows"].as_array().unwrap().len());
            }
        }
        assert!(by_reason.len() >= 2, "{by_reason:?}");
        for (reason, n) in &by_reason {
            let key = reason.replace('_', " ");
            let counted = match reason.as_str() {
                "hand_collision_start" => "hand collision at goal 0, at start".to_string(),
                "no_ik_goal" => "no IK at goal".to_string(),
                _ => key,
            };
            assert!(
                err.contains(&format!("{counted} {n}")),
                "{reason} {n} in {err}"
            );
        }
        assert!(!topics.contains(&format!("/candidates/{}/kept", a.name)));
    }
    check_layout(&mcap, &topics);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_user_urdf_with_package_meshes_is_recorded_with_absolute_mesh_uris() {
    let d = tmpdir("meshes");
    std::fs::create_dir_all(d.join("ws/my_robot/meshes")).unwrap();
    // a tetrahedron, ASCII STL
    let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nfacet normal 1 1 1\nouter loop\nvertex 0.1 0 0\nvertex 0 0.1 0\nvertex 0 0 0.1\nendloop\nendfacet\nendsolid t\n";
    std::fs::write(d.join("ws/my_robot/meshes/torso.stl"), stl).unwrap();
    std::fs::write(d.join("ws/my_robot/meshes/mark.stl"), stl).unwrap();
    let urdf = goalgrasp::assets::BIMANUAL_URDF.replacen(
        "<link name=\"torso\">",
        "<link name=\"torso\">\n    <visual><geometry><mesh filename=\"package://my_robot/meshes/torso.stl\"/></geometry></visual>\n    <visual><geometry><mesh filename=\"ws/my_robot/meshes/mark.stl\" scale=\"2 2 2\"/></geometry></visual>",
        1,
    );
    std::fs::write(d.join("robot.urdf"), &urdf).unwrap();
    let scene_path = unreachable_goal_scene(&d, |t| {
        t.replace(
            "urdf = \"embedded:bimanual\"",
            "urdf = \"robot.urdf\"\npackage_roots = [\"ws\"]",
        )
    });
    let mcap = d.join("m.mcap");
    let (ok, _, err) = run(&[
        "plan",
        "--scene",
        scene_path.to_str().unwrap(),
        "--cloud",
        repo("assets/scenes/demo.mcap").to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("no grasp could be planned"), "{err}");
    let msgs = messages(&mcap);
    let text = ros2_string(&msgs.iter().find(|m| m.0 == "/robot_description").unwrap().3);
    assert!(!text.contains("package://"), "every package URI resolved");
    for name in ["torso.stl", "mark.stl"] {
        let uri = text
            .split('"')
            .find(|s| s.starts_with("file://") && s.ends_with(name))
            .unwrap_or_else(|| panic!("{name} as a file URI"));
        let path = Path::new(uri.strip_prefix("file://").unwrap());
        assert!(path.is_absolute() && path.exists(), "{uri}");
    }
    assert!(text.contains("scale=\"2 2 2\""), "the rest as written");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_layout_is_an_output_like_the_others() {
    let d = tmpdir("layout-output");
    let mcap = d.join("rec.mcap");
    // a layout target that is a directory is refused before any work
    std::fs::create_dir_all(d.join("rec.foxglove-layout.json")).unwrap();
    let (ok, _, err) = run(&[
        "plan",
        "--scene",
        repo("assets/scenes/demo.toml").to_str().unwrap(),
        "--cloud",
        repo("assets/scenes/demo.mcap").to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("rec.foxglove-layout.json"), "{err}");
    assert!(!mcap.exists(), "nothing written");
    // and it cannot be another output
    let (ok, _, err) = run(&[
        "plan",
        "--scene",
        repo("assets/scenes/demo.toml").to_str().unwrap(),
        "--cloud",
        repo("assets/scenes/demo.mcap").to_str().unwrap(),
        "--mcap",
        d.join("x.mcap").to_str().unwrap(),
        "--png",
        d.join("x.foxglove-layout.json").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("named as two outputs") || err.contains("same output"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
