//! Handing the object over from one arm to another, where no single arm can
//! do both ends: the giver picks it at its start and carries it to a handover
//! pose, the taker grasps it there, the giver opens, backs off and goes home,
//! the taker places it at the goal.
//!
//! The handover pose is searched, not fixed. Candidate poses of the object lie
//! in front of the arms' shoulders ([`HandoverOptions`]: distances, lateral
//! offsets, heights, yaws of the object about the vertical); a cheap screen
//! (one IK solve per arm for a spread of the candidate grasps) keeps the poses
//! both arms can reach, and at the best of them both arms' grasps are
//! evaluated as the paper evaluates the goal ([`grasp_gen::evaluate`], the
//! scene's checks and holding check): the giver's from the start to the
//! handover, ranked by its m_g at the handover; the taker's from the handover
//! to the goal, ranked by its m_g at the goal (the paper's criterion for the
//! arm that places). A pose scores the best pair of grasps whose hands keep
//! clear of each other on the object: the smaller of the two arms' m_g there.
//!
//! Planning, per pose in score order, giver grasp in its rank order, taker
//! grasp in its: the giver's pick-and-place onto the handover pose with the
//! taker at home ([`plan_pick_place`]); the taker's reach and approach with
//! the giver standing at the handover holding the object, its transport and
//! place with the giver gone home (`PickPlaceProblem::pick_world`); the
//! giver's opening and retreat re-timed with the taker holding the object,
//! and its way home planned around it. Each arm gets one timed trajectory on
//! a shared clock ([`HandoverPlan::motions`]), holding still ([`Phase::Wait`])
//! while the other moves.

use std::time::{Duration, Instant};

pub mod study;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::grasp_gen::moves::{Task, TaskWorlds};
use crate::grasp_gen::{self, Candidate, Context, GraspSet, Hand, RankedGrasp};
use crate::kinematics::{CollisionWorld, IkOptions, ShapeSet};
use crate::motion::timing::{self, PhaseInput};
use crate::motion::{
    path_collision, plan_path, plan_pick_place, CarryHold, MotionError, MotionOptions, Phase,
    PickPlace, PickPlaceProblem, TimedMotion, TimedPhase,
};
use crate::scene::Scene;
use crate::sq_fit::Superquadric;
use crate::strategy::Validation;
use crate::trajectory::Trajectory;

/// Whether a plan may hand the object over (scene option `handover`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HandoverMode {
    /// Where no single arm can do both ends, and the scene has two arms.
    #[default]
    Auto,
    /// Never: one arm or nothing.
    Never,
}

/// Where handover poses are looked for.
#[derive(Clone, Debug, PartialEq)]
pub struct HandoverOptions {
    /// Horizontal distances of the object from the midpoint of the two arms'
    /// shoulders, towards the middle of the start and the goal, as fractions
    /// of the arms' mean reach.
    pub distances: Vec<f64>,
    /// Lateral offsets of the object from that line, as fractions of the reach.
    pub offsets: Vec<f64>,
    /// Heights of the object's centre above the higher of its start and goal (m).
    pub heights: Vec<f64>,
    /// Yaws of the object about the vertical, relative to its start (rad).
    pub yaws: Vec<f64>,
    /// How many of the screened poses have both arms' grasps evaluated at
    /// once: the best of them is planned first.
    pub evaluated_poses: usize,
    /// How many screened poses are evaluated at most (in batches of
    /// `evaluated_poses`) before the search gives up.
    pub max_evaluated_poses: usize,
    /// How many grasps per arm the screen solves IK for at each pose.
    pub screen_grasps: usize,
    /// How many of each arm's ranked grasps a pose's score and the planner
    /// pair up ([`PAIRED_WIDENING`] times as many where no pair of them keeps
    /// the hands clear).
    pub paired_grasps: usize,
    /// How many grasp pairs are planned before the next pose is tried.
    pub max_pairs: usize,
}

impl Default for HandoverOptions {
    fn default() -> Self {
        use std::f64::consts::{FRAC_PI_2, PI};
        Self {
            distances: vec![0.45, 0.6, 0.75],
            offsets: vec![-0.15, 0.0, 0.15],
            heights: vec![0.15, 0.3],
            yaws: vec![0.0, FRAC_PI_2, PI, -FRAC_PI_2],
            evaluated_poses: 1,
            max_evaluated_poses: 6,
            screen_grasps: 12,
            paired_grasps: 8,
            max_pairs: 6,
        }
    }
}

/// A poses's screen: how many of the spread of grasps each arm reaches there
/// and the best manipulability among them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reachability {
    /// Grasps of the screen with a collision-free IK solution.
    pub reached: usize,
    /// Of them, the largest manipulability (Yoshikawa's) of that solution.
    pub best: f64,
}

/// Which ends each arm reaches, by the screen (the spread of grasps, one IK
/// solve each): what a failed handover reports.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmEnds {
    /// The arm.
    pub arm: String,
    /// At the object's start.
    pub start: Reachability,
    /// At its goal.
    pub goal: Reachability,
}

/// Why no handover was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}no handover: {}; {searched}", .single.as_ref().map_or(String::new(), |s| format!("{s}; ")), ends_text(.arms))]
pub struct HandoverFailure {
    /// Why no single arm planned, where that was tried first (the
    /// pipeline's `no grasp could be planned …`).
    pub single: Option<String>,
    /// Each arm's reach at the start and the goal.
    pub arms: Vec<ArmEnds>,
    /// Where the search ended, in words.
    pub searched: String,
}

