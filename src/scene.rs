//! Scene files (TOML): the robot and its arms, the hand, the table and
//! obstacles, the camera, the object's goal, and the options of every stage.
//!
//! Relative paths resolve against the scene file's folder; `embedded:NAME`
//! names the robots compiled into the library ([`crate::assets`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{GoalBlocker, SceneError};
use crate::grasp_gen::{hold, Hand};
use crate::kinematics::{
    CollisionOptions, CollisionWorld, Geometry, Model, Obstacle, PackageRoots, RobotDescription,
};
use crate::motion::timing::{JointValues, DEFAULT_GRIPPER_SPEED, DEFAULT_MAX_ACCELERATION};
use crate::motion::DEFAULT_CARRY_CLEARANCE;
use crate::strategy::{Strategy, Validation};
use crate::Error;

/// How far the object at its goal may sink into the table (m) before
/// [`Scene::goal_collision`] calls it inside the table: the fit's error at the
/// resting contact.
pub const GOAL_TABLE_SLACK: f64 = 0.01;

/// A pose written as `xyz` (m) and `rpy` (rad, URDF convention).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw.
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseSpec {
    /// As an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }
}

/// One arm: a chain of the robot, its home configuration, and the links the
/// grasped object may touch.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Name used in reports ("left", "right", "arm").
    pub name: String,
    /// Base link of the chain (the robot's root for a fixed robot).
    pub base: String,
    /// Tip link: the tool frame (TCP) of the hand.
    pub tip: String,
    /// Configuration the robot starts from.
    pub home: Vec<f64>,
    /// Links the object may touch; default: links named `*hand*` or `*finger*` carried by the last joint.
    #[serde(default)]
    pub touch_links: Option<Vec<String>>,
    /// The robot's finger links, which the planner replaces by the hand's finger
    /// boxes at the opening of each move; default: links named `*finger*`
    /// carried by the last joint.
    #[serde(default)]
    pub finger_links: Option<Vec<String>>,
    /// The robot's own hand links (besides the fingers), whose collision shapes
    /// the hand file's body replaces, so that any hand collides as itself on
    /// any robot; default: the links named `*hand*` or `*gripper*` with
    /// collision shapes, carried by the last joint. `[]` replaces none (a robot
    /// without a hand of its own, or one whose URDF already models this hand:
    /// its shapes then stay, and the hand file's body is added on its
    /// `tip_link`).
    #[serde(default)]
    pub hand_links: Option<Vec<String>>,
}

/// The robot.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF path, or `embedded:panda_arm` / `embedded:bimanual`.
    pub urdf: String,
    /// SRDF path (or `embedded:...`); without one, never/always pairs are sampled.
    #[serde(default)]
    pub srdf: Option<String>,
    /// Where `package://` URIs resolve (`DIR` or `NAME=DIR`).
    #[serde(default)]
    pub package_roots: Vec<String>,
    /// The arms to plan with; with several, each plans and the better is kept.
    pub arms: Vec<ArmSpec>,
}

/// A box (the table, an obstacle).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Name in collision reports.
    #[serde(default = "table_name")]
    pub name: String,
    /// Centre of the box in the world (robot base) frame.
    pub center: [f64; 3],
    /// Full size along x, y, z.
    pub size: [f64; 3],
    /// Yaw about z (rad).
    #[serde(default)]
    pub yaw: f64,
}

fn table_name() -> String {
    "table".into()
}

impl BoxSpec {
    /// The box as an obstacle.
    pub fn obstacle(&self) -> Obstacle {
        Obstacle {
            name: self.name.clone(),
            pose: Isometry3::from_parts(
                Translation3::new(self.center[0], self.center[1], self.center[2]),
                UnitQuaternion::from_euler_angles(0.0, 0.0, self.yaw),
            ),
            geometry: Geometry::Box {
                half_extents: Vector3::new(self.size[0], self.size[1], self.size[2]) * 0.5,
            },
        }
    }

    /// Height of the top face.
    pub fn top(&self) -> f64 {
        self.center[2] + 0.5 * self.size[2]
    }
}

/// The camera that recorded the cloud.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Camera optical frame (z forward, x right, y down) in the world frame.
    pub pose: PoseSpec,
    /// Frame the cloud's points are in: `camera` (default) or `world`.
    #[serde(default)]
    pub cloud_frame: CloudFrame,
}

/// The frame a scene's cloud is recorded in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CloudFrame {
    /// The camera's optical frame: the scene's camera pose takes it to the world.
    #[default]
    Camera,
    /// The world (robot base) frame already.
    World,
}

impl CloudFrame {
    /// The name scene files use (`camera`, `world`).
    pub fn name(self) -> &'static str {
        match self {
            CloudFrame::Camera => "camera",
            CloudFrame::World => "world",
        }
    }
}

impl std::str::FromStr for CloudFrame {
    type Err = String;

