//! Reach and transport for one grasp: the IK-BiRRT of [`birrt`] on the collision
//! world of [`kinematics`], with a straight approach, lift, lowering and
//! retreat ([`grasp_gen::moves`]).
//!
//! [`plan_pick_place`] runs the phases in the order that fails cheapest first:
//! the straight moves at the start ([`moves::pick`]: pre-grasp, approach, lift)
//! and at the goal ([`moves::place`]: lowering, release, retreat) before any
//! search; only then do the reach and the transport searches run. They are the
//! moves [`grasp_gen::Checks::Full`] checks on every candidate before ranking,
//! so a grasp kept by it fails here only in a search.
//! [`try_in_rank_order`] tries grasps until one plans; the pipeline and the
//! study both call it.

use std::time::{Duration, Instant};

use nalgebra::Isometry3;

use crate::birrt::{self, Goal, PlannerOptions, Space};
use crate::grasp_gen::moves::{self, MoveError, MoveScratch, Task, TaskWorlds};
use crate::grasp_gen::RankedGrasp;
use crate::kinematics::{hull_deficit, CollisionWorld, Geometry};
use crate::sq_fit::Superquadric;

pub mod carry;
mod order;
pub mod timing;

pub use carry::{CarriedHolding, CarryHold};
pub use order::{try_in_rank_order, Attempt, Failure};
pub use timing::{Phase, PhaseStats, TimedMotion, TimedPhase, TimingError, TimingSpec};

use timing::PhaseInput;

/// Options of [`plan_pick_place`]: the searches and the timing (the straight
/// moves' options are the task's, [`Task::moves`], shared with the validation).
#[derive(Clone, Debug)]
pub struct MotionOptions {
    /// The IK-BiRRT's options (seed, budget, step, resolution).
    pub planner: PlannerOptions,
    /// How the motion is timed.
    pub timing: TimingSpec,
    /// The clearance the carried object keeps to everything on the transport
    /// (m): the search keeps the object's shape grown by it off the table and
    /// the obstacles. Where even the transport's ends violate it (an object
    /// lifted among close clutter) or no path keeps it, the transport is planned
    /// without it and [`PickPlace::carry_clearance`] says so.
    pub carry_clearance: f64,
    /// The longest tool path a reach or transport may take before the next
    /// grasps are tried for a straighter one, as a multiple of the straight
    /// distance ([`PickPlace::detour`], [`try_in_rank_order`];
    /// `f64::INFINITY`: the first grasp that plans).
    pub max_detour: f64,
}

/// The carried object's clearance on the transport when a scene gives none (m).
pub const DEFAULT_CARRY_CLEARANCE: f64 = 0.01;

impl Default for MotionOptions {
    fn default() -> Self {
        Self {
            planner: PlannerOptions {
                max_iterations: 3000,
                ..PlannerOptions::default()
            },
            timing: TimingSpec::default(),
            carry_clearance: DEFAULT_CARRY_CLEARANCE,
            max_detour: MAX_DETOUR,
        }
    }
}

/// A planned pick-and-place for one grasp.
#[derive(Clone, Debug)]
pub struct PickPlace {
    /// Home → pre-grasp (planned) → grasp (straight approach), the fingers open.
    pub reach: Vec<Vec<f64>>,
    /// Grasp → lift (straight) → above the goal (planned) → goal (straight
    /// lowering), the fingers closed on the object.
    pub transport: Vec<Vec<f64>>,
    /// Goal → back along the tool's −z (straight), the fingers open, the object left.
    pub retreat: Vec<Vec<f64>>,
    /// The retreat's end → home (planned, the object left at its goal), where
    /// [`PickPlaceProblem::return_home`] asked for it; else empty.
    pub return_path: Vec<Vec<f64>>,
    /// Configurations of the straight approach at the end of `reach`.
    pub approach_len: usize,
    /// Configurations of the straight lift at the start of `transport`.
    pub lift_len: usize,
    /// Configurations of the straight lowering at the end of `transport`.
    pub lowering_len: usize,
    /// Opening of the fingers on the reach and the retreat (m).
    pub opening: f64,
    /// Their opening while carrying: the grasp's width (m).
    pub width: f64,
    /// Path steps of reach and transport (the paper's measure).
    pub steps: usize,
    /// Joint-space length of reach and transport (rad).
    pub length: f64,
    /// The clearance the carried object kept on the transport (m): the
    /// option's, or 0 where it could not be kept ([`MotionOptions::carry_clearance`]).
    pub carry_clearance: f64,
    /// The whole motion timed, phase by phase.
    pub trajectory: TimedMotion,
    /// The grasp's holding along the timed motion, where
    /// [`PickPlaceProblem::hold`] asked for it.
    pub holding: Option<CarriedHolding>,
    /// Time spent smoothing the reach's and the transport's searched paths
    /// (shortcuts and the tightening band, within [`PickPlace::time`]).
    pub smoothing: Duration,
    /// Time spent timing the phases and checking the holding along them
    /// (within [`PickPlace::time`]).
    pub timing: Duration,
    /// Planning time (the searches and the timing).
    pub time: Duration,
}