fn ends_text(arms: &[ArmEnds]) -> String {
    arms.iter()
        .map(|a| {
            format!(
                "{} reaches {} of the screen's grasps at the start, {} at the goal",
                a.arm, a.start.reached, a.goal.reached
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// One arm's part of a handover: its motion on the shared clock.
#[derive(Clone, Debug)]
pub struct ArmMotion {
    /// The arm's index in the scene.
    pub arm: usize,
    /// Its timed trajectory, phase by phase, from time 0 of the handover.
    pub motion: TimedMotion,
}

/// A planned handover.
#[derive(Clone, Debug)]
pub struct HandoverPlan {
    /// The arm that picks (index into the scene's arms).
    pub giver: usize,
    /// The arm that places.
    pub taker: usize,
    /// The object's frame at the handover (base frame).
    pub pose: Isometry3<f64>,
    /// The pose's score: the smaller of the two grasps' m_g there.
    pub score: f64,
    /// The giver's grasp (its goal is the handover pose) and its rank by m_g there.
    pub give: (usize, RankedGrasp),
    /// The taker's grasp (its start is the handover pose) and its rank by m_g at the goal.
    pub take: (usize, RankedGrasp),
    /// The giver's pick-and-place onto the handover pose (its open and
    /// retreat as planned with the taker at home; `motions` has them re-timed
    /// with the taker there).
    pub giver_motion: PickPlace,
    /// The giver's way home after its retreat.
    pub giver_return: Vec<Vec<f64>>,
    /// The taker's pick at the handover pose and place at the goal.
    pub taker_motion: PickPlace,
    /// Both arms' timed trajectories on one clock, giver first.
    pub motions: Vec<ArmMotion>,
    /// Whether the first pair of grasps tried planned (the paper's first
    /// success; a later pair may be kept if the first one's motion went round).
    pub first_success: bool,
    /// Grasp pairs planned (successful or not), those planned for a
    /// straighter motion after the first plan included.
    pub pairs_tried: usize,
    /// Candidate poses, poses both arms reached in the screen, poses evaluated.
    pub poses: [usize; 3],
    /// Time of the search and the planning (the fit excluded).
    pub time: Duration,
}

impl HandoverPlan {
    /// How long the whole handover takes (s).
    pub fn duration(&self) -> f64 {
        self.motions
            .iter()
            .map(|m| m.motion.duration())
            .fold(0.0, f64::max)
    }

    /// How far the tools go round on the searched phases, as
    /// [`PickPlace::detour`] measures it: the larger of the giver's and the
    /// taker's, and of the giver's way home.
    pub fn detour(&self) -> f64 {
        let home = self
            .motions
            .iter()
            .filter(|m| m.arm == self.giver)
            .filter_map(|m| m.motion.phase(Phase::Return))
            .map(|p| p.stats.tcp_path / p.stats.tcp_straight.max(crate::motion::DETOUR_FLOOR))
            .fold(1.0, f64::max);
        self.giver_motion
            .detour()
            .max(self.taker_motion.detour())
            .max(home)
    }
}

/// How many more grasp pairs are planned, after one whose motion goes round
/// ([`HandoverPlan::detour`] above the scene's `max_detour`), for a straighter
/// one before the least round is kept.
pub const DETOUR_TRIES: usize = 1;

/// What a handover is planned from.
#[derive(Clone, Copy, Debug)]
pub struct HandoverProblem<'a> {
    /// The scene (its arms, hand, options).
    pub scene: &'a Scene,
    /// Each arm's world (robot, table, obstacles, clutter; not the object).
    pub worlds: &'a [CollisionWorld],
    /// Each arm's task (hand, the object's shapes, links, moves).
    pub tasks: &'a [Task],
    /// The object's grasp candidates (its own frame).
    pub candidates: &'a [Candidate],
    /// The object in its own frame.
    pub object: &'a Superquadric,
    /// The object's frame at the start.
    pub start: Isometry3<f64>,
    /// The object's frame at the goal.
    pub goal: Isometry3<f64>,
    /// Seed of the samplers and the planner.
    pub seed: u64,
    /// The checks the grasps pass.
    pub validation: Validation,
}

/// The poses a handover may take place at, in screen order.
fn candidate_poses(
    p: &HandoverProblem<'_>,
    pair: [usize; 2],
    o: &HandoverOptions,
) -> Vec<Isometry3<f64>> {
    let arms = &p.scene.arms;
    let shoulder = |k: usize| {
        arms[k]
            .model
            .joints
            .first()
            .map_or(Vector3::zeros(), |j| j.origin.p)
    };
    let (sa, sb) = (shoulder(pair[0]), shoulder(pair[1]));
    let mid = (sa + sb) * 0.5;
    let centre = (p.start.translation.vector + p.goal.translation.vector) * 0.5;
    let mut forward = Vector3::new(centre.x - mid.x, centre.y - mid.y, 0.0);
    if forward.norm() < 1e-6 {
        forward = Vector3::x();
    }
    forward.normalize_mut();
    let lateral = Vector3::z().cross(&forward);
    let reach = 0.5 * (arms[pair[0]].model.reach() + arms[pair[1]].model.reach());
    let top = p.start.translation.z.max(p.goal.translation.z);
    let mut out = Vec::new();
    for &h in &o.heights {
        for &d in &o.distances {
            for &e in &o.offsets {
                let xy = mid + forward * (d * reach) + lateral * (e * reach);
                for &yaw in &o.yaws {
                    out.push(Isometry3::from_parts(
                        Translation3::new(xy.x, xy.y, top + h),
                        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw) * p.start.rotation,
                    ));
                }
            }
        }
    }
    out
}

/// Candidates the screen solves IK for: `n` spread over those that close.
fn screen_set(candidates: &[Candidate], n: usize) -> Vec<&Candidate> {
    let closing: Vec<&Candidate> = candidates.iter().filter(|c| c.closure.is_ok()).collect();
    if closing.len() <= n || n == 0 {
        return closing;
    }
    (0..n).map(|i| closing[i * closing.len() / n]).collect()
}

/// Which of `grasps` arm `k` reaches with the object at `object`, one IK
/// solve each from its home, collision-free: their positions in `grasps` and
/// the manipulability (Yoshikawa's) of the solution.
fn reached(
    p: &HandoverProblem<'_>,
    k: usize,
    grasps: &[&Candidate],
    object: &Isometry3<f64>,
    seed: u64,
) -> Vec<(usize, f64)> {
    let arm = &p.scene.arms[k];
    let world = &p.worlds[k];
    let model = world.model().as_ref();
    let Ok(tcp_in_tool) = p.scene.hand.tcp_in_tool(model) else {
        return Vec::new();
    };
    let o = IkOptions {
        max_iterations: SCREEN_IK_ITERATIONS,
        seed,
        ..IkOptions::default()
    };
    grasps
        .par_iter()
        .enumerate()
        .map_init(
            || (model.data(), world.data()),
            |(kd, cd), (i, c)| {
                let tool = object * c.object_to_tcp * tcp_in_tool.inverse();
                let s = model.ik(kd, &tool, Some(&arm.home), &o).ok()?;
                if !model.within_limits(&s.q, 0.0) || !world.is_free(cd, &s.q) {
                    return None;
                }
                Some((i, model.manipulability(kd, &s.q).unwrap_or(0.0)))
            },
        )
        .flatten()
        .collect()
}

/// IK iterations of one screen solve (one start of the default 60).
const SCREEN_IK_ITERATIONS: usize = 60;

fn reachability(r: &[(usize, f64)]) -> Reachability {
    Reachability {
        reached: r.len(),
        best: r.iter().map(|x| x.1).fold(0.0, f64::max),
    }
}

/// The hand's shapes in its TCP frame: the body once, the fingers per width.
struct HandShapes {
    body: ShapeSet,
    hand: Hand,
}

impl HandShapes {
    fn new(hand: &Hand) -> Result<Self, crate::Error> {
        Ok(Self {
            body: ShapeSet::new(&hand.body_geometry())?,
            hand: hand.clone(),
        })
    }

    fn fingers(&self, width: f64) -> Result<ShapeSet, crate::Error> {
        Ok(ShapeSet::new(&self.hand.finger_geometry(width))?)
    }
}

/// Whether two hands, each closed at its width at its TCP pose (object
/// frame), keep `margin` clear of each other.
fn hands_clear(
    shapes: &HandShapes,
    a: (&Isometry3<f64>, &ShapeSet),
    b: (&Isometry3<f64>, &ShapeSet),
    margin: f64,
) -> bool {
    let sets_a = [&shapes.body, a.1];
    let sets_b = [&shapes.body, b.1];
    !sets_a
        .iter()
        .any(|sa| sets_b.iter().any(|sb| sa.collides(a.0, sb, b.0, margin)))
}

/// The two arms' grasps at one pose, and the pairs whose hands keep clear.
struct Evaluated {
    pose: Isometry3<f64>,
    give: GraspSet,
    take: GraspSet,
    /// (giver rank, taker rank, score), best score first.
    pairs: Vec<(usize, usize, f64)>,
}

/// How far the two hands stay apart on the object at least (m).
pub const HANDS_CLEARANCE: f64 = 0.005;

/// How many times [`HandoverOptions::paired_grasps`] of each arm's grasps are
/// paired at a pose where no pair of the first ones keeps the hands clear.
pub const PAIRED_WIDENING: usize = 4;

fn evaluate_pose(
    p: &HandoverProblem<'_>,
    pair: [usize; 2],
    candidates: [&[Candidate]; 2],
    pose: Isometry3<f64>,
    shapes: &HandShapes,
    o: &HandoverOptions,
) -> Result<Evaluated, crate::Error> {
    let spec = &p.scene.spec.options;
    let ranking = grasp_gen::Strategy::MgGoal;
    let set = |k: usize, candidates: &[Candidate], from: Isometry3<f64>, to: Isometry3<f64>| {
        let mut eopts = spec.eval_options(ranking, p.seed, p.validation, &p.tasks[k]);
        // one SOCP per grasp would cost more than the rest: the pairs tried
        // are checked as they are tried (plan_handover)
        eopts.hold = None;
        grasp_gen::evaluate(
            candidates,
            &p.scene.hand,
            p.object,
            &Context {
                start: &p.worlds[k],
                goal: &p.worlds[k],
                object_start: from,
                object_goal: to,
            },
            &eopts,
        )
    };
    let (give, take) = rayon::join(
        || set(pair[0], candidates[0], p.start, pose),
        || set(pair[1], candidates[1], pose, p.goal),
    );
    let (give, take) = (give?, take?);
    let fingers = |s: &GraspSet, n: usize| -> Result<Vec<ShapeSet>, crate::Error> {
        s.grasps
            .iter()
            .take(n)
            .map(|g| shapes.fingers(g.width))
            .collect()
    };
    let pairs_within = |n: usize| -> Result<Vec<(usize, usize, f64)>, crate::Error> {
        let (fa, fb) = (fingers(&give, n)?, fingers(&take, n)?);
        let mut pairs = Vec::new();
        for (i, (a, sa)) in give.grasps.iter().zip(&fa).enumerate() {
            for (j, (b, sb)) in take.grasps.iter().zip(&fb).enumerate() {
                if hands_clear(
                    shapes,
                    (&a.object_to_tcp, sa),
                    (&b.object_to_tcp, sb),
                    HANDS_CLEARANCE,
                ) {
                    pairs.push((i, j, a.m_g_goal.min(b.m_g_start)));
                }
            }
        }
        Ok(pairs)
    };
    // the best grasps of both arms first; where every pair of them puts the
    // hands into each other (both take the object from the same side), the
    // next ones, which approach from the other sides
    let mut pairs = pairs_within(o.paired_grasps)?;
    if pairs.is_empty() {
        pairs = pairs_within(o.paired_grasps * PAIRED_WIDENING)?;
    }
    // the giver's grasps in its rank order, each with the taker's in theirs
    pairs.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.cmp(&y.1)));
    Ok(Evaluated {
        pose,
        give,
        take,
        pairs,
    })
}

