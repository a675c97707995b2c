//! The readers on the real clouds of `shared/data/clouds`.

use std::path::Path;

use goalgrasp::io::{
    list_cloud_topics, list_topics, read_cloud, read_cloud_bytes, CloudFormat, IoError, ReadOptions,
};

const MILK_PCD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/pcd/milk_color.pcd"
);
const MUG_PCD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/pcd/table_scene_mug_stereo_textured.pcd"
);
const MILK_ROS2: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/mcap/milk_pointcloud2.mcap"
);
const MILK_FOX: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/mcap/milk_foxglove.mcap"
);
const MUG_ROS2: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/clouds/mcap/table_mug_pointcloud2.mcap"
);

fn read(path: &str) -> goalgrasp::io::PointCloud {
    match read_cloud(Path::new(path), &ReadOptions::default()) {
        Ok(c) => c,
        Err(e) => panic!("{path}: {e}"),
    }
}

#[test]
fn milk_pcd_binary_compressed() {
    let c = read(MILK_PCD);
    assert_eq!(c.len(), 13_704);
    assert_eq!((c.width, c.height), (13_704, 1));
    assert_eq!(c.source, "pcd binary_compressed");
    assert_eq!(c.finite_count(), 13_704);
    // A Kinect scan of a carton in front of the camera, optical frame (z forward).
    let zmin = c.points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let zmax = c
        .points
        .iter()
        .map(|p| p.z)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(zmin > 0.3 && zmax < 3.0, "z range {zmin}..{zmax}");
    assert!(zmax - zmin > 0.02);
    let vp = c.viewpoint.expect("VIEWPOINT");
    assert_eq!(vp, nalgebra::Isometry3::identity());
}

#[test]
fn mug_pcd_organized_with_nans() {
    let c = read(MUG_PCD);
    assert_eq!((c.width, c.height), (640, 480));
    assert_eq!(c.len(), 307_200);
    assert!(c.is_organized());
    let finite = c.finite_count();
    assert!(finite > 100_000 && finite < 307_200, "finite {finite}");
    // NaNs are kept as they are in the file.
    assert!(c.points.iter().any(|p| p.x.is_nan()));
    // VIEWPOINT 0 0 0 0 1 0 0: half turn about x.
    let vp = c.viewpoint.expect("VIEWPOINT");
    let r = vp.rotation * nalgebra::Vector3::y();
    assert!((r + nalgebra::Vector3::y()).norm() < 1e-12);
}

#[test]
fn milk_mcaps_equal_the_pcd_point_for_point() {
    let pcd = read(MILK_PCD);
    let ros = read(MILK_ROS2);
    assert_eq!(
        ros.source,
        "mcap /camera/points sensor_msgs/msg/PointCloud2 #0"
    );
    assert_eq!(ros.frame_id.as_deref(), Some("camera"));
    assert_eq!(ros.stamp_ns, Some(1_700_000_000_000_000_000));
    assert_eq!((ros.width, ros.height), (13_704, 1));
    assert_eq!(ros.points, pcd.points);

    let fox = read(MILK_FOX);
    assert_eq!(fox.source, "mcap /cloud foxglove.PointCloud #0");
    assert_eq!(fox.frame_id.as_deref(), Some("camera"));
    assert_eq!(fox.stamp_ns, Some(1_700_000_000_000_000_000));
    assert_eq!(fox.points, pcd.points);
}

#[test]
fn mug_mcap_is_the_finite_part_of_the_pcd() {
    let pcd = read(MUG_PCD);
    let ros = read(MUG_ROS2);
    assert_eq!(ros.height, 1);
    assert_eq!(ros.points, pcd.finite_points());
    assert_eq!(ros.finite_count(), ros.len());
}

#[test]
fn topics_of_the_foxglove_file() {
    let bytes = std::fs::read(MILK_FOX).unwrap();
    let all = list_topics(&bytes).unwrap();
    let names: Vec<&str> = all.iter().map(|t| t.topic.as_str()).collect();
    for t in ["/cloud", "/tf", "/scene", "/grasps"] {
        assert!(names.contains(&t), "{t} missing from {names:?}");
    }
    assert!(all
        .iter()
        .all(|t| t.message_count == 1 && t.message_encoding == "protobuf"));
    let clouds = list_cloud_topics(&bytes).unwrap();
    assert_eq!(clouds.len(), 1);
    assert_eq!(clouds[0].topic, "/cloud");
    assert_eq!(clouds[0].schema_name, "foxglove.PointCloud");

    let bytes = std::fs::read(MILK_ROS2).unwrap();
    let clouds = list_cloud_topics(&bytes).unwrap();
    assert_eq!(clouds.len(), 1);
    assert_eq!(clouds[0].topic, "/camera/points");
    assert_eq!(clouds[0].schema_name, "sensor_msgs/msg/PointCloud2");
    assert_eq!(clouds[0].message_encoding, "cdr");
}

#[test]
fn topic_selection_errors_on_real_files() {
    let bytes = std::fs::read(MILK_FOX).unwrap();
    let opts = |topic: &str, index| ReadOptions {
        topic: Some(topic.into()),
        message_index: index,
        ..ReadOptions::default()
    };
    let c = read_cloud_bytes(&bytes, CloudFormat::Mcap, &opts("/cloud", 0)).unwrap();
    assert_eq!(c.len(), 13_704);
    match read_cloud_bytes(&bytes, CloudFormat::Mcap, &opts("/nope", 0)) {
        Err(IoError::TopicNotFound { topic, available }) => {
            assert_eq!(topic, "/nope");
            assert!(available.contains(&"/cloud".to_string()));
            assert!(available.contains(&"/tf".to_string()));
        }
        other => panic!("expected TopicNotFound, got {other:?}"),
    }
    match read_cloud_bytes(&bytes, CloudFormat::Mcap, &opts("/tf", 0)) {
        Err(IoError::UnsupportedSchema {
            topic, schema_name, ..
        }) => {
            assert_eq!(topic, "/tf");
            assert_eq!(schema_name, "foxglove.FrameTransform");
        }
        other => panic!("expected UnsupportedSchema, got {other:?}"),
    }
    match read_cloud_bytes(&bytes, CloudFormat::Mcap, &opts("/cloud", 1)) {
        Err(IoError::MessageIndexOutOfRange {
            topic,
            index,
            count,
        }) => {
            assert_eq!((topic.as_str(), index, count), ("/cloud", 1, 1));
        }
        other => panic!("expected MessageIndexOutOfRange, got {other:?}"),
    }
    // max_points bounds MCAP clouds too.
    let small = ReadOptions {
        max_points: 1000,
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_cloud_bytes(&bytes, CloudFormat::Mcap, &small),
        Err(IoError::TooLarge {
            claimed: 13_704,
            max: 1000,
            ..
        })
    ));
}