/// The longest tool path a searched phase may take, as a multiple of the
/// straight distance between its ends ([`PickPlace::detour`]), before
/// [`try_in_rank_order`] looks for a grasp whose motion does not detour.
pub const MAX_DETOUR: f64 = 2.0;

/// The straight tool distance [`PickPlace::detour`] divides by at least (m):
/// a reach that starts a few centimetres from its pre-grasp may take a path
/// several times as long and still be short.
pub const DETOUR_FLOOR: f64 = 0.1;

impl PickPlace {
    /// How far the tool goes round on the searched phases (the reach and the
    /// transport): the larger of their tool paths, each divided by the straight
    /// tool distance between its ends (at least [`DETOUR_FLOOR`]). 1 is a
    /// straight line; a branch change of the arm on the way (the elbow or the
    /// wrist swung round) gives 5 or more.
    pub fn detour(&self) -> f64 {
        [Phase::Reach, Phase::Transport]
            .iter()
            .filter_map(|&k| self.trajectory.phase(k))
            .map(|p| p.stats.tcp_path / p.stats.tcp_straight.max(DETOUR_FLOOR))
            .fold(1.0, f64::max)
    }

    /// The whole motion in order: reach, transport, retreat (and the way home,
    /// if planned), each phase's first
    /// configuration (the previous one's last) given once.
    pub fn configurations(&self) -> impl Iterator<Item = &Vec<f64>> {
        self.reach
            .iter()
            .chain(self.transport.iter().skip(1))
            .chain(self.retreat.iter().skip(1))
            .chain(self.return_path.iter().skip(1))
    }
}

/// Why a grasp could not be planned.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MotionError {
    /// A straight move does not exist (approach, lift, lowering, retreat).
    #[error("{0}")]
    Moves(#[from] MoveError),
    /// The reach search failed.
    #[error("reach: {0}")]
    Reach(birrt::Error),
    /// The transport search failed.
    #[error("transport: {0}")]
    Transport(birrt::Error),
    /// The search of the way home after the retreat failed.
    #[error("return: {0}")]
    Return(birrt::Error),
    /// The motion could not be timed within the limits.
    #[error("{0}")]
    Timing(#[from] TimingError),
    /// The grasp's contacts cannot hold the object with the margin asked
    /// (the holding check runs on each grasp the planner tries).
    #[error("cannot hold: holding margin {margin:.2} below min_holding_margin {min}")]
    CannotHold {
        /// The grasp's holding margin (0: it holds nothing).
        margin: f64,
        /// The scene's `min_holding_margin`.
        min: f64,
    },
    /// The grasp holds the object at its start and goal, but not along the
    /// planned motion: not even at rest in some orientation the motion turns
    /// it to, or only with the carrying slowed more than
    /// [`carry::MAX_SLOWDOWN`] times ([`carry`]).
    #[error("cannot hold while carried: {}", carry_failure(*margin, *min, *slowdown))]
    CannotCarry {
        /// The least holding margin along the motion: at rest where
        /// `slowdown` is `None`, else at the pace the motion was timed at.
        margin: f64,
        /// The scene's `min_holding_margin`.
        min: f64,
        /// How many times slower the carrying would have to be; `None`: no
        /// pace holds it.
        slowdown: Option<f64>,
    },
    /// The holding problem of the grasp could not be set up or solved (the
    /// grasp-gen error, as text).
    #[error("holding: {0}")]
    Holding(String),
}

fn carry_failure(margin: f64, min: f64, slowdown: Option<f64>) -> String {
    match slowdown {
        None => format!(
            "the motion turns the object so that even at rest the holding margin is {margin:.2}, below min_holding_margin {min}"
        ),
        Some(k) if k.is_finite() => format!(
            "holding margin {margin:.2} below min_holding_margin {min} at the timed pace, and only {k:.1}× slower (at most {}×) would hold",
            carry::MAX_SLOWDOWN
        ),
        Some(_) => format!(
            "holding margin {margin:.2} below min_holding_margin {min} at the timed pace, and no pace up to {}× slower holds",
            carry::MAX_SLOWDOWN
        ),
    }
}

impl MotionError {
    /// The short name reports give the failure (`reach`, `transport`,
    /// `no_approach`, …): the picture of a failed plan colours the grasps the
    /// planner tried by it.
    pub fn key(&self) -> &'static str {
        match self {
            MotionError::Moves(MoveError::NoApproach { .. }) => "no_approach",
            MotionError::Moves(MoveError::NoLift { .. }) => "no_lift",
            MotionError::Moves(MoveError::NoLowering { .. }) => "no_lowering",
            MotionError::Moves(MoveError::NoRetreat { .. }) => "no_retreat",
            MotionError::Moves(_) => "moves",
            MotionError::Reach(_) => "reach",
            MotionError::Transport(_) => "transport",
            MotionError::Return(_) => "return",
            MotionError::Timing(_) => "timing",
            MotionError::CannotHold { .. } => "cannot_hold",
            MotionError::CannotCarry { .. } => "cannot_carry",
            MotionError::Holding(_) => "holding",
        }
    }
}