impl Evaluated {
    fn score(&self) -> f64 {
        self.pairs.iter().map(|p| p.2).fold(0.0, f64::max)
    }
}

/// Plans a handover of the object from its start to its goal between two
/// of the scene's arms: each ordered pair of arms whose screen reaches the
/// start with the first and the goal with the second, the pair reaching most
/// first.
///
/// # Errors
/// [`HandoverFailure`] (in [`crate::Error::Planning`]) saying which arm
/// reaches which end and where the search ended; the stages' errors for bad
/// shapes, poses or options.
pub fn plan_handover(
    p: &HandoverProblem<'_>,
    o: &HandoverOptions,
) -> Result<HandoverPlan, crate::Error> {
    let t0 = Instant::now();
    let arms = &p.scene.arms;
    let closing: Vec<&Candidate> = p.candidates.iter().filter(|c| c.closure.is_ok()).collect();
    // which grasps each arm reaches at the two fixed ends: a giver's grasps
    // are among those it reaches at the start, a taker's among those at the goal
    let at_ends: Vec<[Vec<(usize, f64)>; 2]> = (0..arms.len())
        .map(|k| {
            [
                reached(p, k, &closing, &p.start, p.seed),
                reached(p, k, &closing, &p.goal, p.seed ^ 1),
            ]
        })
        .collect();
    let ends: Vec<ArmEnds> = at_ends
        .iter()
        .enumerate()
        .map(|(k, e)| ArmEnds {
            arm: arms[k].name.clone(),
            start: reachability(&e[0]),
            goal: reachability(&e[1]),
        })
        .collect();
    let mut pairs: Vec<[usize; 2]> = Vec::new();
    for a in 0..arms.len() {
        for b in 0..arms.len() {
            if a != b && ends[a].start.reached > 0 && ends[b].goal.reached > 0 {
                pairs.push([a, b]);
            }
        }
    }
    pairs.sort_by_key(|&[a, b]| std::cmp::Reverse(ends[a].start.reached * ends[b].goal.reached));
    let fail = |searched: String| -> crate::Error {
        crate::error::PlanningError::NoHandover(HandoverFailure {
            single: None,
            arms: ends.clone(),
            searched,
        })
        .into()
    };
    if arms.len() < 2 {
        return Err(fail("a handover needs two arms".into()));
    }
    if pairs.is_empty() {
        return Err(fail(
            "no arm reaches the start while another reaches the goal".into(),
        ));
    }
    let shapes = HandShapes::new(&p.scene.hand)?;
    let mut counts = [0usize; 3];
    let mut fallback: Option<HandoverPlan> = None;
    let mut first_planned = false;
    let mut tried = 0usize;
    let mut last_failure = String::from("no pose both arms reach");
    for pair in pairs {
        let own = |k: usize, end: usize| -> Vec<Candidate> {
            at_ends[k][end]
                .iter()
                .map(|&(i, _)| closing[i].clone())
                .collect()
        };
        let (give_from, take_from) = (own(pair[0], 0), own(pair[1], 1));
        let (spread_a, spread_b) = (
            screen_set(&give_from, o.screen_grasps),
            screen_set(&take_from, o.screen_grasps),
        );
        let poses = candidate_poses(p, pair, o);
        counts[0] += poses.len();
        let screened: Vec<(Isometry3<f64>, f64)> = poses
            .iter()
            .enumerate()
            .filter_map(|(i, pose)| {
                let seed = crate::kinematics::pose_seed(p.seed, i);
                // how much comfort an arm finds there over the spread
                // of its grasps, those it cannot reach counting nothing
                let comfort = |r: &[(usize, f64)], n: usize| {
                    r.iter().map(|x| x.1).sum::<f64>() / n.max(1) as f64
                };
                let a = reached(p, pair[0], &spread_a, pose, seed);
                if a.is_empty() {
                    return None;
                }
                let b = reached(p, pair[1], &spread_b, pose, seed ^ 1);
                (!b.is_empty()).then(|| {
                    let score = comfort(&a, spread_a.len()).min(comfort(&b, spread_b.len()));
                    (*pose, score)
                })
            })
            .collect();
        counts[1] += screened.len();
        let mut order: Vec<usize> = (0..screened.len()).collect();
        order.sort_by(|&i, &j| screened[j].1.total_cmp(&screened[i].1).then(i.cmp(&j)));
        let batch = o.evaluated_poses.max(1);
        for chunk in order
            .chunks(batch)
            .take(o.max_evaluated_poses.div_ceil(batch))
        {
            let mut evaluated = Vec::new();
            for &i in chunk {
                evaluated.push(evaluate_pose(
                    p,
                    pair,
                    [&give_from, &take_from],
                    screened[i].0,
                    &shapes,
                    o,
                )?);
            }
            counts[2] += evaluated.len();
            evaluated.sort_by(|a, b| b.score().total_cmp(&a.score()));
            for ev in &mut evaluated {
                if ev.pairs.is_empty() {
                    last_failure = format!(
                        "at the best poses the giver keeps {} grasps and the taker {}, no pair of them with hands clear",
                        ev.give.len(),
                        ev.take.len()
                    );
                    continue;
                }
                let mut holds = HoldCheck::new(p, ev.pose);
                let mopts = p
                    .scene
                    .motion_options(p.seed, p.scene.spec.options.planner_iterations);
                // each giver grasp is planned once, for every taker grasp it pairs with
                let mut stages: std::collections::HashMap<usize, Option<GiverStage>> =
                    std::collections::HashMap::new();
                for (i, j, score) in ev.pairs.clone().into_iter().take(o.max_pairs) {
                    let held = [
                        holds.check(0, i, &mut ev.give.grasps[i]),
                        holds.check(1, j, &mut ev.take.grasps[j]),
                    ];
                    if let Some(e) = held.into_iter().find_map(Result::err) {
                        last_failure = e;
                        continue;
                    }
                    if stages.get(&i).is_some_and(Option::is_none) {
                        continue;
                    }
                    if let std::collections::hash_map::Entry::Vacant(e) = stages.entry(i) {
                        tried += 1;
                        match giver_stage(p, pair, ev, i, &mopts) {
                            Ok(st) => {
                                e.insert(Some(st));
                            }
                            Err(err) => {
                                last_failure =
                                    format!("{tried} grasp pairs planned, the last: {err}");
                                e.insert(None);
                                continue;
                            }
                        }
                    } else {
                        tried += 1;
                    }
                    let Some(Some(stage)) = stages.get(&i) else {
                        continue;
                    };
                    if !taker_fits(stage, &ev.take.grasps[j]) {
                        last_failure = format!(
                            "the taker's grasp {j} collides with the giver at the handover in each of its IK solutions"
                        );
                        tried -= 1;
                        continue;
                    }
                    if let Some(f) = &fallback {
                        if tried > f.pairs_tried + DETOUR_TRIES {
                            let mut f = fallback.take().expect("checked");
                            f.time = t0.elapsed();
                            f.pairs_tried = tried - 1;
                            return Ok(f);
                        }
                    }
                    match plan_pair(p, pair, ev, stage, i, j, &mopts) {
                        Ok((giver_motion, giver_return, taker_motion, motions)) => {
                            let plan = HandoverPlan {
                                giver: pair[0],
                                taker: pair[1],
                                pose: ev.pose,
                                score,
                                give: (i, ev.give.grasps[i].clone()),
                                take: (j, ev.take.grasps[j].clone()),
                                giver_motion,
                                giver_return,
                                taker_motion,
                                motions,
                                first_success: tried == 1 || first_planned,
                                pairs_tried: tried,
                                poses: counts,
                                time: t0.elapsed(),
                            };
                            first_planned |= tried == 1;
                            // a plan that goes round waits for a straighter one
                            // a few pairs on, as the single-arm loop does
                            if plan.detour() <= mopts.max_detour {
                                return Ok(plan);
                            }
                            let better = fallback
                                .as_ref()
                                .is_none_or(|f: &HandoverPlan| plan.detour() < f.detour());
                            if better {
                                fallback = Some(plan);
                            }
                        }
                        Err(e) => {
                            last_failure = format!("{tried} grasp pairs planned, the last: {e}");
                        }
                    }
                }
            }
        }
    }
    if let Some(mut f) = fallback {
        f.time = t0.elapsed();
        f.pairs_tried = tried;
        return Ok(f);
    }
    Err(fail(format!(
        "{} candidate poses, {} reached by both arms, {} evaluated; {last_failure}",
        counts[0], counts[1], counts[2]
    )))
}

