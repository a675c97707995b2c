//! The paper's simulation study ("Experiments and Results", Tables I and II):
//! which ranking of the grasps makes the *first* grasp tried plan?
//!
//! The object is a known superquadric (as the paper's simulation uses known
//! object models; no cloud, no fit). Its goal is fixed at the table's middle;
//! its start runs over a 5 × 7 grid 0.1 m apart centred on the table (35
//! scenarios), and with [`StudyOptions::rotations`] the start is also yawed by
//! 0, π/4, …, 7π/4 (280 scenarios). Per scenario the grasps are generated and
//! evaluated once (per arm), then every [`Strategy::ALL`] entry ranks the same
//! grasps ([`grasp_gen::rank`]) and, for each of [`StudyOptions::runs`] planner
//! seeds, grasps are tried in rank order with the IK-BiRRT
//! ([`crate::motion::try_in_rank_order`], the pipeline's own loop) until one
//! plans. A trial records whether the top-ranked grasp planned (the paper's
//! *first success*), the rank of the first grasp that did, its planning time and
//! path steps.
//!
//! Arms: [`StudyOptions::arms`] names the arms used. With one arm (the default,
//! `right`, as the paper's unimanual evaluation) its grasps are ranked. With
//! several, every strategy ranks the *union* of all arms' grasps by its own score
//! (the arms are identical Pandas, so their `m_g` compare), and a grasp plans
//! with the arm it was evaluated for.
//!
//! Entry points: [`Study::new`], [`Study::scenarios`], [`Study::run`] (rayon over
//! scenarios), [`summarize`]. The CSV, the Markdown report and the plots are the
//! application's (`goalgrasp experiment paper`).
//!
//! Determinism: the IK sampler is seeded per candidate, the planner per
//! (scenario, run), the random ranking per (scenario, run); a scenario's result
//! does not depend on which other scenarios run or on the number of threads.
//! Plans are memoised per (grasp, run) inside a scenario: two strategies that try
//! the same grasp with the same seed share one (identical) planner call.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::error::{SceneError, StudySetupError};
use crate::grasp_gen::moves::Task;
use crate::grasp_gen::{self, Context, Hand, RankedGrasp};
use crate::kinematics::{pose_seed, CollisionWorld, Obstacle};
use crate::motion::{
    object_shapes, plan_pick_place, try_in_rank_order, CarryHold, MotionError, PickPlace,
    PickPlaceProblem, MIN_CLEARANCE,
};
use crate::scene::Scene;
use crate::sq_fit::Superquadric;
use crate::strategy::{Strategy, Validation};
use crate::Error;

/// A household object as a superquadric standing upright on the table.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyObject {
    /// Name (`--object NAME`).
    pub name: String,
    /// What it stands for.
    pub description: String,
    /// Semi-axes along the object's x, y, z (m); z is up.
    pub scale: Vector3<f64>,
    /// Shape exponents ε1 (along z), ε2 (around z).
    pub epsilon: [f64; 2],
}

impl StudyObject {
    /// The superquadric in its own frame (centre at the origin).
    ///
    /// # Errors
    /// [`Error::Fit`] for a degenerate shape.
    pub fn superquadric(&self) -> Result<Superquadric, Error> {
        Ok(Superquadric::new(
            Isometry3::identity(),
            self.scale,
            self.epsilon,
        )?)
    }
}

/// The objects of the study: a box, a can and an ovoid.
pub fn household_objects() -> Vec<StudyObject> {
    vec![
        StudyObject {
            name: "box".into(),
            description: "a 6 × 9 × 16 cm box (a small cereal or tea box), ε = (0.1, 0.1)".into(),
            scale: Vector3::new(0.03, 0.045, 0.08),
            epsilon: [0.1, 0.1],
        },
        StudyObject {
            name: "can".into(),
            description: "a 6.6 cm wide, 10 cm tall can, ε = (0.1, 1)".into(),
            scale: Vector3::new(0.033, 0.033, 0.05),
            epsilon: [0.1, 1.0],
        },
        StudyObject {
            name: "ovoid".into(),
            description: "a 7 × 7 × 10 cm ovoid (a lemon or an avocado), ε = (1, 1)".into(),
            scale: Vector3::new(0.035, 0.035, 0.05),
            epsilon: [1.0, 1.0],
        },
    ]
}