/// The smallest clearance kept to an object (m), whatever its fit: a grazing
/// contact moves a light object.
pub const MIN_CLEARANCE: f64 = 0.002;

/// The largest clearance (m): beyond it a poor fit would block every approach
/// rather than protect one.
pub const MAX_CLEARANCE: f64 = 0.01;

/// The clearance kept to a fitted object: three times the fit's RMS radial
/// residual, within [`MIN_CLEARANCE`], [`MAX_CLEARANCE`]. The residual
/// measures how far the seen surface lies from the fitted one; a fit's error on
/// the unseen side is of the same order, so three of it covers most of the
/// real surface.
pub fn clearance_of_fit(residual: f64) -> f64 {
    if residual.is_finite() {
        (3.0 * residual).clamp(MIN_CLEARANCE, MAX_CLEARANCE)
    } else {
        MAX_CLEARANCE
    }
}

/// Grid of the collision hull: 12 × 12 (η, ω) samples of the surface.
const HULL_RESOLUTION: usize = 12;
/// Finer grids tried when the hull's deficit exceeds [`HULL_TOLERANCE`].
const HULL_REFINED: [usize; 2] = [16, 24];
/// Grid the hull's deficit is measured on.
const HULL_CHECK_RESOLUTION: usize = 96;
/// How far the real surface may reach outside the sampled hull before it is
/// sampled finer (m).
const HULL_TOLERANCE: f64 = 0.002;
/// Largest shape exponent for which the object is kept off as its bounding
/// box: the surface lies in the box and touches it on its faces (where the
/// fingers close); only at the corners does the box reach further out (at most
/// 15 % of the half diagonal).
const BOX_EPSILON: f64 = 0.3;

/// The collision geometry of a superquadric object in its own frame: the convex
/// hull of its surface sampled on a 12 × 12 (η, ω) grid (inside the surface).
/// The goal check and the reports use it.
pub fn object_geometry(sq: &Superquadric) -> Geometry {
    Geometry::Convex {
        points: local(sq).hull_points(HULL_RESOLUTION),
    }
}

fn local(sq: &Superquadric) -> Superquadric {
    Superquadric {
        pose: Isometry3::identity(),
        ..*sq
    }
}

/// A collision geometry that contains the superquadric `sq` (in its own frame)
/// and reaches at most about 2 mm beyond it on its faces, grown by `clearance`:
/// for a box-like shape (both exponents ≤ 0.3) its bounding box grown by
/// `clearance`; otherwise the convex hull of its surface sampled on the
/// coarsest grid (12, 16, 24) whose hull a 96 × 96 sampling leaves by at most
/// 2 mm, grown by that deficit plus `clearance`. A finer hull therefore finds
/// no contact this one misses ([`crate::kinematics::hull_deficit`]).
///
/// # Errors
/// A degenerate superquadric (no hull).
pub fn clearance_geometry(
    sq: &Superquadric,
    clearance: f64,
) -> Result<Geometry, crate::kinematics::Error> {
    Ok(object_shapes(sq, clearance)?.1)
}

/// What the planner keeps the robot off: the object's surface (a geometry
/// containing it, [`clearance_geometry`] with no clearance), which the open
/// fingers must not touch, and the same grown by the clearance, which the rest
/// of the arm must not touch.
///
/// # Errors
/// A degenerate superquadric.
pub fn object_shapes(
    sq: &Superquadric,
    clearance: f64,
) -> Result<(Geometry, Geometry), crate::kinematics::Error> {
    let sq = local(sq);
    let c = clearance.max(0.0);
    if sq.epsilon.iter().all(|e| *e <= BOX_EPSILON) {
        let box_of = |grow: f64| Geometry::Box {
            half_extents: sq.scale.add_scalar(grow),
        };
        return Ok((box_of(0.0), box_of(c)));
    }
    let fine = sq.hull_points(HULL_CHECK_RESOLUTION);
    let mut best = None;
    for n in std::iter::once(HULL_RESOLUTION).chain(HULL_REFINED) {
        let points = sq.hull_points(n);
        let deficit = hull_deficit(&points, &fine)?;
        let done = deficit <= HULL_TOLERANCE;
        best = Some((points, deficit));
        if done {
            break;
        }
    }
    let (points, deficit) = best.expect("one grid is tried");
    let round = |grow: f64| Geometry::RoundConvex {
        points: points.clone(),
        radius: deficit + grow,
    };
    Ok((round(0.0), round(c)))
}

