//! The handover study (`goalgrasp experiment handover`): on the embedded
//! two-armed robot at a table widened to 2 m, the study's objects start at
//! the far right, where only the right arm reaches them, and go to the far
//! left, where only the left arm does. Per start–goal pair: can one arm do
//! it (every arm's grasps evaluated from the start to the goal and, if any
//! is kept, planned in rank order), does a handover plan, did its first
//! pair of grasps plan, how long did it take, and does the plan pass
//! [`recheck`] at a quarter of the planner's resolution against the object's
//! fine hull.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::{plan_handover, recheck, HandoverOptions, HandoverPlan, HandoverProblem};
use crate::grasp_gen::{self, moves::Task, Candidate, Context};
use crate::kinematics::CollisionWorld;
use crate::motion::{
    object_shapes, plan_pick_place, try_in_rank_order, PickPlaceProblem, MIN_CLEARANCE,
};
use crate::scene::{BoxSpec, Scene};
use crate::strategy::Validation;
use crate::study::StudyObject;
use crate::Error;

/// Options of the handover study.
#[derive(Clone, Debug)]
pub struct HandoverStudyOptions {
    /// The objects (the paper study's by default).
    pub objects: Vec<StudyObject>,
    /// Start positions (world x, y): the object rests there on the table, unrotated.
    pub starts: Vec<[f64; 2]>,
    /// Goal positions (world x, y).
    pub goals: Vec<[f64; 2]>,
    /// The table.
    pub table: BoxSpec,
    /// Seed of the samplers and the planner.
    pub seed: u64,
    /// The checks a grasp passes.
    pub validation: Validation,
    /// Grasps one arm tries in rank order before the pair counts as not
    /// feasible with one arm.
    pub max_grasps_tried: usize,
    /// Where handover poses are looked for.
    pub handover: HandoverOptions,
}

/// The x positions of the study's starts and goals along the table's depth (m).
pub const DEPTHS: [f64; 5] = [0.5, 0.575, 0.65, 0.725, 0.8];

/// How far right of the robot's middle the starts lie, and left the goals (m):
/// beyond the other arm's reach on the demo robot.
pub const SIDE: f64 = 0.75;

impl Default for HandoverStudyOptions {
    fn default() -> Self {
        Self {
            objects: crate::study::household_objects(),
            starts: DEPTHS.iter().map(|&x| [x, -SIDE]).collect(),
            goals: DEPTHS.iter().map(|&x| [x, SIDE]).collect(),
            table: BoxSpec {
                name: "table".into(),
                center: [0.7, 0.0, 0.725],
                size: [0.8, 2.0, 0.05],
                yaw: 0.0,
            },
            seed: 0,
            validation: Validation::Full,
            max_grasps_tried: 20,
            handover: HandoverOptions::default(),
        }
    }
}

/// What one start–goal pair gave.
#[derive(Clone, Debug)]
pub struct PairOutcome {
    /// Index into the objects.
    pub object: usize,
    /// The start (x, y).
    pub start: [f64; 2],
    /// The goal (x, y).
    pub goal: [f64; 2],
    /// Each arm's grasps kept from the start to the goal.
    pub one_arm_kept: Vec<usize>,
    /// Whether one arm alone planned it.
    pub one_arm_feasible: bool,
    /// The handover, if one was planned.
    pub handover: Option<HandoverPlan>,
    /// Why not, or why its re-check failed.
    pub error: Option<String>,
    /// Whether the plan passed the re-check.
    pub rechecked: bool,
    /// Time of the grasp generation and the handover search and planning.
    pub time: Duration,
}

/// The study, set up: the scene and each arm's world.
#[derive(Debug)]
pub struct HandoverStudy {
    scene: Scene,
    worlds: Vec<CollisionWorld>,
    options: HandoverStudyOptions,
}

impl HandoverStudy {
    /// The study on `scene` (its robot, hand and options) at the options'
    /// table.
    ///
    /// # Errors
    /// As [`Scene::arm_worlds`]; [`crate::error::StudySetupError::NoObjects`].
    pub fn new(mut scene: Scene, options: HandoverStudyOptions) -> Result<Self, Error> {
        if options.objects.is_empty() {
            return Err(crate::error::StudySetupError::NoObjects.into());
        }
        scene.spec.table = Some(options.table.clone());
        let worlds = scene.arm_worlds()?;
        Ok(Self {
            scene,
            worlds,
            options,
        })
    }

