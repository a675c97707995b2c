//! Timing of a planned pick-and-place: its paths become one timed trajectory a
//! controller can follow, phase by phase ([`Phase::ALL`]).
//!
//! Each phase is timed rest to rest by TOPP-RA on a smooth spline through its
//! waypoints ([`trajectory::time_parameterize_checked`]), under the URDF's
//! joint velocity limits and the scene's acceleration limits, both scaled as
//! MoveIt scales them ([`TimingSpec`]). The spline leaves the polyline the
//! planner checked, so every phase is re-checked as it will be driven: within
//! the joint limits, collision-free in that phase's own world (the fingers open
//! or closed, the object attached or not), and for the straight moves within
//! [`TimingSpec::line_tolerance`] of the tool's line and never past its ends —
//! the approach does not push through the grasp, the lowering does not press the
//! object into the table. Where a sample fails, the planner's polyline is
//! followed more closely there (a waypoint is inserted) and the phase is timed
//! again.
//!
//! Why rest between phases: the fingers close and open with the arm still, and
//! a straight move entered at speed from a free-space curve would leave its line
//! while the controller blends; within each phase the timing is time-optimal.
//! The gripper's closing and opening are phases of their own: the arm holds
//! still for the opening change at [`TimingSpec::gripper_speed`].

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

use crate::kinematics::{CollisionWorld, Model};
use crate::trajectory::{self, AccelLimit, Limits, TimingOptions, Trajectory};

/// The phases of a pick-and-place, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Home to the pre-grasp (planned), the fingers open.
    Reach,
    /// Pre-grasp to grasp, straight along the tool's approach axis.
    Approach,
    /// The fingers close on the object, the arm still.
    Close,
    /// Straight up from the start, the object in the hand.
    Lift,
    /// Above the start to above the goal (planned).
    Transport,
    /// Straight down onto the goal.
    Lower,
    /// The fingers open, the arm still.
    Open,
    /// Straight back from the object along the tool's −z.
    Retreat,
    /// The arm holds still while another arm moves (a handover).
    Wait,
    /// Back home after the retreat (planned): the arm that handed the
    /// object over leaves the other's way.
    Return,
}

impl Phase {
    /// Every phase of a pick-and-place, in order (a handover adds
    /// [`Phase::Wait`] and [`Phase::Return`]).
    pub const ALL: [Phase; 8] = [
        Phase::Reach,
        Phase::Approach,
        Phase::Close,
        Phase::Lift,
        Phase::Transport,
        Phase::Lower,
        Phase::Open,
        Phase::Retreat,
    ];