/// One grasp's pick-and-place task.
#[derive(Clone, Copy, Debug)]
pub struct PickPlaceProblem<'a> {
    /// The robot, table and obstacles (not the object).
    pub world: &'a CollisionWorld,
    /// The hand, the object's clearance geometry, the links that may touch it,
    /// the straight moves' options.
    pub task: &'a Task,
    /// The object's frame at the start (world frame).
    pub object_start: Isometry3<f64>,
    /// The object's frame at the goal (world frame).
    pub object_goal: Isometry3<f64>,
    /// The grasp (its tool poses, width, IK sets at both ends).
    pub grasp: &'a RankedGrasp,
    /// The arm's configuration before the reach.
    pub home: &'a [f64],
    /// The world of the reach, the approach and the closing of the fingers
    /// where it is not `world`: another arm holds the object at its start
    /// (a handover) and stands in it. `None`: `world`.
    pub pick_world: Option<&'a CollisionWorld>,
    /// After the retreat, go back to `home` ([`Phase::Return`], planned with
    /// the object left at its goal): the next task of a sequence starts there.
    pub return_home: bool,
    /// Check that the grasp holds the object along the timed motion, slowing
    /// the carrying phases where it does not ([`carry`]); `None`: not checked.
    pub hold: Option<&'a CarryHold>,
}

impl<'a> PickPlaceProblem<'a> {
    /// The task of a ranked grasp.
    pub fn for_grasp(
        world: &'a CollisionWorld,
        task: &'a Task,
        object_start: Isometry3<f64>,
        object_goal: Isometry3<f64>,
        grasp: &'a RankedGrasp,
        home: &'a [f64],
    ) -> Self {
        Self {
            world,
            task,
            object_start,
            object_goal,
            grasp,
            home,
            pick_world: None,
            return_home: false,
            hold: None,
        }
    }
}

