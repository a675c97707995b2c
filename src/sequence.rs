//! Several objects in one plan: a scene's `[[tasks]]` each move one object of
//! the cloud to its goal, in an order chosen so that no placement blocks a
//! later pick or place.
//!
//! Every cluster the segmentation found is fitted: the objects not being moved
//! are superquadric obstacles (the hull of their fit; a cluster whose fit the
//! quality gate refuses stays the hull of its points), and an object once
//! placed is an obstacle at its goal. Each task is the single-object plan
//! ([`Pipeline::plan_with`]'s grasps, rank-order loop and choice of the arm) in
//! the world as it is at that point of the sequence; every arm starts each task
//! from home, and the arm that moved the object goes back there after its
//! retreat (the plan's `return` phase, planned with the object at its goal).
//!
//! The order: a task whose goal lies on an object not yet moved waits for that
//! object; among the tasks free to go, the greedy order takes the one whose
//! placement leaves the most grasps feasible for the tasks after it (of each
//! task's first `max_grasps_tried` grasps, those with a collision-free IK
//! solution at both ends with the placed objects in the world). When a step of
//! an order fails, the other orders are tried, nearest the greedy one first
//! (up to [`MAX_ORDERS_TRIED`]); the written order is reported too (its steps
//! that no order planned are shown, where they can be, from the other orders'
//! plans and grasps, [`OrderOutcome::reused`]), and each failed order is
//! reported with the task that failed and the objects that blocked it.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rayon::prelude::*;

use crate::error::GoalBlocker;
use crate::kinematics::{CollisionWorld, Geometry, IkMemo, Obstacle};
use crate::motion::{clearance_of_fit, object_geometry, object_shapes};
use crate::pipeline::{
    check_table, object_name, FittedObject, Plan, PlanOptions, SceneSurvey, TaskMemo,
};
use crate::scene::TaskObject;
use crate::sq_fit::{self, cloud::Selector, fit::FitStats, objects::Quality, Superquadric};
use crate::{Error, Pipeline};

/// The most orders of the tasks planned before giving up (all 24 of four tasks).
pub const MAX_ORDERS_TRIED: usize = 24;

/// What is wrong with a scene's tasks, found before any planning, or why no
/// order of them planned.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// The scene has no `[[tasks]]`.
    #[error("the scene names no [[tasks]]: give one [[tasks]] entry per object to move (id, near or size_rank, and a goal)")]
    NoTasks,
    /// A task's `id` or `near` names no object of the cloud.
    #[error("tasks[{task}]: {source}")]
    Choice {
        /// The task (index in the scene's `[[tasks]]`).
        task: usize,
        /// The survey's error (it names the ids there are).
        #[source]
        source: sq_fit::Error,
    },
    /// A task names its object by none or several of `id`, `near`,
    /// `size_rank` (a scene file with it is refused on load).
    #[error("tasks[{task}] must name its object by exactly one of id, near, size_rank")]
    NoChoice {
        /// The task.
        task: usize,
    },
    /// A task's `size_rank` is beyond the objects within range.
    #[error("tasks[{task}]: size_rank = {rank}, but the cloud holds {count} objects within range (ranks 0..{count}; ids {ids:?})")]
    NoSuchRank {
        /// The task.
        task: usize,
        /// The rank asked for.
        rank: usize,
        /// The objects within range.
        count: usize,
        /// Their ids, largest first.
        ids: Vec<usize>,
    },
    /// Two tasks move the same object.
    #[error("tasks[{first}] and tasks[{second}] both move object {id}: one task per object")]
    SameObject {
        /// The first task naming it.
        first: usize,
        /// The second.
        second: usize,
        /// The object.
        id: usize,
    },
    /// A task's object cannot be fitted.
    #[error("tasks[{task}]: object {id}: {source}")]
    Fit {
        /// The task.
        task: usize,
        /// Its object.
        id: usize,
        /// Why.
        #[source]
        source: sq_fit::Error,
    },
    /// Two goals overlap: no order places both.
    #[error("the goal of tasks[{task}] (object {id} at [{:.3}, {:.3}, {:.3}]) is inside the goal of tasks[{other}] (object {other_id}): no order places both", goal[0], goal[1], goal[2])]
    GoalsOverlap {
        /// The later task.
        task: usize,
        /// Its object.
        id: usize,
        /// Its goal's centre (world).
        goal: [f64; 3],
        /// The earlier task whose goal it overlaps.
        other: usize,
        /// That task's object.
        other_id: usize,
    },
    /// A goal is inside something no task moves (an obstacle, the table, an
    /// object of the cloud that stays).
    #[error("the goal of tasks[{task}] (object {id} at [{:.3}, {:.3}, {:.3}]) is inside {blocker}, which no task moves", goal[0], goal[1], goal[2])]
    GoalBlocked {
        /// The task.
        task: usize,
        /// Its object.
        id: usize,
        /// Its goal's centre (world).
        goal: [f64; 3],
        /// What it would be inside of.
        blocker: GoalBlocker,
    },
    /// The goals lie on each other's objects in a cycle: every order places
    /// an object where another still stands.
    #[error("no order frees the goals: {}", cycle_text(.0))]
    Deadlock(Vec<(usize, usize, usize)>),
    /// Every order tried failed at some task.
    #[error("no order of the {tasks} tasks plans ({} tried): {}", orders.len(), orders.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))]
    NoOrder {
        /// The number of tasks.
        tasks: usize,
        /// Each order tried and why it failed.
        orders: Vec<OrderOutcome>,
        /// What the sequence saw and fitted, for a picture of why.
        seen: Box<SequenceSeen>,
    },
}

/// What a sequence saw before it planned: the cloud, every object fitted and
/// every task's goal, so that a sequence that does not plan can still be
/// drawn and recorded ([`SequenceError::NoOrder`]).
#[derive(Clone, Debug)]
pub struct SequenceSeen {
    /// The cloud's points (world frame, finite).
    pub cloud: Vec<Point3<f64>>,
    /// Every object of the cloud, by id.
    pub objects: Vec<SequenceObject>,
    /// Each task's goal pose (world), by task.
    pub goals: Vec<Isometry3<f64>>,
    /// The tasks' objects, by task.
    pub task_objects: Vec<usize>,
    /// The table, if the scene has one.
    pub table: Option<crate::scene::BoxSpec>,
}

