//! The straight moves of a pick-and-place, checked per grasp: the approach from
//! a pre-grasp to the grasp and the lift at the start; the lowering onto the
//! goal, the release and the retreat there. The planner runs them before its
//! searches, and [`Checks::Full`](crate::Checks::Full) runs the same code on
//! every candidate before ranking, so a kept grasp is one whose straight moves
//! exist and a rejected one is one the planner would reject too.
//!
//! Each move is a straight line of the tool in Cartesian space: one IK of its
//! end warm-started from its start (an IK solution of the m_g sampler, or the
//! move before), then the joint-space segment between them, split at an IK
//! solution of the line's midpoint wherever the tool strays from the line by
//! more than [`MoveOptions::straightness`] (FK at samples of each segment). The
//! joint path is continuous and never jumps to another branch; every
//! configuration and the segments between them are collision-checked.
//!
//! The waypoints' IK is local: one start from the neighbour, no random
//! restarts, the joint limits held as an active set
//! ([`IkOptions::hold_limits`]): clamping the step instead left the redundant
//! arm crawling along a limit until the budget ran out (most of the moves' IK
//! time, for lines that failed), where the other joints can take up the motion.
//!
//! The hand is checked as it is during each move: the robot's own finger links
//! (held still at one opening in the chain) are replaced by the hand's finger
//! boxes ([`Hand::geometry`]), open to the grasp's width plus
//! [`MoveOptions::finger_clearance`] a side on the reach, the approach, the
//! release and the retreat, and closed on the object while carrying it.

use std::fmt;
use std::sync::Arc;

use birrt::Space;
use kinematics::{
    CollisionData, CollisionWorld, Data, Frame, Geometry, IkOptions, Model, Obstacle,
    SamplerOptions,
};
use nalgebra::{Isometry3, Translation3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::hand::Hand;

/// Options of the straight moves.
#[derive(Clone, Debug)]
pub struct MoveOptions {
    /// Pre-grasp retreat along the tool's −z from the grasp, and the retreat
    /// after releasing at the goal (m); 0 approaches straight from the reach.
    pub pregrasp: f64,
    /// Lift of the object above its start, and above its goal before lowering (m).
    pub lift: f64,
    /// Joint-space check resolution, normalized as the planner's
    /// ([`birrt::PlannerOptions::resolution`]).
    pub resolution: f64,
    /// Most roots [`pick`] and [`place`] return for the planner's searches:
    /// enough branches of the self-motion to choose from, few enough to stay cheap.
    pub max_roots: usize,
    /// The fresh IK sample of the pre-grasp pose, drawn only when no grasp IK
    /// solution leads to a free pre-grasp.
    pub pregrasp_sampler: SamplerOptions,
    /// The warm-started IK of each waypoint: one start from the previous
    /// waypoint's configuration, with the joint limits held as an active set
    /// (see the module doc); no random restarts, whose far solutions the line
    /// would reject. A waypoint a few centimetres from a solved one converges
    /// in a few iterations (at most 11 on the cracker-box bench); one whose
    /// error has not halved in 10 (the stall cut) is stuck at the edge of the
    /// workspace, where the full budget never converged either.
    pub warm_ik: IkOptions,
    /// Tool travel per [`Self::max_joint_step`] (m).
    pub step: f64,
    /// Largest change of any joint per [`Self::step`] of tool travel (rad): a
    /// larger one is a jump to another branch, which the straight move would
    /// not follow.
    pub max_joint_step: f64,
    /// How far the tool may stray from a straight move's line (m); its
    /// orientation may stray by [`STRAIGHT_ROTATION`].
    pub straightness: f64,
    /// The shorter retreat tried when no root is found at [`Self::pregrasp`],
    /// as a fraction of it.
    pub pregrasp_fallback: f64,
    /// Opening of the fingers beyond the grasp's width on each side while
    /// they are open (m), capped by the hand's largest opening.
    pub finger_clearance: f64,
    /// Seed of the fresh pre-grasp IK sample (mixed with the candidate's index).
    pub seed: u64,
}

impl Default for MoveOptions {
    fn default() -> Self {
        Self {
            pregrasp: 0.06,
            lift: 0.05,
            resolution: birrt::PlannerOptions::default().resolution,
            max_roots: 16,
            pregrasp_sampler: SamplerOptions {
                solutions: 24,
                branch_seeds: 3,
                ..SamplerOptions::default()
            },
            warm_ik: IkOptions {
                max_iterations: 100,
                iterations_per_start: 100,
                stall_window: 10,
                stall_ratio: 0.5,
                restarts: false,
                hold_limits: true,
                ..IkOptions::default()
            },
            step: 0.01,
            max_joint_step: 0.25,
            straightness: 0.001,
            pregrasp_fallback: 0.5,
            finger_clearance: 0.01,
            seed: 0,
        }
    }
}

/// What the straight moves need to know of the task besides the arm's world:
/// the object's collision shape, which links may touch it, the hand, the table.
#[derive(Clone, Debug)]
pub struct Task {
    /// The hand (its fingers replace the robot's finger links).
    pub hand: Hand,
    /// The object's collision geometry in its own frame, with its clearance
    /// margin: the arm is kept off it.
    pub object: Geometry,
    /// A geometry containing the object's surface, without the margin: the open
    /// fingers, which pass close to the object by design, are kept off it.
    pub surface: Geometry,
    /// Links that may touch the object: the hand's, as it closes (not its fingers,
    /// which are checked as the hand's boxes).
    pub touch_links: Vec<String>,
    /// The robot's finger links, replaced by the hand's finger boxes.
    pub finger_links: Vec<String>,
    /// The moves' options.
    pub moves: MoveOptions,
}

/// A straight move's configurations, first to last.
pub type Path = Vec<Vec<f64>>;

/// Why candidates of one straight move were dropped.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Misses {
    /// No IK solution of a waypoint near the one before (or a branch jump).
    pub no_ik: usize,
    /// The move's end configuration is in collision.
    pub blocked: usize,
    /// The move is blocked between its ends.
    pub path_blocked: usize,
    /// The first contact found.
    pub contact: Option<String>,
}