/// The grid of start positions.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Cells along the world x (away from the robot).
    pub nx: usize,
    /// Cells along the world y.
    pub ny: usize,
    /// Distance between neighbouring cells (m).
    pub spacing: f64,
    /// Centre of the grid in the world x, y (m).
    pub center: [f64; 2],
}

impl Default for Grid {
    fn default() -> Self {
        Self {
            nx: 5,
            ny: 7,
            spacing: 0.1,
            center: [0.7, 0.0],
        }
    }
}

impl Grid {
    /// The world x, y of cell (i, j), i along x, j along y.
    pub fn xy(&self, i: usize, j: usize) -> [f64; 2] {
        let off = |k: usize, n: usize| (k as f64 - (n as f64 - 1.0) * 0.5) * self.spacing;
        [
            self.center[0] + off(i, self.nx),
            self.center[1] + off(j, self.ny),
        ]
    }
}

/// Options of the study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Also yaw the start by 0, π/4, …, 7π/4 (experiment 2).
    pub rotations: bool,
    /// Planner seeds per scenario and strategy (the paper: 5).
    pub runs: usize,
    /// Base seed of the IK sampler, the planner and the random ranking.
    pub seed: u64,
    /// The objects.
    pub objects: Vec<StudyObject>,
    /// Names of the arms used (see the module doc).
    pub arms: Vec<String>,
    /// Start positions.
    pub grid: Grid,
    /// Goal position in the world x, y (the object rests on the table there, unrotated).
    pub goal_xy: [f64; 2],
    /// Grasps tried in rank order per trial before it counts as failed.
    pub max_grasps_tried: usize,
    /// A scenario where no trial planned is searched further, in m_g-at-goal order,
    /// with the first run's seed, up to this many grasps in all, before it counts
    /// as infeasible.
    pub feasibility_grasps: usize,
    /// IK-BiRRT iterations per phase.
    pub planner_iterations: usize,
    /// The checks a grasp passes before it is ranked.
    pub validation: Validation,
    /// With [`Validation::Full`]: also evaluate with [`Validation::Paper`] and plan,
    /// with the first run's seed, every grasp either keeps, to count how well
    /// the full validation predicts the planner ([`Audit`]).
    pub audit: bool,
}

impl Default for StudyOptions {
    fn default() -> Self {
        Self {
            rotations: false,
            runs: 5,
            seed: 0,
            objects: household_objects(),
            arms: vec!["right".into()],
            grid: Grid::default(),
            goal_xy: [0.7, 0.0],
            max_grasps_tried: 20,
            feasibility_grasps: 60,
            planner_iterations: 3000,
            validation: Validation::Full,
            audit: false,
        }
    }
}

/// One scenario: an object, a start pose and the goal.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Index in [`Study::scenarios`] (stable: `--scenario K`).
    pub index: usize,
    /// Index into [`StudyOptions::objects`].
    pub object: usize,
    /// Grid cell (i along x, j along y).
    pub cell: [usize; 2],
    /// Yaw step k (yaw = k·π/4).
    pub yaw_step: usize,
    /// Object frame at the start.
    pub object_start: Isometry3<f64>,
    /// Object frame at the goal.
    pub object_goal: Isometry3<f64>,
}

impl Scenario {
    /// The start yaw (rad).
    pub fn yaw(&self) -> f64 {
        self.yaw_step as f64 * std::f64::consts::FRAC_PI_4
    }
}

/// A grasp of one arm, evaluated at the start and the goal.
#[derive(Clone, Debug)]
pub struct ArmGrasp {
    /// Index into [`Study::arm_names`].
    pub arm: usize,
    /// The grasp.
    pub grasp: RankedGrasp,
}