    /// The name reports use (`reach`, `approach`, `close`, `lift`, `transport`,
    /// `lower`, `open`, `retreat`, `wait`, `return`).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Reach => "reach",
            Phase::Approach => "approach",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Transport => "transport",
            Phase::Lower => "lower",
            Phase::Open => "open",
            Phase::Retreat => "retreat",
            Phase::Wait => "wait",
            Phase::Return => "return",
        }
    }

    /// Whether the tool moves on a straight line.
    pub fn is_straight(self) -> bool {
        matches!(
            self,
            Phase::Approach | Phase::Lift | Phase::Lower | Phase::Retreat
        )
    }

    /// Whether only the gripper moves.
    pub fn is_gripper(self) -> bool {
        matches!(self, Phase::Close | Phase::Open)
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One value for every joint, or one per joint (a scene's `max_acceleration = 3.0`
/// or `max_acceleration = [15, 7.5, 10, 12.5, 15, 20, 20]`).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum JointValues {
    /// The same value for every joint.
    All(f64),
    /// One value per joint, base to tip.
    Each(Vec<f64>),
}

impl JointValues {
    /// The values for `dof` joints, or `None` if a list has another length.
    pub fn resolve(&self, dof: usize) -> Option<Vec<f64>> {
        match self {
            JointValues::All(v) => Some(vec![*v; dof]),
            JointValues::Each(v) => (v.len() == dof).then(|| v.clone()),
        }
    }
}

/// The acceleration limit used when a scene gives none (rad/s², every joint):
/// URDF carries no acceleration limits, and this is well inside every joint's of
/// the Panda (7.5 to 20 rad/s² published) and of arms of its class.
pub const DEFAULT_MAX_ACCELERATION: f64 = 3.0;

/// The gripper's opening speed used when a scene gives none (m/s of opening):
/// the Franka hand's, 0.05 m/s per finger.
pub const DEFAULT_GRIPPER_SPEED: f64 = 0.1;

/// How far the tool may stray from a straight move's line (m).
pub const LINE_TOLERANCE: f64 = 0.002;

/// How far the tool may pass a straight move's end along its line (m): the
/// approach stops at the grasp, the lowering at the resting height.
pub const END_TOLERANCE: f64 = 0.0005;

/// How far the tool's orientation may turn on a straight move (rad).
pub const LINE_ROTATION_TOLERANCE: f64 = 0.03;

/// How a pick-and-place is timed: the limits, their scales, the gripper.
#[derive(Clone, Debug, PartialEq)]
pub struct TimingSpec {
    /// Joint acceleration limits (rad/s²); URDF has none.
    pub max_acceleration: JointValues,
    /// Joint velocity limits (rad/s) that cap the URDF's and stand in where a
    /// joint has none; `None`: the URDF's.
    pub max_velocity: Option<JointValues>,
    /// Scales, sample period and the TOPP-RA grid.
    pub options: TimingOptions,
    /// The gripper's opening speed (m/s).
    pub gripper_speed: f64,
    /// How far the tool may stray from a straight move's line (m).
    pub line_tolerance: f64,
}

impl Default for TimingSpec {
    fn default() -> Self {
        Self {
            max_acceleration: JointValues::All(DEFAULT_MAX_ACCELERATION),
            max_velocity: None,
            options: TimingOptions::default(),
            gripper_speed: DEFAULT_GRIPPER_SPEED,
            line_tolerance: LINE_TOLERANCE,
        }
    }
}

/// Why a pick-and-place could not be timed, or its timing options are bad.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TimingError {
    /// A joint has no velocity limit and none is given.
    #[error("joint `{joint}` has no velocity limit in the URDF: set options.max_velocity")]
    NoVelocityLimit {
        /// The joint.
        joint: String,
    },
    /// A per-joint list has the wrong length.
    #[error("{name} has {got} values, the arm has {dof} joints")]
    Count {
        /// The option.
        name: &'static str,
        /// Values given.
        got: usize,
        /// Joints of the arm.
        dof: usize,
    },
    /// A limit is not finite and positive.
    #[error("{name} of joint `{joint}` is {value}: must be finite and > 0")]
    NotPositive {
        /// The option.
        name: &'static str,
        /// The joint.
        joint: String,
        /// The value given.
        value: f64,
    },
    /// An option is out of its range.
    #[error("{name} = {value} must be {expected}")]
    Option {
        /// The option.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Its range.
        expected: &'static str,
    },
    /// A waypoint is outside the joint limits.
    #[error(
        "waypoint {waypoint}: joint `{joint}` = {value} is outside its limits [{lower}, {upper}]"
    )]
    OutsideLimits {
        /// The waypoint's index.
        waypoint: usize,
        /// The joint.
        joint: String,
        /// Its value.
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// A waypoint has the wrong length or is not finite.
    #[error("waypoint {waypoint}: {reason}")]
    BadWaypoint {
        /// The waypoint's index.
        waypoint: usize,
        /// Why.
        reason: String,
    },
    /// A waypoint is in collision.
    #[error("waypoint {waypoint} is in collision: {contact}")]
    WaypointInCollision {
        /// The waypoint's index.
        waypoint: usize,
        /// The first contact.
        contact: String,
    },
    /// The path could not be timed.
    #[error("timing the path: {0}")]
    Path(trajectory::Error),
    /// A phase could not be timed.
    #[error("timing the {phase}: {source}")]
    Phase {
        /// The phase.
        phase: Phase,
        /// Why.
        source: trajectory::Error,
    },
}