impl Misses {
    fn total(&self) -> usize {
        self.no_ik + self.blocked + self.path_blocked
    }
}

impl fmt::Display for Misses {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} without IK along the line, {} ending in collision, {} blocked on the way",
            self.no_ik, self.blocked, self.path_blocked
        )?;
        if let Some(c) = &self.contact {
            write!(f, " (first: {c})")?;
        }
        Ok(())
    }
}

/// Why a grasp's straight moves do not exist.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MoveError {
    /// No pre-grasp configuration with a free straight approach to the grasp.
    #[error(
        "no collision-free approach to the grasp at the start ({solutions} IK solutions: {misses})"
    )]
    NoApproach {
        /// Grasp IK solutions tried.
        solutions: usize,
        /// Why each approach missed (its end is the pre-grasp).
        misses: Misses,
    },
    /// Approaches exist, but none of their grasp configurations lifts the object.
    #[error(
        "cannot lift the object from its start ({roots} approached grasp configurations: {misses})"
    )]
    NoLift {
        /// Grasp configurations with a free approach.
        roots: usize,
        /// Why each lift missed.
        misses: Misses,
    },
    /// No configuration above the goal with a free straight lowering.
    #[error("no collision-free lowering onto the goal ({solutions} goal IK solutions: {misses})")]
    NoLowering {
        /// Goal IK solutions tried.
        solutions: usize,
        /// Why each lowering missed.
        misses: Misses,
    },
    /// Lowerings exist, but from none of their goal configurations can the
    /// open hand retreat.
    #[error("no retreat from the placed object at the goal ({roots} lowered goal configurations: {misses})")]
    NoRetreat {
        /// Goal configurations with a free lowering.
        roots: usize,
        /// Why each retreat missed.
        misses: Misses,
    },
    /// The worlds could not be built (bad geometry, a hand the arm lacks).
    #[error("{0}")]
    World(#[source] Arc<crate::Error>),
}

impl From<crate::Error> for MoveError {
    fn from(e: crate::Error) -> Self {
        MoveError::World(Arc::new(e))
    }
}

