//! Keeping the candidates the arm can execute at the goal and at the start
//! (Algorithms 1 and 2), and ranking them (situated grasp manipulability).

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Mutex;

use kinematics::{pose_seed, CollisionWorld, IkMemo, IkOptions, IkSet, SamplerOptions};
use nalgebra::Isometry3;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sq_fit::Superquadric;

use crate::closing::{CloseFailure, Closure};
use crate::error::{check_pose, check_shape, invalid_arg, Result};
use crate::generate::Candidate;
use crate::hand::Hand;
use crate::hold::{self, HoldOptions, HoldSolver, Holding};
use crate::moves::{self, MoveError, MoveScratch, Task, TaskWorlds};

/// The two situations a grasp must work in. The worlds hold the robot, the
/// table and the obstacles (each as it is around the start / goal pose); the
/// object itself is *not* an obstacle in them.
#[derive(Clone, Copy, Debug)]
pub struct Context<'a> {
    /// The world with the object at its start pose.
    pub start: &'a CollisionWorld,
    /// The world with the object at its goal pose.
    pub goal: &'a CollisionWorld,
    /// Object frame → robot base frame at the start.
    pub object_start: Isometry3<f64>,
    /// Object frame → robot base frame at the goal.
    pub object_goal: Isometry3<f64>,
}

/// The order in which the kept grasps are returned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Strategy {
    /// Largest situated grasp manipulability `m_g` at the goal first (the paper's choice).
    #[default]
    MgGoal,
    /// Largest `m_g` at the start first.
    MgStart,
    /// Largest mean of the two `m_g` first.
    MgMean,
    /// A seeded random order (the paper's control).
    Random(u64),
    /// Generation order.
    Generated,
}

/// Which checks a candidate must pass to be kept.
#[derive(Clone, Debug, Default)]
pub enum Checks {
    /// The paper's Algorithms 1 and 2: the hand closes on the object, the closed
    /// hand is free, and a collision-free IK solution exists at the goal and at
    /// the start.
    #[default]
    Paper,
    /// Those, and the task's straight moves ([`crate::moves`]): a pre-grasp with a
    /// free approach and a free lift at the start, a free lowering, release and
    /// retreat at the goal, with the hand as it is during each.
    Full(Box<Task>),
}

/// Options of [`evaluate`].
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// IK sampler for the goal and the start. The default is the cheap ranking
    /// setting ([`EvalOptions::ranking_sampler`]); the paper's ~100 solutions is
    /// `SamplerOptions::default()`.
    pub sampler: SamplerOptions,
    /// Ranking.
    pub strategy: Strategy,
    /// Seed of the IK sampler (candidate `i` at the goal uses
    /// `pose_seed(seed, 2i)`, at the start `pose_seed(seed, 2i + 1)`).
    pub seed: u64,
    /// The checks a kept grasp passes.
    pub checks: Checks,
    /// The holding check ([`crate::hold`]): each grasp's grip force and margin,
    /// and grasps with a margin below [`HoldOptions::min_margin`] rejected
    /// ([`Reason::CannotHold`]). On by default; the hand must then have a
    /// [`Hand::max_grip_force`]. `None`: not computed.
    pub hold: Option<HoldOptions>,
    /// Where the IK of the grasps' poses is remembered for the next
    /// evaluation of the same candidates by the same arm among other
    /// obstacles ([`IkMemo`]): that evaluation then only checks the
    /// solutions' collisions. The result is the same with or without it.
    /// `None`: nothing remembered.
    pub ik_memo: Option<std::sync::Arc<IkMemo>>,
}

impl EvalOptions {
    /// The sampler setting used for ranking: 24 strata of the free joint
    /// (instead of 100), 3 branch seeds, 300 iterations for a branch-seeking
    /// solve (the sampler gives up on a pose when its first such solve fails; with
    /// the IK's stall cut, 300 keeps as many grasps of the cracker-box scene as 900
    /// did without it, 158 against 153, in 40 % less time)
    /// and 20 iterations per warm-started stratum solve (the strata are 4× wider). On the cracker-box scene of `examples/grasp_stats.rs`
    /// it keeps the same grasps as the default sampler but one and ranks them
    /// with Spearman ρ ≈ 0.99 against it.
    pub fn ranking_sampler() -> SamplerOptions {
        SamplerOptions {
            solutions: 24,
            branch_seeds: 3,
            ik: IkOptions {
                max_iterations: 300,
                iterations_per_start: 20,
                ..IkOptions::default()
            },
            ..SamplerOptions::default()
        }
    }
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            sampler: Self::ranking_sampler(),
            strategy: Strategy::MgGoal,
            seed: 0,
            checks: Checks::Paper,
            hold: Some(HoldOptions::default()),
            ik_memo: None,
        }
    }
}

