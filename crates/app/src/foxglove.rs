//! The Foxglove layout written beside a recording (`X.mcap` →
//! `X.foxglove-layout.json`, [`layout_path`]): a 3D panel that follows the
//! `world` frame with the recording's topics on (the robot from
//! `/robot_description`, the scene, the objects, the chosen arm's
//! candidates, the cloud) and plots of the joint positions and the gripper.
//! Import it in Foxglove (Layouts → Import from file) after opening the MCAP.
//!
//! The layout is built from what the recording holds ([`Recording`], which
//! [`crate::report::write_mcap`] returns), so it names no topic the file lacks.
//! Its format is Foxglove's layout JSON (`configById` of panels by
//! `Type!id`, the `layout` tree of splits); the 3D panel's keys are those of
//! its settings (`followTf`, `followMode`, `topics`, `layers`, `transforms`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::{json, Map, Value};

use crate::report::out_err;

/// The frame every entity of a recording is drawn in, and the 3D panel follows.
pub const WORLD: &str = "world";

/// What a recording holds, as its layout shows it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Every topic with its schema name, by topic.
    pub topics: Vec<(String, String)>,
    /// Topics the 3D panel lists but hides at first (the candidates of the
    /// arms that were not chosen).
    pub hidden: Vec<String>,
    /// The names on `/joint_states` (one plot series each), in order.
    pub joint_names: Vec<String>,
    /// The robot's link frames (their axes hidden: the robot is drawn instead).
    pub links: Vec<String>,
    /// Where the camera looks (world frame): the object.
    pub focus: [f64; 3],
}

/// The layout file beside the recording `mcap`: its name with the extension
/// `.foxglove-layout.json` instead of `.mcap` (or added, if it has none).
pub fn layout_path(mcap: &Path) -> PathBuf {
    mcap.with_extension("foxglove-layout.json")
}

/// Schemas the 3D panel draws (the ROS 2 JointState and JointTrajectory and
/// the gripper are plotted instead).
fn drawn(schema: &str) -> bool {
    matches!(
        schema,
        "foxglove.SceneUpdate" | "foxglove.PointCloud" | "std_msgs/msg/String"
    )
}

/// The layout as Foxglove's layout JSON.
pub fn layout_json(rec: &Recording) -> Value {
    let has = |topic: &str| rec.topics.iter().any(|(t, _)| t == topic);
    let mut topics = Map::new();
    for (t, schema) in rec.topics.iter().filter(|(_, s)| drawn(s)) {
        let visible = !rec.hidden.contains(t);
        let settings = match schema.as_str() {
            // the URDF layer: drawn from the topic, collision shapes when a
            // link has no visual (the embedded robots), in a light grey
            "std_msgs/msg/String" => json!({
                "visible": visible, "displayMode": "auto", "fallbackColor": "#c8ccd2",
            }),
            "foxglove.PointCloud" => json!({"visible": visible, "pointSize": 2}),
            _ => json!({"visible": visible}),
        };
        topics.insert(t.clone(), settings);
    }
    let mut transforms = Map::new();
    for l in &rec.links {
        transforms.insert(format!("frame:{l}"), json!({"visible": false}));
    }
    let [x, y, z] = rec.focus;
    let three_d = json!({
        "cameraState": {
            "perspective": true,
            "distance": 2.2,
            "phi": 55.0,
            "thetaOffset": 135.0,
            "target": [0.0, 0.0, 0.0],
            "targetOffset": [x, y, z],
            "targetOrientation": [0.0, 0.0, 0.0, 1.0],
            "fovy": 45.0,
            "near": 0.01,
            "far": 100.0,
        },
        "followMode": "follow-pose",
        "followTf": WORLD,
        "scene": {"transforms": {"showLabel": false, "axisScale": 0.5}},
        "transforms": transforms,
        "topics": topics,
        "layers": {
            "grid": {
                "layerId": "foxglove.Grid", "instanceId": "grid", "label": "Grid",
                "visible": true, "frameLocked": true, "frameId": WORLD,
                "size": 2, "divisions": 20, "lineWidth": 1, "color": "#248eff80",
                "position": [0.0, 0.0, 0.0], "rotation": [0.0, 0.0, 0.0], "order": 1,
            }
        },
        "publish": {
            "type": "point", "poseTopic": "/move_base_simple/goal", "pointTopic": "/clicked_point",
            "poseEstimateTopic": "/initialpose", "poseEstimateXDeviation": 0.5,
            "poseEstimateYDeviation": 0.5, "poseEstimateThetaDeviation": 0.26179939,
        },
        "imageMode": {},
    });
    let plot = |title: &str, paths: Vec<Value>| {
        json!({
            "paths": paths,
            "showLegend": true,
            "legendDisplay": "floating",
            "showPlotValuesInLegend": true,
            "showXAxisLabels": true,
            "showYAxisLabels": true,
            "isSynced": true,
            "xAxisVal": "timestamp",
            "sidebarDimension": 240,
            "foxglovePanelTitle": title,
        })
    };
    let mut config = Map::new();
    config.insert("3D!goalgrasp".into(), three_d);
    let mut plots = Vec::new();
    if has("/joint_states") && !rec.joint_names.is_empty() {
        let paths = rec
            .joint_names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                json!({
                    "value": format!("/joint_states.position[{i}]"),
                    "enabled": true, "timestampMethod": "receiveTime", "label": n,
                })
            })
            .collect();
        config.insert(
            "Plot!joints".into(),
            plot("joint positions (rad), /joint_states", paths),
        );
        plots.push("Plot!joints");
    }
    if has("/gripper") {
        let paths = vec![json!({
            "value": "/gripper.position[0]", "enabled": true,
            "timestampMethod": "receiveTime", "label": "opening (m)",
        })];
        config.insert(
            "Plot!gripper".into(),
            plot("gripper opening (m), /gripper", paths),
        );
        plots.push("Plot!gripper");
    }
    let layout = match plots.as_slice() {
        [] => json!("3D!goalgrasp"),
        [one] => {
            json!({"direction": "row", "first": "3D!goalgrasp", "second": one, "splitPercentage": 65})
        }
        [a, b, ..] => json!({
            "direction": "row", "first": "3D!goalgrasp", "splitPercentage": 65,
            "second": {"direction": "column", "first": a, "second": b, "splitPercentage": 70},
        }),
    };
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": layout,
    })
}