impl From<kinematics::Error> for MoveError {
    fn from(e: kinematics::Error) -> Self {
        MoveError::World(Arc::new(crate::Error::Kinematics(e)))
    }
}

/// The seed of candidate `index`'s fresh pre-grasp IK sample: the same in the
/// validation and the planner, so both find the same roots.
pub fn pregrasp_seed(seed: u64, index: usize) -> u64 {
    kinematics::pose_seed(seed ^ 0x5052_4547_5241_5350, index)
}

/// The obstacles the object touches where it rests at `pose` (the table, a
/// shelf, a neighbour it leans on): it may touch them at the ends of the
/// transport, where it is picked up and set down, but nowhere between.
fn supports(
    world: &CollisionWorld,
    object: &Geometry,
    pose: &Isometry3<f64>,
) -> crate::Result<Vec<String>> {
    let mut found: Vec<String> = Vec::new();
    loop {
        let ignore: Vec<&str> = found.iter().map(String::as_str).collect();
        match world.shape_hits_obstacle(object, pose, &ignore)? {
            Some(name) => found.push(name),
            None => return Ok(found),
        }
    }
}

/// The obstacle name of the object's surface (the fingers' keep-off shape).
const SURFACE: &str = "object surface";

/// Names of the attached finger bodies.
fn finger_name(i: usize) -> String {
    format!("finger{i}")
}

/// One object's collision worlds for every move, for one grasp at a time
/// ([`TaskWorlds::set_grasp`]). Build it once per object and arm; clone it per
/// thread.
#[derive(Clone, Debug)]
pub struct TaskWorlds {
    /// The arm alone with the object at the start as an obstacle; the fingers open.
    reach: CollisionWorld,
    /// As `reach`, the hand's links allowed to touch the object (the last of the approach).
    approach: CollisionWorld,
    /// The object in the closed hand.
    carry: CollisionWorld,
    /// As `carry`, the object allowed to touch the table (where it rests).
    carry_ends: CollisionWorld,
    /// As `carry`, in the goal's world (the lowering's end).
    lower: CollisionWorld,
    /// As `lower`, the object allowed to touch the table.
    lower_ends: CollisionWorld,
    /// The object at the goal as an obstacle; the fingers open.
    release: CollisionWorld,
    /// As `release`, the hand's links allowed to touch the object.
    retreat: CollisionWorld,
    hand: Hand,
    tcp_in_tool: Isometry3<f64>,
    finger_clearance: f64,
    opening: f64,
    width: f64,
}

impl TaskWorlds {
    /// The worlds of `task` around `start` and `goal` (the arm, the table, the
    /// obstacles as they are around the start / the goal; not the object) with
    /// the object at `object_start` and `object_goal`. The transport is
    /// checked in the start's world.
    ///
    /// # Errors
    /// [`crate::Error::TipLinkNotInChain`] for a hand the arm does not carry,
    /// [`crate::Error::Kinematics`] for a bad object geometry or pose.
    pub fn new(
        start: &CollisionWorld,
        goal: &CollisionWorld,
        task: &Task,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
    ) -> crate::Result<Self> {
        Self::handed_over(start, start, goal, task, object_start, object_goal)
    }