    /// `camera` or `world`; anything else is an error naming both.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [CloudFrame::Camera, CloudFrame::World]
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| format!("unknown cloud frame `{s}` (camera, world)"))
    }
}

/// Where the object must go.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// The object's centre at the goal (x, y; z is the resting height on the table unless `z` is given).
    pub xy: [f64; 2],
    /// Explicit height of the object's centre at the goal.
    #[serde(default)]
    pub z: Option<f64>,
    /// Rotation of the object about the vertical between the start and the goal (rad).
    #[serde(default)]
    pub yaw: f64,
}

/// The object.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Goal.
    pub goal: GoalSpec,
    /// Pick the object whose centre is nearest to this world point (default:
    /// the largest within `max_range`); it must lie within 5 cm of the object's
    /// bounding sphere.
    #[serde(default)]
    pub near: Option<[f64; 3]>,
    /// Pick the object with this id (as `goalgrasp objects` lists them; not
    /// with `near`).
    #[serde(default)]
    pub id: Option<usize>,
    /// The true start pose (for tests and studies; the pipeline never reads it).
    #[serde(default)]
    pub start: Option<PoseSpec>,
}

/// One task of a scene with several objects (`[[tasks]]`, [`crate::sequence`]):
/// which object of the cloud to move, by exactly one of `id`, `near` or
/// `size_rank`, and where it must go.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The object with this id (as `goalgrasp objects` lists them).
    #[serde(default)]
    pub id: Option<usize>,
    /// The object whose centre is nearest this world point (within 5 cm of
    /// its bounding sphere, as `[object] near`).
    #[serde(default)]
    pub near: Option<[f64; 3]>,
    /// The object of this size rank among those within range: 0 is the
    /// largest (the most points, as `goalgrasp objects` orders them).
    #[serde(default)]
    pub size_rank: Option<usize>,
    /// Goal.
    pub goal: GoalSpec,
}

/// How a task names its object ([`TaskSpec::choice`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskObject {
    /// By id.
    Id(usize),
    /// The object nearest this world point.
    Near([f64; 3]),
    /// By size rank (0 = largest).
    SizeRank(usize),
}

impl TaskSpec {
    /// The task's choice of its object; `None` unless exactly one of `id`,
    /// `near`, `size_rank` is given ([`crate::limits::check_scene`] refuses
    /// such a scene on load).
    pub fn choice(&self) -> Option<TaskObject> {
        match (self.id, self.near, self.size_rank) {
            (Some(id), None, None) => Some(TaskObject::Id(id)),
            (None, Some(p), None) => Some(TaskObject::Near(p)),
            (None, None, Some(k)) => Some(TaskObject::SizeRank(k)),
            _ => None,
        }
    }
}

/// Options of the stages; every field has a default.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OptionsSpec {
    /// Seed of every random choice.
    pub seed: u64,
    /// Mirror the view about a symmetry plane before fitting.
    pub mirror: bool,
    /// Ranking strategy: mg-goal, mg-start, mg-mean, random, generated.
    pub strategy: Strategy,
    /// Checks before ranking: `full` (the default: the paper's and the task's
    /// straight moves at both ends) or `paper` (Algorithms 1 and 2 only).
    pub validation: Validation,
    /// Spacing of the grasp samples on the superquadric (m).
    pub grasp_spacing: f64,
    /// Tilted grasps at ±this angle about the closing axis (deg); 0 = none.
    pub tilt_deg: f64,
    /// IK solutions per grasp for m_g.
    pub ik_solutions: usize,
    /// Grasps tried in rank order before giving up.
    pub max_grasps_tried: usize,
    /// IK-BiRRT iterations per phase.
    pub planner_iterations: usize,
    /// Pre-grasp retreat (m).
    pub pregrasp: f64,
    /// Lift above the table during transport (m).
    pub lift: f64,
    /// Collision margin (m).
    pub margin: f64,
    /// Joint acceleration limits (rad/s²): one value or one per joint of every
    /// arm (URDF carries none).
    pub max_acceleration: JointValues,
    /// Joint velocity limits (rad/s), one value or one per joint: they cap the
    /// URDF's and stand in for missing ones. Default: the URDF's.
    pub max_velocity: Option<JointValues>,
    /// Factor in (0, 1] on every velocity limit (MoveIt's `velocity_scaling_factor`).
    pub velocity_scale: f64,
    /// Factor in (0, 1] on every acceleration limit (MoveIt's `acceleration_scaling_factor`).
    pub acceleration_scale: f64,
    /// The gripper's opening speed (m/s).
    pub gripper_speed: f64,
    /// The clearance the carried object keeps to everything on the transport (m).
    pub carry_clearance: f64,
    /// The longest tool path of a reach or transport, as a multiple of the
    /// straight distance, before the next grasps are tried for a straighter
    /// motion (≥ 1; `inf`: keep the first grasp that plans).
    pub max_detour: f64,
    /// Friction coefficient of the fingers' pads on the object (> 0), for the
    /// holding check ([`crate::grasp_gen::hold`]).
    pub mu: f64,
    /// Torsional (soft-finger) friction of a pad (m): the torque about the
    /// contact normal resisted per newton of normal force (≥ 0).
    pub torsional_friction: f64,
    /// The object's mass (kg); default: the fitted superquadric's volume × `density`.
    pub mass: Option<f64>,
    /// The object's density (kg/m³) when `mass` is not given.
    pub density: f64,
    /// Grasps whose holding margin (how far the load may grow in its worst
    /// direction before the object slips) is below this are rejected as
    /// `cannot_hold`; 0 turns the check off (margins are still reported if the
    /// hand has a `max_grip_force`).
    pub min_holding_margin: f64,
    /// How deep (m) a point seen on the object must lie inside an open finger's
    /// path to the grasp to count against the grasp: the sensor's depth noise
    /// ([`crate::grasp_gen::seen`]).
    pub seen_tolerance: f64,
    /// Grasps whose open fingers pass through this many seen points or more are
    /// rejected as `seen_surface`; 0 turns the check off.
    pub seen_min_points: usize,
    /// Objects whose centre is farther from the camera than this (m) are
    /// neither chosen by default nor clutter (a wall, a chair behind the
    /// table); default: no limit.
    pub max_range: Option<f64>,
    /// Plan on a fit the quality gate refuses (a cluster that is not one whole
    /// object: a large residual, few inliers, cut by the image border) instead
    /// of stopping with an error.
    pub allow_partial: bool,
    /// Whether `plan` hands the object over between two arms where no arm
    /// can do both ends (`auto`, the default) or not (`never`).
    pub handover: crate::handover::HandoverMode,
}