/// A grasp that works at both poses, with what the planner needs.
#[derive(Clone, Debug)]
pub struct RankedGrasp {
    /// The candidate's index.
    pub index: usize,
    /// The candidate's surface sample.
    pub sample: usize,
    /// The candidate's tilt, radians.
    pub tilt: f64,
    /// TCP pose in the object frame (the grasp relative to the object).
    pub object_to_tcp: Isometry3<f64>,
    /// Opening at contact, metres.
    pub width: f64,
    /// Pose of the robot's tool frame (what IK solves for) in the base frame with
    /// the object at the start.
    pub tool_start: Isometry3<f64>,
    /// The same with the object at the goal.
    pub tool_goal: Isometry3<f64>,
    /// Situated grasp manipulability at the start.
    pub m_g_start: f64,
    /// Situated grasp manipulability at the goal.
    pub m_g_goal: f64,
    /// Number of collision-free IK solutions at the start.
    pub solutions_start: usize,
    /// Number at the goal.
    pub solutions_goal: usize,
    /// The IK solutions at the start.
    pub ik_start: IkSet,
    /// The IK solutions at the goal (the planner's goal-tree roots).
    pub ik_goal: IkSet,
    /// Grip force and holding margin, if the holding check ran ([`EvalOptions::hold`]).
    pub holding: Option<Holding>,
}

/// How many candidates were dropped, by the first check they failed, in the
/// order the checks run: aperture (closing), hand collision at the goal, hand
/// collision at the start, IK at the goal, IK at the start, the moves, holding.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rejections {
    /// The object is wider than the largest opening where the fingers close.
    pub too_wide: usize,
    /// The object is thinner than the smallest opening.
    pub too_narrow: usize,
    /// A finger does not touch the object within its pad.
    pub no_contact: usize,
    /// A contact normal lies outside the friction cone (an edge or corner pinch).
    pub slip: usize,
    /// The palm cannot be kept off the object.
    pub palm: usize,
    /// The open fingers pass through points seen on the object ([`crate::seen`]).
    pub seen_surface: usize,
    /// The closed hand hits an obstacle at the goal.
    pub hand_collision_goal: usize,
    /// The closed hand hits an obstacle at the start.
    pub hand_collision_start: usize,
    /// No collision-free IK solution at the goal.
    pub no_ik_goal: usize,
    /// No collision-free IK solution at the start.
    pub no_ik_start: usize,
    /// No pre-grasp with a free straight approach at the start ([`Checks::Full`]).
    pub no_approach_start: usize,
    /// No approached grasp configuration with a free lift ([`Checks::Full`]).
    pub no_lift_start: usize,
    /// No free straight lowering onto the goal ([`Checks::Full`]).
    pub no_lowering_goal: usize,
    /// No free release and retreat of the open hand at the goal ([`Checks::Full`]).
    pub no_retreat_goal: usize,
    /// The contact forces cannot hold the object with the required margin
    /// ([`EvalOptions::hold`]).
    pub cannot_hold: usize,
    /// The narrowest width among the too-wide candidates, metres.
    pub narrowest_too_wide: Option<f64>,
    /// Hand-collision rejections by the obstacle hit (goal and start together).
    pub obstacles_hit: BTreeMap<String, usize>,
}

/// Why a candidate was rejected: one variant per counter of [`Rejections`], so a
/// report that walks [`Reason::ALL`] cannot leave one out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reason {
    /// The object is wider than the largest opening.
    TooWide,
    /// The object is thinner than the smallest opening.
    TooNarrow,
    /// A finger does not touch the object within its pad.
    NoContact,
    /// A contact normal lies outside the friction cone.
    Slip,
    /// The palm cannot be kept off the object.
    Palm,
    /// The open fingers pass through points seen on the object.
    SeenSurface,
    /// The closed hand hits an obstacle at the goal.
    HandCollisionGoal,
    /// The closed hand hits an obstacle at the start.
    HandCollisionStart,
    /// No collision-free IK solution at the goal.
    NoIkGoal,
    /// No collision-free IK solution at the start.
    NoIkStart,
    /// No pre-grasp with a free straight approach at the start.
    NoApproachStart,
    /// No approached grasp configuration with a free lift.
    NoLiftStart,
    /// No free straight lowering onto the goal.
    NoLoweringGoal,
    /// No free release and retreat at the goal.
    NoRetreatGoal,
    /// The contact forces cannot hold the object with the required margin.
    CannotHold,
}