fn cycle_text(edges: &[(usize, usize, usize)]) -> String {
    edges
        .iter()
        .map(|(t, id, k)| format!("the goal of tasks[{t}] lies on object {id} of tasks[{k}]"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a task of an order could not be planned.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFailure {
    /// The task (index in `[[tasks]]`).
    pub task: usize,
    /// Its object.
    pub object: usize,
    /// The step of the order it failed at (0 = first).
    pub step: usize,
    /// What failed, in words.
    pub reason: String,
    /// The other objects named in the failure (by id): where the hand or arm
    /// hit them, or on whose start the goal lies.
    pub blocked_by: Vec<usize>,
    /// The objects already placed at their goals when it failed.
    pub placed: Vec<usize>,
}

impl std::fmt::Display for StepFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "tasks[{}] (object {}) failed at step {} with objects {:?} placed",
            self.task, self.object, self.step, self.placed
        )?;
        if !self.blocked_by.is_empty() {
            write!(f, ", blocked by objects {:?}", self.blocked_by)?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// An order of the tasks and how it went.
#[derive(Clone, Debug, PartialEq)]
pub struct OrderOutcome {
    /// The tasks in the order planned (indices in `[[tasks]]`).
    pub order: Vec<usize>,
    /// `None` if every task planned; else the first that failed.
    pub failure: Option<StepFailure>,
    /// The steps (positions in `order`) shown to plan from what other orders
    /// found, without ranking their grasps again in this order's world: by a
    /// plan of the same task from another order's world, checked sample by
    /// sample in this one and found free ([`crate::motion::recheck`]), or by a
    /// plan made here from the grasps ranked with nothing placed. Only the
    /// written order, which is reported and not kept, is shown this way.
    pub reused: Vec<usize>,
}

impl OrderOutcome {
    /// Whether every task of the order planned.
    pub fn planned(&self) -> bool {
        self.failure.is_none()
    }
}

impl std::fmt::Display for OrderOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.failure {
            None => write!(f, "order {:?} plans", self.order)?,
            Some(e) => write!(f, "order {:?}: {e}", self.order)?,
        }
        if !self.reused.is_empty() {
            write!(
                f,
                " (steps {:?} shown from other orders' plans and grasps)",
                self.reused
            )?;
        }
        Ok(())
    }
}

/// How the order kept was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderChoice {
    /// The greedy order, which is also the written one.
    Written,
    /// The greedy order, not the written one.
    Greedy,
    /// Another order, after the greedy one failed.
    Alternative,
}

impl OrderChoice {
    /// The name reports use.
    pub fn name(self) -> &'static str {
        match self {
            OrderChoice::Written => "written",
            OrderChoice::Greedy => "greedy",
            OrderChoice::Alternative => "alternative",
        }
    }
}

/// One object of the cloud as the sequence sees it.
#[derive(Clone, Debug)]
pub struct SequenceObject {
    /// Its id (as `goalgrasp objects` lists them).
    pub id: usize,
    /// The task that moves it, if any.
    pub task: Option<usize>,
    /// Its fitted superquadric (world frame at its start); `None` if the fit
    /// was refused and it stands as the hull of its points.
    pub superquadric: Option<Superquadric>,
    /// Its collision hull at its start (world frame).
    pub hull: Vec<Point3<f64>>,
}

/// One task of the order kept, planned.
#[derive(Clone, Debug)]
pub struct SequenceStep {
    /// The task (index in `[[tasks]]`).
    pub task: usize,
    /// Its plan, in the world as it was at this step (its `object.clutter`
    /// are the other objects' hulls where they stood then).
    pub plan: Plan,
    /// Of the later tasks' first grasps, how many stayed feasible once this
    /// object was placed (the greedy order's count).
    pub feasible_after: usize,
}

/// Wall-clock time of a sequence.
#[derive(Clone, Copy, Debug, Default)]
pub struct SequenceTimings {
    /// Survey and every object's fit.
    pub fit: Duration,
    /// The first grasps of every task and the greedy order.
    pub ordering: Duration,
    /// Every step of every order planned (the written one too).
    pub planning: Duration,
    /// Everything.
    pub total: Duration,
}

/// The result of [`Pipeline::plan_sequence`].
#[derive(Clone, Debug)]
pub struct SequencePlan {
    /// Every object of the cloud, by id.
    pub objects: Vec<SequenceObject>,
    /// The tasks' objects, by task.
    pub task_objects: Vec<usize>,
    /// The order kept (indices in `[[tasks]]`).
    pub order: Vec<usize>,
    /// How it was found.
    pub choice: OrderChoice,
    /// Its steps, in order.
    pub steps: Vec<SequenceStep>,
    /// The greedy order.
    pub greedy: Vec<usize>,
    /// The written order's outcome.
    pub written: OrderOutcome,
    /// The orders tried before the one kept, and why each failed.
    pub rejected: Vec<OrderOutcome>,
    /// Timings.
    pub timings: SequenceTimings,
}

impl SequencePlan {
    /// When each step starts on the sequence's one clock (s): the steps one
    /// after the other, each from home back to home.
    pub fn step_starts(&self) -> Vec<f64> {
        self.steps
            .iter()
            .scan(0.0, |t, st| {
                let start = *t;
                *t += st.plan.paths().map_or(0.0, |p| p.trajectory.duration());
                Some(start)
            })
            .collect()
    }

    /// The whole motion's duration (s): every step's, one after the other.
    pub fn duration(&self) -> f64 {
        self.steps
            .iter()
            .filter_map(|st| st.plan.paths())
            .map(|p| p.trajectory.duration())
            .sum()
    }

    /// Why this order, in one sentence.
    pub fn reason(&self) -> String {
        let written = match &self.written.failure {
            None => "the written order plans too".to_string(),
            Some(f) => format!("the written order fails: {f}"),
        };
        match self.choice {
            OrderChoice::Written => {
                "the written order, which is also the greedy order by grasps left feasible for the later tasks".into()
            }
            OrderChoice::Greedy => format!(
                "the greedy order by grasps left feasible for the later tasks; {written}"
            ),
            OrderChoice::Alternative => format!(
                "the greedy order {:?} failed ({}); this is the nearest order that plans; {written}",
                self.greedy,
                self.rejected
                    .first()
                    .and_then(|o| o.failure.as_ref())
                    .map_or_else(String::new, ToString::to_string)
            ),
        }
    }
}