impl Default for OptionsSpec {
    fn default() -> Self {
        Self {
            seed: 0,
            mirror: true,
            strategy: Strategy::MgGoal,
            validation: Validation::Full,
            grasp_spacing: 0.02,
            tilt_deg: 30.0,
            ik_solutions: 24,
            max_grasps_tried: 20,
            planner_iterations: 3000,
            pregrasp: 0.06,
            lift: 0.05,
            margin: 0.0,
            max_acceleration: JointValues::All(DEFAULT_MAX_ACCELERATION),
            max_velocity: None,
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            gripper_speed: DEFAULT_GRIPPER_SPEED,
            carry_clearance: DEFAULT_CARRY_CLEARANCE,
            max_detour: crate::motion::MAX_DETOUR,
            mu: hold::DEFAULT_MU,
            torsional_friction: hold::DEFAULT_TORSIONAL_FRICTION,
            mass: None,
            density: hold::DEFAULT_DENSITY,
            min_holding_margin: hold::DEFAULT_MIN_HOLDING_MARGIN,
            seen_tolerance: crate::grasp_gen::seen::DEFAULT_SEEN_TOLERANCE,
            seen_min_points: crate::grasp_gen::seen::DEFAULT_SEEN_MIN_POINTS,
            max_range: None,
            allow_partial: false,
            handover: crate::handover::HandoverMode::Auto,
        }
    }
}

/// A scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// The robot.
    pub robot: RobotSpec,
    /// Hand description file (TOML) or `embedded:franka_hand`.
    #[serde(default = "default_hand")]
    pub hand: String,
    /// The table. `[table] auto = true` (with at most a `name`) takes it from
    /// the cloud instead: the plane found, its seen extent, 5 cm thick
    /// ([`SceneSpec::table_from_cloud`]); this field is then `None`.
    pub table: Option<BoxSpec>,
    /// `[table] auto = true`: the name of the table to take from the cloud.
    #[serde(skip)]
    pub table_from_cloud: Option<String>,
    /// Other obstacles (boxes).
    #[serde(default)]
    pub obstacles: Vec<BoxSpec>,
    /// The camera.
    pub camera: CameraSpec,
    /// The object.
    pub object: ObjectSpec,
    /// Stage options.
    #[serde(default)]
    pub options: OptionsSpec,
    /// Several objects moved in one plan, one `[[tasks]]` entry each
    /// ([`crate::sequence`]); empty: the one `[object]`. With tasks, `[object]`
    /// may be left out: the single-object commands then take the first task's
    /// object (by its `id` or `near`; else the largest) and goal.
    #[serde(default)]
    pub tasks: Vec<TaskSpec>,
}