impl Reason {
    /// Every reason, in the order the checks run (the hand's closing first).
    pub const ALL: [Reason; 15] = [
        Reason::TooWide,
        Reason::TooNarrow,
        Reason::NoContact,
        Reason::Slip,
        Reason::Palm,
        Reason::SeenSurface,
        Reason::HandCollisionGoal,
        Reason::HandCollisionStart,
        Reason::NoIkGoal,
        Reason::NoIkStart,
        Reason::NoApproachStart,
        Reason::NoLiftStart,
        Reason::NoLoweringGoal,
        Reason::NoRetreatGoal,
        Reason::CannotHold,
    ];

    /// The key reports use (`too_wide`, `hand_collision_goal`, …).
    pub fn key(self) -> &'static str {
        match self {
            Reason::TooWide => "too_wide",
            Reason::TooNarrow => "too_narrow",
            Reason::NoContact => "no_contact",
            Reason::Slip => "slip",
            Reason::Palm => "palm",
            Reason::SeenSurface => "seen_surface",
            Reason::HandCollisionGoal => "hand_collision_goal",
            Reason::HandCollisionStart => "hand_collision_start",
            Reason::CannotHold => "cannot_hold",
            Reason::NoIkGoal => "no_ik_goal",
            Reason::NoIkStart => "no_ik_start",
            Reason::NoApproachStart => "no_approach_start",
            Reason::NoLiftStart => "no_lift_start",
            Reason::NoLoweringGoal => "no_lowering_goal",
            Reason::NoRetreatGoal => "no_retreat_goal",
        }
    }

    /// Whether the hand itself does not close on the object (no arm involved).
    pub fn is_aperture(self) -> bool {
        matches!(
            self,
            Reason::TooWide
                | Reason::TooNarrow
                | Reason::NoContact
                | Reason::Slip
                | Reason::Palm
                | Reason::SeenSurface
        )
    }
}

impl Rejections {
    /// The count of one reason.
    pub fn count(&self, reason: Reason) -> usize {
        match reason {
            Reason::TooWide => self.too_wide,
            Reason::TooNarrow => self.too_narrow,
            Reason::NoContact => self.no_contact,
            Reason::Slip => self.slip,
            Reason::Palm => self.palm,
            Reason::SeenSurface => self.seen_surface,
            Reason::HandCollisionGoal => self.hand_collision_goal,
            Reason::HandCollisionStart => self.hand_collision_start,
            Reason::CannotHold => self.cannot_hold,
            Reason::NoIkGoal => self.no_ik_goal,
            Reason::NoIkStart => self.no_ik_start,
            Reason::NoApproachStart => self.no_approach_start,
            Reason::NoLiftStart => self.no_lift_start,
            Reason::NoLoweringGoal => self.no_lowering_goal,
            Reason::NoRetreatGoal => self.no_retreat_goal,
        }
    }

    /// Every reason with its count, in [`Reason::ALL`] order.
    pub fn counts(&self) -> [(Reason, usize); 15] {
        Reason::ALL.map(|r| (r, self.count(r)))
    }

    /// Rejections for the hand not closing on the object (too wide, too narrow,
    /// no contact, slip, palm, seen surface).
    pub fn aperture(&self) -> usize {
        self.counts()
            .iter()
            .filter(|(r, _)| r.is_aperture())
            .map(|(_, n)| n)
            .sum()
    }

    /// All rejections.
    pub fn total(&self) -> usize {
        self.counts().iter().map(|(_, n)| n).sum()
    }
}