/// The holding check of the grasps a handover tries, as they are tried (one
/// SOCP each, cached): the giver's at the start and the handover, the
/// taker's at the handover and the goal.
struct HoldCheck<'p> {
    p: &'p HandoverProblem<'p>,
    options: Option<grasp_gen::hold::HoldOptions>,
    solvers: [Option<grasp_gen::hold::HoldSolver>; 2],
    orientations: [[UnitQuaternion<f64>; 2]; 2],
    done: [std::collections::HashMap<usize, Result<(), String>>; 2],
}

impl<'p> HoldCheck<'p> {
    fn new(p: &'p HandoverProblem<'p>, pose: Isometry3<f64>) -> Self {
        let options = p.scene.spec.options.hold_options(&p.scene.hand);
        Self {
            p,
            options,
            solvers: [None, None],
            orientations: [
                [p.start.rotation, pose.rotation],
                [pose.rotation, p.goal.rotation],
            ],
            done: Default::default(),
        }
    }

    /// Whether grasp `g` (rank `rank`) of role `role` (0 giver, 1 taker)
    /// holds with the scene's margin; its holding is stored in `g`.
    fn check(&mut self, role: usize, rank: usize, g: &mut RankedGrasp) -> Result<(), String> {
        let Some(opts) = self.options.clone() else {
            return Ok(());
        };
        if let Some(r) = self.done[role].get(&rank) {
            return r.clone();
        }
        let r = self.solve(role, g, &opts);
        self.done[role].insert(rank, r.clone());
        r
    }