/// A fitted object of the cloud.
struct Fitted {
    sq: Superquadric,
    stats: FitStats,
    /// The points seen on the object, in its frame (a task's object; empty
    /// for clutter).
    seen: grasp_gen::seen::SeenSurface,
    quality: Quality,
    near_distance: Option<f64>,
}

/// Where every object stands: its hull at the start and, for a task's
/// object, at its goal.
struct Layout {
    ids: Vec<usize>,
    start_hulls: Vec<Vec<Point3<f64>>>,
    /// By task: the hull at the goal (world frame).
    goal_hulls: Vec<Vec<Point3<f64>>>,
    /// By task: its index in `ids`.
    of_task: Vec<usize>,
}

impl Layout {
    /// The obstacles of the world of task `t` with the tasks of `placed` done:
    /// every object but `t`'s (if any), the placed ones at their goals.
    fn obstacles(&self, t: Option<usize>, placed: u32) -> Vec<(usize, Vec<Point3<f64>>)> {
        let moving = t.map(|t| self.of_task[t]);
        self.ids
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != moving)
            .map(|(i, &id)| {
                let done = self
                    .of_task
                    .iter()
                    .position(|&j| j == i)
                    .filter(|u| placed & (1 << u) != 0);
                let hull = match done {
                    Some(u) => self.goal_hulls[u].clone(),
                    None => self.start_hulls[i].clone(),
                };
                (id, hull)
            })
            .collect()
    }
}

/// The object names of `text` among `ids` (`object3`, not `object31`).
fn objects_named(text: &str, ids: impl IntoIterator<Item = usize>) -> Vec<usize> {
    ids.into_iter()
        .filter(|&id| {
            let name = object_name(id);
            text.match_indices(&name).any(|(at, _)| {
                !text[at + name.len()..]
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit())
            })
        })
        .collect()
}

/// Every order of `n` tasks, `first` leading, the rest by how many pairs of
/// tasks they swap from it (fewest first), ties lexicographic.
fn orders_from(first: &[usize]) -> Vec<Vec<usize>> {
    let n = first.len();
    let rank: Vec<usize> = {
        let mut r = vec![0; n];
        for (i, &t) in first.iter().enumerate() {
            r[t] = i;
        }
        r
    };
    let mut all = Vec::new();
    let mut cur: Vec<usize> = (0..n).collect();
    permute(&mut cur, 0, &mut all);
    let swaps = |o: &Vec<usize>| {
        let mut s = 0;
        for a in 0..n {
            for b in a + 1..n {
                s += usize::from(rank[o[a]] > rank[o[b]]);
            }
        }
        s
    };
    all.sort_by(|a, b| swaps(a).cmp(&swaps(b)).then(a.cmp(b)));
    all
}

fn permute(cur: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k == cur.len() {
        out.push(cur.clone());
        return;
    }
    for i in k..cur.len() {
        cur.swap(k, i);
        permute(cur, k + 1, out);
        cur.swap(k, i);
    }
}

/// The hull of `sq` (its collision geometry, [`object_geometry`]) at `pose`.
fn hull_at(sq: &Superquadric, pose: &Isometry3<f64>) -> Vec<Point3<f64>> {
    match object_geometry(sq) {
        Geometry::Convex { points } => points.iter().map(|p| pose * p).collect(),
        _ => Vec::new(),
    }
}

fn mask_of(tasks: &[usize]) -> u32 {
    tasks.iter().fold(0, |m, t| m | (1 << t))
}

impl Pipeline {
    /// Plans the scene's `[[tasks]]` on a cloud in the scene's cloud frame: every
    /// object fitted, the tasks' objects resolved and their goals checked, an
    /// order chosen (see the [module](crate::sequence)) and each task planned in
    /// the world as the earlier ones left it.
    ///
    /// # Errors
    /// [`SequenceError`] (in [`Error::Sequence`]) before any planning for no
    /// tasks, an object no task's choice finds, two tasks on one object, a goal
    /// inside another task's goal or inside what no task moves, goals lying on
    /// each other's objects in a cycle; [`SequenceError::NoOrder`] if no order
    /// tried plans. [`Error::Fit`] as [`Pipeline::survey`].
    pub fn plan_sequence(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
    ) -> Result<SequencePlan, Error> {
        let t0 = Instant::now();
        let spec = &self.scene().spec;
        if spec.tasks.is_empty() {
            return Err(SequenceError::NoTasks.into());
        }
        let sv = self.survey(cloud, po.image)?;
        if let Some(name) = &spec.table_from_cloud {
            // the table the cloud shows, in a pipeline of its own for this cloud
            let seg = &sv.survey.segmentation;
            let table =
                crate::scene::table_from_cloud(name, seg.table.as_ref(), &seg.table_points)?;
            let mut scene = self.scene().clone();
            scene.spec.table = Some(table);
            scene.spec.table_from_cloud = None;
            return Pipeline::new(scene)?.sequence_surveyed(sv, po, t0);
        }
        if let Some(t) = &spec.table {
            check_table(t, sv.survey.segmentation.table.as_ref())?;
        }
        self.sequence_surveyed(sv, po, t0)
    }

    /// The object id each task names, checked: each found, no object twice.
    fn task_ids(&self, sv: &SceneSurvey) -> Result<Vec<usize>, SequenceError> {
        let survey = &sv.survey;
        let mut ids: Vec<usize> = Vec::new();
        for (task, t) in self.scene().spec.tasks.iter().enumerate() {
            let choose = |sel| {
                survey
                    .choose(sel)
                    .map(|c| c.id)
                    .map_err(|source| SequenceError::Choice { task, source })
            };
            let id = match t.choice() {
                Some(TaskObject::Id(id)) => choose(Selector::Id(id))?,
                Some(TaskObject::Near(p)) => choose(Selector::NearestTo(Point3::from(p)))?,
                Some(TaskObject::SizeRank(rank)) => {
                    let within: Vec<usize> = survey
                        .objects
                        .iter()
                        .filter(|o| !o.flags.beyond_range)
                        .map(|o| o.id)
                        .collect();
                    *within.get(rank).ok_or(SequenceError::NoSuchRank {
                        task,
                        rank,
                        count: within.len(),
                        ids: within.clone(),
                    })?
                }
                // a scene built in code, not loaded (and checked) from a file
                None => return Err(SequenceError::NoChoice { task }),
            };
            if let Some(first) = ids.iter().position(|&i| i == id) {
                return Err(SequenceError::SameObject {
                    first,
                    second: task,
                    id,
                });
            }
            ids.push(id);
        }
        Ok(ids)
    }