impl fmt::Display for Rejections {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "aperture {} (too wide {}, too narrow {}, no contact {}, slip {}, palm {}, \
             seen surface {}), \
             hand collision at goal {}, at start {}, no IK at goal {}, at start {}, \
             no approach at start {}, no lift {}, no lowering at goal {}, no retreat at goal {}, \
             cannot hold {}",
            self.aperture(),
            self.too_wide,
            self.too_narrow,
            self.no_contact,
            self.slip,
            self.palm,
            self.seen_surface,
            self.hand_collision_goal,
            self.hand_collision_start,
            self.no_ik_goal,
            self.no_ik_start,
            self.no_approach_start,
            self.no_lift_start,
            self.no_lowering_goal,
            self.no_retreat_goal,
            self.cannot_hold
        )?;
        if let Some(w) = self.narrowest_too_wide {
            write!(f, "; narrowest too-wide closing {w:.4} m")?;
        }
        if !self.obstacles_hit.is_empty() {
            let hits: Vec<String> = self
                .obstacles_hit
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            write!(f, "; hand hit {}", hits.join(", "))?;
        }
        Ok(())
    }
}

/// One candidate that was dropped, where it was and the first check it
/// failed: what a picture of a failed plan colours by reason.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rejected {
    /// The candidate's index.
    pub index: usize,
    /// Its TCP pose in the object frame.
    pub object_to_tcp: Isometry3<f64>,
    /// The first check it failed.
    pub reason: Reason,
}

/// The kept grasps in rank order, with the rejection counts.
#[derive(Clone, Debug)]
pub struct GraspSet {
    /// Grasps executable at both poses, best first.
    pub grasps: Vec<RankedGrasp>,
    /// Why the others were dropped.
    pub rejected: Rejections,
    /// The dropped candidates one by one, in candidate order (their counts by
    /// reason are `rejected`'s).
    pub rejects: Vec<Rejected>,
    /// Number of candidates evaluated.
    pub candidates: usize,
    /// The ranking used.
    pub strategy: Strategy,
}

impl GraspSet {
    /// Whether no grasp survived.
    pub fn is_empty(&self) -> bool {
        self.grasps.is_empty()
    }

    /// Number of kept grasps.
    pub fn len(&self) -> usize {
        self.grasps.len()
    }

    /// A sentence on the outcome: how many were kept and why the rest were not.
    pub fn summary(&self) -> String {
        format!(
            "{} of {} candidates kept; rejected: {}",
            self.grasps.len(),
            self.candidates,
            self.rejected
        )
    }
}

enum Verdict {
    Aperture(CloseFailure),
    HandGoal(String),
    HandStart(String),
    CannotHold,
    NoIkGoal,
    NoIkStart,
    Move(Reason),
}

impl Verdict {
    /// The counter of [`Rejections`] it adds to.
    fn reason(&self) -> Reason {
        match self {
            Verdict::Aperture(CloseFailure::TooWide { .. }) => Reason::TooWide,
            Verdict::Aperture(CloseFailure::TooNarrow { .. }) => Reason::TooNarrow,
            Verdict::Aperture(CloseFailure::NoContact { .. }) => Reason::NoContact,
            Verdict::Aperture(CloseFailure::Slip { .. }) => Reason::Slip,
            Verdict::Aperture(CloseFailure::Palm) => Reason::Palm,
            Verdict::Aperture(CloseFailure::SeenSurface { .. }) => Reason::SeenSurface,
            Verdict::HandGoal(_) => Reason::HandCollisionGoal,
            Verdict::HandStart(_) => Reason::HandCollisionStart,
            Verdict::CannotHold => Reason::CannotHold,
            Verdict::NoIkGoal => Reason::NoIkGoal,
            Verdict::NoIkStart => Reason::NoIkStart,
            Verdict::Move(r) => *r,
        }
    }
}

/// First obstacle the closed hand at `tcp_in_base` touches.
fn hand_hits(
    world: &CollisionWorld,
    parts: &[(Isometry3<f64>, kinematics::Geometry)],
    tcp_in_base: &Isometry3<f64>,
) -> Result<Option<String>> {
    for (pose, geometry) in parts {
        if let Some(name) = world.shape_hits_obstacle(geometry, &(tcp_in_base * pose), &[])? {
            return Ok(Some(name));
        }
    }
    Ok(None)
}