    /// As [`TaskWorlds::new`], the lift and the transport checked in `carry`
    /// instead of `start`: where something else held the object at its start
    /// (another arm handing it over) and is gone once this arm holds it. The
    /// reach and the approach are in `start`, with that holder in it.
    ///
    /// # Errors
    /// As [`TaskWorlds::new`].
    pub fn handed_over(
        start: &CollisionWorld,
        carry: &CollisionWorld,
        goal: &CollisionWorld,
        task: &Task,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
    ) -> crate::Result<Self> {
        let model = start.model().clone();
        let tcp_in_tool = task.hand.tcp_in_tool(&model)?;
        let last = model.dof();
        let wrist: Vec<&str> = model
            .links
            .iter()
            .filter(|l| l.frame == last)
            .map(|l| l.name.as_str())
            .collect();
        let fingers: Vec<&str> = task.finger_links.iter().map(String::as_str).collect();
        let touch: Vec<&str> = task
            .touch_links
            .iter()
            .map(String::as_str)
            .filter(|l| !fingers.contains(l))
            .collect();
        let parts = task.hand.finger_geometry(task.hand.max_aperture);
        let with_hand = |world: &CollisionWorld| -> crate::Result<CollisionWorld> {
            let mut w = world.clone();
            w.remove_links(&fingers);
            for (i, (pose, g)) in parts.iter().enumerate() {
                w.attach(&finger_name(i), g, &(tcp_in_tool * pose), &wrist)?;
            }
            Ok(w)
        };
        let (base, base_goal) = (with_hand(start)?, with_hand(goal)?);
        let base_carry = if std::ptr::eq(carry, start) {
            base.clone()
        } else {
            with_hand(carry)?
        };
        let n_fingers = parts.len();
        let object_at = |w: &mut CollisionWorld, pose: &Isometry3<f64>| -> crate::Result<()> {
            w.add_obstacle(Obstacle {
                name: "object".into(),
                pose: *pose,
                geometry: task.object.clone(),
            })?;
            w.add_obstacle(Obstacle {
                name: SURFACE.into(),
                pose: *pose,
                geometry: task.surface.clone(),
            })?;
            for i in 0..n_fingers {
                w.allow("object", &finger_name(i));
            }
            Ok(())
        };
        let mut reach = base;
        object_at(&mut reach, object_start)?;
        let mut approach = reach.clone();
        let mut release = base_goal.clone();
        object_at(&mut release, object_goal)?;
        let mut retreat = release.clone();
        for l in &touch {
            for o in ["object", SURFACE] {
                approach.allow(o, l);
                retreat.allow(o, l);
            }
        }
        let carrying = |mut w: CollisionWorld,
                        world: &CollisionWorld,
                        at: &Isometry3<f64>|
         -> crate::Result<[CollisionWorld; 2]> {
            w.attach("object", &task.object, &Isometry3::identity(), &touch)?;
            let mut ends = w.clone();
            for s in supports(world, &task.object, at)? {
                ends.allow("object", &s);
            }
            Ok([w, ends])
        };
        let [carry, carry_ends] = carrying(base_carry, carry, object_start)?;
        let [lower, lower_ends] = carrying(base_goal, goal, object_goal)?;
        Ok(Self {
            reach,
            approach,
            carry,
            carry_ends,
            lower,
            lower_ends,
            release,
            retreat,
            hand: task.hand.clone(),
            tcp_in_tool,
            finger_clearance: task.moves.finger_clearance,
            opening: task.hand.max_aperture,
            width: task.hand.max_aperture,
        })
    }

    /// Sets the grasp: the object at `tool_to_object` in the carrying worlds, the
    /// fingers closed at `width` there and open to `width` plus the clearance
    /// a side (at most the hand's largest opening) in the others.
    ///
    /// # Errors
    /// [`crate::Error::Kinematics`] for a non-finite pose.
    pub fn set_grasp(&mut self, tool_to_object: &Isometry3<f64>, width: f64) -> crate::Result<()> {
        let opening = self.hand.opening_for(width, self.finger_clearance);
        let fingers = |aperture: f64| -> Vec<Isometry3<f64>> {
            self.hand
                .finger_geometry(aperture)
                .iter()
                .map(|(p, _)| self.tcp_in_tool * p)
                .collect()
        };
        let (open, closed) = (fingers(opening), fingers(width));
        for w in [
            &mut self.reach,
            &mut self.approach,
            &mut self.release,
            &mut self.retreat,
        ] {
            for (i, p) in open.iter().enumerate() {
                w.move_attached(&finger_name(i), p)?;
            }
        }
        for w in [
            &mut self.carry,
            &mut self.carry_ends,
            &mut self.lower,
            &mut self.lower_ends,
        ] {
            for (i, p) in closed.iter().enumerate() {
                w.move_attached(&finger_name(i), p)?;
            }
            w.move_attached("object", tool_to_object)?;
        }
        self.opening = opening;
        self.width = width;
        Ok(())
    }

    /// The reach's world: the arm with the fingers open, the object at its start.
    pub fn reach(&self) -> &CollisionWorld {
        &self.reach
    }