/// The scene file's spec; `[table] auto = true` is taken out of the TOML
/// before the rest is read (into [`SceneSpec::table_from_cloud`]).
fn parse_spec(text: &str) -> Result<SceneSpec, Error> {
    let value: toml::Table = toml::from_str(text).map_err(SceneError::Toml)?;
    if let Some(object) = object_of_first_task(&value) {
        let mut value = value;
        value.insert("object".into(), toml::Value::Table(object));
        return parse_spec(&value.to_string());
    }
    let auto = value
        .get("table")
        .and_then(|t| t.as_table())
        .and_then(|t| t.get("auto"));
    let Some(auto) = auto else {
        // read from the text, so that errors point at lines
        return Ok(toml::from_str(text).map_err(SceneError::Toml)?);
    };
    let bad = |why: String| Error::from(SceneError::AutoTable(why));
    if auto.as_bool() != Some(true) {
        return Err(bad(format!(
            "table.auto = {auto}: set it to true to take the table from the cloud, or leave it out and give center and size"
        )));
    }
    let mut value = value;
    let table = value
        .remove("table")
        .and_then(|t| t.as_table().cloned())
        .unwrap_or_default();
    if let Some(k) = table.keys().find(|k| *k != "auto" && *k != "name") {
        return Err(bad(format!(
            "table.auto = true takes the table from the cloud: `{k}` cannot be given with it (only `name`)"
        )));
    }
    let name = match table.get("name") {
        Some(n) => n
            .as_str()
            .ok_or_else(|| bad("table.name must be a string".into()))?
            .to_string(),
        None => table_name(),
    };
    let mut spec: SceneSpec = value.try_into().map_err(SceneError::Toml)?;
    spec.table_from_cloud = Some(name);
    Ok(spec)
}

/// A scene of `[[tasks]]` without `[object]`: the `[object]` its first task
/// stands for (its `goal`, and its `id` or `near`), for the commands that move
/// one object. `None` if the scene has an `[object]` or no tasks.
fn object_of_first_task(value: &toml::Table) -> Option<toml::Table> {
    if value.contains_key("object") {
        return None;
    }
    let first = value.get("tasks")?.as_array()?.first()?.as_table()?;
    first.get("goal")?;
    Some(
        ["goal", "id", "near"]
            .into_iter()
            .filter_map(|k| Some((k.to_string(), first.get(k)?.clone())))
            .collect(),
    )
}

/// Thickness (m) of a table taken from the cloud: a slab under the plane found,
/// enough to keep the arm above it.
pub const AUTO_TABLE_THICKNESS: f64 = 0.05;

/// The table box of the plane `plane` (world frame, normal up) seen at
/// `points`: level within [`crate::error::TABLE_TILT_DEG`], its footprint the
/// seen points' extent along their principal axes (1st to 99th percentile),
/// [`AUTO_TABLE_THICKNESS`] thick under the plane.
///
/// # Errors
/// [`PlanningError::NoTableInCloud`] if there is no plane, too few points, or
/// the plane is tilted.
pub fn table_from_cloud(
    name: &str,
    plane: Option<&sq_fit::Plane>,
    points: &[Point3<f64>],
) -> Result<BoxSpec, crate::error::PlanningError> {
    use crate::error::PlanningError;
    let none = |why: String| PlanningError::NoTableInCloud {
        name: name.to_string(),
        why,
    };
    let Some(p) = plane else {
        return Err(none("no table plane was found".into()));
    };
    let tilt = p.normal.z.clamp(-1.0, 1.0).acos().to_degrees();
    if tilt > crate::error::TABLE_TILT_DEG {
        return Err(none(format!(
            "the plane found is tilted {tilt:.1}° from the world's z (at most {}° for a table)",
            crate::error::TABLE_TILT_DEG
        )));
    }
    if points.len() < 10 {
        return Err(none(format!("only {} points lie on it", points.len())));
    }
    let n = points.len() as f64;
    let c = points.iter().fold(Vector3::zeros(), |a, q| a + q.coords) / n;
    let flat: Vec<nalgebra::Point2<f64>> = points
        .iter()
        .map(|q| nalgebra::Point2::new(q.x, q.y))
        .collect();
    let (major, minor) = sq_fit::objects::principal_2d(&flat);
    let yaw = major.y.atan2(major.x);
    let (u, v) = (
        Vector3::new(major.x, major.y, 0.0),
        Vector3::new(minor.x, minor.y, 0.0),
    );
    let span = |axis: &Vector3<f64>| {
        let mut t: Vec<f64> = points.iter().map(|q| (q.coords - c).dot(axis)).collect();
        t.sort_by(f64::total_cmp);
        let k = |f: f64| t[((t.len() - 1) as f64 * f).round() as usize];
        (k(0.01), k(0.99))
    };
    let (u0, u1) = span(&u);
    let (v0, v1) = span(&v);
    let mid = c + u * (0.5 * (u0 + u1)) + v * (0.5 * (v0 + v1));
    // the plane's height over the footprint's centre
    let top = (p.offset - p.normal.x * mid.x - p.normal.y * mid.y) / p.normal.z;
    Ok(BoxSpec {
        name: name.to_string(),
        center: [mid.x, mid.y, top - 0.5 * AUTO_TABLE_THICKNESS],
        size: [u1 - u0, v1 - v0, AUTO_TABLE_THICKNESS],
        yaw,
    })
}