    fn solve(
        &mut self,
        role: usize,
        g: &mut RankedGrasp,
        opts: &grasp_gen::hold::HoldOptions,
    ) -> Result<(), String> {
        let p = self.p;
        let closure = p
            .candidates
            .iter()
            .find(|c| c.index == g.index)
            .and_then(|c| c.closure.as_ref().ok())
            .ok_or_else(|| format!("grasp {} has no closing contacts", g.index))?;
        let solver = match &mut self.solvers[role] {
            Some(s) => s,
            slot => {
                let limit =
                    grasp_gen::hold::grip_limit(&p.scene.hand).map_err(|e| e.to_string())?;
                slot.insert(
                    grasp_gen::hold::HoldSolver::new(
                        usize::from(p.scene.hand.fingers),
                        p.object,
                        &self.orientations[role],
                        limit,
                        opts,
                    )
                    .map_err(|e| e.to_string())?,
                )
            }
        };
        let contacts = grasp_gen::hold::object_contacts(closure, &g.object_to_tcp);
        let held = solver
            .solve(&contacts[..closure.fingers.min(contacts.len())])
            .map_err(|e| e.to_string())?;
        g.holding = Some(held);
        if held.margin < opts.min_margin {
            return Err(format!(
                "the {}'s grasp cannot hold: holding margin {:.2} below min_holding_margin {}",
                ["giver", "taker"][role],
                held.margin,
                opts.min_margin
            ));
        }
        Ok(())
    }
}