    /// [`Pipeline::plan_sequence`] once the cloud is surveyed (at `t0`).
    fn sequence_surveyed(
        &self,
        sv: SceneSurvey,
        po: &PlanOptions,
        t0: Instant,
    ) -> Result<SequencePlan, Error> {
        let spec = &self.scene().spec;
        let tasks = &spec.tasks;
        let n = tasks.len();
        let task_objects = self.task_ids(&sv)?;
        // as Pipeline::grasps_surveyed: a cloud segmented elsewhere
        let segmented_elsewhere = spec.table.is_some() && sv.survey.segmentation.table.is_none();
        let mut options = sv.options.clone();
        options.silhouette_without_table &= !segmented_elsewhere;
        let fit_one = |id: usize| -> Result<(Fitted, sq_fit::Recovery), sq_fit::Error> {
            let mut o = options.clone();
            o.select = Selector::Id(id);
            let rec = sq_fit::recover_in(&sv.survey, sv.camera, &o, Instant::now())?;
            Ok((
                Fitted {
                    sq: rec.fit.superquadric,
                    stats: rec.fit.stats,
                    seen: grasp_gen::seen::SeenSurface::default(),
                    quality: rec.quality.clone(),
                    near_distance: rec.near_distance,
                },
                rec,
            ))
        };
        // the tasks' objects (their fit must succeed), then every other
        // cluster the first fit counts as clutter (its fit, or its points)
        let mut fitted: Vec<Fitted> = Vec::new();
        let mut clutter: Vec<(usize, Vec<Point3<f64>>)> = Vec::new();
        for (task, &id) in task_objects.iter().enumerate() {
            let (mut f, rec) =
                fit_one(id).map_err(|source| SequenceError::Fit { task, id, source })?;
            if let Some(TaskObject::Near(_)) = tasks[task].choice() {
                f.near_distance = sv
                    .survey
                    .choose(Selector::of(None, tasks[task].near))
                    .ok()
                    .and_then(|c| c.distance);
            }
            // a task's object only: a clutter's fit needs none
            f.seen = grasp_gen::seen::SeenSurface::from_frame(
                &rec.object_points,
                &rec.fit.superquadric.pose,
            );
            if task == 0 {
                clutter = rec
                    .other_ids
                    .iter()
                    .copied()
                    .zip(rec.other_clusters)
                    .filter(|(i, _)| !task_objects.contains(i))
                    .collect();
            }
            fitted.push(f);
        }
        let mut layout = Layout {
            ids: task_objects.clone(),
            start_hulls: fitted.iter().map(|f| hull_at(&f.sq, &f.sq.pose)).collect(),
            goal_hulls: Vec::new(),
            of_task: (0..n).collect(),
        };
        let mut objects: Vec<SequenceObject> = task_objects
            .iter()
            .zip(&fitted)
            .enumerate()
            .map(|(t, (&id, f))| SequenceObject {
                id,
                task: Some(t),
                superquadric: Some(f.sq),
                hull: layout.start_hulls[t].clone(),
            })
            .collect();
        for (id, points) in clutter {
            // a refused fit (cut by the border, not one whole object) keeps
            // the hull of what was seen
            let (sq, hull) = match fit_one(id) {
                Ok((f, _)) => (Some(f.sq), hull_at(&f.sq, &f.sq.pose)),
                Err(_) => (None, points),
            };
            layout.ids.push(id);
            layout.start_hulls.push(hull.clone());
            objects.push(SequenceObject {
                id,
                task: None,
                superquadric: sq,
                hull,
            });
        }
        objects.sort_by_key(|o| o.id);
        let goals: Vec<Isometry3<f64>> = tasks
            .iter()
            .zip(&fitted)
            .map(|(t, f)| {
                let start = f.sq.pose;
                Isometry3::from_parts(
                    Translation3::new(
                        t.goal.xy[0],
                        t.goal.xy[1],
                        t.goal.z.unwrap_or(start.translation.z),
                    ),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, t.goal.yaw) * start.rotation,
                )
            })
            .collect();
        layout.goal_hulls = fitted
            .iter()
            .zip(&goals)
            .map(|(f, g)| hull_at(&f.sq, g))
            .collect();
        let fit_time = t0.elapsed();
        let waits = self.check_goals(&layout, &fitted, &goals)?;
        let t1 = Instant::now();
        let survey = sv.survey.clone();
        let cloud: Vec<Point3<f64>> = sv
            .world_points
            .iter()
            .filter(|p| p.coords.iter().all(|c| c.is_finite()))
            .copied()
            .collect();
        // each object's geometry, clearance and what the planner keeps the
        // robot off, once per object (the same in every world an order leaves)
        type Body = (Geometry, f64, (Geometry, Geometry));
        let bodies: Vec<Body> = fitted
            .par_iter()
            .map(|f| {
                let local = Superquadric::new(Isometry3::identity(), f.sq.scale, f.sq.epsilon)?;
                let clearance = clearance_of_fit(f.stats.residual);
                Ok((
                    object_geometry(&local),
                    clearance,
                    object_shapes(&local, clearance)?,
                ))
            })
            .collect::<Result<_, Error>>()?;
        let fitted_object =
            |t: usize, placed: u32| -> Result<(FittedObject, Vec<CollisionWorld>), Error> {
                let f = &fitted[t];
                let (geometry, clearance, shapes) = &bodies[t];
                let around = layout.obstacles(Some(t), placed);
                let mut worlds = self.worlds_with(&around)?;
                worlds.shrink_to_fit();
                Ok((
                    FittedObject {
                        superquadric: f.sq,
                        fit: f.stats,
                        start: f.sq.pose,
                        goal: goals[t],
                        geometry: geometry.clone(),
                        clearance: *clearance,
                        shapes: shapes.clone(),
                        seen: f.seen.clone(),
                        cloud: cloud.clone(),
                        table: spec.table.clone(),
                        clutter: around.iter().map(|(_, h)| h.clone()).collect(),
                        clutter_ids: around.iter().map(|(id, _)| *id).collect(),
                        id: task_objects[t],
                        near_distance: f.near_distance,
                        objects: survey.objects.clone(),
                        quality: f.quality.clone(),
                    },
                    worlds,
                ))
            };
        // Each task's candidates are evaluated again in every world an order
        // leaves it (its start and goal stay, the objects around change), and
        // the IK of a grasp pose does not depend on the obstacles: each arm
        // remembers it per task, and the later evaluations check collisions only.
        // The candidates (generated, held against the seen points) are the
        // task's own in every world: made once.
        let memos: Vec<TaskMemo> = (0..n)
            .map(|_| TaskMemo {
                ik: self
                    .scene()
                    .arms
                    .iter()
                    .map(|_| Arc::new(IkMemo::new()))
                    .collect(),
                ..TaskMemo::default()
            })
            .collect();
        // every task's grasps with nothing placed: the greedy order's counts
        // (side by side: each evaluation is only partly parallel)
        let evaluated: Vec<Result<Option<crate::pipeline::Grasps>, Error>> = (0..n)
            .into_par_iter()
            .map(|t| {
                let (object, worlds) = fitted_object(t, 0)?;
                // a task with no grasps counts none; its step reports why
                Ok(self
                    .grasps_for_plan(object, survey.clone(), worlds, po, fit_time, &memos[t])
                    .ok())
            })
            .collect();
        let mut grasps: HashMap<usize, crate::pipeline::Grasps> = HashMap::new();
        for (t, g) in evaluated.into_iter().enumerate() {
            if let Some(g) = g? {
                grasps.insert(t, g);
            }
        }
        let mut placed_worlds = HashMap::new();
        let greedy = self.greedy_order(&layout, &grasps, &waits, &mut placed_worlds)?;
        let ordering = t1.elapsed();
        let t2 = Instant::now();
        // with nothing placed, the grasps the greedy order counted are planned
        // from; with objects placed, the grasps are ranked again in that world
        let step = |t: usize, placed: u32| {
            let pre = (placed == 0).then(|| grasps.get(&t).cloned()).flatten();
            self.plan_step(
                t,
                placed,
                &waits,
                &task_objects,
                &layout,
                pre,
                &fitted_object,
                &survey,
                po,
                fit_time,
                &memos[t],
            )
        };
        // Every task starts from home in the world its order leaves it, so the
        // greedy order's steps (the order usually kept) are planned side by
        // side; the planning of one arm, once the other stops, is sequential.
        let keys: Vec<(usize, u32)> = greedy
            .iter()
            .scan(0u32, |placed, &t| {
                let key = (t, *placed);
                *placed |= 1 << t;
                Some(key)
            })
            .collect();
        let ahead: Vec<Result<Plan, StepFailure>> = keys
            .par_iter()
            .map(|&(t, placed)| step(t, placed))
            .collect();
        let mut steps: HashMap<(usize, u32), Result<Plan, StepFailure>> =
            keys.into_iter().zip(ahead).collect();
        // `reuse`: a step no order planned yet is first shown to plan from
        // what other orders found, cheapest first: a plan of the same task
        // from another order's world, checked again in this one (in the order
        // of the placed sets, for the same answer every run); else a plan made
        // here from the grasps ranked with nothing placed. Only if neither
        // plans is it planned as a kept step would be, grasps ranked here.
        let run = |order: &[usize],
                   steps: &mut HashMap<(usize, u32), Result<Plan, StepFailure>>,
                   reuse: bool|
         -> OrderOutcome {
            let mut placed = 0u32;
            let mut reused = Vec::new();
            for (step_index, &t) in order.iter().enumerate() {
                let key = (t, placed);
                if reuse && !steps.contains_key(&key) && waits[t] & !placed == 0 {
                    let mut others: Vec<(u32, &Plan)> = steps
                        .iter()
                        .filter_map(|(&(u, p), r)| (u == t).then_some((p, r.as_ref().ok()?)))
                        .collect();
                    others.sort_by_key(|(p, _)| *p);
                    let worth = !others.is_empty() || placed != 0 && grasps.contains_key(&t);
                    if let Some((object, worlds)) =
                        worth.then(|| fitted_object(t, placed).ok()).flatten()
                    {
                        let shown = others
                            .iter()
                            .any(|(_, plan)| self.recheck_step(plan, &worlds, po).is_ok())
                            || placed != 0
                                && grasps.get(&t).is_some_and(|g| {
                                    let g = g.clone().among(object, worlds);
                                    self.plan_step_grasps(g, po, Instant::now()).is_ok()
                                });
                        if shown {
                            reused.push(step_index);
                            placed |= 1 << t;
                            continue;
                        }
                    }
                }
                let r = steps.entry(key).or_insert_with(|| step(t, placed));
                if let Err(f) = r {
                    let mut f = f.clone();
                    f.step = step_index;
                    return OrderOutcome {
                        order: order.to_vec(),
                        failure: Some(f),
                        reused,
                    };
                }
                placed |= 1 << t;
            }
            OrderOutcome {
                order: order.to_vec(),
                failure: None,
                reused,
            }
        };
        let mut rejected = Vec::new();
        let mut kept = None;
        let free = |o: &[usize]| {
            o.iter()
                .enumerate()
                .all(|(i, t)| waits[*t] & !mask_of(&o[..i]) == 0)
        };
        for order in orders_from(&greedy)
            .into_iter()
            .filter(|o| free(o))
            .take(MAX_ORDERS_TRIED)
        {
            let out = run(&order, &mut steps, false);
            if out.planned() {
                kept = Some(order);
                break;
            }
            rejected.push(out);
        }
        let written_order: Vec<usize> = (0..n).collect();
        // The written order is reported, not kept (unless it is the one
        // kept): its steps are shown by re-checking plans where they can be.
        let written = match rejected.iter().find(|o| o.order == written_order) {
            Some(o) => o.clone(),
            None => run(&written_order, &mut steps, true),
        };
        let planning = t2.elapsed();
        let Some(order) = kept else {
            return Err(SequenceError::NoOrder {
                tasks: n,
                orders: rejected,
                seen: Box::new(SequenceSeen {
                    cloud,
                    objects,
                    goals,
                    task_objects,
                    table: spec.table.clone(),
                }),
            }
            .into());
        };
        let choice = if order != greedy {
            OrderChoice::Alternative
        } else if order == written_order {
            OrderChoice::Written
        } else {
            OrderChoice::Greedy
        };
        let mut placed = 0u32;
        let mut out_steps = Vec::new();
        for &t in &order {
            let plan = steps
                .remove(&(t, placed))
                .and_then(Result::ok)
                .expect("the kept order planned every step");
            placed |= 1 << t;
            let feasible_after = (0..n)
                .filter(|j| placed & (1 << j) == 0)
                .map(|j| self.feasible(&layout, &grasps, j, placed, &mut placed_worlds))
                .sum();
            out_steps.push(SequenceStep {
                task: t,
                plan,
                feasible_after,
            });
        }
        Ok(SequencePlan {
            objects,
            task_objects,
            order,
            choice,
            steps: out_steps,
            greedy,
            written,
            rejected,
            timings: SequenceTimings {
                fit: fit_time,
                ordering,
                planning,
                total: t0.elapsed(),
            },
        })
    }

    /// Every arm's world with `around` (object id, world hull) added.
    fn worlds_with(
        &self,
        around: &[(usize, Vec<Point3<f64>>)],
    ) -> Result<Vec<CollisionWorld>, Error> {
        let obstacles: Vec<Obstacle> = around
            .iter()
            .map(|(id, h)| Obstacle {
                name: object_name(*id),
                pose: Isometry3::identity(),
                geometry: Geometry::Convex { points: h.clone() },
            })
            .collect();
        (0..self.scene().arms.len())
            .map(|k| {
                let mut w = self.world(k).expect("one world per arm").clone();
                w.add_obstacles(obstacles.iter().cloned())?;
                Ok(w)
            })
            .collect()
    }

    /// The goals checked before any planning: each free of the scene's
    /// obstacles, the table, the objects no task moves and the other goals.
    /// Returns, by task, the tasks (a bit mask) whose objects stand on its
    /// goal and must go first.
    fn check_goals(
        &self,
        layout: &Layout,
        fitted: &[Fitted],
        goals: &[Isometry3<f64>],
    ) -> Result<Vec<u32>, Error> {
        let n = goals.len();
        let base = self.world(0).expect("a pipeline has an arm");
        let goal_name = |t: usize| format!("goal of tasks[{t}]");
        let mut probe = base.clone();
        let scene_names: Vec<String> = base
            .obstacle_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        probe.add_obstacles(
            layout
                .ids
                .iter()
                .zip(&layout.start_hulls)
                .map(|(id, h)| Obstacle {
                    name: object_name(*id),
                    pose: Isometry3::identity(),
                    geometry: Geometry::Convex { points: h.clone() },
                })
                .chain(layout.goal_hulls.iter().enumerate().map(|(t, h)| Obstacle {
                    name: goal_name(t),
                    pose: Isometry3::identity(),
                    geometry: Geometry::Convex { points: h.clone() },
                })),
        )?;
        let mut waits = vec![0u32; n];
        for t in 0..n {
            let id = layout.ids[t];
            let sq = &fitted[t].sq;
            let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)?;
            let geometry = object_geometry(&local);
            let g = goals[t].translation.vector;
            let goal = [g.x, g.y, g.z];
            if let Some(blocker) = self.scene().goal_collision(base, &geometry, &goals[t])? {
                return Err(SequenceError::GoalBlocked {
                    task: t,
                    id,
                    goal,
                    blocker,
                }
                .into());
            }
            let mut ignore: Vec<String> = scene_names.clone();
            ignore.push(object_name(id));
            ignore.push(goal_name(t));
            loop {
                let names: Vec<&str> = ignore.iter().map(String::as_str).collect();
                let Some(hit) = probe.shape_hits_obstacle(&geometry, &goals[t], &names)? else {
                    break;
                };
                if let Some(u) = (0..n).find(|&u| goal_name(u) == hit) {
                    return Err(SequenceError::GoalsOverlap {
                        task: t.max(u),
                        id: layout.ids[t.max(u)],
                        goal: {
                            let g = goals[t.max(u)].translation.vector;
                            [g.x, g.y, g.z]
                        },
                        other: t.min(u),
                        other_id: layout.ids[t.min(u)],
                    }
                    .into());
                }
                match layout.ids.iter().position(|&i| object_name(i) == hit) {
                    Some(k) if k < n => waits[t] |= 1 << k,
                    _ => {
                        return Err(SequenceError::GoalBlocked {
                            task: t,
                            id,
                            goal,
                            blocker: GoalBlocker::Obstacle(hit),
                        }
                        .into())
                    }
                }
                ignore.push(hit);
            }
        }
        // a cycle of waits: no order frees the goals
        let mut done = 0u32;
        while done != (1 << n) - 1 {
            let Some(t) = (0..n).find(|&t| done & (1 << t) == 0 && waits[t] & !done == 0) else {
                let w = &waits;
                let edges = (0..n)
                    .filter(|&t| done & (1 << t) == 0)
                    .flat_map(|t| {
                        (0..n)
                            .filter(move |&k| w[t] & (1 << k) != 0)
                            .map(move |k| (t, layout.ids[k], k))
                    })
                    .collect();
                return Err(SequenceError::Deadlock(edges).into());
            };
            done |= 1 << t;
        }
        Ok(waits)
    }

    /// Of task `j`'s first `max_grasps_tried` grasps of each arm (ranked with
    /// nothing placed), those that keep a collision-free IK solution at the
    /// start and at the goal with the tasks of `placed` done.
    fn feasible(
        &self,
        layout: &Layout,
        grasps: &HashMap<usize, crate::pipeline::Grasps>,
        j: usize,
        placed: u32,
        placed_worlds: &mut HashMap<u32, Option<Vec<CollisionWorld>>>,
    ) -> usize {
        let Some(g) = grasps.get(&j) else {
            return 0;
        };
        let first = self.scene().spec.options.max_grasps_tried;
        // the worlds with the placed objects, built once per set placed
        let worlds = placed_worlds.entry(placed).or_insert_with(|| {
            let around: Vec<(usize, Vec<Point3<f64>>)> = (0..layout.of_task.len())
                .filter(|u| placed & (1 << u) != 0)
                .map(|u| (layout.ids[u], layout.goal_hulls[u].clone()))
                .collect();
            self.worlds_with(&around).ok()
        });
        let Some(worlds) = worlds else {
            return 0;
        };
        g.arms
            .iter()
            .zip(worlds.iter())
            .map(|((_, set), w)| {
                let mut d = w.data();
                let mut free = |qs: &[Vec<f64>]| qs.iter().any(|q| w.is_free(&mut d, q));
                set.grasps
                    .iter()
                    .take(first)
                    .filter(|g| free(&g.ik_start.solutions) && free(&g.ik_goal.solutions))
                    .count()
            })
            .sum()
    }

    /// The greedy order: of the tasks whose goal is free, those with a grasp
    /// feasible now first, and of them the one after whose placement the most
    /// grasps of the remaining tasks stay feasible, ties to the written order.
    fn greedy_order(
        &self,
        layout: &Layout,
        grasps: &HashMap<usize, crate::pipeline::Grasps>,
        waits: &[u32],
        placed_worlds: &mut HashMap<u32, Option<Vec<CollisionWorld>>>,
    ) -> Result<Vec<usize>, Error> {
        let n = waits.len();
        let mut placed = 0u32;
        let mut order = Vec::new();
        while order.len() < n {
            let best = (0..n)
                .filter(|&t| placed & (1 << t) == 0 && waits[t] & !placed == 0)
                .map(|t| {
                    // a task none of whose grasps is feasible now (its hand
                    // would hit an object still standing) waits for them
                    let own = self.feasible(layout, grasps, t, placed, placed_worlds) > 0;
                    let after = placed | (1 << t);
                    let left: usize = (0..n)
                        .filter(|j| after & (1 << j) == 0)
                        .map(|j| self.feasible(layout, grasps, j, after, placed_worlds))
                        .sum();
                    (t, own, left)
                })
                // feasible itself, then the most left; ties to the earlier task
                .max_by(|a, b| a.1.cmp(&b.1).then(a.2.cmp(&b.2)).then(b.0.cmp(&a.0)))
                .map(|(t, _, _)| t)
                .expect("check_goals leaves no cycle of waits");
            placed |= 1 << best;
            order.push(best);
        }
        Ok(order)
    }

    /// Task `t` planned with the tasks of `placed` done.
    #[allow(clippy::type_complexity)]
    fn plan_step(
        &self,
        t: usize,
        placed: u32,
        waits: &[u32],
        task_objects: &[usize],
        layout: &Layout,
        grasps: Option<crate::pipeline::Grasps>,
        fitted_object: &(dyn Fn(usize, u32) -> Result<(FittedObject, Vec<CollisionWorld>), Error>
              + Sync),
        survey: &sq_fit::objects::Survey,
        po: &PlanOptions,
        fit_time: Duration,
        memo: &TaskMemo,
    ) -> Result<Plan, StepFailure> {
        let n = task_objects.len();
        let placed_ids: Vec<usize> = (0..n)
            .filter(|u| placed & (1 << u) != 0)
            .map(|u| task_objects[u])
            .collect();
        let others: Vec<usize> = layout
            .ids
            .iter()
            .copied()
            .filter(|&i| i != task_objects[t])
            .collect();
        let fail = |reason: String, blocked_by: Vec<usize>| StepFailure {
            task: t,
            object: task_objects[t],
            step: 0,
            reason,
            blocked_by,
            placed: placed_ids.clone(),
        };
        let waiting = waits[t] & !placed;
        if waiting != 0 {
            let on: Vec<usize> = (0..n)
                .filter(|k| waiting & (1 << k) != 0)
                .map(|k| task_objects[k])
                .collect();
            return Err(fail(
                format!("its goal lies on objects {on:?}, not yet moved"),
                on,
            ));
        }
        let t0 = Instant::now();
        let g = match grasps {
            Some(g) => Ok(g),
            None => {
                let (object, worlds) =
                    fitted_object(t, placed).map_err(|e| fail(e.to_string(), Vec::new()))?;
                self.grasps_for_plan(object, survey.clone(), worlds, po, fit_time, memo)
            }
        };
        let planned = g.and_then(|g| self.plan_step_grasps(g, po, t0));
        planned.map_err(|f| {
            let mut text = f.error.to_string();
            for a in &f.arms {
                for name in a.grasps.rejected.obstacles_hit.keys() {
                    text.push(' ');
                    text.push_str(name);
                }
            }
            let by = objects_named(&text, others.iter().copied());
            fail(f.error.to_string(), by)
        })
    }
}