/// A hand fits an arm's flange if its body, mounted, meets no link of the
/// arm that moves against it (links on other joints than the last, SRDF or
/// not) at the home configuration: a body inside the wrist would make every
/// configuration near home a collision.
fn check_hand_fits(
    model: &Model,
    home: &[f64],
    hand_link: &str,
    hand: &str,
    arm: &str,
) -> Result<(), Error> {
    use crate::kinematics::{CollisionOptions, CollisionWorld};
    let Some(host) = model.links.iter().position(|l| l.name == hand_link) else {
        return Ok(());
    };
    let world = CollisionWorld::new(
        Arc::new(model.clone()),
        &CollisionOptions {
            srdf: None,
            sample_disabled_pairs: 0,
            ..CollisionOptions::default()
        },
    )
    .map_err(|source| SceneError::Arm {
        arm: arm.to_string(),
        source,
    })?;
    let last = model.dof();
    let hit: Vec<&str> = world
        .colliding_link_pairs(home)
        .into_iter()
        .filter_map(|(i, j)| match (i == host, j == host) {
            (true, false) => Some(j),
            (false, true) => Some(i),
            _ => None,
        })
        .filter(|&k| model.links[k].frame != last)
        .map(|k| model.links[k].name.as_str())
        .collect();
    if hit.is_empty() {
        Ok(())
    } else {
        Err(SceneError::HandDoesNotFit {
            hand: hand.to_string(),
            arm: arm.to_string(),
            links: hit.join(", "),
        }
        .into())
    }
}

fn default_hand() -> String {
    "embedded:franka_hand".into()
}

/// An arm ready to plan with.
#[derive(Clone, Debug)]
pub struct Arm {
    /// Its name.
    pub name: String,
    /// The chain.
    pub model: Arc<Model>,
    /// Home configuration.
    pub home: Vec<f64>,
    /// Links the object may touch.
    pub touch_links: Vec<String>,
    /// The robot's finger links (replaced by the hand's finger boxes in the moves).
    pub finger_links: Vec<String>,
    /// The link that carries the hand's body (see [`ArmSpec::hand_links`]):
    /// the first robot hand link it replaced, else the hand's `tip_link`.
    pub hand_link: String,
}

/// A loaded, checked scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// What the file said.
    pub spec: SceneSpec,
    /// The robot.
    pub robot: RobotDescription,
    /// The URDF text the robot was loaded from (what a recording publishes).
    pub urdf: String,
    /// SRDF text, if any.
    pub srdf: Option<String>,
    /// The arms.
    pub arms: Vec<Arm>,
    /// The hand, parsed once from its file.
    pub hand: Hand,
    /// Folder relative paths resolve against.
    pub base_dir: PathBuf,
}

/// Where `package://` and relative mesh paths of a scene's URDF resolve: the
/// scene's `robot.package_roots` (`DIR` or `NAME=DIR`, relative to the
/// scene's folder), then the folder itself.
pub(crate) fn package_roots(package_roots: &[String], base_dir: &Path) -> PackageRoots {
    let mut roots = PackageRoots {
        base_dir: Some(base_dir.to_path_buf()),
        ..PackageRoots::default()
    };
    for r in package_roots {
        let (name, dir) = r
            .split_once('=')
            .map_or((None, r.as_str()), |(n, d)| (Some(n), d));
        let dir = base_dir.join(dir).display().to_string();
        roots.push_arg(&name.map_or(dir.clone(), |n| format!("{n}={dir}")));
    }
    roots
}