/// The phases of one pair, planned.
type PairMotion = (PickPlace, Vec<Vec<f64>>, PickPlace, Vec<ArmMotion>);

/// Why a pair of grasps did not plan.
#[derive(Debug, thiserror::Error)]
enum PairError {
    #[error("the giver: {0}")]
    Giver(MotionError),
    #[error("the taker: {0}")]
    Taker(MotionError),
    #[error("the giver's retreat with the taker holding: {0}")]
    Release(MotionError),
    #[error("the giver's way home: {0}")]
    Home(String),
    #[error("{0}")]
    Setup(String),
}

fn setup(e: impl std::fmt::Display) -> PairError {
    PairError::Setup(e.to_string())
}

/// The giver's worlds: the object in its hand from the start to the handover,
/// the taker at home.
fn giver_worlds(
    p: &HandoverProblem<'_>,
    task: &Task,
    a: usize,
    pose: &Isometry3<f64>,
    ga: &RankedGrasp,
) -> Result<TaskWorlds, PairError> {
    let wa = &p.worlds[a];
    let mut tw = TaskWorlds::new(wa, wa, task, &p.start, pose).map_err(setup)?;
    tw.set_grasp(&(ga.tool_start.inverse() * p.start), ga.width)
        .map_err(setup)?;
    Ok(tw)
}

/// `world` with arm `k` standing at `q` as `stand_in` has it (its fingers,
/// not the object), named by the arm.
fn with_arm(
    p: &HandoverProblem<'_>,
    world: &CollisionWorld,
    k: usize,
    stand_in: &CollisionWorld,
    q: &[f64],
) -> Result<CollisionWorld, PairError> {
    let mut w = world.clone();
    let prefix = format!("{} ", p.scene.arms[k].name);
    w.place_other_arm(stand_in, q, &prefix, &["object"])
        .map_err(setup)?;
    Ok(w)
}

/// The taker's worlds: its reach and approach with the giver holding the
/// object at the handover (`giver` at `qa`), its lift, transport and place
/// with the giver gone home.
fn taker_worlds(
    p: &HandoverProblem<'_>,
    task: &Task,
    [a, b]: [usize; 2],
    giver: &TaskWorlds,
    qa: &[f64],
    pose: &Isometry3<f64>,
    gb: &RankedGrasp,
) -> Result<TaskWorlds, PairError> {
    let pick = with_arm(p, &p.worlds[b], a, giver.lowering(), qa)?;
    taker_worlds_from(p, task, b, &pick, pose, gb)
}

/// [`taker_worlds`] from the pick world already made.
fn taker_worlds_from(
    p: &HandoverProblem<'_>,
    task: &Task,
    b: usize,
    pick: &CollisionWorld,
    pose: &Isometry3<f64>,
    gb: &RankedGrasp,
) -> Result<TaskWorlds, PairError> {
    let wb = &p.worlds[b];
    let mut tw = TaskWorlds::handed_over(pick, wb, wb, task, pose, &p.goal).map_err(setup)?;
    tw.set_grasp(&(gb.tool_start.inverse() * pose), gb.width)
        .map_err(setup)?;
    Ok(tw)
}

/// The giver's release: the object at the handover held by the taker (`taker`
/// at `qb`), the giver's fingers open.
fn release_worlds(
    p: &HandoverProblem<'_>,
    task: &Task,
    [a, b]: [usize; 2],
    taker: &TaskWorlds,
    qb: &[f64],
    pose: &Isometry3<f64>,
    ga: &RankedGrasp,
) -> Result<TaskWorlds, PairError> {
    let wa = with_arm(p, &p.worlds[a], b, taker.carry(), qb)?;
    let mut tw = TaskWorlds::new(&wa, &wa, task, pose, pose).map_err(setup)?;
    tw.set_grasp(&(ga.tool_start.inverse() * p.start), ga.width)
        .map_err(setup)?;
    Ok(tw)
}

/// The holding check along the motion of grasp `g` ([`CarryHold`]), where
/// the scene checks holding.
fn carry_hold(p: &HandoverProblem<'_>, g: &RankedGrasp) -> Result<Option<CarryHold>, MotionError> {
    p.scene
        .spec
        .options
        .hold_options(&p.scene.hand)
        .map(|h| CarryHold::of(p.candidates, p.object, g, &p.scene.hand, &h))
        .transpose()
}

/// The giver's part of a pair: its pick-and-place onto the handover pose,
/// where it stands there, and the taker's pick world with it standing in it.
struct GiverStage {
    giver: PickPlace,
    qa: Vec<f64>,
    pick_b: CollisionWorld,
}

fn giver_stage(
    p: &HandoverProblem<'_>,
    [a, b]: [usize; 2],
    ev: &Evaluated,
    i: usize,
    mopts: &MotionOptions,
) -> Result<GiverStage, PairError> {
    let ga = &ev.give.grasps[i];
    let wa = &p.worlds[a];
    // the giver: start → handover pose, the taker at home
    let hold = carry_hold(p, ga).map_err(PairError::Giver)?;
    let mut problem =
        PickPlaceProblem::for_grasp(wa, &p.tasks[a], p.start, ev.pose, ga, &p.scene.arms[a].home);
    problem.hold = hold.as_ref();
    let giver = plan_pick_place(&problem, mopts).map_err(PairError::Giver)?;
    let qa = giver
        .transport
        .last()
        .cloned()
        .ok_or_else(|| setup("empty transport"))?;
    let tw_giver = giver_worlds(p, &p.tasks[a], a, &ev.pose, ga)?;
    let pick_b = with_arm(p, &p.worlds[b], a, tw_giver.lowering(), &qa)?;
    Ok(GiverStage { giver, qa, pick_b })
}