/// Plans reach, transport and retreat for one grasp.
///
/// # Errors
/// A [`MotionError`] saying which phase failed and why.
pub fn plan_pick_place(
    p: &PickPlaceProblem<'_>,
    opts: &MotionOptions,
) -> Result<PickPlace, MotionError> {
    let t0 = Instant::now();
    let g = p.grasp;
    let model = p.world.model().as_ref();
    let space = Space::from_model(model).map_err(MotionError::Reach)?;
    let tw = task_worlds(p)?;
    let o = &p.task.moves;
    let mut scratch = MoveScratch::new(&tw)?;
    let seed = moves::pregrasp_seed(o.seed, g.index);
    let mut kd = model.data();
    let start_solutions = with_continued(
        model,
        &mut kd,
        &g.tool_start,
        [p.home],
        &g.ik_start.solutions,
    );
    let pick = moves::pick(
        &tw,
        &g.tool_start,
        &start_solutions,
        o,
        o.max_roots,
        seed,
        &mut scratch,
    )?;
    let goal_solutions = with_continued(
        model,
        &mut kd,
        &g.tool_goal,
        pick.lifts
            .iter()
            .map(|l| l.last().expect("a lift has its ends").as_slice()),
        &g.ik_goal.solutions,
    );
    let place = moves::place(
        &tw,
        &g.tool_goal,
        &goal_solutions,
        o,
        o.max_roots,
        &mut scratch,
    )?;
    // a root whose lift leaves the arm on a branch far from every place root
    // costs a swing of the whole arm on the transport: count it with the reach
    let onward: Vec<f64> = pick
        .lifts
        .iter()
        .map(|l| {
            let end = l.last().expect("a lift has its ends");
            place
                .above
                .iter()
                .map(|a| space.distance(end, a))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let reach = search_nearest_first(
        &space,
        tw.reach(),
        p.home,
        &pick.roots,
        &onward,
        &opts.planner,
    )
    .map_err(MotionError::Reach)?;
    let k = reach.goal_index;
    let mut reach_path = reach.path;
    reach_path.extend(pick.approaches[k].iter().skip(1).cloned());
    let lift = &pick.lifts[k];
    let lifted = lift.last().expect("a lift has its ends");
    let search = |world: &CollisionWorld| {
        search_nearest_first(&space, world, lifted, &place.above, &[], &opts.planner)
    };
    let kept = carrying_clear(tw.carry(), p, opts.carry_clearance)?;
    let (transport, carry_clearance, carry_world) = match kept.as_ref().map(|w| (search(w), w)) {
        Some((Ok(t), w)) => (t, opts.carry_clearance, w),
        _ => (
            search(tw.carry()).map_err(MotionError::Transport)?,
            0.0,
            tw.carry(),
        ),
    };
    let j = transport.goal_index;
    let mut transport_path = lift.clone();
    transport_path.extend(transport.path.iter().skip(1).cloned());
    transport_path.extend(place.lowerings[j].iter().skip(1).cloned());
    let length =
        birrt::path_length(&space, &reach_path) + birrt::path_length(&space, &transport_path);
    let retreat = place.retreats[j].clone();
    let (released, _) = tw.release();
    let back = if p.return_home {
        let from = retreat.last().expect("a retreat has its ends");
        Some(plan_path(released, from, p.home, &opts.planner).map_err(MotionError::Return)?)
    } else {
        None
    };
    let return_path = back.as_ref().map(|b| b.path.clone()).unwrap_or_default();
    let (approach_len, lift_len, lowering_len) = (
        pick.approaches[k].len(),
        lift.len(),
        place.lowerings[j].len(),
    );
    let pre = reach_path.len() - approach_len;
    let lowered = transport_path.len() - lowering_len;
    let grasped = std::slice::from_ref(reach_path.last().expect("a reach has its ends"));
    let placed = std::slice::from_ref(transport_path.last().expect("a transport has its ends"));
    let (open, closed) = (tw.opening(), tw.width());
    let phases = [
        (Phase::Reach, &reach_path[..=pre], [open, open]),
        (Phase::Approach, &reach_path[pre..], [open, open]),
        (Phase::Close, grasped, [open, closed]),
        (Phase::Lift, &transport_path[..lift_len], [closed, closed]),
        (
            Phase::Transport,
            &transport_path[lift_len - 1..=lowered],
            [closed, closed],
        ),
        (Phase::Lower, &transport_path[lowered..], [closed, closed]),
        (Phase::Open, placed, [closed, open]),
        (Phase::Retreat, &retreat[..], [open, open]),
        (Phase::Return, &return_path[..], [open, open]),
    ]
    .into_iter()
    .filter(|(phase, ..)| *phase != Phase::Return || p.return_home)
    .map(|(phase, path, gripper)| PhaseInput {
        phase,
        path,
        world: phase_world(&tw, carry_world, phase),
        gripper,
    })
    .collect::<Vec<_>>();
    let resolution = space.extent() * opts.planner.resolution
        / f64::from(opts.planner.verify_subdivision.max(1));
    let timed_at = Instant::now();
    let mut trajectory = timing::time_phases(model, &phases, &opts.timing, resolution)?;
    let holding = p
        .hold
        .map(|h| carry::hold_along(model, &mut trajectory, &phases, &opts.timing, resolution, h))
        .transpose()?;
    let timing = timed_at.elapsed();
    let smoothing = reach.smooth_time
        + transport.smooth_time
        + back.as_ref().map_or(Duration::ZERO, |b| b.smooth_time);
    Ok(PickPlace {
        steps: reach_path.len().saturating_sub(1) + transport_path.len().saturating_sub(1),
        reach: reach_path,
        transport: transport_path,
        retreat,
        return_path,
        approach_len,
        lift_len,
        lowering_len,
        opening: open,
        width: closed,
        length,
        carry_clearance,
        trajectory,
        holding,
        smoothing,
        timing,
        time: t0.elapsed(),
    })
}

/// The worlds of `p`'s phases, the hand on its grasp.
fn task_worlds(p: &PickPlaceProblem<'_>) -> Result<TaskWorlds, MoveError> {
    let mut tw = TaskWorlds::handed_over(
        p.pick_world.unwrap_or(p.world),
        p.world,
        p.world,
        p.task,
        &p.object_start,
        &p.object_goal,
    )?;
    tw.set_grasp(
        &(p.grasp.tool_start.inverse() * p.object_start),
        p.grasp.width,
    )?;
    Ok(tw)
}

/// The world a phase of one arm's pick-and-place is checked in: `carry`
/// for the transport (the carry world, with or without the carrying
/// clearance), the release world's for the return home (the object left at
/// its goal). The hand's phases are checked where the arm stands.
fn phase_world<'w>(
    tw: &'w TaskWorlds,
    carry: &'w CollisionWorld,
    phase: Phase,
) -> &'w CollisionWorld {
    match phase {
        Phase::Reach | Phase::Wait => tw.reach(),
        Phase::Approach | Phase::Close => tw.approach(),
        Phase::Lift => tw.lift(),
        Phase::Transport => carry,
        Phase::Lower => tw.lowering(),
        Phase::Open | Phase::Retreat => tw.release().1,
        Phase::Return => tw.release().0,
    }
}

/// How far past a joint limit a timed sample may lie in a re-check (rad): a
/// timed path along a limit rounds past it by up to 1e-5 rad (the spline
/// between checked samples).
pub const LIMIT_SLACK: f64 = 1e-4;