/// Keeps the candidates that the arm can execute with the object at the goal
/// and at the start, and ranks them.
///
/// `sq` is the object's superquadric in the object frame (the frame the
/// candidates are expressed in; `ctx.object_start` / `ctx.object_goal` map it to
/// the base frame). For each candidate, in this order (cheap checks first, no
/// IK for a candidate that fails one): the hand must close on the object
/// ([`Candidate::closure`]); the closed hand (palm and fingers at the measured
/// width, [`Hand::geometry`]) must touch no obstacle at the goal, nor at the
/// start; the goal world must have a collision-free IK solution for the tool
/// pose of the grasp (Algorithm 2); then the start world (Algorithm 1); then
/// the task's moves ([`Checks::Full`]); last, its contacts must hold the object
/// with the margin [`EvalOptions::hold`] asks (an SOCP per grasp, dearer than
/// all but IK and the moves; one [`HoldSolver`] per rayon job, the object held
/// at its start and goal orientations). The IK
/// sets come from [`CollisionWorld::ik_solutions_batch`] with one pose per
/// call inside a rayon loop over candidates, seeded by the candidate's index,
/// so the result does not depend on the number of threads or on which other
/// candidates were kept.
///
/// An unreachable goal or an object no grasp fits gives an empty set whose
/// [`GraspSet::rejected`] says why; it is not an error.
///
/// # Errors
/// [`crate::Error::InvalidShape`] for a degenerate superquadric,
/// [`crate::Error::InvalidPose`] for a non-finite object pose or candidate pose,
/// [`crate::Error::InvalidHand`] (also for a hand without a
/// [`Hand::max_grip_force`] when the holding check is on), [`crate::Error::TipLinkNotInChain`],
/// [`crate::Error::InvalidArgument`] for a sampler with zero solutions or seeds,
/// [`crate::Error::Kinematics`] if a query fails.
pub fn evaluate(
    candidates: &[Candidate],
    hand: &Hand,
    sq: &Superquadric,
    ctx: &Context<'_>,
    opts: &EvalOptions,
) -> Result<GraspSet> {
    hand.validate()?;
    check_shape(sq)?;
    check_pose("object_start", &ctx.object_start)?;
    check_pose("object_goal", &ctx.object_goal)?;
    if opts.sampler.solutions == 0 || opts.sampler.branch_seeds == 0 {
        return Err(invalid_arg(
            "sampler",
            "needs solutions > 0 and branch_seeds > 0",
        ));
    }
    for c in candidates {
        check_pose("candidate object_to_tcp", &c.object_to_tcp)?;
    }
    let tcp_in_tool_goal = hand.tcp_in_tool(ctx.goal.model())?;
    let tcp_in_tool_start = hand.tcp_in_tool(ctx.start.model())?;
    let tool_of =
        |object: &Isometry3<f64>, grasp: &Isometry3<f64>, tcp_in_tool: &Isometry3<f64>| {
            object * grasp * tcp_in_tool.inverse()
        };

    // the holding problem, set up once here so that bad options are an error
    // before any work, then once per rayon job
    let orientations = [ctx.object_start.rotation, ctx.object_goal.rotation];
    let hold_setup = match &opts.hold {
        Some(h) => {
            let limit = hold::grip_limit(hand)?;
            HoldSolver::new(usize::from(hand.fingers), sq, &orientations, limit, h)?;
            Some((h, limit))
        }
        None => None,
    };
    type Cheap<'c> = std::result::Result<(f64, &'c Closure), Verdict>;
    // cheap checks: closing, hand collisions
    let cheap: Vec<Cheap<'_>> = candidates
        .par_iter()
        .map(|c| -> Result<Cheap<'_>> {
            let (width, closure) = match &c.closure {
                Ok(cl) => (cl.width, cl),
                Err(e) => return Ok(Err(Verdict::Aperture(*e))),
            };
            let parts = hand.geometry(width);
            if let Some(hit) = hand_hits(ctx.goal, &parts, &(ctx.object_goal * c.object_to_tcp))? {
                return Ok(Err(Verdict::HandGoal(hit)));
            }
            if let Some(hit) = hand_hits(ctx.start, &parts, &(ctx.object_start * c.object_to_tcp))?
            {
                return Ok(Err(Verdict::HandStart(hit)));
            }
            Ok(Ok((width, closure)))
        })
        .collect::<Result<_>>()?;

    let ik = |world: &CollisionWorld, pose: &Isometry3<f64>, seed: u64| -> Result<IkSet> {
        if let Some(memo) = &opts.ik_memo {
            return Ok(world.ik_solutions_remembered(pose, &opts.sampler, seed, memo)?);
        }
        let mut v = world.ik_solutions_batch(std::slice::from_ref(pose), &opts.sampler, seed)?;
        Ok(v.pop().unwrap_or_default())
    };
    // The task's worlds and the moves' scratch, built once; each thread keeps
    // one copy in its slot (rayon's map_init would clone them per job, tens of
    // times) and moves the object and the fingers in it per candidate.
    let task_worlds = match &opts.checks {
        Checks::Paper => None,
        Checks::Full(task) => {
            let tw = TaskWorlds::new(
                ctx.start,
                ctx.goal,
                task,
                &ctx.object_start,
                &ctx.object_goal,
            )?;
            let ms = MoveScratch::new(&tw).map_err(|e| invalid_arg("task", e.to_string()))?;
            Some((task.as_ref(), tw, ms))
        }
    };
    let slots: Vec<Mutex<Option<(TaskWorlds, MoveScratch)>>> = (0..rayon::current_num_threads()
        .max(1))
        .map(|_| Mutex::new(None))
        .collect();
    // IK at the goal, then at the start for those that reach the goal, then the moves
    let results: Vec<std::result::Result<RankedGrasp, Verdict>> = candidates
        .par_iter()
        .zip(cheap.into_par_iter())
        .map_init(
            || {
                hold_setup.and_then(|(h, limit)| {
                    HoldSolver::new(usize::from(hand.fingers), sq, &orientations, limit, h).ok()
                })
            },
            |solver, (c, pre)| -> Result<std::result::Result<RankedGrasp, Verdict>> {
                let (width, closure) = match pre {
                    Ok(w) => w,
                    Err(v) => return Ok(Err(v)),
                };
                let tool_goal = tool_of(&ctx.object_goal, &c.object_to_tcp, &tcp_in_tool_goal);
                let ik_goal = ik(ctx.goal, &tool_goal, pose_seed(opts.seed, 2 * c.index))?;
                if ik_goal.is_empty() {
                    return Ok(Err(Verdict::NoIkGoal));
                }
                let tool_start = tool_of(&ctx.object_start, &c.object_to_tcp, &tcp_in_tool_start);
                let ik_start = ik(
                    ctx.start,
                    &tool_start,
                    pose_seed(opts.seed, 2 * c.index + 1),
                )?;
                if ik_start.is_empty() {
                    return Ok(Err(Verdict::NoIkStart));
                }
                if let Some((task, tw0, ms0)) = &task_worlds {
                    let o = &task.moves;
                    let run =
                        |tw: &mut TaskWorlds, ms: &mut MoveScratch| -> Result<Option<Reason>> {
                            tw.set_grasp(&(tool_start.inverse() * ctx.object_start), width)?;
                            let seed = moves::pregrasp_seed(o.seed, c.index);
                            let verdict =
                                moves::pick(tw, &tool_start, &ik_start.solutions, o, 1, seed, ms)
                                    .and_then(|_| {
                                        moves::place(tw, &tool_goal, &ik_goal.solutions, o, 1, ms)
                                    });
                            Ok(match verdict {
                                Ok(_) => None,
                                Err(MoveError::NoApproach { .. }) => Some(Reason::NoApproachStart),
                                Err(MoveError::NoLift { .. }) => Some(Reason::NoLiftStart),
                                Err(MoveError::NoLowering { .. }) => Some(Reason::NoLoweringGoal),
                                Err(MoveError::NoRetreat { .. }) => Some(Reason::NoRetreatGoal),
                                Err(e) => return Err(invalid_arg("task", e.to_string())),
                            })
                        };
                    let slot = &slots[rayon::current_thread_index().unwrap_or(0) % slots.len()];
                    // A nested rayon call (the pre-grasp's fresh IK sample) may run another
                    // candidate on this thread while the slot is held: it takes a copy.
                    let missed = match slot.try_lock() {
                        Ok(mut held) => {
                            let (tw, ms) = held.get_or_insert_with(|| (tw0.clone(), ms0.clone()));
                            run(tw, ms)?
                        }
                        Err(_) => run(&mut tw0.clone(), &mut ms0.clone())?,
                    };
                    if let Some(r) = missed {
                        return Ok(Err(Verdict::Move(r)));
                    }
                }
                // last: an SOCP per grasp costs more than the other checks but the moves
                let holding = match (hold_setup, solver.as_mut()) {
                    (Some((h, _)), Some(s)) => {
                        let k = hold::object_contacts(closure, &c.object_to_tcp);
                        let held = s.solve(&k[..closure.fingers.min(k.len())])?;
                        if held.margin < h.min_margin {
                            return Ok(Err(Verdict::CannotHold));
                        }
                        Some(held)
                    }
                    (Some(_), None) => {
                        return Err(invalid_arg(
                            "hold",
                            "the holding problem could not be set up",
                        ))
                    }
                    (None, _) => None,
                };
                Ok(Ok(RankedGrasp {
                    index: c.index,
                    sample: c.sample,
                    tilt: c.tilt,
                    object_to_tcp: c.object_to_tcp,
                    width,
                    tool_start,
                    tool_goal,
                    m_g_start: ik_start.mean_manipulability(),
                    m_g_goal: ik_goal.mean_manipulability(),
                    solutions_start: ik_start.len(),
                    solutions_goal: ik_goal.len(),
                    ik_start,
                    ik_goal,
                    holding,
                }))
            },
        )
        .collect::<Result<_>>()?;

    let mut rejected = Rejections::default();
    let mut rejects = Vec::new();
    let mut grasps = Vec::new();
    for (c, r) in candidates.iter().zip(results) {
        if let Err(v) = &r {
            rejects.push(Rejected {
                index: c.index,
                object_to_tcp: c.object_to_tcp,
                reason: v.reason(),
            });
        }
        match r {
            Ok(g) => grasps.push(g),
            Err(Verdict::Aperture(e)) => match e {
                CloseFailure::TooWide { width } => {
                    rejected.too_wide += 1;
                    rejected.narrowest_too_wide =
                        Some(rejected.narrowest_too_wide.map_or(width, |w| w.min(width)));
                }
                CloseFailure::TooNarrow { .. } => rejected.too_narrow += 1,
                CloseFailure::NoContact { .. } => rejected.no_contact += 1,
                CloseFailure::Slip { .. } => rejected.slip += 1,
                CloseFailure::Palm => rejected.palm += 1,
                CloseFailure::SeenSurface { .. } => rejected.seen_surface += 1,
            },
            Err(Verdict::HandGoal(name)) => {
                rejected.hand_collision_goal += 1;
                *rejected.obstacles_hit.entry(name).or_default() += 1;
            }
            Err(Verdict::HandStart(name)) => {
                rejected.hand_collision_start += 1;
                *rejected.obstacles_hit.entry(name).or_default() += 1;
            }
            Err(Verdict::CannotHold) => rejected.cannot_hold += 1,
            Err(Verdict::NoIkGoal) => rejected.no_ik_goal += 1,
            Err(Verdict::NoIkStart) => rejected.no_ik_start += 1,
            Err(Verdict::Move(r)) => match r {
                Reason::NoApproachStart => rejected.no_approach_start += 1,
                Reason::NoLiftStart => rejected.no_lift_start += 1,
                Reason::NoLoweringGoal => rejected.no_lowering_goal += 1,
                _ => rejected.no_retreat_goal += 1,
            },
        }
    }
    rank(&mut grasps, opts.strategy);
    Ok(GraspSet {
        grasps,
        rejected,
        rejects,
        candidates: candidates.len(),
        strategy: opts.strategy,
    })
}

/// Sorts grasps by a strategy (ties by candidate index).
pub fn rank(grasps: &mut [RankedGrasp], strategy: Strategy) {
    grasps.sort_by_key(|g| g.index);
    let by = |key: fn(&RankedGrasp) -> f64| {
        move |a: &RankedGrasp, b: &RankedGrasp| {
            key(b).total_cmp(&key(a)).then(a.index.cmp(&b.index))
        }
    };
    match strategy {
        Strategy::MgGoal => grasps.sort_by(by(|g| g.m_g_goal)),
        Strategy::MgStart => grasps.sort_by(by(|g| g.m_g_start)),
        Strategy::MgMean => grasps.sort_by(by(|g| 0.5 * (g.m_g_goal + g.m_g_start))),
        Strategy::Random(seed) => grasps.shuffle(&mut ChaCha8Rng::seed_from_u64(seed)),
        Strategy::Generated => {}
    }
}
