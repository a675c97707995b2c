//! The readers on the small fixtures of `tests/fixtures/clouds`, written by
//! hand or by `make_fixtures.py` (numpy and the Python `mcap` writer), so
//! independently of this crate's writers.

use std::path::{Path, PathBuf};

use goalgrasp::io::{list_topics, read_cloud, IoError, PointCloud, ReadOptions};
use nalgebra::Point3;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/clouds")
        .join(name)
}

fn read_with(name: &str, opts: &ReadOptions) -> Result<PointCloud, IoError> {
    read_cloud(&fixture(name), opts)
}

fn read(name: &str) -> PointCloud {
    match read_with(name, &ReadOptions::default()) {
        Ok(c) => c,
        Err(e) => panic!("{name}: {e}"),
    }
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn assert_same(got: &[Point3<f64>], want: &[Point3<f64>], tol: f64) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for k in 0..3 {
            let ok = same(g[k], w[k]) || (g[k] - w[k]).abs() <= tol;
            assert!(ok, "point {i} coord {k}: got {} want {}", g[k], w[k]);
        }
    }
}

fn to_f32(p: &[Point3<f64>]) -> Vec<Point3<f64>> {
    p.iter().map(|p| p.map(|c| f64::from(c as f32))).collect()
}

#[test]
fn npy_versions_orders_and_dtypes() {
    let reference = read("grid_f8.npy");
    assert_eq!((reference.width, reference.height), (20, 1));
    assert_eq!(reference.source, "npy <f8 c_order");
    assert!(reference.points[3].y.is_nan());
    assert_eq!(reference.points[7].z, f64::INFINITY);
    assert_eq!(reference.finite_count(), 18);
    let want = to_f32(&reference.points);
    for name in ["grid_be_f4_fortran_v2.npy", "grid_le_f4_v3.npy"] {
        let c = read(name);
        assert_eq!((c.width, c.height), (5, 4), "{name}");
        assert_same(&c.points, &want, 0.0);
    }
    assert_eq!(
        read("grid_be_f4_fortran_v2.npy").source,
        "npy >f4 fortran_order"
    );
}

#[test]
fn ply_binary_big_endian_faces_first() {
    let c = read("faces_first_be.ply");
    assert_eq!(c.source, "ply binary_big_endian");
    let want = read("ply_expected.npy");
    assert_same(&c.points, &want.points, 0.0);
    assert_eq!(c.points[0], Point3::new(0.5, -1.25, 2.0));
}

#[test]
fn ply_ascii_with_other_elements_and_lists() {
    let c = read("mesh_ascii.ply");
    assert_eq!(c.source, "ply ascii");
    assert_eq!((c.width, c.height), (4, 1));
    let want = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.5, 0.0, -2.25),
        Point3::new(0.0, f64::from(1e-3f32), f64::NAN),
        Point3::new(-4.0, 5.0, 6.0),
    ];
    assert_same(&c.points, &want, 0.0);
}

#[test]
fn pcd_v06_ascii_organized() {
    let c = read("organized_v06.pcd");
    assert_eq!(c.source, "pcd ascii");
    assert_eq!((c.width, c.height), (3, 2));
    assert_eq!(c.viewpoint, None);
    let want = to_f32(&[
        Point3::new(0.1, 0.2, 0.3),
        Point3::new(-1.0, -2.0, -3.0),
        Point3::new(f64::NAN, f64::NAN, f64::NAN),
        Point3::new(1.5, 2.5, 3.5),
        Point3::new(7.0, 8.0, 9.0),
        Point3::new(1e-2, -2e-2, 3.0),
    ]);
    assert_same(&c.points, &want, 0.0);
    assert_eq!(c.finite_count(), 5);
}

#[test]
fn foxglove_json_pose_applied_and_messages_selected() {
    let path = fixture("json_cloud.mcap");
    let topics = list_topics(&std::fs::read(&path).unwrap()).unwrap();
    let names: Vec<_> = topics
        .iter()
        .map(|t| (t.topic.as_str(), t.message_count))
        .collect();
    assert_eq!(names, [("/tf", 1), ("/cloud", 2)]);
    // Default: the first cloud topic (/tf comes first but is not a cloud), message 0.
    for k in 0..2 {
        let c = read_with(
            "json_cloud.mcap",
            &ReadOptions {
                message_index: k,
                ..ReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(c.source, format!("mcap /cloud foxglove.PointCloud #{k}"));
        assert_eq!(c.frame_id.as_deref(), Some("cam"));
        assert_eq!(
            c.stamp_ns,
            Some((1_700_000_000 + k as u64) * 1_000_000_000 + 250)
        );
        let want = read(&format!("json_cloud_expected_{k}.npy"));
        assert_eq!(c.len(), 7 + k);
        assert_same(&c.points, &want.points, 1e-12);
    }
    let e = read_with(
        "json_cloud.mcap",
        &ReadOptions {
            message_index: 2,
            ..ReadOptions::default()
        },
    );
    assert!(
        matches!(
            e,
            Err(IoError::MessageIndexOutOfRange {
                index: 2,
                count: 2,
                ..
            })
        ),
        "{e:?}"
    );
}

#[test]
fn pointcloud2_organized_padded_rows_both_endians() {
    let want = read("ros2_expected.npy");
    // default: /points_le, the first cloud topic
    let le = read("ros2_organized.mcap");
    assert_eq!(le.source, "mcap /points_le sensor_msgs/msg/PointCloud2 #0");
    assert_eq!((le.width, le.height), (3, 2));
    assert_eq!(le.frame_id.as_deref(), Some("camera_optical"));
    assert_eq!(le.stamp_ns, Some(1_700_000_000_000_000_500));
    assert_same(&le.points, &want.points, 0.0);
    let third = read_with(
        "ros2_organized.mcap",
        &ReadOptions {
            message_index: 2,
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!(third.stamp_ns, Some(1_700_000_002_000_000_500));
    let be = read_with(
        "ros2_organized.mcap",
        &ReadOptions {
            topic: Some("/points_be".into()),
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!((be.width, be.height), (3, 2));
    assert_same(&be.points, &want.points, 0.0);
}

#[test]
fn mcap_without_cloud_topic_says_what_is_there() {
    match read_with("no_cloud.mcap", &ReadOptions::default()) {
        Err(e @ IoError::NoCloudTopic { .. }) => {
            let msg = e.to_string();
            let IoError::NoCloudTopic { available } = e else {
                unreachable!()
            };
            assert_eq!(available, ["/tf", "/joint_states"]);
            assert!(msg.contains("/joint_states"), "{msg}");
        }
        other => panic!("expected NoCloudTopic, got {other:?}"),
    }
    let e = read_with(
        "no_cloud.mcap",
        &ReadOptions {
            topic: Some("/camera/points".into()),
            ..ReadOptions::default()
        },
    );
    match e {
        Err(IoError::TopicNotFound { topic, available }) => {
            assert_eq!(topic, "/camera/points");
            assert_eq!(available, ["/tf", "/joint_states"]);
        }
        other => panic!("expected TopicNotFound, got {other:?}"),
    }
}