/// The joint rows of a timed phase, each clamped into the limits it lies
/// within [`LIMIT_SLACK`] of; an error naming the sample if one lies further.
pub(crate) fn phase_samples(
    model: &crate::kinematics::Model,
    ph: &TimedPhase,
) -> Result<Vec<Vec<f64>>, String> {
    let tr = &ph.trajectory;
    let mut path: Vec<Vec<f64>> = Vec::with_capacity(tr.len());
    for r in 0..tr.len() {
        let mut q = tr.q_row(r).to_vec();
        if !model.within_limits(&q, LIMIT_SLACK) {
            let (lo, hi) = (model.lower(), model.upper());
            let past = q
                .iter()
                .zip(lo.iter().zip(&hi))
                .map(|(v, (l, h))| (l - v).max(v - h))
                .fold(f64::NEG_INFINITY, f64::max);
            return Err(format!(
                "{} leaves the joint limits at sample {r} of {} by {past:.2e} rad",
                ph.phase,
                tr.len()
            ));
        }
        model.clamp(&mut q);
        path.push(q);
    }
    Ok(path)
}

/// Where `path` first leaves `world`'s free space, checked sample to sample
/// at `resolution` (a fraction of the joint space's extent), in words: the
/// sample and what collides there.
pub(crate) fn path_collision(
    space: &Space,
    world: &CollisionWorld,
    path: &[Vec<f64>],
    resolution: f64,
) -> Result<(), String> {
    birrt::check_path(space, world, path, resolution).map_err(|(i, t)| {
        let mut q = path[i].clone();
        if let Some(next) = path.get(i + 1) {
            birrt::interpolate(&path[i], next, t, &mut q);
        }
        let what = world
            .check(&mut world.data(), &q)
            .map_or("the joint limits".to_string(), |c| c.to_string());
        format!("sample {i} (+{t:.2}): {what}")
    })
}

/// Checks a planned pick-and-place again in `p`'s worlds, which may hold other
/// obstacles than those it was planned among (an object of a sequence placed
/// in another order): it starts at `p.home`, and every timed sample of every
/// phase, sample to sample at the planner's verification resolution, is free
/// in that phase's world with the hand on `p.grasp`. The transport is checked
/// without the carrying clearance the planner may have kept: the validity its
/// search falls back to.
///
/// # Errors
/// What collides, in words: the phase, the sample, the contact.
pub fn recheck(
    p: &PickPlaceProblem<'_>,
    plan: &PickPlace,
    opts: &MotionOptions,
) -> Result<(), String> {
    let model = p.world.model().as_ref();
    let space = Space::from_model(model).map_err(|e| e.to_string())?;
    let tw = task_worlds(p).map_err(|e| e.to_string())?;
    let first = plan
        .trajectory
        .phases
        .first()
        .map(|ph| ph.trajectory.q_row(0));
    if first != Some(p.home) {
        return Err("the motion does not start at home".into());
    }
    let resolution = opts.planner.resolution / f64::from(opts.planner.verify_subdivision.max(1));
    for ph in &plan.trajectory.phases {
        let path = phase_samples(model, ph)?;
        path_collision(
            &space,
            phase_world(&tw, tw.carry(), ph.phase),
            &path,
            resolution,
        )
        .map_err(|e| format!("{} at {e}", ph.phase))?;
    }
    Ok(())
}

/// `solutions` (IK solutions of `pose` on the branches the m_g sampler found)
/// with, first, the solutions IK reaches on the branch of each of `from` (at
/// most [`CONTINUED_STARTS`] of them; one start's budget), duplicates
/// dropped: the branches next to where the arm comes from, which the sampler's
/// random starts may have missed. From a home with the elbow tucked, or at the
/// end of a lift, the sampler's branches can all lie 5 rad or more away and
/// the whole arm would swing round to reach a pose a few centimetres off.
fn with_continued<'q>(
    model: &crate::kinematics::Model,
    kd: &mut crate::kinematics::Data,
    pose: &Isometry3<f64>,
    from: impl IntoIterator<Item = &'q [f64]>,
    solutions: &[Vec<f64>],
) -> Vec<Vec<f64>> {
    let defaults = crate::kinematics::IkOptions::default();
    let one_start = crate::kinematics::IkOptions {
        max_iterations: defaults.iterations_per_start,
        ..defaults
    };
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(solutions.len() + CONTINUED_STARTS);
    for near in from.into_iter().take(CONTINUED_STARTS) {
        if let Some(q) = continued_ik(model, kd, pose, near, &one_start) {
            let same = |o: &Vec<f64>| o.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-3);
            if !out.iter().any(same) {
                out.push(q);
            }
        }
    }
    out.extend(solutions.iter().cloned());
    out
}

/// How many starts (the lifts' ends, for the goal) [`with_continued`] follows.
const CONTINUED_STARTS: usize = 4;

/// Steps of the tool's pose from `near`'s to the target in [`continued_ik`].
const CONTINUATION_STEPS: usize = 8;