impl TimingSpec {
    /// The limits for `model`'s joints, checked: the velocity limits the URDF's
    /// capped by [`TimingSpec::max_velocity`], the acceleration limits
    /// [`TimingSpec::max_acceleration`]; the scales, the sample period and the
    /// gripper speed in range.
    ///
    /// # Errors
    /// A [`TimingError`] naming the option and the joint.
    pub fn limits(&self, model: &Model) -> Result<Limits, TimingError> {
        let dof = model.dof();
        let per_joint = |name: &'static str, v: &JointValues| -> Result<Vec<f64>, TimingError> {
            let got = match v {
                JointValues::All(_) => dof,
                JointValues::Each(v) => v.len(),
            };
            let values = v
                .resolve(dof)
                .ok_or(TimingError::Count { name, got, dof })?;
            for (j, &value) in model.joints.iter().zip(&values) {
                if !(value.is_finite() && value > 0.0) {
                    return Err(TimingError::NotPositive {
                        name,
                        joint: j.name.clone(),
                        value,
                    });
                }
            }
            Ok(values)
        };
        let acceleration = per_joint("max_acceleration", &self.max_acceleration)?;
        let cap = self
            .max_velocity
            .as_ref()
            .map(|v| per_joint("max_velocity", v))
            .transpose()?;
        let mut velocity = Vec::with_capacity(dof);
        for (k, j) in model.joints.iter().enumerate() {
            let urdf = (j.velocity.is_finite() && j.velocity > 0.0).then_some(j.velocity);
            let c = cap.as_ref().map(|c| c[k]);
            velocity.push(match (urdf, c) {
                (Some(u), Some(c)) => u.min(c),
                (Some(v), None) | (None, Some(v)) => v,
                (None, None) => {
                    return Err(TimingError::NoVelocityLimit {
                        joint: j.name.clone(),
                    })
                }
            });
        }
        let unit = |name: &'static str, value: f64| {
            if value > 0.0 && value <= 1.0 {
                Ok(())
            } else {
                Err(TimingError::Option {
                    name,
                    value,
                    expected: "in (0, 1]",
                })
            }
        };
        unit("velocity_scale", self.options.velocity_scale)?;
        unit("acceleration_scale", self.options.acceleration_scale)?;
        let period = self.options.sample_period;
        if !(period > 0.0 && period <= trajectory::MAX_SAMPLE_PERIOD) {
            return Err(TimingError::Option {
                name: "sample_period",
                value: period,
                expected: "in (0, 0.01] s",
            });
        }
        for (name, value) in [
            ("gripper_speed", self.gripper_speed),
            ("line_tolerance", self.line_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(TimingError::Option {
                    name,
                    value,
                    expected: "finite and > 0",
                });
            }
        }
        Ok(Limits::new(velocity, AccelLimit::PerJoint(acceleration)))
    }
}

/// Times a joint path of `world`'s arm as the pipeline times each phase: its
/// waypoints checked (within the joint limits, collision-free), then TOPP-RA
/// on a spline through them, re-checked at `resolution` (rad) within the
/// limits and collision-free, rest to rest, samples at most
/// [`TimingOptions::sample_period`] apart, through every waypoint.
///
/// # Errors
/// The first waypoint outside the limits or in collision, a bad option, or
/// [`TimingError::Path`] when the path cannot be timed.
pub fn time_path(
    world: &CollisionWorld,
    path: &[Vec<f64>],
    spec: &TimingSpec,
    resolution: f64,
) -> Result<Trajectory, TimingError> {
    let model = world.model().as_ref();
    let limits = spec.limits(model)?;
    let mut cd = world.data();
    for (i, q) in path.iter().enumerate() {
        model.check_q(q).map_err(|e| TimingError::BadWaypoint {
            waypoint: i,
            reason: e.to_string(),
        })?;
        if let Some((j, v)) = model
            .joints
            .iter()
            .zip(q)
            .find(|(j, v)| !(j.is_continuous() || (j.lower..=j.upper).contains(*v)))
        {
            return Err(TimingError::OutsideLimits {
                waypoint: i,
                joint: j.name.clone(),
                value: *v,
                lower: j.lower,
                upper: j.upper,
            });
        }
        if let Some(c) = world.check(&mut cd, q) {
            return Err(TimingError::WaypointInCollision {
                waypoint: i,
                contact: c.to_string(),
            });
        }
    }
    trajectory::time_parameterize_checked(
        path,
        &limits,
        &spec.options,
        |q| model.within_limits(q, 1e-9) && world.is_free(&mut cd, q),
        resolution,
    )
    .map_err(TimingError::Path)
}

/// What the robot does in one phase, measured on its timed samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseStats {
    /// Joint-space length of the motion (rad, Euclidean, summed over the samples).
    pub joint_path: f64,
    /// Joint-space distance between its ends (rad).
    pub joint_straight: f64,
    /// Length of the tool's path (m, FK of the samples).
    pub tcp_path: f64,
    /// Distance between the tool's positions at its ends (m).
    pub tcp_straight: f64,
    /// For a straight move, the largest distance of the tool from its line (m).
    pub line_error: Option<f64>,
}

