//! The recorder's MCAP read back with the `mcap` crate and with this crate's reader.

use std::collections::BTreeMap;
use std::path::PathBuf;

use goalgrasp::io::{
    list_cloud_topics, list_topics, read_cloud, read_cloud_bytes, CloudFormat, Primitive,
    ReadOptions, SceneEntity, SceneRecorder,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

const MILK_PCD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/pcd/milk_color.pcd"
);

fn record<W: std::io::Write + std::io::Seek>(
    rec: &mut SceneRecorder<W>,
    pts: &[Point3<f64>],
) -> Result<(), goalgrasp::io::IoError> {
    let cam = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    rec.frame_transform("/tf", 10, "world", "camera", &cam)?;
    rec.point_cloud("/cloud", 10, "camera", pts)?;
    let tet = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.1, 0.0, 0.0),
        Point3::new(0.0, 0.1, 0.0),
        Point3::new(0.0, 0.0, 0.1),
    ];
    rec.scene(
        "/scene",
        10,
        &[
            SceneEntity {
                id: "fit".into(),
                frame_id: "camera".into(),
                primitives: vec![
                    Primitive::Mesh {
                        pose: Isometry3::translation(0.0, 0.0, 0.6),
                        vertices: tet,
                        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
                        color: [0.0, 1.0, 0.0, 0.5],
                    },
                    Primitive::Cube {
                        pose: Isometry3::identity(),
                        size: Vector3::new(0.1, 0.2, 0.3),
                        color: [1.0, 0.0, 0.0, 1.0],
                    },
                ],
                metadata: vec![("reason".into(), "no_ik_goal".into())],
            },
            SceneEntity {
                id: "grasp0".into(),
                frame_id: "world".into(),
                primitives: vec![
                    Primitive::Arrow {
                        pose: Isometry3::identity(),
                        length: 0.2,
                        diameter: 0.01,
                        color: [1.0, 1.0, 0.0, 1.0],
                    },
                    Primitive::Axes {
                        pose: Isometry3::translation(0.3, 0.0, 0.0),
                        length: 0.1,
                    },
                    Primitive::Sphere {
                        pose: Isometry3::translation(0.0, 0.5, 0.0),
                        size: Vector3::new(0.05, 0.05, 0.05),
                        color: [0.0, 0.0, 1.0, 0.3],
                    },
                    Primitive::LineStrip {
                        pose: Isometry3::identity(),
                        points: vec![Point3::origin(), Point3::new(0.1, 0.2, 0.3)],
                        thickness: 0.005,
                        color: [1.0, 1.0, 1.0, 1.0],
                    },
                ],
                metadata: vec![],
            },
        ],
    )?;
    for k in 0..3u64 {
        rec.joint_state(
            "/joint_states",
            20 + k,
            &["j1", "j2"],
            &[0.1 * k as f64, -0.2],
        )?;
    }
    rec.frame_transform("/tf", 30, "world", "camera", &cam)?;
    Ok(())
}

#[test]
fn recording_reads_back() {
    let pts = read_cloud(std::path::Path::new(MILK_PCD), &ReadOptions::default())
        .unwrap()
        .points;
    let mut rec = SceneRecorder::new(std::io::Cursor::new(Vec::new())).unwrap();
    record(&mut rec, &pts).unwrap();
    let bytes = rec.finish().unwrap().into_inner();

    // With the mcap crate: schemas, encodings, counts, contents.
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut scene: Option<Value> = None;
    let mut tf: Option<Value> = None;
    let mut joints: Vec<Value> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        let s: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(s["title"], schema.name.as_str());
        let want = match m.channel.topic.as_str() {
            "/tf" => "foxglove.FrameTransform",
            "/cloud" => "foxglove.PointCloud",
            "/scene" => "foxglove.SceneUpdate",
            "/joint_states" => "sensor_msgs/msg/JointState",
            t => panic!("unexpected topic {t}"),
        };
        assert_eq!(schema.name, want);
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        // Every key written is described by the schema (one level, and entities).
        let props = s["properties"].as_object().unwrap();
        for k in v.as_object().unwrap().keys() {
            assert!(props.contains_key(k), "{want}: {k} not in the schema");
        }
        if let Some(ents) = v["entities"].as_array() {
            let eprops = s["properties"]["entities"]["items"]["properties"]
                .as_object()
                .unwrap();
            for e in ents {
                for k in e.as_object().unwrap().keys() {
                    assert!(eprops.contains_key(k), "entity key {k} not in the schema");
                }
            }
        }
        match m.channel.topic.as_str() {
            "/scene" => scene = Some(v),
            "/tf" => tf = Some(v),
            "/joint_states" => joints.push(v),
            _ => {}
        }
    }
    let want: BTreeMap<String, usize> = [
        ("/cloud", 1),
        ("/joint_states", 3),
        ("/scene", 1),
        ("/tf", 2),
    ]
    .iter()
    .map(|(t, n)| (t.to_string(), *n))
    .collect();
    assert_eq!(counts, want);
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    assert_eq!(summary.stats.unwrap().message_count, 7);
    assert_eq!(summary.channels.len(), 4);

    let scene = scene.unwrap();
    let ents = scene["entities"].as_array().unwrap();
    assert_eq!(ents.len(), 2);
    assert_eq!(ents[0]["id"], "fit");
    let tri = &ents[0]["triangles"][0];
    assert_eq!(tri["points"].as_array().unwrap().len(), 4);
    assert_eq!(tri["indices"].as_array().unwrap().len(), 12);
    assert_eq!(tri["pose"]["position"]["z"], 0.6);
    assert_eq!(ents[0]["cubes"][0]["size"]["y"], 0.2);
    assert_eq!(ents[0]["metadata"][0]["key"], "reason");
    assert_eq!(ents[0]["metadata"][0]["value"], "no_ik_goal");
    // one arrow + three for the axes; the y axis arrow points along world y
    let arrows = ents[1]["arrows"].as_array().unwrap();
    assert_eq!(arrows.len(), 4);
    let o = &arrows[2]["pose"]["orientation"];
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        o["w"].as_f64().unwrap(),
        o["x"].as_f64().unwrap(),
        o["y"].as_f64().unwrap(),
        o["z"].as_f64().unwrap(),
    ));
    assert!((q * Vector3::x() - Vector3::y()).norm() < 1e-12);
    let o = &arrows[3]["pose"]["orientation"];
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        o["w"].as_f64().unwrap(),
        o["x"].as_f64().unwrap(),
        o["y"].as_f64().unwrap(),
        o["z"].as_f64().unwrap(),
    ));
    assert!((q * Vector3::x() - Vector3::z()).norm() < 1e-12);
    assert_eq!(ents[1]["spheres"][0]["size"]["x"], 0.05);
    let line = &ents[1]["lines"][0];
    assert_eq!(line["type"], 0);
    assert_eq!(line["points"][1]["z"], 0.3);
    let a = &arrows[0];
    let total = a["shaft_length"].as_f64().unwrap() + a["head_length"].as_f64().unwrap();
    assert!((total - 0.2).abs() < 1e-12);
    let tf = tf.unwrap();
    assert_eq!(tf["child_frame_id"], "camera");
    assert_eq!(tf["translation"]["z"], 1.0);
    assert!((tf["rotation"]["x"].as_f64().unwrap().abs() - 1.0).abs() < 1e-12);
    assert_eq!(joints[2]["name"][1], "j2");
    assert_eq!(joints[2]["position"][0], 0.2);
    assert_eq!(joints[1]["header"]["stamp"]["nanosec"], 21);

    // With this crate's reader: the cloud comes back exactly.
    let clouds = list_cloud_topics(&bytes).unwrap();
    assert_eq!(clouds.len(), 1);
    assert_eq!(clouds[0].topic, "/cloud");
    assert_eq!(list_topics(&bytes).unwrap().len(), 4);
    let c = read_cloud_bytes(&bytes, CloudFormat::Mcap, &ReadOptions::default()).unwrap();
    assert_eq!(c.points, pts);
    assert_eq!(c.frame_id.as_deref(), Some("camera"));
    assert_eq!(c.stamp_ns, Some(10));
}