/// Three objects on the demo robot's table and three goals, as `goalgrasp
/// experiment sequence`, the tests and the bench plan them: the objects are
/// known superquadrics, seen by the scene's camera ([`VirtualCamera`]'s
/// Kinect model, seeded), and the tasks name them by `near` (their centres).
#[derive(Clone, Debug)]
pub struct Arrangement {
    /// Its name in reports.
    pub name: &'static str,
    /// What it tests, in words.
    pub what: &'static str,
    /// The objects (world frame, resting on the table).
    pub objects: Vec<Superquadric>,
    /// The tasks as written: (object index, goal x, y, yaw).
    pub tasks: Vec<(usize, [f64; 2], f64)>,
}

/// The demo table's top (m): `assets/scenes/demo.toml`'s table.
const DEMO_TOP: f64 = 0.75;

fn resting(x: f64, y: f64, yaw: f64, scale: [f64; 3], epsilon: [f64; 2]) -> Superquadric {
    Superquadric {
        pose: Isometry3::from_parts(
            Translation3::new(x, y, DEMO_TOP + scale[2]),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        ),
        scale: scale.into(),
        epsilon,
    }
}

/// The three objects of every arrangement: the demo's box on the right, a can
/// on the left, a narrower box at the far middle.
fn three_objects() -> Vec<Superquadric> {
    vec![
        resting(0.55, -0.3, 0.4, [0.03, 0.045, 0.08], [0.1, 0.1]),
        resting(0.55, 0.28, 0.0, [0.035, 0.035, 0.06], [0.1, 1.0]),
        resting(0.8, 0.02, 0.3, [0.03, 0.03, 0.07], [0.1, 0.1]),
    ]
}