/// IK of `pose` on the branch of `near`: tried from `near` directly, else
/// followed from `near`'s tool pose in [`CONTINUATION_STEPS`] interpolated
/// poses, each solved from the last solution, so that the solution stays on
/// the branch the arm is on (a single far jump may converge to any).
fn continued_ik(
    model: &crate::kinematics::Model,
    kd: &mut crate::kinematics::Data,
    pose: &Isometry3<f64>,
    near: &[f64],
    o: &crate::kinematics::IkOptions,
) -> Option<Vec<f64>> {
    let ok = |q: &[f64]| model.within_limits(q, 0.0);
    if let Ok(s) = model.ik(kd, pose, Some(near), o) {
        if ok(&s.q) {
            return Some(s.q);
        }
    }
    let from = model.fk(kd, near).ok()?;
    let mut q = near.to_vec();
    for k in 1..=CONTINUATION_STEPS {
        let t = k as f64 / CONTINUATION_STEPS as f64;
        let step = from.lerp_slerp(pose, t);
        q = model.ik(kd, &step, Some(&q), o).ok()?.q;
        if !ok(&q) {
            return None;
        }
    }
    Some(q)
}

/// How much farther than the nearest goal (rad, joint space, plus a fifth of
/// the nearest's distance) a goal may lie from the start and still be tried
/// first.
const NEAR_GOAL_SLACK: f64 = 0.5;

/// Plans from `start` to one of `goals`, trying first only those about as near
/// `start` in joint space as the nearest, then, if no path to them is found,
/// all. The goals are IK solutions of one tool pose on different branches: a
/// far one (the elbow or the wrist flipped) swings the whole arm, and the
/// search, which takes whichever root it reaches first, would take it as
/// readily as the near one. `onward[i]`, where given, is added to goal `i`'s
/// distance: what reaching it costs the motion after it. The plan's
/// `goal_index` is an index into `goals`.
fn search_nearest_first(
    space: &Space,
    world: &CollisionWorld,
    start: &[f64],
    goals: &[Vec<f64>],
    onward: &[f64],
    o: &PlannerOptions,
) -> Result<birrt::Plan, birrt::Error> {
    let d: Vec<f64> = goals
        .iter()
        .enumerate()
        .map(|(i, g)| space.distance(start, g) + onward.get(i).copied().unwrap_or(0.0))
        .collect();
    let nearest = d.iter().copied().fold(f64::INFINITY, f64::min);
    let near: Vec<usize> = (0..goals.len())
        .filter(|&i| d[i] <= 1.2 * nearest + NEAR_GOAL_SLACK)
        .collect();
    let plan_to = |idx: &[usize]| {
        birrt::plan(
            space,
            world,
            start,
            Goal::Set {
                initial: idx.iter().map(|&i| goals[i].clone()).collect(),
                sampler: None,
            },
            o,
        )
        .map(|mut p| {
            p.goal_index = idx[p.goal_index.min(idx.len() - 1)];
            p
        })
    };
    if near.len() < goals.len() {
        if let Ok(p) = plan_to(&near) {
            return Ok(p);
        }
    }
    let all: Vec<usize> = (0..goals.len()).collect();
    plan_to(&all)
}

/// The transport's world with the carried object's shape grown by `clearance`
/// attached beside it (the hand's links may touch it: they hold the object);
/// `None` for no clearance.
fn carrying_clear(
    carry: &CollisionWorld,
    p: &PickPlaceProblem<'_>,
    clearance: f64,
) -> Result<Option<CollisionWorld>, MotionError> {
    if clearance.is_nan() || clearance <= 0.0 {
        return Ok(None);
    }
    let mut w = carry.clone();
    let touch: Vec<&str> = p.task.touch_links.iter().map(String::as_str).collect();
    w.attach(
        "object clearance",
        &grown(&p.task.object, clearance),
        &(p.grasp.tool_start.inverse() * p.object_start),
        &touch,
    )
    .map_err(|e| MotionError::Moves(MoveError::from(crate::grasp_gen::Error::from(e))))?;
    Ok(Some(w))
}

/// A geometry containing `g` grown by `by` in every direction.
fn grown(g: &Geometry, by: f64) -> Geometry {
    match g {
        Geometry::Sphere { radius } => Geometry::Sphere {
            radius: radius + by,
        },
        Geometry::Capsule {
            radius,
            half_length,
        } => Geometry::Capsule {
            radius: radius + by,
            half_length: *half_length,
        },
        Geometry::Box { half_extents } => Geometry::Box {
            half_extents: half_extents.add_scalar(by),
        },
        Geometry::Cylinder {
            radius,
            half_length,
        } => Geometry::Cylinder {
            radius: radius + by,
            half_length: half_length + by,
        },
        Geometry::Convex { points } => Geometry::RoundConvex {
            points: points.clone(),
            radius: by,
        },
        Geometry::RoundConvex { points, radius } => Geometry::RoundConvex {
            points: points.clone(),
            radius: radius + by,
        },
    }
}