    /// The approach's world: as [`TaskWorlds::reach`], the hand's links (not its
    /// fingers) allowed to touch the object.
    pub fn approach(&self) -> &CollisionWorld {
        &self.approach
    }

    /// The transport's world: the object in the closed hand.
    pub fn carry(&self) -> &CollisionWorld {
        &self.carry
    }

    /// The lift's world: as [`TaskWorlds::carry`], the object allowed to touch
    /// what it rests on at the start.
    pub fn lift(&self) -> &CollisionWorld {
        &self.carry_ends
    }

    /// The lowering's world: the object in the closed hand in the goal's world,
    /// allowed to touch what it comes to rest on there.
    pub fn lowering(&self) -> &CollisionWorld {
        &self.lower_ends
    }

    /// The worlds of the retreat at the goal: the object there, the fingers open;
    /// the second lets the hand's links touch the object.
    pub fn release(&self) -> (&CollisionWorld, &CollisionWorld) {
        (&self.release, &self.retreat)
    }

    /// The opening of the fingers on the approach and the release (m).
    pub fn opening(&self) -> f64 {
        self.opening
    }

    /// The grasp's width, the fingers' opening while carrying (m).
    pub fn width(&self) -> f64 {
        self.width
    }
}

/// Scratch of the moves: the arm's kinematics, its joint space, and one
/// collision scratch for every world of a [`TaskWorlds`]. Build it once and
/// clone it per thread.
#[derive(Clone, Debug)]
pub struct MoveScratch {
    kin: Kin,
    space: Space,
    cd: CollisionData,
}

/// The kinematics scratch of the lines: FK and IK data and a joint vector, so
/// the warm-started IK and the straightness samples allocate nothing.
#[derive(Clone, Debug)]
struct Kin {
    kd: Data,
    /// The straightness samples' configuration.
    buf: Vec<f64>,
    /// The IK's generator of restarts, which [`MoveOptions::warm_ik`] turns off.
    rng: ChaCha8Rng,
}

impl MoveScratch {
    /// Scratch for the worlds of `tw`.
    ///
    /// # Errors
    /// [`MoveError::World`] for an arm whose joint limits make no joint space.
    pub fn new(tw: &TaskWorlds) -> Result<Self, MoveError> {
        let model = tw.carry.model();
        let space = Space::from_model(model).map_err(|e| {
            MoveError::World(Arc::new(crate::Error::InvalidArgument {
                name: "model",
                reason: e.to_string(),
            }))
        })?;
        let n = model.dof();
        // Every world has the same robot bodies; the carrying ones attach the
        // most (the fingers and the object), so their scratch fits them all.
        Ok(Self {
            kin: Kin {
                kd: model.data(),
                buf: vec![0.0; n],
                rng: ChaCha8Rng::seed_from_u64(0),
            },
            space,
            cd: tw.carry.data(),
        })
    }
}

/// The tool pose `t` of the way from `a` to `b`.
fn between(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(a.translation.vector.lerp(&b.translation.vector, t)),
        a.rotation.slerp(&b.rotation, t),
    )
}

/// How far the tool's orientation may stray from a straight move's (rad).
pub const STRAIGHT_ROTATION: f64 = 0.02;

/// Samples per joint-space segment at which a straight move's tool is checked.
const STRAIGHT_SAMPLES: usize = 8;

/// The order of the samples `k / STRAIGHT_SAMPLES`: the middle first, where a
/// segment that leaves the line strays the most, so most rejections take one FK.
const SAMPLE_ORDER: [usize; STRAIGHT_SAMPLES - 1] = [4, 2, 6, 1, 3, 5, 7];

/// Most splits of one straight move before it counts as not straight.
const MAX_SPLITS: usize = 16;

/// IK of `target` near `near`, kept only if no joint moved more than `window`.
fn solve(
    model: &Model,
    k: &mut Kin,
    target: &Isometry3<f64>,
    near: &[f64],
    window: f64,
    o: &MoveOptions,
) -> Option<Vec<f64>> {
    let stats = model.ik_into(
        &mut k.kd,
        &Frame::from_isometry(target),
        near,
        &mut k.rng,
        &o.warm_ik,
    );
    let q = model.ik_result(&k.kd);
    (stats.converged && q.iter().zip(near).all(|(a, b)| (a - b).abs() <= window))
        .then(|| q.to_vec())
}