    /// The study on the embedded demo robot.
    ///
    /// # Errors
    /// As [`HandoverStudy::new`].
    pub fn demo(options: HandoverStudyOptions) -> Result<Self, Error> {
        let scene =
            Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, std::path::Path::new("."))?;
        Self::new(scene, options)
    }

    /// The options.
    pub fn options(&self) -> &HandoverStudyOptions {
        &self.options
    }

    /// The scene (with the study's table).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The object `object` resting upright at `xy`.
    pub fn resting(&self, object: usize, xy: [f64; 2]) -> Isometry3<f64> {
        let top = self.options.table.top();
        Isometry3::from_parts(
            Translation3::new(xy[0], xy[1], top + self.options.objects[object].scale.z),
            UnitQuaternion::identity(),
        )
    }

    /// Every pair of every object, object-major, then start, then goal.
    ///
    /// # Errors
    /// [`Error::Fit`] / [`Error::Grasp`] for an object that is no valid
    /// superquadric or whose grasps cannot be generated.
    pub fn run(&self, mut progress: impl FnMut(&PairOutcome)) -> Result<Vec<PairOutcome>, Error> {
        let mut out = Vec::new();
        for (k, object) in self.options.objects.iter().enumerate() {
            let sq = object.superquadric()?;
            let shapes = object_shapes(&sq, MIN_CLEARANCE)?;
            let tasks: Vec<Task> = self
                .scene
                .arms
                .iter()
                .map(|a| self.scene.task(a, shapes.clone(), self.options.seed))
                .collect();
            for &start in &self.options.starts {
                for &goal in &self.options.goals {
                    let o = self.pair(k, &sq, &tasks, start, goal)?;
                    progress(&o);
                    out.push(o);
                }
            }
        }
        Ok(out)
    }

    fn pair(
        &self,
        object: usize,
        sq: &crate::sq_fit::Superquadric,
        tasks: &[Task],
        start: [f64; 2],
        goal: [f64; 2],
    ) -> Result<PairOutcome, Error> {
        let so = &self.scene.spec.options;
        let (s, g) = (self.resting(object, start), self.resting(object, goal));
        let t0 = Instant::now();
        let candidates: Vec<Candidate> =
            grasp_gen::generate(&self.scene.hand, sq, &so.generate_options())?;
        let generated = t0.elapsed();
        let (one_arm_kept, one_arm_feasible) = self.one_arm(sq, tasks, &candidates, &s, &g)?;
        let p = HandoverProblem {
            scene: &self.scene,
            worlds: &self.worlds,
            tasks,
            candidates: &candidates,
            object: sq,
            start: s,
            goal: g,
            seed: self.options.seed,
            validation: self.options.validation,
        };
        let t1 = Instant::now();
        let planned = plan_handover(&p, &self.options.handover);
        let time = generated + t1.elapsed();
        let (handover, error, rechecked) = match planned {
            Ok(h) => {
                let fine = crate::birrt::PlannerOptions::default().resolution / 4.0;
                match recheck(&p, &h, fine, RECHECK_HULL) {
                    Ok(()) => (Some(h), None, true),
                    Err(e) => (Some(h), Some(format!("re-check: {e}")), false),
                }
            }
            Err(e) => (None, Some(e.to_string()), false),
        };
        Ok(PairOutcome {
            object,
            start,
            goal,
            one_arm_kept,
            one_arm_feasible,
            handover,
            error,
            rechecked,
            time,
        })
    }

    /// Each arm's grasps kept from `s` to `g`, and whether one of them plans
    /// (in rank order, up to the options' count).
    fn one_arm(
        &self,
        sq: &crate::sq_fit::Superquadric,
        tasks: &[Task],
        candidates: &[Candidate],
        s: &Isometry3<f64>,
        g: &Isometry3<f64>,
    ) -> Result<(Vec<usize>, bool), Error> {
        let so = &self.scene.spec.options;
        let mut kept = Vec::new();
        let mut feasible = false;
        for (k, (w, task)) in self.worlds.iter().zip(tasks).enumerate() {
            let eopts = so.eval_options(
                grasp_gen::Strategy::MgGoal,
                self.options.seed,
                self.options.validation,
                task,
            );
            let set = grasp_gen::evaluate(
                candidates,
                &self.scene.hand,
                sq,
                &Context {
                    start: w,
                    goal: w,
                    object_start: *s,
                    object_goal: *g,
                },
                &eopts,
            )?;
            kept.push(set.len());
            if feasible || set.is_empty() {
                continue;
            }
            let mopts = self
                .scene
                .motion_options(self.options.seed, so.planner_iterations);
            let home = &self.scene.arms[k].home;
            let attempt = try_in_rank_order(
                &set.grasps,
                self.options.max_grasps_tried,
                mopts.max_detour,
                |_, grasp| {
                    plan_pick_place(
                        &PickPlaceProblem::for_grasp(w, task, *s, *g, grasp, home),
                        &mopts,
                    )
                },
            );
            feasible = attempt.success.is_some();
        }
        Ok((kept, feasible))
    }
}

/// Points per axis of the object's hull in the study's re-check.
pub const RECHECK_HULL: usize = 48;

/// One line of the study's summary.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandoverSummary {
    /// Start–goal pairs.
    pub pairs: usize,
    /// Of them, those one arm alone planned.
    pub one_arm_feasible: usize,
    /// Those a handover planned that passed the re-check.
    pub handover_planned: usize,
    /// Those whose first pair of grasps tried planned (and passed the re-check).
    pub first_success: usize,
    /// Median time of the planned handovers (grasp generation, search,
    /// planning; no fit: the objects are known), ms.
    pub plan_time_ms: f64,
}

/// The summary of `outcomes` (of one object, or all).
pub fn summarize<'a>(outcomes: impl IntoIterator<Item = &'a PairOutcome>) -> HandoverSummary {
    let mut s = HandoverSummary::default();
    let mut times = Vec::new();
    for o in outcomes {
        s.pairs += 1;
        s.one_arm_feasible += usize::from(o.one_arm_feasible);
        if let (Some(h), true) = (&o.handover, o.rechecked) {
            s.handover_planned += 1;
            s.first_success += usize::from(h.first_success);
            times.push(o.time.as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    s.plan_time_ms = match times.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => times[n / 2],
        n => 0.5 * (times[n / 2 - 1] + times[n / 2]),
    };
    s
}
