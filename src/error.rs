//! The root package's errors: one enum over every stage, each stage's own
//! typed error inside it, so the CLI and Python can tell what failed without
//! reading a message.

use std::path::PathBuf;

use crate::grasp_gen::GraspSet;
use crate::kinematics::Contact;
use crate::motion::Failure;
use crate::strategy::{UnknownStrategy, UnknownValidation};

/// Errors of the pipeline, scene files and readers.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scene file is unreadable or invalid.
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    /// The cloud file could not be read.
    #[error(transparent)]
    Cloud(#[from] crate::io::IoError),
    /// Superquadric recovery failed.
    #[error("fit: {0}")]
    Fit(#[from] sq_fit::Error),
    /// Kinematics or collision setup failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] kinematics::Error),
    /// Grasp generation failed.
    #[error("grasps: {0}")]
    Grasp(#[from] grasp_gen::Error),
    /// No grasp could be planned, or the task cannot be planned at all.
    #[error("planning: {0}")]
    Planning(#[from] PlanningError),
    /// A scene's `[[tasks]]` name their objects or goals wrongly, or no
    /// order of them plans ([`crate::sequence`]).
    #[error("tasks: {0}")]
    Sequence(#[from] crate::sequence::SequenceError),
}

impl From<UnknownStrategy> for Error {
    fn from(e: UnknownStrategy) -> Self {
        Error::Scene(SceneError::Strategy(e))
    }
}

impl From<UnknownValidation> for Error {
    fn from(e: UnknownValidation) -> Self {
        Error::Scene(SceneError::Validation(e))
    }
}

/// What is wrong with a scene (or a study's set-up on it).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A file the scene names (or the scene itself) cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The TOML does not parse or has unknown keys or bad values.
    #[error("{}", one_line(.0))]
    Toml(#[from] toml::de::Error),
    /// `embedded:NAME` names no embedded file.
    #[error("no embedded file `{name}` (have: {have})")]
    NoEmbedded {
        /// The name asked for.
        name: String,
        /// The embedded files of that kind.
        have: String,
    },
    /// The robot's URDF does not load.
    #[error("robot: {0}")]
    Robot(#[source] kinematics::Error),
    /// `robot.arms` is empty.
    #[error("robot.arms is empty: name at least one arm")]
    NoArms,
    /// An arm's chain does not exist in the robot.
    #[error("arm `{arm}`: {source}")]
    Arm {
        /// The arm.
        arm: String,
        /// Why.
        source: kinematics::Error,
    },
    /// An arm's home configuration does not fit its chain.
    #[error("arm `{arm}` home: {source}")]
    Home {
        /// The arm.
        arm: String,
        /// Why.
        source: kinematics::Error,
    },
    /// An arm's home configuration is outside the joint limits.
    #[error("arm `{0}` home is outside the joint limits")]
    HomeOutsideLimits(String),
    /// An arm's home configuration is in collision.
    #[error("arm `{arm}` home configuration is in collision: {contact}")]
    HomeInCollision {
        /// The arm.
        arm: String,
        /// The first contact.
        contact: Contact,
    },
    /// The hand file does not describe a usable hand.
    #[error("hand: {0}")]
    Hand(#[source] grasp_gen::Error),
    /// The hand's body, mounted on the arm, is inside the arm's own links.
    #[error("hand `{hand}` does not fit arm `{arm}`'s flange: mounted, its body meets {links} at the home configuration (check the hand file's tip_link, tcp and body against the robot)")]
    HandDoesNotFit {
        /// The hand.
        hand: String,
        /// The arm.
        arm: String,
        /// The links it meets.
        links: String,
    },
    /// The camera pose or the object's goal has a non-finite number.
    #[error("camera pose and object goal must be finite")]
    NonFinite,
    /// A box has a non-finite centre or a size that is not positive.
    #[error("box `{0}` needs a finite centre and positive sizes")]
    BadBox(String),
    /// `[table] auto` given wrongly.
    #[error("{0}")]
    AutoTable(String),
    /// An unknown strategy name.
    #[error("{0}")]
    Strategy(#[from] UnknownStrategy),
    /// An unknown validation name.
    #[error("{0}")]
    Validation(#[from] UnknownValidation),
    /// The study cannot run on this set-up.
    #[error("{0}")]
    Study(StudySetupError),
    /// A scene option outside its accepted range, or naming a link the robot
    /// lacks ([`crate::limits`]).
    #[error("{0}")]
    Limit(crate::limits::LimitError),
    /// A timing option is out of range.
    #[error("options: {0}")]
    Timing(crate::motion::TimingError),
    /// The timing options do not fit an arm (a list of another length, a joint
    /// without a velocity limit).
    #[error("options for arm `{arm}`: {source}")]
    ArmTiming {
        /// The arm.
        arm: String,
        /// Why.
        source: crate::motion::TimingError,
    },
}

/// Why the paper's study cannot run on a scene.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StudySetupError {
    /// `runs` is 0.
    #[error("the study needs at least one run")]
    NoRuns,
    /// No object.
    #[error("the study needs at least one object")]
    NoObjects,
    /// No arm.
    #[error("the study needs at least one arm")]
    NoArms,
    /// The scene has no table to put the objects on.
    #[error("the study needs a table in the scene")]
    NoTable,
    /// An arm name the scene does not have.
    #[error("no arm `{name}` (arms: {known})")]
    UnknownArm {
        /// The name asked for.
        name: String,
        /// The scene's arms.
        known: String,
    },
}

impl From<StudySetupError> for Error {
    fn from(e: StudySetupError) -> Self {
        Error::Scene(SceneError::Study(e))
    }
}

fn one_line(e: &toml::de::Error) -> String {
    e.to_string().trim().replace('\n', " ")
}

/// How far (deg) the table plane found in the cloud may tilt from the
/// scene's table (level in the world) and still be it.
pub const TABLE_TILT_DEG: f64 = 10.0;
/// How far (m) the plane found may lie above or below the scene table's top
/// over its centre and still be it.
pub const TABLE_HEIGHT_TOLERANCE: f64 = 0.03;

/// Why a task cannot be planned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanningError {
    /// The object at its goal would be inside an obstacle or the table.
    #[error("the object at its goal ({:.3}, {:.3}, {:.3}) would be inside {blocker}: move the goal or the obstacle", goal[0], goal[1], goal[2])]
    GoalBlocked {
        /// The object's centre at the goal (world frame).
        goal: [f64; 3],
        /// What it would be inside of.
        blocker: GoalBlocker,
    },
    /// The scene's table is not the plane the cloud shows.
    #[error("the scene's table `{name}` (top at z = {top:.3} m) is not in the cloud: the plane found is tilted {:.1}° from the world's z and at z = {:.3} m over the table's centre (accepted: within {TABLE_TILT_DEG}° and {TABLE_HEIGHT_TOLERANCE} m); check the camera pose and the table's height", found.0, found.1)]
    TableNotInCloud {
        /// The table's name.
        name: String,
        /// Its top's height (m).
        top: f64,
        /// The plane found: its tilt from the world's z (deg) and its height
        /// over the table's centre (m).
        found: (f64, f64),
    },
    /// `[table] auto = true`, and the cloud shows no table to take.
    #[error("the table `{name}` is to be taken from the cloud (table.auto = true), but {why}: give the table's center and size in the scene, or check the camera pose")]
    NoTableInCloud {
        /// The table's name.
        name: String,
        /// Why no table could be taken.
        why: String,
    },
    /// No grasp of any arm planned.
    #[error("no grasp could be planned for the fitted superquadric (scale [{:.3}, {:.3}, {:.3}] m, epsilon [{:.2}, {:.2}]): {}", scale[0], scale[1], scale[2], epsilon[0], epsilon[1], arms_text(.arms))]
    NoGrasp {
        /// The fitted superquadric's semi-axes (m).
        scale: [f64; 3],
        /// Its shape exponents.
        epsilon: [f64; 2],
        /// Each arm: its name, its ranked grasps' summary and its first failure.
        arms: Vec<ArmFailure>,
    },
    /// No single arm planned and no handover between two arms was found.
    #[error("{0}")]
    NoHandover(crate::handover::HandoverFailure),
}

/// What the object at its goal would be inside of.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GoalBlocker {
    /// An obstacle, by name.
    Obstacle(String),
    /// The table, by name.
    Table(String),
}

impl std::fmt::Display for GoalBlocker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoalBlocker::Obstacle(n) => write!(f, "obstacle `{n}`"),
            GoalBlocker::Table(n) => write!(f, "the table `{n}`"),
        }
    }
}

/// One arm's part of [`PlanningError::NoGrasp`].
#[derive(Clone, Debug)]
pub struct ArmFailure {
    /// The arm.
    pub arm: String,
    /// Its grasps' summary (kept of generated, rejections by reason).
    pub summary: String,
    /// The first grasp tried and why it failed, if any was tried.
    pub first: Option<Failure>,
}

impl ArmFailure {
    /// The part of an arm that planned nothing.
    pub fn new(arm: &str, grasps: &GraspSet, failures: &[Failure]) -> Self {
        Self {
            arm: arm.to_string(),
            summary: grasps.summary(),
            first: failures.first().cloned(),
        }
    }
}

fn arms_text(arms: &[ArmFailure]) -> String {
    arms.iter()
        .map(|a| {
            let tried = a
                .first
                .as_ref()
                .map_or(String::new(), |f| format!("; first failure: {f}"));
            format!("arm `{}`: {}{tried}", a.arm, a.summary)
        })
        .collect::<Vec<_>>()
        .join("; ")
}