/// The arrangements of `goalgrasp experiment sequence`: one whose written
/// order plans; one whose written order places an object on another that is
/// still to be moved; one whose first placement, beside an object still to be
/// moved, the hand cannot make (found by planning, not by the goals' check);
/// a chain of three; and one where two goals lie on each other's objects (no
/// order: refused before planning).
pub fn arrangements() -> Vec<Arrangement> {
    let o = three_objects;
    let start = |i: usize| {
        let t = o()[i].pose.translation.vector;
        [t.x, t.y]
    };
    vec![
        Arrangement {
            name: "independent",
            what: "three goals apart from every object: the written order plans",
            objects: o(),
            tasks: vec![
                (0, [0.6, -0.1], 0.6),
                (1, [0.6, 0.12], 0.0),
                (2, [0.45, 0.0], 0.0),
            ],
        },
        Arrangement {
            name: "goal-on-later-object",
            what:
                "the first task's goal is where the second task's can stands: the can must go first",
            objects: o(),
            tasks: vec![
                (0, start(1), 0.0),
                (1, [0.6, 0.05], 0.0),
                (2, [0.45, -0.12], 0.0),
            ],
        },
        Arrangement {
            name: "goal-beside-later-object",
            what: "the first goal is 1 cm beside the can, which the hand placing the box there would hit: the can must go first",
            objects: o(),
            tasks: vec![(0, [0.55, 0.183], 0.0), (2, [0.55, 0.377], 0.0), (1, [0.6, -0.05], 0.0)],
        },
        Arrangement {
            name: "chain",
            what: "each goal is on the next task's object: only the reverse order plans",
            objects: o(),
            tasks: vec![
                (0, start(1), 0.0),
                (1, start(2), 0.0),
                (2, [0.6, -0.05], 0.0),
            ],
        },
        Arrangement {
            name: "swap",
            what: "two objects swap places: no order frees either goal (refused before planning)",
            objects: o(),
            tasks: vec![
                (0, start(1), 0.0),
                (1, start(0), 0.0),
                (2, [0.6, -0.05], 0.0),
            ],
        },
    ]
}