/// Whether one of the taker's IK solutions of grasp `gb` at the handover
/// is free of the giver standing there (the prefilter before its planning).
fn taker_fits(stage: &GiverStage, gb: &RankedGrasp) -> bool {
    let mut d = stage.pick_b.data();
    gb.ik_start
        .solutions
        .iter()
        .any(|q| stage.pick_b.is_free(&mut d, q))
}

fn plan_pair(
    p: &HandoverProblem<'_>,
    [a, b]: [usize; 2],
    ev: &Evaluated,
    stage: &GiverStage,
    i: usize,
    j: usize,
    mopts: &MotionOptions,
) -> Result<PairMotion, PairError> {
    let scene = p.scene;
    let (ga, gb) = (&ev.give.grasps[i], &ev.take.grasps[j]);
    let wa = &p.worlds[a];
    let wb = &p.worlds[b];
    let GiverStage { giver, qa, pick_b } = stage;
    let tw_taker = taker_worlds_from(p, &p.tasks[b], b, pick_b, &ev.pose, gb)?;
    let mut problem =
        PickPlaceProblem::for_grasp(wb, &p.tasks[b], ev.pose, p.goal, gb, &scene.arms[b].home);
    problem.pick_world = Some(pick_b);
    let hold = carry_hold(p, gb).map_err(PairError::Taker)?;
    problem.hold = hold.as_ref();
    let taker = plan_pick_place(&problem, mopts).map_err(PairError::Taker)?;
    let qb = taker
        .reach
        .last()
        .cloned()
        .ok_or_else(|| setup("empty reach"))?;
    let tw_release = release_worlds(p, &p.tasks[a], [a, b], &tw_taker, &qb, &ev.pose, ga)?;
    let (leave, retreat_world) = tw_release.release();
    let backed = giver
        .retreat
        .last()
        .cloned()
        .ok_or_else(|| setup("empty retreat"))?;
    let home = plan_path(leave, &backed, &scene.arms[a].home, &mopts.planner)
        .map_err(|e| PairError::Home(e.to_string()))?;
    // the giver's release and way home, timed with the taker there
    let model_a = wa.model().as_ref();
    let (open, closed) = (giver.opening, giver.width);
    let placed = std::slice::from_ref(qa);
    let release = [
        PhaseInput {
            phase: Phase::Open,
            path: placed,
            world: retreat_world,
            gripper: [closed, open],
        },
        PhaseInput {
            phase: Phase::Retreat,
            path: &giver.retreat,
            world: retreat_world,
            gripper: [open, open],
        },
        PhaseInput {
            phase: Phase::Return,
            path: &home.path,
            world: leave,
            gripper: [open, open],
        },
    ];
    let space = crate::birrt::Space::from_model(model_a).map_err(setup)?;
    let resolution = space.extent() * mopts.planner.resolution
        / f64::from(mopts.planner.verify_subdivision.max(1));
    let released = timing::time_phases(model_a, &release, &mopts.timing, resolution)
        .map_err(|e| PairError::Release(MotionError::from(e)))?;
    let motions = schedule(giver, &released, &taker, [a, b], mopts).map_err(setup)?;
    Ok((giver.clone(), home.path, taker, motions))
}

/// Re-checks a planned handover as a controller would run it: every phase of
/// both arms' timed trajectories, sample to sample at `resolution` (a
/// fraction of the joint space's extent, as the planner's), in the world of
/// that moment — the other arm where it stands with its fingers and, where
/// it holds it, the object; the object as a hull of `hull_points` per axis
/// without clearance — and that the two arms never move at once.
///
/// # Errors
/// What collides, in words: the arm, the phase, the sample.
pub fn recheck(
    p: &HandoverProblem<'_>,
    plan: &HandoverPlan,
    resolution: f64,
    hull_points: usize,
) -> Result<(), String> {
    let [a, b] = [plan.giver, plan.taker];
    let (ga, gb) = (&plan.give.1, &plan.take.1);
    let hull = crate::kinematics::Geometry::Convex {
        points: p.object.hull_points(hull_points),
    };
    let fine = |k: usize| {
        let mut t = p.tasks[k].clone();
        t.object = hull.clone();
        t.surface = hull.clone();
        t
    };
    let (task_a, task_b) = (fine(a), fine(b));
    let end = |v: &[Vec<f64>]| v.last().cloned().ok_or_else(|| "an empty path".to_string());
    let qa = end(&plan.giver_motion.transport)?;
    let qb = end(&plan.taker_motion.reach)?;
    let text = |e: PairError| e.to_string();
    let tw_g = giver_worlds(p, &task_a, a, &plan.pose, ga).map_err(text)?;
    let tw_t = taker_worlds(p, &task_b, [a, b], &tw_g, &qa, &plan.pose, gb).map_err(text)?;
    let tw_r = release_worlds(p, &task_a, [a, b], &tw_t, &qb, &plan.pose, ga).map_err(text)?;
    // the object rests on the table at the start and the goal: the fine hull
    // sits on it exactly, where the planner's grown one was found touching it
    let resting = |w: &CollisionWorld| {
        let mut w = w.clone();
        if let Some(t) = &p.scene.spec.table {
            w.allow("object", &t.name);
        }
        w
    };
    let (lift, lowering) = (resting(tw_g.lift()), resting(tw_t.lowering()));
    // the arms take turns: while one moves, the other waits
    let moving = |m: &TimedMotion| -> Vec<(f64, f64)> {
        m.phases
            .iter()
            .filter(|ph| ph.phase != Phase::Wait && ph.trajectory.duration() > 0.0)
            .map(|ph| (ph.start, ph.end()))
            .collect()
    };
    let [ma, mb] = [&plan.motions[0].motion, &plan.motions[1].motion];
    for x in moving(ma) {
        for y in moving(mb) {
            if x.0.max(y.0) + 1e-9 < x.1.min(y.1) {
                return Err(format!(
                    "both arms move at once, from {:.3} s to {:.3} s",
                    x.0.max(y.0),
                    x.1.min(y.1)
                ));
            }
        }
    }
    for (m, role) in [(ma, 0), (mb, 1)] {
        let k = [a, b][role];
        let model = p.worlds[k].model().as_ref();
        let space = crate::birrt::Space::from_model(model).map_err(|e| e.to_string())?;
        let home = &p.scene.arms[k].home;
        let first = m.phases.first().map(|ph| ph.trajectory.q_row(0).to_vec());
        if first.as_ref() != Some(home) {
            return Err(format!("{} does not start at home", p.scene.arms[k].name));
        }
        for ph in &m.phases {
            let world = match (role, ph.phase) {
                (_, Phase::Wait | Phase::Close | Phase::Open) => continue,
                (0, Phase::Reach) => tw_g.reach(),
                (0, Phase::Approach) => tw_g.approach(),
                (0, Phase::Lift) => &lift,
                (0, Phase::Transport) => tw_g.carry(),
                (0, Phase::Lower) => tw_g.lowering(),
                (0, Phase::Retreat) => tw_r.release().1,
                (0, Phase::Return) => tw_r.release().0,
                (_, Phase::Reach) => tw_t.reach(),
                (_, Phase::Approach) => tw_t.approach(),
                (_, Phase::Lift) => tw_t.lift(),
                (_, Phase::Transport) => tw_t.carry(),
                (_, Phase::Lower) => &lowering,
                (_, Phase::Retreat) => tw_t.release().1,
                (_, Phase::Return) => tw_t.release().0,
            };
            let path = crate::motion::phase_samples(model, ph)
                .map_err(|e| format!("{}'s {e}", p.scene.arms[k].name))?;
            // the transport's ends touch what the object rests on there
            let inner = if ph.phase == Phase::Transport && path.len() > 4 {
                &path[2..path.len() - 2]
            } else {
                &path[..]
            };
            let checked = if ph.phase == Phase::Transport {
                let ends = if role == 0 { &lift } else { &lowering };
                path_collision(&space, ends, &path, resolution)
                    .and_then(|()| path_collision(&space, world, inner, resolution))
            } else {
                path_collision(&space, world, inner, resolution)
            };
            if let Err(e) = checked {
                return Err(format!("{}'s {} at {e}", p.scene.arms[k].name, ph.phase));
            }
        }
    }
    Ok(())
}