/// Plans a collision-free joint path of `world`'s arm from `start` to `goal`
/// with the pipeline's IK-BiRRT (the search, shortcutting and verification of
/// the reach and the transport), among `world`'s obstacles.
///
/// # Errors
/// The planner's: a start or goal outside the limits or in collision (naming
/// the bodies), no path within the budget, bad options.
pub fn plan_path(
    world: &CollisionWorld,
    start: &[f64],
    goal: &[f64],
    opts: &PlannerOptions,
) -> Result<birrt::Plan, birrt::Error> {
    let space = Space::from_model(world.model().as_ref())?;
    birrt::plan(
        &space,
        world,
        start,
        Goal::Configuration(goal.to_vec()),
        opts,
    )
}

/// Plans a collision-free path of `world`'s arm from `start` to a configuration
/// that puts its tool frame at `pose` (the chain's base frame): the IK-BiRRT as
/// the paper has it, whose goal tree grows its roots from IK solutions of the
/// pose drawn during the search ([`birrt::IkGoal`]), so no IK set is computed
/// beforehand. `opts.goal_bias` sets how often an iteration draws a new root.
///
/// # Errors
/// [`birrt::Error::InvalidInput`] for a non-finite pose; the planner's errors
/// (start in collision or outside the limits, no valid goal found, no path
/// within the budget).
pub fn plan_to_pose(
    world: &CollisionWorld,
    start: &[f64],
    pose: &Isometry3<f64>,
    opts: &PlannerOptions,
) -> Result<birrt::Plan, birrt::Error> {
    let model = world.model().as_ref();
    let space = Space::from_model(model)?;
    let sampler = birrt::IkGoal::new(model, pose)?;
    birrt::plan(
        &space,
        world,
        start,
        Goal::Set {
            initial: Vec::new(),
            sampler: Some(&sampler),
        },
        opts,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{CollisionOptions, Obstacle, RobotDescription};
    use nalgebra::Vector3;

    /// The embedded Panda and, if `block` is given, a 12 cm cube where the tool
    /// is at that configuration.
    fn panda_world(block: Option<&[f64]>) -> CollisionWorld {
        let robot =
            RobotDescription::from_urdf_str(crate::assets::PANDA_ARM_URDF, &Default::default())
                .unwrap();
        let model = robot.chain("panda_link0", "panda_hand_tcp").unwrap();
        let opts = CollisionOptions {
            srdf: Some(crate::assets::PANDA_ARM_SRDF.to_string()),
            ..CollisionOptions::default()
        };
        let mut w = CollisionWorld::new(std::sync::Arc::new(model), &opts).unwrap();
        if let Some(q) = block {
            let model = w.model().clone();
            let at = model.fk(&mut model.data(), q).unwrap().translation;
            w.add_obstacle(Obstacle {
                name: "block".into(),
                pose: Isometry3::from_parts(at, Default::default()),
                geometry: Geometry::Box {
                    half_extents: Vector3::new(0.06, 0.06, 0.06),
                },
            })
            .unwrap();
        }
        w
    }

    #[test]
    fn plan_to_pose_ends_at_the_pose_around_an_obstacle() {
        // The tool swings about the base from one side to the other; the block sits
        // where the joint-space straight line puts it halfway.
        let start = [-0.8, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
        let goal_q = [0.8, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
        let halfway = [0.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
        let w = panda_world(Some(&halfway));
        let model = w.model().clone();
        let space = Space::from_model(&model).unwrap();
        let opts = PlannerOptions {
            seed: 7,
            ..PlannerOptions::default()
        };
        assert!(
            birrt::straight_line(&space, &w, &start, &goal_q, opts.resolution).is_err(),
            "the straight line must be blocked for the test to mean anything"
        );
        let mut d = model.data();
        let pose = model.fk(&mut d, &goal_q).unwrap();
        let p = plan_to_pose(&w, &start, &pose, &opts).unwrap();
        assert_eq!(p.path.first().unwrap().as_slice(), start.as_slice());
        let end = model.fk(&mut d, p.path.last().unwrap()).unwrap();
        assert!((end.translation.vector - pose.translation.vector).norm() < 1e-4);
        assert!(end.rotation.angle_to(&pose.rotation) < 1e-3);
        birrt::check_path(&space, &w, &p.path, opts.resolution / 4.0).unwrap();
        // the same seed, the same path
        let again = plan_to_pose(&w, &start, &pose, &opts).unwrap();
        assert_eq!(again.path, p.path);
    }

    #[test]
    fn plan_to_pose_refuses_a_non_finite_pose() {
        let w = panda_world(None);
        let mut pose = Isometry3::translation(0.4, 0.0, 0.4);
        pose.translation.vector.x = f64::NAN;
        let e = plan_to_pose(&w, &[0.0; 7], &pose, &PlannerOptions::default()).unwrap_err();
        assert!(matches!(e, birrt::Error::InvalidInput(_)), "{e}");
    }
}