/// One timed phase.
#[derive(Clone, Debug)]
pub struct TimedPhase {
    /// Which phase.
    pub phase: Phase,
    /// When it starts (s from the start of the motion).
    pub start: f64,
    /// The arm's trajectory, its times from 0 at the phase's start.
    pub trajectory: Trajectory,
    /// The gripper's opening at the phase's start and end (m), linear in time between.
    pub gripper: [f64; 2],
    /// What the tool and the joints do.
    pub stats: PhaseStats,
}

impl TimedPhase {
    /// The gripper's commanded opening at sample `k` (m).
    pub fn gripper_at(&self, k: usize) -> f64 {
        let d = self.trajectory.duration();
        let f = if d > 0.0 {
            (self.trajectory.t[k] / d).clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.gripper[0] + f * (self.gripper[1] - self.gripper[0])
    }

    /// When it ends (s from the start of the motion).
    pub fn end(&self) -> f64 {
        self.start + self.trajectory.duration()
    }
}

/// The whole pick-and-place as one timed trajectory, phase by phase.
#[derive(Clone, Debug)]
pub struct TimedMotion {
    /// The arm's joint names, base to tip (the columns of `q`, `qd`, `qdd`).
    pub joint_names: Vec<String>,
    /// The phases in order, each starting where and when the previous ended.
    pub phases: Vec<TimedPhase>,
}

/// Every sample of a [`TimedMotion`] in time order, row-major like
/// [`Trajectory`]'s arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Samples {
    /// Number of joints.
    pub dof: usize,
    /// Times (s from the start).
    pub t: Vec<f64>,
    /// Positions (rad).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²).
    pub qdd: Vec<f64>,
    /// The gripper's commanded opening (m).
    pub gripper: Vec<f64>,
    /// The index into [`TimedMotion::phases`] of each sample.
    pub phase: Vec<usize>,
}

impl TimedMotion {
    /// How long the whole motion takes (s).
    pub fn duration(&self) -> f64 {
        self.phases.last().map_or(0.0, TimedPhase::end)
    }

    /// The phase of kind `phase`.
    pub fn phase(&self, phase: Phase) -> Option<&TimedPhase> {
        self.phases.iter().find(|p| p.phase == phase)
    }

    /// Every sample in time order. A phase's first sample repeats the previous
    /// phase's last (the same time, at rest) and is given once.
    pub fn samples(&self) -> Samples {
        let dof = self.joint_names.len();
        let mut s = Samples {
            dof,
            ..Samples::default()
        };
        for (i, p) in self.phases.iter().enumerate() {
            let tr = &p.trajectory;
            let skip = usize::from(i > 0);
            for k in skip..tr.len() {
                s.t.push(p.start + tr.t[k]);
                s.q.extend_from_slice(tr.q_row(k));
                s.qd.extend_from_slice(tr.qd_row(k));
                s.qdd.extend_from_slice(tr.qdd_row(k));
                s.gripper.push(p.gripper_at(k));
                s.phase.push(i);
            }
        }
        s
    }
}

/// One phase to time: its waypoints, the world it is checked in, the gripper.
#[derive(Clone, Copy)]
pub(crate) struct PhaseInput<'a> {
    pub phase: Phase,
    /// The waypoints; for a gripper phase, the one configuration held.
    pub path: &'a [Vec<f64>],
    /// The collision world of the phase (unused for a gripper phase).
    pub world: &'a CollisionWorld,
    /// The gripper's opening at the start and the end (m).
    pub gripper: [f64; 2],
}

/// The tool's line on a straight move.
struct Line {
    from: Point3<f64>,
    dir: nalgebra::Vector3<f64>,
    len: f64,
    rot: [nalgebra::UnitQuaternion<f64>; 2],
}