/// Both arms' phases on one clock: the giver picks and brings the object
/// while the taker waits at home; the taker reaches and closes while the
/// giver holds still; the giver opens, backs off and goes home while the
/// taker holds; the taker lifts, carries and places while the giver waits.
fn schedule(
    giver: &PickPlace,
    released: &TimedMotion,
    taker: &PickPlace,
    [a, b]: [usize; 2],
    mopts: &MotionOptions,
) -> Result<Vec<ArmMotion>, crate::trajectory::Error> {
    let period = mopts.timing.options.sample_period;
    let upto = |m: &TimedMotion, last: Phase| -> Vec<TimedPhase> {
        let mut out = Vec::new();
        for ph in &m.phases {
            out.push(ph.clone());
            if ph.phase == last {
                break;
            }
        }
        out
    };
    let after = |m: &TimedMotion, first: Phase| -> Vec<TimedPhase> {
        let at = m.phases.iter().position(|ph| ph.phase == first);
        at.map_or(Vec::new(), |k| m.phases[k..].to_vec())
    };
    let mut ga = upto(&giver.trajectory, Phase::Lower);
    let tb_pick = upto(&taker.trajectory, Phase::Close);
    let tb_place = after(&taker.trajectory, Phase::Lift);
    let span = |v: &[TimedPhase]| v.iter().map(|ph| ph.trajectory.duration()).sum::<f64>();
    let last_q = |v: &[TimedPhase]| -> Vec<f64> {
        v.last()
            .map(|ph| ph.trajectory.q_row(ph.trajectory.len() - 1).to_vec())
            .unwrap_or_default()
    };
    let wait =
        |q: &[f64], duration: f64, gripper: f64| -> Result<TimedPhase, crate::trajectory::Error> {
            Ok(TimedPhase {
                phase: Phase::Wait,
                start: 0.0,
                trajectory: Trajectory::hold(q, duration, period)?,
                gripper: [gripper, gripper],
                stats: Default::default(),
            })
        };
    let gripper_end = |v: &[TimedPhase]| v.last().map_or(0.0, |ph| ph.gripper[1]);
    // giver: pick and bring, wait for the taker's grasp, release and go home
    ga.push(wait(&last_q(&ga), span(&tb_pick), gripper_end(&ga))?);
    ga.extend(released.phases.iter().cloned());
    // taker: wait, reach and close, wait for the giver to leave, place
    let home_b = taker.reach.first().cloned().unwrap_or_default();
    let mut gb = vec![wait(
        &home_b,
        span(&upto(&giver.trajectory, Phase::Lower)),
        taker.opening,
    )?];
    gb.extend(tb_pick.iter().cloned());
    gb.push(wait(
        &last_q(&gb),
        span(&released.phases),
        gripper_end(&gb),
    )?);
    gb.extend(tb_place.iter().cloned());
    // the giver waits at home until the taker is done
    let done = span(&gb) - span(&ga);
    if done > 0.0 {
        ga.push(wait(&last_q(&ga), done, gripper_end(&ga))?);
    }
    let clock = |mut v: Vec<TimedPhase>| {
        let mut t = 0.0;
        for ph in &mut v {
            ph.start = t;
            t += ph.trajectory.duration();
        }
        v
    };
    Ok(vec![
        ArmMotion {
            arm: a,
            motion: TimedMotion {
                joint_names: giver.trajectory.joint_names.clone(),
                phases: clock(ga),
            },
        },
        ArmMotion {
            arm: b,
            motion: TimedMotion {
                joint_names: taker.trajectory.joint_names.clone(),
                phases: clock(gb),
            },
        },
    ])
}