/// One trial: a scenario, a strategy, a planner seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// Scenario index.
    pub scenario: usize,
    /// Object name.
    pub object: String,
    /// Grid cell.
    pub cell: [usize; 2],
    /// Start x, y (m).
    pub start_xy: [f64; 2],
    /// Yaw step (yaw = k·π/4).
    pub yaw_step: usize,
    /// The ranking.
    pub strategy: Strategy,
    /// Run index.
    pub run: usize,
    /// The planner's seed.
    pub seed: u64,
    /// Grasps kept (all arms).
    pub kept: usize,
    /// The top-ranked grasp planned (the paper's measure, which looks at no
    /// path: detour or not).
    pub first_success: bool,
    /// The top-ranked grasp planned with a tool path that does not go round
    /// ([`crate::motion::PickPlace::detour`] within the scene's
    /// `max_detour`), so the pipeline keeps it.
    pub first_straight: bool,
    /// Grasps that planned but were passed over, or kept for want of a better
    /// one, because their tool went round.
    pub detours: usize,
    /// Rank of the first grasp that planned (0 = the top one).
    pub success_rank: Option<usize>,
    /// Grasps tried.
    pub tried: usize,
    /// Arm of the grasp that planned.
    pub arm: Option<String>,
    /// Candidate index of the grasp that planned.
    pub grasp: Option<usize>,
    /// m_g at the goal of the grasp that planned.
    pub m_g_goal: Option<f64>,
    /// m_g at the start of the grasp that planned.
    pub m_g_start: Option<f64>,
    /// Approach axis (TCP z) in the world at the goal of the grasp that planned.
    pub approach_goal: Option<[f64; 3]>,
    /// Planning time of the grasp that planned (ms).
    pub plan_time_ms: Option<f64>,
    /// Path steps of the grasp that planned.
    pub path_steps: Option<usize>,
    /// Joint-space length of the grasp that planned (rad).
    pub path_length: Option<f64>,
    /// Why the top-ranked grasp failed (none kept: `no grasp`).
    pub first_failure: Option<String>,
}

/// What one scenario gave.
#[derive(Clone, Debug)]
pub struct ScenarioOutcome {
    /// The scenario.
    pub scenario: Scenario,
    /// Grasps kept per arm.
    pub kept: Vec<usize>,
    /// Some grasp planned (in a trial or in the feasibility search).
    pub feasible: bool,
    /// Grasps planned in the feasibility search (0 when a trial already succeeded).
    pub feasibility_tried: usize,
    /// Every trial, strategy-major.
    pub trials: Vec<Trial>,
    /// Generation + evaluation time (ms).
    pub eval_ms: f64,
    /// How the full validation's verdicts compare with the planner's ([`StudyOptions::audit`]).
    pub audit: Option<Audit>,
}

/// The full validation against the planner on one scenario: every grasp the
/// paper's validation keeps is planned with the first run's seed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Audit {
    /// Grasps the paper's validation keeps.
    pub paper_kept: usize,
    /// Of those, kept by the full validation too.
    pub full_kept: usize,
    /// Kept by the full validation, but the planner failed (false positives).
    pub kept_failed: usize,
    /// Rejected by the full validation, but the planner planned (false negatives).
    pub rejected_planned: usize,
}

impl std::ops::AddAssign for Audit {
    fn add_assign(&mut self, o: Self) {
        self.paper_kept += o.paper_kept;
        self.full_kept += o.full_kept;
        self.kept_failed += o.kept_failed;
        self.rejected_planned += o.rejected_planned;
    }
}

/// The study: the scene's robot and table, the hand, one collision world per arm.
#[derive(Clone, Debug)]
pub struct Study {
    scene: Scene,
    arms: Vec<usize>,
    worlds: Vec<CollisionWorld>,
    /// Each object's task per arm (`tasks[object][arm]`), built once: every
    /// plan of every scenario checks the same hull.
    tasks: Vec<Vec<Task>>,
    /// Each object's grasp candidates, generated once: every scenario of an
    /// object evaluates them, and its plans check their contacts' holding.
    candidates: Vec<Vec<grasp_gen::Candidate>>,
    options: StudyOptions,
}