#[test]
fn recording_to_a_file() {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("io_mcap_out.mcap");
    let pts = vec![Point3::new(1.0, 2.0, 3.0), Point3::new(f64::NAN, 0.0, -1.0)];
    let mut rec = SceneRecorder::create(&path).unwrap();
    record(&mut rec, &pts).unwrap();
    rec.finish().unwrap();
    let c = read_cloud(&path, &ReadOptions::default()).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(c.points[0], pts[0]);
    assert!(c.points[1].x.is_nan());
    // mismatched joint arrays are refused
    let mut rec = SceneRecorder::new(std::io::Cursor::new(Vec::new())).unwrap();
    assert!(rec.joint_state("/j", 0, &["a"], &[1.0, 2.0]).is_err());
    assert!(SceneRecorder::create(std::path::Path::new("/nonexistent/dir/x.mcap")).is_err());
}

#[test]
fn transforms_in_one_message_and_a_ros2_string_read_back() {
    let mut rec = SceneRecorder::new(std::io::Cursor::new(Vec::new())).unwrap();
    let urdf = "<robot name=\"r\"><link name=\"base\"/></robot>";
    rec.ros2_string("/robot_description", 0, urdf).unwrap();
    let pose = Isometry3::translation(0.1, 0.2, 0.3);
    for k in 0..3u64 {
        rec.frame_transforms(
            "/tf",
            k * 10_000_000,
            &[
                ("world", "base", pose),
                ("base", "l1", Isometry3::identity()),
            ],
        )
        .unwrap();
    }
    assert_eq!(
        rec.topics(),
        [
            (
                "/robot_description".to_string(),
                "std_msgs/msg/String".to_string()
            ),
            ("/tf".to_string(), "foxglove.FrameTransforms".to_string()),
        ]
    );
    assert!(rec.ros2_string("/x", 0, "a\0b").is_err());
    let bytes = rec.finish().unwrap().into_inner();
    let mut tf = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        match m.channel.topic.as_str() {
            "/robot_description" => {
                assert_eq!(m.channel.message_encoding, "cdr");
                assert_eq!(schema.encoding, "ros2msg");
                assert_eq!(std::str::from_utf8(&schema.data).unwrap(), "string data\n");
                // CDR: encapsulation header, then the length with its NUL, the bytes, the NUL
                assert_eq!(&m.data[..4], &[0, 1, 0, 0]);
                let n = u32::from_le_bytes(m.data[4..8].try_into().unwrap()) as usize;
                assert_eq!(n, urdf.len() + 1);
                assert_eq!(&m.data[8..8 + urdf.len()], urdf.as_bytes());
                assert_eq!(m.data[8 + urdf.len()], 0);
            }
            "/tf" => {
                let v: Value = serde_json::from_slice(&m.data).unwrap();
                let t = v["transforms"].as_array().unwrap();
                assert_eq!(t.len(), 2);
                assert_eq!(t[0]["child_frame_id"], "base");
                assert_eq!(t[0]["translation"]["z"], 0.3);
                assert_eq!(t[1]["parent_frame_id"], "base");
                assert_eq!(
                    t[1]["timestamp"]["nsec"].as_u64().unwrap(),
                    m.log_time % 1_000_000_000
                );
                tf += 1;
            }
            t => panic!("unexpected topic {t}"),
        }
    }
    assert_eq!(tf, 3);
}