/// Stages the layout beside the recording `mcap` ([`layout_path`]) in
/// `outputs` and writes it there: it is renamed into place with the other
/// outputs when the command succeeds.
///
/// # Errors
/// As [`crate::output::Outputs::stage`], or if the file cannot be written.
pub fn stage_layout(
    outputs: &mut crate::output::Outputs,
    mcap: &Path,
    rec: &Recording,
) -> Result<()> {
    let path = layout_path(mcap);
    let staged = outputs.stage(&path)?;
    write_layout(&staged, rec).with_context(|| format!("writing {}", path.display()))
}

/// Writes the layout of `rec` to `path` (pretty JSON).
///
/// # Errors
/// If the file cannot be written.
pub fn write_layout(path: &Path, rec: &Recording) -> Result<()> {
    let text = serde_json::to_string_pretty(&layout_json(rec)).map_err(out_err)?;
    std::fs::write(path, text + "\n").map_err(out_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_sits_beside_the_recording() {
        assert_eq!(
            layout_path(Path::new("out/plan.mcap")),
            Path::new("out/plan.foxglove-layout.json")
        );
        assert_eq!(
            layout_path(Path::new("run")),
            Path::new("run.foxglove-layout.json")
        );
    }

    #[test]
    fn the_layout_names_only_topics_the_recording_has() {
        let rec = Recording {
            topics: vec![
                (
                    "/candidates/left/kept".into(),
                    "foxglove.SceneUpdate".into(),
                ),
                (
                    "/candidates/right/kept".into(),
                    "foxglove.SceneUpdate".into(),
                ),
                ("/robot_description".into(), "std_msgs/msg/String".into()),
                ("/tf".into(), "foxglove.FrameTransforms".into()),
            ],
            hidden: vec!["/candidates/right/kept".into()],
            links: vec!["torso".into()],
            ..Recording::default()
        };
        let v = layout_json(&rec);
        let topics = v["configById"]["3D!goalgrasp"]["topics"]
            .as_object()
            .unwrap();
        assert_eq!(topics.len(), 3);
        assert_eq!(topics["/candidates/left/kept"]["visible"], true);
        assert_eq!(topics["/candidates/right/kept"]["visible"], false);
        assert_eq!(topics["/robot_description"]["visible"], true);
        assert_eq!(v["configById"]["3D!goalgrasp"]["followTf"], "world");
        // no joint states: no plots, the 3D panel alone
        assert_eq!(v["layout"], "3D!goalgrasp");
    }
}