impl Study {
    /// Prepares the study on a scene (its robot, table, hand and stage options).
    ///
    /// # Errors
    /// A [`StudySetupError`] for an unknown arm name, no table, no objects or zero
    /// runs; [`Error::Fit`] for an object that is no valid superquadric; the
    /// errors of [`Scene::arm_worlds`].
    pub fn new(scene: Scene, options: StudyOptions) -> Result<Self, Error> {
        if options.runs == 0 {
            return Err(StudySetupError::NoRuns.into());
        }
        if options.objects.is_empty() {
            return Err(StudySetupError::NoObjects.into());
        }
        if scene.spec.table.is_none() {
            return Err(StudySetupError::NoTable.into());
        }
        let mut arms = Vec::new();
        for name in &options.arms {
            let k = scene
                .arms
                .iter()
                .position(|a| &a.name == name)
                .ok_or_else(|| StudySetupError::UnknownArm {
                    name: name.clone(),
                    known: scene
                        .arms
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            arms.push(k);
        }
        if arms.is_empty() {
            return Err(StudySetupError::NoArms.into());
        }
        let all = scene.arm_worlds()?;
        let worlds = arms.iter().map(|&k| all[k].clone()).collect();
        // Known objects: no fit error, the smallest clearance.
        let tasks = options
            .objects
            .iter()
            .map(|o| {
                let shapes = object_shapes(&o.superquadric()?, MIN_CLEARANCE)?;
                Ok(arms
                    .iter()
                    .map(|&k| scene.task(&scene.arms[k], shapes.clone(), options.seed))
                    .collect())
            })
            .collect::<Result<_, Error>>()?;
        let so = &scene.spec.options;
        let candidates = options
            .objects
            .iter()
            .map(|o| {
                Ok(grasp_gen::generate(
                    &scene.hand,
                    &o.superquadric()?,
                    &so.generate_options(),
                )?)
            })
            .collect::<Result<_, Error>>()?;
        Ok(Self {
            scene,
            arms,
            worlds,
            tasks,
            candidates,
            options,
        })
    }

    /// The study on the embedded demo robot and table.
    ///
    /// # Errors
    /// As [`Study::new`].
    pub fn demo(options: StudyOptions) -> Result<Self, Error> {
        let scene = Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, Path::new("."))?;
        Self::new(scene, options)
    }

    /// The options.
    pub fn options(&self) -> &StudyOptions {
        &self.options
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Names of the arms used, in [`ArmGrasp::arm`] order.
    pub fn arm_names(&self) -> Vec<&str> {
        self.arms
            .iter()
            .map(|&k| self.scene.arms[k].name.as_str())
            .collect()
    }

    /// The collision world of arm `a` (an index into [`Study::arm_names`]).
    pub fn world(&self, a: usize) -> Option<&CollisionWorld> {
        self.worlds.get(a)
    }

    /// The hand.
    pub fn hand(&self) -> &Hand {
        &self.scene.hand
    }

    /// Adds an obstacle to every arm's world (constrained goals).
    ///
    /// # Errors
    /// [`Error::Kinematics`] for bad geometry.
    pub fn add_obstacle(&mut self, obstacle: Obstacle) -> Result<(), Error> {
        for w in &mut self.worlds {
            w.add_obstacle(obstacle.clone())?;
        }
        Ok(())
    }

    /// Height of the table top.
    pub fn table_top(&self) -> f64 {
        self.scene.spec.table.as_ref().map_or(0.0, |t| t.top())
    }

    /// The pose of an object resting upright on a surface at height `z` at x, y, yawed.
    pub fn resting(&self, object: usize, xy: [f64; 2], z: f64, yaw: f64) -> Isometry3<f64> {
        let c = self.options.objects[object].scale.z;
        Isometry3::from_parts(
            Translation3::new(xy[0], xy[1], z + c),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        )
    }

    /// Every scenario, object-major, then yaw step, then cell (i, then j).
    pub fn scenarios(&self) -> Vec<Scenario> {
        let o = &self.options;
        let yaws = if o.rotations { 8 } else { 1 };
        let top = self.table_top();
        let mut out = Vec::new();
        for object in 0..o.objects.len() {
            let goal = self.resting(object, o.goal_xy, top, 0.0);
            for yaw_step in 0..yaws {
                for i in 0..o.grid.nx {
                    for j in 0..o.grid.ny {
                        let yaw = yaw_step as f64 * std::f64::consts::FRAC_PI_4;
                        out.push(Scenario {
                            index: out.len(),
                            object,
                            cell: [i, j],
                            yaw_step,
                            object_start: self.resting(object, o.grid.xy(i, j), top, yaw),
                            object_goal: goal,
                        });
                    }
                }
            }
        }
        out
    }

    /// Generates the object's grasps and keeps, per arm, those executable at the
    /// start and the goal (one [`grasp_gen::evaluate`] per arm), in generation order.
    ///
    /// # Errors
    /// [`Error::Grasp`] / [`Error::Fit`] for a bad object or pose.
    pub fn evaluate(
        &self,
        object: usize,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
    ) -> Result<Vec<ArmGrasp>, Error> {
        self.evaluate_with(object, object_start, object_goal, self.options.validation)
    }

    /// As [`Study::evaluate`], with the given validation.
    ///
    /// # Errors
    /// As [`Study::evaluate`].
    pub fn evaluate_with(
        &self,
        object: usize,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
        validation: Validation,
    ) -> Result<Vec<ArmGrasp>, Error> {
        let sq = self.options.objects[object].superquadric()?;
        let so = &self.scene.spec.options;
        let hand = &self.scene.hand;
        let candidates = &self.candidates[object];
        crate::limits::check_ik_work(candidates.len(), so.grasp_spacing, so.ik_solutions)
            .map_err(SceneError::Limit)?;
        let mut out = Vec::new();
        for (a, w) in self.worlds.iter().enumerate() {
            let eopts = so.eval_options(
                grasp_gen::Strategy::Generated,
                self.options.seed,
                validation,
                &self.tasks[object][a],
            );
            let set = grasp_gen::evaluate(
                candidates,
                hand,
                &sq,
                &Context {
                    start: w,
                    goal: w,
                    object_start: *object_start,
                    object_goal: *object_goal,
                },
                &eopts,
            )?;
            out.extend(
                set.grasps
                    .into_iter()
                    .map(|grasp| ArmGrasp { arm: a, grasp }),
            );
        }
        Ok(out)
    }

    /// The order in which a strategy tries the grasps: indices into `grasps`.
    ///
    /// Ranks the union with [`grasp_gen::rank`] (ties and the random shuffle
    /// by candidate index, then arm).
    pub fn order(&self, grasps: &[ArmGrasp], strategy: grasp_gen::Strategy) -> Vec<usize> {
        let n = self.arms.len();
        let mut keyed: Vec<RankedGrasp> = grasps
            .iter()
            .map(|g| RankedGrasp {
                index: g.grasp.index * n + g.arm,
                ik_start: Default::default(),
                ik_goal: Default::default(),
                ..g.grasp.clone()
            })
            .collect();
        grasp_gen::rank(&mut keyed, strategy);
        let pos: BTreeMap<usize, usize> = grasps
            .iter()
            .enumerate()
            .map(|(p, g)| (g.grasp.index * n + g.arm, p))
            .collect();
        keyed.iter().map(|k| pos[&k.index]).collect()
    }

    /// Plans reach and transport for one grasp with a planner seed.
    ///
    /// # Errors
    /// Why the grasp does not plan.
    pub fn plan(
        &self,
        object: usize,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
        g: &ArmGrasp,
        seed: u64,
    ) -> Result<PickPlace, MotionError> {
        let arm = &self.scene.arms[self.arms[g.arm]];
        let mopts = self
            .scene
            .motion_options(seed, self.options.planner_iterations);
        // the pipeline's holding check along the timed motion
        let hold = self
            .scene
            .spec
            .options
            .hold_options(&self.scene.hand)
            .map(|h| {
                let sq = self.options.objects[object]
                    .superquadric()
                    .map_err(|e| MotionError::Holding(e.to_string()))?;
                CarryHold::of(
                    &self.candidates[object],
                    &sq,
                    &g.grasp,
                    &self.scene.hand,
                    &h,
                )
            })
            .transpose()?;
        let mut problem = PickPlaceProblem::for_grasp(
            &self.worlds[g.arm],
            &self.tasks[object][g.arm],
            *object_start,
            *object_goal,
            &g.grasp,
            &arm.home,
        );
        problem.hold = hold.as_ref();
        plan_pick_place(&problem, &mopts)
    }

    /// The planner seed of run `run` of scenario `scenario`.
    pub fn planner_seed(&self, scenario: usize, run: usize) -> u64 {
        pose_seed(self.options.seed.wrapping_add(run as u64), scenario)
    }

    /// Runs every strategy and run of one scenario.
    ///
    /// # Errors
    /// As [`Study::evaluate`].
    pub fn run_scenario(&self, sc: &Scenario) -> Result<ScenarioOutcome, Error> {
        let t0 = std::time::Instant::now();
        let grasps = self.evaluate(sc.object, &sc.object_start, &sc.object_goal)?;
        let eval_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut kept = vec![0; self.arms.len()];
        for g in &grasps {
            kept[g.arm] += 1;
        }
        let names = self.arm_names();
        let object = &self.options.objects[sc.object];
        let o = &self.options;
        // (grasp position, run) → plan result
        let mut memo: BTreeMap<(usize, usize), Result<PickPlace, MotionError>> = BTreeMap::new();
        let mut trials = Vec::new();
        let max_detour = self.scene.spec.options.max_detour;
        let mut plan_memo = |p: usize, run: usize| {
            memo.entry((p, run))
                .or_insert_with(|| {
                    self.plan(
                        sc.object,
                        &sc.object_start,
                        &sc.object_goal,
                        &grasps[p],
                        self.planner_seed(sc.index, run),
                    )
                })
                .clone()
        };
        for strategy in Strategy::ALL {
            for run in 0..o.runs {
                let rseed = pose_seed(o.seed ^ 0x0052_414e_444f_4d00, sc.index * 1024 + run);
                let order = self.order(&grasps, strategy.ranking(rseed));
                let attempt = try_in_rank_order(
                    order.iter().copied(),
                    o.max_grasps_tried,
                    max_detour,
                    |_, p| plan_memo(p, run),
                );
                let mut trial = Trial {
                    scenario: sc.index,
                    object: object.name.clone(),
                    cell: sc.cell,
                    start_xy: [sc.object_start.translation.x, sc.object_start.translation.y],
                    yaw_step: sc.yaw_step,
                    strategy,
                    run,
                    seed: self.planner_seed(sc.index, run),
                    kept: grasps.len(),
                    first_success: attempt.first_planned() == Some(0),
                    first_straight: false,
                    detours: attempt.detours.len(),
                    success_rank: None,
                    tried: attempt.tried(),
                    arm: None,
                    grasp: None,
                    m_g_goal: None,
                    m_g_start: None,
                    approach_goal: None,
                    plan_time_ms: None,
                    path_steps: None,
                    path_length: None,
                    first_failure: if grasps.is_empty() {
                        Some("no grasp".to_string())
                    } else {
                        attempt
                            .failures
                            .first()
                            .filter(|f| f.rank == 0)
                            .map(|f| f.error.to_string())
                    },
                };
                if let Some((rank, pp)) = &attempt.success {
                    let g = &grasps[order[*rank]];
                    let z = (sc.object_goal * g.grasp.object_to_tcp).rotation * Vector3::z();
                    trial.first_straight =
                        *rank == 0 && attempt.detours.first().is_none_or(|d| d.0 != 0);
                    trial.success_rank = Some(*rank);
                    trial.arm = Some(names[g.arm].to_string());
                    trial.grasp = Some(g.grasp.index);
                    trial.m_g_goal = Some(g.grasp.m_g_goal);
                    trial.m_g_start = Some(g.grasp.m_g_start);
                    trial.approach_goal = Some([z.x, z.y, z.z]);
                    trial.plan_time_ms = Some(pp.time.as_secs_f64() * 1e3);
                    trial.path_steps = Some(pp.steps);
                    trial.path_length = Some(pp.length);
                }
                trials.push(trial);
            }
        }
        let mut feasible = trials.iter().any(|t| t.success_rank.is_some());
        let mut feasibility_tried = 0;
        if !feasible {
            let search = try_in_rank_order(
                self.order(&grasps, grasp_gen::Strategy::MgGoal),
                o.feasibility_grasps,
                f64::INFINITY,
                |_, p| plan_memo(p, 0),
            );
            feasibility_tried = search.tried();
            feasible = search.success.is_some();
        }
        let audit = if o.audit && o.validation == Validation::Full {
            let paper = self.evaluate_with(
                sc.object,
                &sc.object_start,
                &sc.object_goal,
                Validation::Paper,
            )?;
            let kept: std::collections::BTreeSet<(usize, usize)> =
                grasps.iter().map(|g| (g.arm, g.grasp.index)).collect();
            let mut a = Audit {
                paper_kept: paper.len(),
                ..Audit::default()
            };
            a.full_kept = grasps.len();
            for p in 0..grasps.len() {
                a.kept_failed += usize::from(plan_memo(p, 0).is_err());
            }
            for g in paper
                .iter()
                .filter(|g| !kept.contains(&(g.arm, g.grasp.index)))
            {
                let planned = self
                    .plan(
                        sc.object,
                        &sc.object_start,
                        &sc.object_goal,
                        g,
                        self.planner_seed(sc.index, 0),
                    )
                    .is_ok();
                a.rejected_planned += usize::from(planned);
            }
            Some(a)
        } else {
            None
        };
        Ok(ScenarioOutcome {
            scenario: sc.clone(),
            kept,
            feasible,
            feasibility_tried,
            trials,
            eval_ms,
            audit,
        })
    }

    /// Runs scenarios in parallel (rayon, in the current pool), in their order;
    /// `progress` is called once per finished scenario.
    ///
    /// # Errors
    /// The first scenario's error.
    pub fn run(
        &self,
        scenarios: &[Scenario],
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<ScenarioOutcome>, Error> {
        scenarios
            .par_iter()
            .map(|sc| {
                let r = self.run_scenario(sc);
                progress();
                r
            })
            .collect()
    }
}

/// One strategy's figures over a set of scenarios.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct StrategySummary {
    /// Scenarios.
    pub scenarios: usize,
    /// Scenarios where some grasp planned.
    pub feasible: usize,
    /// Scenarios whose top-ranked grasp planned (detour or not), mean over runs.
    pub first_success: f64,
    /// Scenarios whose top-ranked grasp planned without its tool going round,
    /// so the pipeline kept it, mean over runs.
    pub first_straight: f64,
    /// Plans passed over (or kept for want of a better one) because their tool
    /// went round, per run.
    pub detours: f64,
    /// Scenarios where some grasp within the tried ones planned, mean over runs.
    pub any_success: f64,
    /// Mean rank of the first grasp that planned (0 = top), over successful trials.
    pub success_rank: f64,
    /// Mean planning time of the grasps that planned (ms).
    pub plan_time_ms: f64,
    /// Median planning time of the grasps that planned (ms).
    pub plan_time_median_ms: f64,
    /// Mean path steps of the grasps that planned.
    pub path_steps: f64,
    /// Runs.
    pub runs: usize,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Per-strategy figures over the given outcomes, by strategy.
pub fn summarize(outcomes: &[ScenarioOutcome]) -> BTreeMap<Strategy, StrategySummary> {
    let runs = outcomes
        .iter()
        .flat_map(|o| o.trials.iter().map(|t| t.run + 1))
        .max()
        .unwrap_or(0);
    Strategy::ALL
        .iter()
        .map(|&strategy| {
            let trials: Vec<&Trial> = outcomes
                .iter()
                .flat_map(|o| o.trials.iter())
                .filter(|t| t.strategy == strategy)
                .collect();
            let ok: Vec<&&Trial> = trials.iter().filter(|t| t.success_rank.is_some()).collect();
            let times: Vec<f64> = ok.iter().filter_map(|t| t.plan_time_ms).collect();
            let per_run = |f: &dyn Fn(&Trial) -> bool| {
                trials.iter().filter(|t| f(t)).count() as f64 / runs.max(1) as f64
            };
            let s = StrategySummary {
                scenarios: outcomes.len(),
                feasible: outcomes.iter().filter(|o| o.feasible).count(),
                first_success: per_run(&|t| t.first_success),
                first_straight: per_run(&|t| t.first_straight),
                detours: trials.iter().map(|t| t.detours).sum::<usize>() as f64
                    / runs.max(1) as f64,
                any_success: per_run(&|t| t.success_rank.is_some()),
                success_rank: mean(
                    &ok.iter()
                        .filter_map(|t| t.success_rank.map(|r| r as f64))
                        .collect::<Vec<_>>(),
                ),
                plan_time_ms: mean(&times),
                plan_time_median_ms: median(&times),
                path_steps: mean(
                    &ok.iter()
                        .filter_map(|t| t.path_steps.map(|s| s as f64))
                        .collect::<Vec<_>>(),
                ),
                runs,
            };
            (strategy, s)
        })
        .collect()
}