fn read_text(base: &Path, spec: &str, embedded: &[(&str, &'static str)]) -> Result<String, Error> {
    match crate::assets::embedded(spec, embedded) {
        Some(Ok(text)) => Ok(text.to_string()),
        Some(Err(have)) => Err(SceneError::NoEmbedded {
            name: spec.trim_start_matches("embedded:").to_string(),
            have,
        }
        .into()),
        None => read_file(&base.join(spec)),
    }
}

fn read_file(path: &Path) -> Result<String, Error> {
    crate::io::read_regular_text(path, crate::io::MAX_TEXT_FILE_BYTES).map_err(|source| {
        SceneError::Read {
            path: path.to_path_buf(),
            source,
        }
        .into()
    })
}

impl Scene {
    /// Loads a scene file.
    ///
    /// # Errors
    /// [`Error::Scene`] for an unreadable file, unknown keys, bad values, or a
    /// robot/arm that does not load.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        let text = read_file(path)?;
        let base = path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Self::from_toml_str(&text, &base)
    }

    /// Parses scene text; relative paths resolve against `base_dir`.
    ///
    /// # Errors
    /// As [`Scene::from_file`].
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Self, Error> {
        let spec = parse_spec(text)?;
        let urdf = read_text(base_dir, &spec.robot.urdf, crate::assets::URDFS)?;
        let srdf = spec
            .robot
            .srdf
            .as_deref()
            .map(|s| read_text(base_dir, s, crate::assets::SRDFS))
            .transpose()?;
        let roots = package_roots(&spec.robot.package_roots, base_dir);
        let robot = RobotDescription::from_urdf_str(&urdf, &roots).map_err(SceneError::Robot)?;
        if spec.robot.arms.is_empty() {
            return Err(SceneError::NoArms.into());
        }
        let arm_err = |a: &ArmSpec| {
            let arm = a.name.clone();
            move |source| SceneError::Arm { arm, source }
        };
        let home_err = |a: &ArmSpec| {
            let arm = a.name.clone();
            move |source| SceneError::Home { arm, source }
        };
        // Each arm's chain holds the other arms at their home configurations.
        let mut homes: Vec<(String, f64)> = Vec::new();
        for a in &spec.robot.arms {
            let chain = robot.chain(&a.base, &a.tip).map_err(arm_err(a))?;
            chain.check_q(&a.home).map_err(home_err(a))?;
            homes.extend(
                chain
                    .joint_names()
                    .iter()
                    .map(|n| n.to_string())
                    .zip(a.home.iter().copied()),
            );
        }
        let hand_dir = crate::assets::embedded(&spec.hand, crate::assets::HANDS)
            .is_none()
            .then(|| base_dir.join(&spec.hand))
            .and_then(|p| p.parent().map(Path::to_path_buf));
        let hand = Hand::from_toml_str_in(
            &read_text(base_dir, &spec.hand, crate::assets::HANDS)?,
            hand_dir.as_deref(),
        )
        .map_err(SceneError::Hand)?;
        let mut arms: Vec<Arm> = Vec::new();
        // per arm: its hand's mount link, its hand links and finger links
        let mut mounts: Vec<(String, Vec<String>, Vec<String>)> = Vec::new();
        for a in &spec.robot.arms {
            let model = robot
                .chain_with_positions(&a.base, &a.tip, &homes)
                .map_err(arm_err(a))?;
            model.check_q(&a.home).map_err(home_err(a))?;
            if !model.within_limits(&a.home, 1e-9) {
                return Err(SceneError::HomeOutsideLimits(a.name.clone()).into());
            }
            let last = model.dof();
            let carried = |keep: &dyn Fn(&str) -> bool| -> Vec<String> {
                model
                    .links
                    .iter()
                    .filter(|l| l.frame == last && keep(&l.name))
                    .map(|l| l.name.clone())
                    .collect()
            };
            let touch_links = a
                .touch_links
                .clone()
                .unwrap_or_else(|| carried(&|n: &str| n.contains("hand") || n.contains("finger")));
            let finger_links = a
                .finger_links
                .clone()
                .unwrap_or_else(|| carried(&|n: &str| n.contains("finger")));
            let hand_links = a.hand_links.clone().unwrap_or_else(|| {
                let shaped: Vec<&str> = model
                    .links
                    .iter()
                    .filter(|l| !l.collisions.is_empty())
                    .map(|l| l.name.as_str())
                    .collect();
                carried(&|n: &str| {
                    (n.contains("hand") || n.contains("gripper"))
                        && !n.contains("finger")
                        && shaped.contains(&n)
                })
            });
            let mount = hand.mount_link_name(&model).map_err(SceneError::Hand)?;
            mounts.push((mount, hand_links, finger_links.clone()));
            arms.push(Arm {
                name: a.name.clone(),
                model: Arc::new(model),
                home: a.home.clone(),
                touch_links,
                finger_links,
                hand_link: String::new(),
            });
        }
        // Every arm's chain holds the others at home, with their hands: each
        // hand, the arm's own and the others', becomes the hand file's.
        for (k, arm) in arms.iter_mut().enumerate() {
            let mut model = (*arm.model).clone();
            for (j, (mount, hand_links, finger_links)) in mounts.iter().enumerate() {
                if j != k && !model.links.iter().any(|l| &l.name == mount) {
                    continue;
                }
                let (m, host) = hand
                    .mount(&model, mount, hand_links, finger_links)
                    .map_err(SceneError::Hand)?;
                model = m;
                if j == k {
                    arm.hand_link = host;
                }
            }
            check_hand_fits(&model, &arm.home, &arm.hand_link, &hand.name, &arm.name)?;
            if !arm.touch_links.contains(&arm.hand_link) {
                arm.touch_links.push(arm.hand_link.clone());
            }
            arm.model = Arc::new(model);
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&spec.camera.pose.xyz)
            || !finite(&spec.camera.pose.rpy)
            || !finite(&spec.object.goal.xy)
            || !spec.object.goal.yaw.is_finite()
        {
            return Err(SceneError::NonFinite.into());
        }
        for b in spec.table.iter().chain(&spec.obstacles) {
            if !finite(&b.center) || !b.size.iter().all(|s| s.is_finite() && *s > 0.0) {
                return Err(SceneError::BadBox(b.name.clone()).into());
            }
        }
        let o = &spec.options;
        if !(o.carry_clearance.is_finite() && o.carry_clearance >= 0.0) {
            return Err(SceneError::Timing(crate::motion::TimingError::Option {
                name: "carry_clearance",
                value: o.carry_clearance,
                expected: "finite and >= 0 m",
            })
            .into());
        }
        let timing = o.timing_spec();
        for a in &arms {
            timing
                .limits(&a.model)
                .map_err(|source| SceneError::ArmTiming {
                    arm: a.name.clone(),
                    source,
                })?;
        }
        let scene = Self {
            spec,
            robot,
            urdf,
            srdf,
            arms,
            hand,
            base_dir: base_dir.to_path_buf(),
        };
        crate::limits::check_scene(&scene)?;
        Ok(scene)
    }

    /// The table and obstacles as collision objects.
    pub fn obstacles(&self) -> Vec<Obstacle> {
        self.spec
            .table
            .iter()
            .chain(&self.spec.obstacles)
            .map(BoxSpec::obstacle)
            .collect()
    }

    /// The collision world of every arm, in [`Scene::arms`] order: the robot
    /// (with the scene's SRDF and margin), the table and the obstacles; each arm's
    /// home must be free in it and the hand must fit the arm's flange.
    ///
    /// # Errors
    /// [`Error::Grasp`] for a hand whose tool frame the arm lacks,
    /// [`Error::Kinematics`] for robot geometry, [`SceneError::HomeInCollision`].
    pub fn arm_worlds(&self) -> Result<Vec<CollisionWorld>, Error> {
        let opts = CollisionOptions {
            margin: self.spec.options.margin,
            srdf: self.srdf.clone(),
            ..CollisionOptions::default()
        };
        let obstacles = self.obstacles();
        self.arms
            .iter()
            .map(|arm| {
                self.hand.tcp_in_tool(&arm.model)?;
                let mut w = CollisionWorld::new(arm.model.clone(), &opts)?;
                w.add_obstacles(obstacles.iter().cloned())?;
                let mut d = w.data();
                if let Some(contact) = w.check(&mut d, &arm.home) {
                    return Err(SceneError::HomeInCollision {
                        arm: arm.name.clone(),
                        contact,
                    }
                    .into());
                }
                Ok(w)
            })
            .collect()
    }

    /// What the object would be inside of at its goal: the obstacle (or the
    /// table) that a body of `geometry` (the object, in its own frame) at `goal`
    /// (world frame) would be inside of; `None` if the goal is free. `world`
    /// holds the scene's obstacles (any arm's collision world). The object rests
    /// on the table, so the table is checked with the object raised by
    /// [`GOAL_TABLE_SLACK`] (fit noise may sink it that far).
    ///
    /// # Errors
    /// [`Error::Kinematics`] for a bad geometry or pose.
    pub fn goal_collision(
        &self,
        world: &CollisionWorld,
        geometry: &Geometry,
        goal: &Isometry3<f64>,
    ) -> Result<Option<GoalBlocker>, Error> {
        let table = self.spec.table.as_ref().map(|t| t.name.as_str());
        let ignore: Vec<&str> = table.into_iter().collect();
        if let Some(hit) = world.shape_hits_obstacle(geometry, goal, &ignore)? {
            return Ok(Some(GoalBlocker::Obstacle(hit.to_string())));
        }
        if let Some(t) = table {
            let others: Vec<&str> = world
                .obstacle_names()
                .into_iter()
                .filter(|n| *n != t)
                .collect();
            let raised = Translation3::new(0.0, 0.0, GOAL_TABLE_SLACK + world.margin()) * goal;
            if world
                .shape_hits_obstacle(geometry, &raised, &others)?
                .is_some()
            {
                return Ok(Some(GoalBlocker::Table(t.to_string())));
            }
        }
        Ok(None)
    }

    /// The camera's optical frame in the world.
    pub fn camera_pose(&self) -> Isometry3<f64> {
        self.spec.camera.pose.isometry()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo_with(from: &str, to: &str) -> Result<Scene, Error> {
        let text = crate::assets::DEMO_SCENE_TOML;
        assert!(text.contains(from), "{from}");
        Scene::from_toml_str(&text.replace(from, to), Path::new("."))
    }

    #[test]
    fn spelled_options_are_typed_on_load_and_bad_ones_fail_there() {
        let s = demo_with("strategy = \"mg-goal\"", "strategy = \"mg-start\"").unwrap();
        assert_eq!(s.spec.options.strategy, Strategy::MgStart);
        assert_eq!(s.spec.camera.cloud_frame, CloudFrame::Camera);
        let e = demo_with("strategy = \"mg-goal\"", "strategy = \"best\"").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Scene(SceneError::Toml(_))), "{msg}");
        assert!(
            msg.contains("unknown strategy `best` (mg-goal, mg-start, mg-mean, random, generated)"),
            "{msg}"
        );
        assert!(!msg.contains('\n'), "{msg}");
        let e = demo_with("cloud_frame = \"camera\"", "cloud_frame = \"sensor\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`sensor`") && e.contains("camera") && e.contains("world"),
            "{e}"
        );
        let w = demo_with("cloud_frame = \"camera\"", "cloud_frame = \"world\"").unwrap();
        assert_eq!(w.spec.camera.cloud_frame, CloudFrame::World);
        assert_eq!("world".parse::<CloudFrame>(), Ok(CloudFrame::World));
        assert_eq!(
            "optical".parse::<CloudFrame>().unwrap_err(),
            "unknown cloud frame `optical` (camera, world)"
        );
    }

    #[test]
    fn the_seen_surface_options_are_read_and_checked_on_load() {
        let s = demo_with(
            "[options]",
            "[options]\nseen_tolerance = 0.004\nseen_min_points = 0",
        )
        .unwrap();
        let o = &s.spec.options;
        assert_eq!((o.seen_tolerance, o.seen_min_points), (0.004, 0));
        let d = demo_with("[options]", "[options]").unwrap();
        assert_eq!(
            (
                d.spec.options.seen_tolerance,
                d.spec.options.seen_min_points
            ),
            (0.002, 3)
        );
        for (opt, says) in [
            (
                "seen_tolerance = -0.001",
                "options.seen_tolerance = -0.001 is out of range: accepted 0 ..= 0.02 m",
            ),
            (
                "seen_tolerance = nan",
                "options.seen_tolerance = NaN is out of range",
            ),
            (
                "seen_tolerance = 0.05",
                "options.seen_tolerance = 0.05 is out of range",
            ),
        ] {
            let e = demo_with("[options]", &format!("[options]\n{opt}")).unwrap_err();
            assert!(matches!(e, Error::Scene(SceneError::Limit(_))), "{e}");
            assert!(e.to_string().contains(says), "{opt}: {e}");
        }
        let e = demo_with("[options]", "[options]\nseen_min_points = -1").unwrap_err();
        assert!(e.to_string().contains("seen_min_points"), "{e}");
    }

    #[test]
    fn holding_options_are_checked_on_load() {
        let s = demo_with("[options]", "[options]\nmu = 0.8\nmass = 0.4").unwrap();
        assert_eq!((s.spec.options.mu, s.spec.options.mass), (0.8, Some(0.4)));
        assert_eq!(s.spec.options.min_holding_margin, 1.5);
        for (opt, says) in [
            (
                "mu = 0.0",
                "options.mu = 0 is out of range: accepted > 0 (finite)",
            ),
            ("mu = nan", "options.mu = NaN is out of range"),
            ("mu = -0.5", "options.mu = -0.5 is out of range"),
            (
                "density = 0.0",
                "options.density = 0 is out of range: accepted > 0 kg/m³",
            ),
            (
                "mass = -1.0",
                "options.mass = -1 is out of range: accepted > 0 kg",
            ),
            (
                "torsional_friction = -0.001",
                "options.torsional_friction = -0.001 is out of range: accepted >= 0 m",
            ),
            (
                "min_holding_margin = inf",
                "options.min_holding_margin = inf is out of range",
            ),
        ] {
            let e = demo_with("[options]", &format!("[options]\n{opt}")).unwrap_err();
            assert!(matches!(e, Error::Scene(SceneError::Limit(_))), "{e}");
            assert!(e.to_string().contains(says), "{opt}: {e}");
        }
        // a hand without a grip-force limit: an error while the check is on
        let dir = std::env::temp_dir().join(format!("goalgrasp-hold-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let hand = dir.join("hand.toml");
        let text = crate::assets::FRANKA_HAND_TOML.replace("max_grip_force = 70.0", "");
        std::fs::write(&hand, text).unwrap();
        let spec = format!("hand = \"{}\"", hand.display());
        let e = demo_with("hand = \"embedded:franka_hand\"", &spec).unwrap_err();
        assert!(matches!(e, Error::Scene(SceneError::Hand(_))), "{e}");
        assert!(e.to_string().contains("max_grip_force"), "{e}");
        let text = crate::assets::DEMO_SCENE_TOML
            .replace("hand = \"embedded:franka_hand\"", &spec)
            .replace("[options]", "[options]\nmin_holding_margin = 0.0");
        let s = Scene::from_toml_str(&text, Path::new(".")).unwrap();
        assert_eq!(s.hand.max_grip_force, None);
        assert_eq!(s.spec.options.hold_options(&s.hand), None);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_hand_is_parsed_once_on_load_and_a_bad_one_is_a_scene_error() {
        let s = Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, Path::new(".")).unwrap();
        assert_eq!(s.hand.fingers, 2);
        let e = demo_with(
            "hand = \"embedded:franka_hand\"",
            "hand = \"embedded:gripper\"",
        )
        .unwrap_err();
        assert!(
            matches!(e, Error::Scene(SceneError::NoEmbedded { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("franka_hand, schunk_sdh"), "{e}");
    }
}