impl Arrangement {
    /// `base` (the demo scene) with this arrangement's `[[tasks]]`.
    pub fn scene(&self, base: &crate::Scene) -> crate::Scene {
        let mut scene = base.clone();
        scene.spec.tasks = self
            .tasks
            .iter()
            .map(|&(i, xy, yaw)| {
                let c = self.objects[i].pose.translation.vector;
                crate::scene::TaskSpec {
                    id: None,
                    near: Some([c.x, c.y, c.z]),
                    size_rank: None,
                    goal: crate::scene::GoalSpec { xy, z: None, yaw },
                }
            })
            .collect();
        scene
    }

    /// The cloud the scene's camera sees (in the scene's cloud frame), with
    /// the sensor noise drawn from `seed`.
    pub fn cloud(&self, scene: &crate::Scene, seed: u64) -> Vec<Point3<f64>> {
        use crate::sq_fit::camera::{Scene as View, TableTop, VirtualCamera};
        let mut view = View::new();
        for o in &self.objects {
            view.add_superquadric(*o);
        }
        if let Some(t) = &scene.spec.table {
            view.add_table(TableTop {
                plane: crate::sq_fit::Plane {
                    normal: nalgebra::Unit::new_normalize(nalgebra::Vector3::z()),
                    offset: t.top(),
                },
                center: Point3::new(t.center[0], t.center[1], t.top()),
                half_extent: 0.4,
            });
        }
        let pose = scene.camera_pose();
        let cam = VirtualCamera::kinect(pose);
        let world = cam.render(&view, seed);
        match scene.spec.camera.cloud_frame {
            crate::scene::CloudFrame::Camera => {
                let inv = pose.inverse();
                world.iter().map(|p| inv * p).collect()
            }
            crate::scene::CloudFrame::World => world,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_start_from_the_given_one_and_cover_every_permutation() {
        let o = orders_from(&[2, 0, 1]);
        assert_eq!(o.len(), 6);
        assert_eq!(o[0], vec![2, 0, 1]);
        // one swap from it next
        assert!(o[1..3].iter().all(|x| x != &vec![1, 0, 2]));
        assert_eq!(o.last().unwrap(), &vec![1, 0, 2]);
        let mut sorted = o.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 6);
    }

    #[test]
    fn a_step_plan_rechecks_in_its_own_world_and_not_with_an_obstacle_on_its_path() {
        let base =
            crate::Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, std::path::Path::new("."))
                .unwrap();
        let a = arrangements()
            .into_iter()
            .find(|a| a.name == "independent")
            .unwrap();
        let scene = a.scene(&base);
        let cloud = a.cloud(&scene, 7);
        let p = Pipeline::new(scene).unwrap();
        let po = p.default_options();
        let s = p.plan_sequence(&cloud, &po).unwrap();
        // the written order is not the one kept; it plans, and the steps it
        // shares with no order planned are shown from the kept order's work
        assert_ne!(s.order, vec![0, 1, 2]);
        assert!(s.written.planned(), "{}", s.written);
        assert!(!s.written.reused.is_empty(), "{}", s.written);
        // a kept step's plan is free in the world it was planned in: the
        // other objects where they stood then
        let plan = &s.steps[1].plan;
        let around: Vec<(usize, Vec<Point3<f64>>)> = plan
            .object
            .clutter_ids
            .iter()
            .copied()
            .zip(plan.object.clutter.iter().cloned())
            .collect();
        let mut worlds = p.worlds_with(&around).unwrap();
        p.recheck_step(plan, &worlds, &po).unwrap();
        // a ball where the tool passes halfway through the transport is hit
        let k = plan.chosen;
        let transport = plan
            .paths()
            .unwrap()
            .trajectory
            .phase(crate::motion::Phase::Transport)
            .unwrap();
        let q = transport.trajectory.q_row(transport.trajectory.len() / 2);
        let model = worlds[k].model().clone();
        let tool = model.fk(&mut model.data(), q).unwrap();
        worlds[k]
            .add_obstacle(Obstacle {
                name: "in the way".into(),
                pose: Isometry3::from_parts(tool.translation, UnitQuaternion::identity()),
                geometry: Geometry::Sphere { radius: 0.03 },
            })
            .unwrap();
        let e = p.recheck_step(plan, &worlds, &po).unwrap_err();
        assert!(e.contains("in the way"), "{e}");
    }

    #[test]
    fn object_names_are_matched_whole() {
        assert_eq!(objects_named("left: hand vs object12", [1, 12]), vec![12]);
        assert_eq!(objects_named("object1 vs object3", [1, 2, 3]), vec![1, 3]);
    }
}