/// Whether the joint segment `a → b`, which moves the tool from parameter `ta`
/// to `tb` of the line `from → to`, keeps it on the line.
fn stays_on(
    model: &Model,
    k: &mut Kin,
    a: &[f64],
    b: &[f64],
    (from, to): (&Isometry3<f64>, &Isometry3<f64>),
    (ta, tb): (f64, f64),
    o: &MoveOptions,
) -> bool {
    let (p0, p1) = (from.translation.vector, to.translation.vector);
    let len2 = (p1 - p0).norm_squared();
    // The moves keep the tool's orientation: then the line's is one matrix.
    let fixed =
        (from.rotation == to.rotation).then(|| *from.rotation.to_rotation_matrix().matrix());
    // |angle| <= STRAIGHT_ROTATION as the trace of the relative rotation.
    let min_trace = 1.0 + 2.0 * STRAIGHT_ROTATION.cos();
    SAMPLE_ORDER.iter().all(|&i| {
        let s = i as f64 / STRAIGHT_SAMPLES as f64;
        birrt::interpolate(a, b, s, &mut k.buf);
        model.fk_unchecked(&mut k.kd, &k.buf);
        let tool = &k.kd.tool;
        let p = tool.p;
        let u = if len2 > 0.0 {
            ((p - p0).dot(&(p1 - p0)) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        if (p - (p0 + (p1 - p0) * u)).norm() > o.straightness {
            return false;
        }
        let want = fixed.unwrap_or_else(|| {
            let t = ta + (tb - ta) * s;
            *from
                .rotation
                .slerp(&to.rotation, t)
                .to_rotation_matrix()
                .matrix()
        });
        // trace(wantᵀ · r) = 1 + 2 cos(angle)
        want.component_mul(&tool.r).sum() >= min_trace
    })
}

/// The configurations that move the tool on the straight line `from → to`,
/// starting at `q0` (which puts the tool at `from`): the IK of `to` near `q0`,
/// and IK solutions of midpoints of the line wherever the joint segment
/// between two of them leaves it (see the module doc).
fn line(
    model: &Model,
    k: &mut Kin,
    q0: &[f64],
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    o: &MoveOptions,
) -> Option<Path> {
    let dist = (to.translation.vector - from.translation.vector).norm();
    let window = |d: f64| o.max_joint_step * (d / o.step.max(1e-4)).ceil().max(1.0);
    let end = solve(model, k, to, q0, window(dist), o)?;
    let mut path = vec![q0.to_vec(), end];
    let mut ts = vec![0.0, 1.0];
    let mut mid_q = q0.to_vec();
    let (mut i, mut splits) = (0, 0);
    while i + 1 < path.len() {
        let (ta, tb) = (ts[i], ts[i + 1]);
        if stays_on(model, k, &path[i], &path[i + 1], (from, to), (ta, tb), o) {
            i += 1;
            continue;
        }
        splits += 1;
        if splits > MAX_SPLITS {
            return None;
        }
        let tm = 0.5 * (ta + tb);
        birrt::interpolate(&path[i], &path[i + 1], 0.5, &mut mid_q);
        let mid = solve(
            model,
            k,
            &between(from, to, tm),
            &mid_q,
            window(dist * (tb - ta)),
            o,
        )?;
        path.insert(i + 1, mid);
        ts.insert(i + 1, tm);
    }
    Some(path)
}

/// A world whose check skips one configuration, known free in a stricter one.
struct Except<'a> {
    world: &'a CollisionWorld,
    known: &'a [f64],
}

impl birrt::Validity for Except<'_> {
    type Scratch = CollisionData;

    fn scratch(&self) -> CollisionData {
        self.world.data()
    }

    fn is_valid(&self, d: &mut CollisionData, q: &[f64]) -> bool {
        q == self.known || birrt::Validity::is_valid(self.world, d, q)
    }
}