impl Line {
    fn new(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Self {
        let from = Point3::from(a.translation.vector);
        let d = b.translation.vector - a.translation.vector;
        let len = d.norm();
        Self {
            from,
            dir: if len > 0.0 { d / len } else { d },
            len,
            rot: [a.rotation, b.rotation],
        }
    }

    /// Distance of `p` from the segment, and how far it passes its ends along
    /// the line (m, 0 within).
    fn errors(&self, p: &Isometry3<f64>) -> (f64, f64) {
        let v = p.translation.vector - self.from.coords;
        let along = v.dot(&self.dir);
        let past = (-along).max(along - self.len).max(0.0);
        let off = (v - self.dir * along.clamp(0.0, self.len)).norm();
        (off, past)
    }

    fn turned(&self, p: &Isometry3<f64>) -> f64 {
        self.rot
            .iter()
            .map(|r| r.angle_to(&p.rotation))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Times the phases in order, each re-checked in its world at `resolution`
/// (rad, the largest joint step between checked samples).
pub(crate) fn time_phases(
    model: &Model,
    phases: &[PhaseInput<'_>],
    spec: &TimingSpec,
    resolution: f64,
) -> Result<TimedMotion, TimingError> {
    let limits = spec.limits(model)?;
    let mut kd = model.data();
    let mut out = Vec::with_capacity(phases.len());
    let mut start = 0.0;
    for p in phases {
        let err = |source| TimingError::Phase {
            phase: p.phase,
            source,
        };
        let trajectory = if p.phase.is_gripper() {
            let q = p
                .path
                .last()
                .ok_or(err(trajectory::Error::TooFewWaypoints { got: 0 }))?;
            let duration = (p.gripper[1] - p.gripper[0]).abs() / spec.gripper_speed;
            Trajectory::hold(q, duration, spec.options.sample_period).map_err(err)?
        } else {
            let (first, last) = match (p.path.first(), p.path.last()) {
                (Some(a), Some(b)) => (a, b),
                _ => return Err(err(trajectory::Error::TooFewWaypoints { got: 0 })),
            };
            let line = if p.phase.is_straight() {
                let a = model.fk(&mut kd, first).map_err(|_| err(nonfinite(0)))?;
                let b = model
                    .fk(&mut kd, last)
                    .map_err(|_| err(nonfinite(p.path.len() - 1)))?;
                Some(Line::new(&a, &b))
            } else {
                None
            };
            let mut cd = p.world.data();
            let mut fk = model.data();
            let valid = |q: &[f64]| {
                if !model.within_limits(q, 1e-9) || !p.world.is_free(&mut cd, q) {
                    return false;
                }
                line.as_ref().is_none_or(|l| {
                    let Ok(x) = model.fk(&mut fk, q) else {
                        return false;
                    };
                    let (off, past) = l.errors(&x);
                    off <= spec.line_tolerance
                        && past <= END_TOLERANCE
                        && l.turned(&x) <= LINE_ROTATION_TOLERANCE
                })
            };
            if p.path.len() == 1 {
                Trajectory::hold(first, 0.0, spec.options.sample_period).map_err(err)?
            } else {
                trajectory::time_parameterize_checked(
                    p.path,
                    &limits,
                    &spec.options,
                    valid,
                    resolution,
                )
                .map_err(err)?
            }
        };
        let stats = stats(model, &mut kd, &trajectory, p)?;
        let phase = TimedPhase {
            phase: p.phase,
            start,
            trajectory,
            gripper: p.gripper,
            stats,
        };
        start = phase.end();
        out.push(phase);
    }
    Ok(TimedMotion {
        joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
        phases: out,
    })
}

fn nonfinite(index: usize) -> trajectory::Error {
    trajectory::Error::NonFiniteWaypoint {
        index,
        joint: 0,
        value: f64::NAN,
    }
}

fn stats(
    model: &Model,
    kd: &mut crate::kinematics::Data,
    tr: &Trajectory,
    p: &PhaseInput<'_>,
) -> Result<PhaseStats, TimingError> {
    let n = tr.len();
    let mut s = PhaseStats::default();
    let mut tool = Vec::with_capacity(n);
    for k in 0..n {
        let x = model.fk(kd, tr.q_row(k)).map_err(|_| TimingError::Phase {
            phase: p.phase,
            source: nonfinite(k),
        })?;
        tool.push(x);
        if k > 0 {
            s.joint_path += dist(tr.q_row(k - 1), tr.q_row(k));
            s.tcp_path += (tool[k].translation.vector - tool[k - 1].translation.vector).norm();
        }
    }
    s.joint_straight = dist(tr.q_row(0), tr.q_row(n - 1));
    s.tcp_straight = (tool[n - 1].translation.vector - tool[0].translation.vector).norm();
    if p.phase.is_straight() {
        let line = Line::new(&tool[0], &tool[n - 1]);
        s.line_error = Some(tool.iter().map(|x| line.errors(x).0).fold(0.0, f64::max));
    }
    Ok(s)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
