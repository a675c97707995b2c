//! The robot in a recording: its URDF on `/robot_description` and its link
//! frames on `/tf_static` and `/tf`, named as the URDF names its links, so
//! Foxglove's URDF layer draws the robot and poses it.
//!
//! Frames as ROS 2's `robot_state_publisher` sends them: one transform per
//! URDF joint, its child link in its parent link, and `world → root link`
//! (the arms' base frame is the world the scene is given in). The fixed ones
//! once at the recording's start on `/tf_static`; the movable ones (every
//! arm's joints, the fingers) at every sample of the motion on `/tf`.
//! Foxglove's URDF layer adds each joint's transform at its zero position (at
//! time 0) for the same parent and child, so these take over from them without
//! re-parenting a frame (a frame that changes parent loses its history in
//! Foxglove's transform tree).

use std::collections::HashMap;

use anyhow::Result;
use nalgebra::Isometry3;

use goalgrasp::io::SceneRecorder;
use goalgrasp::kinematics::{JointInfo, JointKind, RobotDescription};
use goalgrasp::Scene;

use crate::report::out_err;

pub(super) use crate::foxglove::WORLD;

/// The joint positions of the whole robot at one instant, by joint name:
/// every arm at its home (as the planner holds the arms it does not move),
/// the moving arm's joints and fingers as given; any other movable joint at 0
/// clamped into its limits (as [`RobotDescription::chain_with_positions`]
/// holds an unnamed joint).
pub(super) struct Posture<'a> {
    scene: &'a Scene,
    held: HashMap<String, f64>,
}

impl<'a> Posture<'a> {
    /// Every arm at home.
    pub(super) fn home(scene: &'a Scene) -> Self {
        let mut held = HashMap::new();
        for a in &scene.arms {
            for (n, q) in a.model.joint_names().iter().zip(&a.home) {
                held.insert(n.to_string(), *q);
            }
        }
        Posture { scene, held }
    }

    /// Arm `arm` at `q` (its chain's joints, in order: `names`) with its
    /// gripper `opening` (m) apart: each prismatic joint of a finger link the
    /// scene names ([`goalgrasp::scene::Arm::finger_links`]) moves half the
    /// opening, as the two jaws of a parallel gripper do.
    pub(super) fn set_arm(&mut self, arm: usize, names: &[String], q: &[f64], opening: f64) {
        for (n, v) in names.iter().zip(q) {
            self.held.insert(n.clone(), *v);
        }
        let robot = &self.scene.robot;
        for link in &self.scene.arms[arm].finger_links {
            let joint = robot
                .link_id(link)
                .and_then(|l| robot.links[l].parent_joint)
                .map(|j| &robot.joints[j]);
            if let Some(j) = joint.filter(|j| j.kind == JointKind::Prismatic) {
                self.held.insert(j.name.clone(), 0.5 * opening);
            }
        }
    }

    /// The position of joint `j`, clamped into its limits.
    pub(super) fn of(&self, j: &JointInfo) -> f64 {
        let (lo, hi) = (j.lower.min(j.upper), j.upper.max(j.lower));
        self.held.get(&j.name).copied().unwrap_or(0.0).clamp(lo, hi)
    }
}

/// Writes the robot's URDF on `/robot_description` (a ROS 2
/// `std_msgs/msg/String` at `stamp_ns`, the recording's start, as ROS 2 latches it; mesh URIs made
/// absolute by [`goalgrasp::viewer::urdf_for_viewer`]) and the fixed frames on
/// `/tf_static`: `world → root link` and every fixed joint's transform.
/// Returns the URDF's link names.
pub(super) fn write_description<W: std::io::Write + std::io::Seek>(
    rec: &mut SceneRecorder<W>,
    scene: &Scene,
    arm: usize,
    stamp_ns: u64,
) -> Result<Vec<String>> {
    let urdf = goalgrasp::viewer::urdf_for_viewer(scene).map_err(out_err)?;
    rec.ros2_string("/robot_description", stamp_ns, &urdf.text)
        .map_err(out_err)?;
    let robot = &scene.robot;
    let home = Posture::home(scene);
    let mut fixed = vec![(
        WORLD.to_string(),
        robot.root_name().to_string(),
        root_in_world(robot, scene, arm, &home)?,
    )];
    fixed.extend(
        robot
            .joint_transforms(|j| home.of(j))
            .into_iter()
            .filter(|t| !t.movable)
            .map(|t| (t.parent.to_string(), t.child.to_string(), t.pose)),
    );
    rec.frame_transforms("/tf_static", stamp_ns, &fixed)
        .map_err(out_err)?;
    Ok(robot.links.iter().map(|l| l.name.clone()).collect())
}

/// Writes the movable joints' transforms at `posture` on `/tf` at `stamp_ns`.
pub(super) fn write_posture<W: std::io::Write + std::io::Seek>(
    rec: &mut SceneRecorder<W>,
    robot: &RobotDescription,
    stamp_ns: u64,
    posture: &Posture<'_>,
) -> Result<()> {
    let moving: Vec<(&str, &str, Isometry3<f64>)> = robot
        .joint_transforms(|j| posture.of(j))
        .into_iter()
        .filter(|t| t.movable)
        .map(|t| (t.parent, t.child, t.pose))
        .collect();
    if moving.is_empty() {
        return Ok(());
    }
    rec.frame_transforms("/tf", stamp_ns, &moving)
        .map_err(out_err)
}

/// The URDF's root link in the world: the world is the base frame of the
/// arms' chains (scene coordinates are given in it), so the root sits at the
/// inverse of the base link's pose in the root frame (identity when the base
/// is the root, as for the embedded robots).
fn root_in_world(
    robot: &RobotDescription,
    scene: &Scene,
    arm: usize,
    home: &Posture<'_>,
) -> Result<Isometry3<f64>> {
    let base = &scene.arms[arm].model.base;
    Ok(robot
        .link_in_root(base, |j| home.of(j))
        .map_err(out_err)?
        .inverse())
}