/// Checks a move's path: its end strictly in `end` (first: a move that fails
/// mostly fails there), its start and edges in `along` (which may allow
/// contacts at the ends of the move). `end` must be at least as strict as
/// `along` (the same bodies, fewer allowed contacts), so the end, free there, is
/// not checked again in `along`. Tallies a miss.
fn check(
    space: &Space,
    cd: &mut CollisionData,
    along: &CollisionWorld,
    end: &CollisionWorld,
    path: &[Vec<f64>],
    res: f64,
    t: &mut Misses,
) -> bool {
    let last = path.last().expect("a move has its start");
    if !end.is_free(cd, last) {
        t.blocked += 1;
        if t.contact.is_none() {
            t.contact = end.check(cd, last).map(|c| c.to_string());
        }
        return false;
    }
    let rest = Except {
        world: along,
        known: last,
    };
    if let Err((i, s)) = birrt::check_path_with(space, &rest, cd, path, res) {
        t.path_blocked += 1;
        if t.contact.is_none() {
            let mut q = path[i].clone();
            if let Some(b) = path.get(i + 1) {
                birrt::interpolate(&path[i], b, s.clamp(0.0, 1.0), &mut q);
            }
            t.contact = along.check(cd, &q).map(|c| c.to_string());
        }
        return false;
    }
    true
}

/// Grasp configurations at the start with a free approach and a free lift:
/// `roots[i]` (a pre-grasp) starts `approaches[i]`, which ends at the grasp
/// configuration that starts `lifts[i]`.
#[derive(Clone, Debug, Default)]
pub struct Pick {
    /// Pre-grasp configurations (the reach search's goal set).
    pub roots: Vec<Vec<f64>>,
    /// The straight approach from each root to its grasp configuration.
    pub approaches: Vec<Path>,
    /// The straight lift from each grasp configuration.
    pub lifts: Vec<Path>,
}

/// Finds up to `max` pick roots of a grasp whose tool pose at the start is
/// `grasp` (world frame): from the grasp's own IK solutions `solutions` (the
/// approach solved back from each to the pre-grasp), then, if none works, from
/// a fresh IK sample of the pre-grasp pose (seeded by `seed`), then at
/// [`MoveOptions::pregrasp_fallback`] of the retreat. `tw` must hold the grasp.
///
/// # Errors
/// [`MoveError::NoApproach`] or [`MoveError::NoLift`] with the tally of every
/// candidate dropped.
pub fn pick(
    tw: &TaskWorlds,
    grasp: &Isometry3<f64>,
    solutions: &[Vec<f64>],
    o: &MoveOptions,
    max: usize,
    seed: u64,
    s: &mut MoveScratch,
) -> Result<Pick, MoveError> {
    let model = tw.reach.model().clone();
    let res = o.resolution;
    let lifted = Translation3::new(0.0, 0.0, o.lift) * grasp;
    let mut found = Pick::default();
    let (mut approach, mut lift) = (Misses::default(), Misses::default());
    let mut approached = 0;
    let retreats = if o.pregrasp > 0.0 {
        vec![o.pregrasp, o.pregrasp * o.pregrasp_fallback]
    } else {
        vec![0.0]
    };
    'retreats: for retreat in retreats {
        let pre_pose = grasp * Translation3::new(0.0, 0.0, -retreat);
        for stage in 0..2 {
            // Stage 0: the approach solved back from each of the grasp's own IK
            // solutions; stage 1, only if stage 0 gave no root: from a fresh IK
            // sample of the pre-grasp. Each line is solved only when it is tried.
            let fresh;
            let starts: &[Vec<f64>] = if stage == 0 {
                solutions
            } else if found.roots.is_empty() && retreat > 0.0 {
                fresh = tw
                    .reach
                    .ik_solutions(&pre_pose, &o.pregrasp_sampler, seed)
                    .map(|s| s.solutions)
                    .unwrap_or_default();
                &fresh
            } else {
                break;
            };
            for q in starts {
                // the approach backwards, grasp → pre-grasp: its end, the
                // pre-grasp, must be free of the object
                let back = if stage == 0 {
                    line(&model, &mut s.kin, q, grasp, &pre_pose, o)
                } else {
                    line(&model, &mut s.kin, q, &pre_pose, grasp, o).map(|mut p| {
                        p.reverse();
                        p
                    })
                };
                let Some(mut p) = back else {
                    approach.no_ik += 1;
                    continue;
                };
                if !check(
                    &s.space,
                    &mut s.cd,
                    &tw.approach,
                    &tw.reach,
                    &p,
                    res,
                    &mut approach,
                ) {
                    continue;
                }
                p.reverse();
                approached += 1;
                let grasp_q = p.last().expect("a move has its ends").clone();
                let Some(l) = line(&model, &mut s.kin, &grasp_q, grasp, &lifted, o) else {
                    lift.no_ik += 1;
                    continue;
                };
                if !check(
                    &s.space,
                    &mut s.cd,
                    &tw.carry_ends,
                    &tw.carry,
                    &l,
                    res,
                    &mut lift,
                ) {
                    continue;
                }
                found.roots.push(p[0].clone());
                found.approaches.push(p);
                found.lifts.push(l);
                if found.roots.len() >= max {
                    break 'retreats;
                }
            }
        }
        if !found.roots.is_empty() {
            break;
        }
    }
    if !found.roots.is_empty() {
        return Ok(found);
    }
    if approached == 0 {
        Err(MoveError::NoApproach {
            solutions: solutions.len(),
            misses: approach,
        })
    } else {
        debug_assert!(lift.total() > 0);
        Err(MoveError::NoLift {
            roots: approached,
            misses: lift,
        })
    }
}

/// Goal configurations with a free lowering onto them and a free retreat of
/// the open hand from them: `above[i]` starts `lowerings[i]`, which ends at the
/// goal configuration that starts `retreats[i]`.
#[derive(Clone, Debug, Default)]
pub struct Place {
    /// Configurations with the tool above the goal (the transport's goal set).
    pub above: Vec<Vec<f64>>,
    /// The straight lowering from each onto its goal configuration.
    pub lowerings: Vec<Path>,
    /// The straight retreat of the open hand from each goal configuration.
    pub retreats: Vec<Path>,
}

/// Finds up to `max` place roots of a grasp whose tool pose at the goal is
/// `goal` (world frame), from its goal IK solutions `solutions`. `tw` must hold
/// the grasp.
///
/// # Errors
/// [`MoveError::NoLowering`] or [`MoveError::NoRetreat`] with the tally of
/// every candidate dropped.
pub fn place(
    tw: &TaskWorlds,
    goal: &Isometry3<f64>,
    solutions: &[Vec<f64>],
    o: &MoveOptions,
    max: usize,
    s: &mut MoveScratch,
) -> Result<Place, MoveError> {
    let model = tw.lower.model().clone();
    let res = o.resolution;
    let above = Translation3::new(0.0, 0.0, o.lift) * goal;
    let back = goal * Translation3::new(0.0, 0.0, -o.pregrasp);
    let mut found = Place::default();
    let (mut lower, mut retreat) = (Misses::default(), Misses::default());
    let mut lowered = 0;
    for q in solutions {
        let Some(mut l) = line(&model, &mut s.kin, q, goal, &above, o) else {
            lower.no_ik += 1;
            continue;
        };
        if !check(
            &s.space,
            &mut s.cd,
            &tw.lower_ends,
            &tw.lower,
            &l,
            res,
            &mut lower,
        ) {
            continue;
        }
        lowered += 1;
        l.reverse();
        let r = if o.pregrasp > 0.0 {
            let Some(r) = line(&model, &mut s.kin, q, goal, &back, o) else {
                retreat.no_ik += 1;
                continue;
            };
            if !check(
                &s.space,
                &mut s.cd,
                &tw.retreat,
                &tw.release,
                &r,
                res,
                &mut retreat,
            ) {
                continue;
            }
            r
        } else {
            vec![q.clone()]
        };
        found.above.push(l[0].clone());
        found.lowerings.push(l);
        found.retreats.push(r);
        if found.above.len() >= max {
            break;
        }
    }
    if !found.above.is_empty() {
        return Ok(found);
    }
    if lowered == 0 {
        Err(MoveError::NoLowering {
            solutions: solutions.len(),
            misses: lower,
        })
    } else {
        Err(MoveError::NoRetreat {
            roots: lowered,
            misses: retreat,
        })
    }
}
