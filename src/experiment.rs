//! The paper's simulation study ("Experiments and Results", Tables I and II):
//! which ranking of the grasps makes the *first* grasp tried plan?
//!
//! The object is a known superquadric (as the paper's simulation uses known
//! object models; no cloud, no fit). Its goal is fixed at the table's middle;
//! its start runs over a 5 × 7 grid 0.1 m apart centred on the table (35
//! scenarios), and with [`StudyOptions::rotations`] the start is also yawed by
//! 0, π/4, …, 7π/4 (280 scenarios). Per scenario the grasps are generated and
//! evaluated once (per arm), then every [`STRATEGIES`] entry ranks the same
//! grasps ([`grasp_gen::rank`]) and, for each of [`StudyOptions::runs`] planner
//! seeds, grasps are tried in rank order with the IK-BiRRT
//! ([`crate::motion::plan_pick_place`]) until one plans. A trial records whether
//! the top-ranked grasp planned (the paper's *first success*), the rank of the
//! first grasp that did, its planning time and path steps.
//!
//! Arms: [`StudyOptions::arms`] names the arms used. With one arm (the default,
//! `right`, as the paper's unimanual evaluation) its grasps are ranked. With
//! several, every strategy ranks the *union* of all arms' grasps by its own score
//! (the arms are identical Pandas, so their `m_g` compare), and a grasp plans
//! with the arm it was evaluated for.
//!
//! Entry points: [`Study::new`], [`Study::scenarios`], [`Study::run`] (rayon over
//! scenarios), [`summarize`], [`write_csv`], [`report_markdown`], [`write_plots`].
//!
//! Determinism: the IK sampler is seeded per candidate, the planner per
//! (scenario, run), the random ranking per (scenario, run); a scenario's result
//! does not depend on which other scenarios run or on the number of threads.
//! Plans are memoised per (grasp, run) inside a scenario: two strategies that try
//! the same grasp with the same seed share one (identical) planner call.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::grasp_gen::{self, Context, EvalOptions, GenerateOptions, Hand, RankedGrasp, Strategy};
use crate::kinematics::{pose_seed, CollisionWorld, Geometry, Obstacle};
use crate::motion::{plan_pick_place, MotionOptions, PickPlace};
use crate::scene::Scene;
use crate::sq_fit::Superquadric;
use crate::{Error, Pipeline};

/// The ranking strategies compared, by their CLI names, in table order.
pub const STRATEGIES: [&str; 5] = ["mg-start", "mg-goal", "mg-mean", "random", "generated"];

/// The strategy of a [`STRATEGIES`] name; `random` is seeded with `seed`.
pub fn strategy_of(name: &str, seed: u64) -> Option<Strategy> {
    Some(match name {
        "mg-start" => Strategy::MgStart,
        "mg-goal" => Strategy::MgGoal,
        "mg-mean" => Strategy::MgMean,
        "random" => Strategy::Random(seed),
        "generated" => Strategy::Generated,
        _ => return None,
    })
}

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
    /// Strategy name.
    pub strategy: &'static str,
    /// Run index.
    pub run: usize,
    /// The planner's seed.
    pub seed: u64,
    /// Grasps kept (all arms).
    pub kept: usize,
    /// The top-ranked grasp planned.
    pub first_success: bool,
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
}

/// The study: the scene's robot and table, the hand, one collision world per arm.
#[derive(Clone, Debug)]
pub struct Study {
    scene: Scene,
    hand: Hand,
    arms: Vec<usize>,
    worlds: Vec<CollisionWorld>,
    options: StudyOptions,
}

impl Study {
    /// Prepares the study on a scene (its robot, table, hand and stage options).
    ///
    /// # Errors
    /// [`Error::Scene`] for an unknown arm name, no table, no objects or zero runs;
    /// the errors of [`Pipeline::new`].
    pub fn new(scene: Scene, options: StudyOptions) -> Result<Self, Error> {
        if options.runs == 0 {
            return Err(Error::Scene("the study needs at least one run".into()));
        }
        if options.objects.is_empty() {
            return Err(Error::Scene("the study needs at least one object".into()));
        }
        if scene.spec.table.is_none() {
            return Err(Error::Scene("the study needs a table in the scene".into()));
        }
        let pipeline = Pipeline::new(scene.clone())?;
        let mut arms = Vec::new();
        let mut worlds = Vec::new();
        for name in &options.arms {
            let k = scene
                .arms
                .iter()
                .position(|a| &a.name == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = scene.arms.iter().map(|a| a.name.as_str()).collect();
                    Error::Scene(format!("no arm `{name}` (arms: {})", known.join(", ")))
                })?;
            arms.push(k);
            worlds.push(
                pipeline
                    .world(k)
                    .ok_or_else(|| Error::Scene(format!("no world for arm `{name}`")))?
                    .clone(),
            );
        }
        if arms.is_empty() {
            return Err(Error::Scene("the study needs at least one arm".into()));
        }
        let hand = Hand::from_toml_str(&scene.hand_toml)?;
        Ok(Self {
            scene,
            hand,
            arms,
            worlds,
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
        &self.hand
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
        let sq = self.options.objects[object].superquadric()?;
        let so = &self.scene.spec.options;
        let candidates = grasp_gen::generate(
            &self.hand,
            &sq,
            &GenerateOptions {
                spacing: so.grasp_spacing,
                tilt: so.tilt_deg.to_radians(),
                ..GenerateOptions::default()
            },
        )?;
        let mut eopts = EvalOptions {
            strategy: Strategy::Generated,
            seed: self.options.seed,
            ..EvalOptions::default()
        };
        eopts.sampler.solutions = so.ik_solutions.max(1);
        let mut out = Vec::new();
        for (a, w) in self.worlds.iter().enumerate() {
            let set = grasp_gen::evaluate(
                &candidates,
                &self.hand,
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
    pub fn order(&self, grasps: &[ArmGrasp], strategy: Strategy) -> Vec<usize> {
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
    /// The planner's reason, as text.
    pub fn plan(
        &self,
        object: usize,
        object_start: &Isometry3<f64>,
        object_goal: &Isometry3<f64>,
        g: &ArmGrasp,
        seed: u64,
    ) -> Result<PickPlace, String> {
        let sq = self.options.objects[object]
            .superquadric()
            .map_err(|e| e.to_string())?;
        let geometry = Geometry::Convex {
            points: sq.hull_points(12),
        };
        let arm = &self.scene.arms[self.arms[g.arm]];
        let so = &self.scene.spec.options;
        let mopts = MotionOptions {
            planner: birrt::PlannerOptions {
                seed,
                max_iterations: self.options.planner_iterations,
                ..MotionOptions::default().planner
            },
            pregrasp: so.pregrasp,
            lift: so.lift,
            touch_links: arm.touch_links.clone(),
            table: self.scene.spec.table.as_ref().map(|t| t.name.clone()),
        };
        let object_to_tool = object_start.inverse() * g.grasp.tool_start;
        plan_pick_place(
            &self.worlds[g.arm],
            &geometry,
            object_start,
            object_goal,
            &object_to_tool,
            &g.grasp.ik_start.solutions,
            &g.grasp.ik_goal.solutions,
            &arm.home,
            &mopts,
        )
        .map_err(|e| e.to_string())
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
        let mut memo: BTreeMap<(usize, usize), Result<PickPlace, String>> = BTreeMap::new();
        let mut trials = Vec::new();
        let plan_memo = |p: usize, run: usize, memo: &mut BTreeMap<_, _>| {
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
        for &name in &STRATEGIES {
            for run in 0..o.runs {
                let rseed = pose_seed(o.seed ^ 0x0052_414e_444f_4d00, sc.index * 1024 + run);
                let strategy = strategy_of(name, rseed).expect("a listed strategy");
                let order = self.order(&grasps, strategy);
                let mut trial = Trial {
                    scenario: sc.index,
                    object: object.name.clone(),
                    cell: sc.cell,
                    start_xy: [sc.object_start.translation.x, sc.object_start.translation.y],
                    yaw_step: sc.yaw_step,
                    strategy: name,
                    run,
                    seed: self.planner_seed(sc.index, run),
                    kept: grasps.len(),
                    first_success: false,
                    success_rank: None,
                    tried: 0,
                    arm: None,
                    grasp: None,
                    m_g_goal: None,
                    m_g_start: None,
                    approach_goal: None,
                    plan_time_ms: None,
                    path_steps: None,
                    path_length: None,
                    first_failure: grasps.is_empty().then(|| "no grasp".to_string()),
                };
                for (rank, &p) in order.iter().enumerate().take(o.max_grasps_tried) {
                    trial.tried = rank + 1;
                    match plan_memo(p, run, &mut memo) {
                        Ok(pp) => {
                            let g = &grasps[p];
                            let z =
                                (sc.object_goal * g.grasp.object_to_tcp).rotation * Vector3::z();
                            trial.first_success = rank == 0;
                            trial.success_rank = Some(rank);
                            trial.arm = Some(names[g.arm].to_string());
                            trial.grasp = Some(g.grasp.index);
                            trial.m_g_goal = Some(g.grasp.m_g_goal);
                            trial.m_g_start = Some(g.grasp.m_g_start);
                            trial.approach_goal = Some([z.x, z.y, z.z]);
                            trial.plan_time_ms = Some(pp.time.as_secs_f64() * 1e3);
                            trial.path_steps = Some(pp.steps);
                            trial.path_length = Some(pp.length);
                            break;
                        }
                        Err(e) => {
                            if rank == 0 {
                                trial.first_failure = Some(e);
                            }
                        }
                    }
                }
                trials.push(trial);
            }
        }
        let mut feasible = trials.iter().any(|t| t.success_rank.is_some());
        let mut feasibility_tried = 0;
        if !feasible {
            for p in self
                .order(&grasps, Strategy::MgGoal)
                .into_iter()
                .take(o.feasibility_grasps)
            {
                feasibility_tried += 1;
                if plan_memo(p, 0, &mut memo).is_ok() {
                    feasible = true;
                    break;
                }
            }
        }
        Ok(ScenarioOutcome {
            scenario: sc.clone(),
            kept,
            feasible,
            feasibility_tried,
            trials,
            eval_ms,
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
    /// Scenarios whose top-ranked grasp planned, mean over runs.
    pub first_success: f64,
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

/// Per-strategy figures over the given outcomes, keyed by strategy name.
pub fn summarize(outcomes: &[ScenarioOutcome]) -> BTreeMap<&'static str, StrategySummary> {
    let runs = outcomes
        .iter()
        .flat_map(|o| o.trials.iter().map(|t| t.run + 1))
        .max()
        .unwrap_or(0);
    STRATEGIES
        .iter()
        .map(|&name| {
            let trials: Vec<&Trial> = outcomes
                .iter()
                .flat_map(|o| o.trials.iter())
                .filter(|t| t.strategy == name)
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
            (name, s)
        })
        .collect()
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The CSV header of [`trial_row`].
pub const CSV_HEADER: &str = "scenario,object,cell_i,cell_j,start_x,start_y,yaw_step,strategy,run,seed,kept,\
feasible,first_success,success_rank,tried,arm,grasp,m_g_goal,m_g_start,approach_x,approach_y,approach_z,\
plan_time_ms,path_steps,path_length,first_failure";

/// Columns of [`CSV_HEADER`] that are wall-clock measurements (they differ between
/// runs of the same study; every other column is reproducible from the seeds).
pub const CSV_TIMING_COLUMNS: [&str; 1] = ["plan_time_ms"];

/// One CSV row of a trial.
pub fn trial_row(t: &Trial, feasible: bool) -> String {
    let ap = t.approach_goal;
    [
        t.scenario.to_string(),
        csv_field(&t.object),
        t.cell[0].to_string(),
        t.cell[1].to_string(),
        format!("{:.3}", t.start_xy[0]),
        format!("{:.3}", t.start_xy[1]),
        t.yaw_step.to_string(),
        t.strategy.to_string(),
        t.run.to_string(),
        t.seed.to_string(),
        t.kept.to_string(),
        u8::from(feasible).to_string(),
        u8::from(t.first_success).to_string(),
        opt(t.success_rank),
        t.tried.to_string(),
        opt(t.arm.as_deref()),
        opt(t.grasp),
        opt(t.m_g_goal.map(|v| format!("{v:.6}"))),
        opt(t.m_g_start.map(|v| format!("{v:.6}"))),
        opt(ap.map(|a| format!("{:.4}", a[0]))),
        opt(ap.map(|a| format!("{:.4}", a[1]))),
        opt(ap.map(|a| format!("{:.4}", a[2]))),
        opt(t.plan_time_ms.map(|v| format!("{v:.3}"))),
        opt(t.path_steps),
        opt(t.path_length.map(|v| format!("{v:.4}"))),
        csv_field(t.first_failure.as_deref().unwrap_or("")),
    ]
    .join(",")
}

/// Writes every trial as CSV (header + one row per trial).
///
/// # Errors
/// [`Error::Output`] if the file cannot be written.
pub fn write_csv(path: &Path, outcomes: &[ScenarioOutcome]) -> Result<(), Error> {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for o in outcomes {
        for t in &o.trials {
            s.push_str(&trial_row(t, o.feasible));
            s.push('\n');
        }
    }
    std::fs::write(path, s).map_err(|e| Error::Output(format!("{}: {e}", path.display())))
}

/// The paper's Tables I (no rotation) and II (rotation): path steps, planning
/// time (s), first successes, out of (35, 278) scenarios; rows m_g at start,
/// at goal, mean.
pub const PAPER_TABLES: [[(&str, f64, f64, f64); 3]; 2] = [
    [
        ("mg-start", 82.92, 2.17, 21.8),
        ("mg-goal", 89.28, 2.218, 33.0),
        ("mg-mean", 92.92, 2.29, 31.4),
    ],
    [
        ("mg-start", 100.7, 4.70, 255.0),
        ("mg-goal", 99.6, 4.49, 275.0),
        ("mg-mean", 100.4, 3.83, 260.0),
    ],
];

/// The paper's scenario counts (feasible ones): 35 and 278.
pub const PAPER_FEASIBLE: [usize; 2] = [35, 278];

/// Where and how a study ran (for the report).
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    /// The command line.
    pub command: String,
    /// Logical CPUs available.
    pub nproc: usize,
    /// CPU model (from /proc/cpuinfo).
    pub cpu: String,
    /// Worker threads used.
    pub workers: usize,
    /// Wall-clock time of the study (s).
    pub wall_s: f64,
    /// When (UTC, as `date -u` prints it), if known.
    pub date: String,
    /// Load averages (1, 5, 15 min, /proc/loadavg) when the study started and ended:
    /// the planning times are wall-clock, so a loaded machine inflates them.
    pub load: [Option<[f64; 3]>; 2],
}

/// The current UTC time as `YYYY-MM-DD HH:MM UTC`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // civil from days (H. Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

/// The 1, 5 and 15 minute load averages of this machine (/proc/loadavg), if readable.
pub fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

impl RunInfo {
    /// Reads `nproc` and the CPU model of this machine.
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|m| m.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            nproc: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu,
            ..Self::default()
        }
    }
}

fn load_txt(l: Option<[f64; 3]>) -> String {
    l.map_or("unknown".into(), |l| {
        format!("{:.1}/{:.1}/{:.1}", l[0], l[1], l[2])
    })
}

fn paper_name(s: &str) -> &'static str {
    match s {
        "mg-start" => "m_g at start",
        "mg-goal" => "m_g at goal",
        "mg-mean" => "avg. m_g",
        "random" => "random (control)",
        _ => "generation order",
    }
}

fn fmt_num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

/// The Markdown report: per object, the paper's table and ours side by side,
/// then the setup, the machine and the notes.
pub fn report_markdown(study: &Study, outcomes: &[ScenarioOutcome], info: &RunInfo) -> String {
    let o = study.options();
    let table = if o.rotations { 1 } else { 0 };
    let mut s = String::new();
    let title = if o.rotations {
        "Table II (start also yawed by k·π/4)"
    } else {
        "Table I (no rotation change)"
    };
    let _ = writeln!(s, "# The paper's simulation study, reproduced: {title}\n");
    let _ = writeln!(
        s,
        "Command: `{}`  \nMachine: {} logical CPUs (`nproc`), {}; {} worker threads; \
         wall-clock {:.1} s{}; load average (1/5/15 min) {} at the start, {} at the end.\n",
        info.command,
        info.nproc,
        info.cpu,
        info.workers,
        info.wall_s,
        if info.date.is_empty() {
            String::new()
        } else {
            format!(", {}", info.date)
        },
        load_txt(info.load[0]),
        load_txt(info.load[1]),
    );
    let objects: Vec<usize> = {
        let mut v: Vec<usize> = outcomes.iter().map(|x| x.scenario.object).collect();
        v.dedup();
        v
    };
    for &ob in &objects {
        let obj = &o.objects[ob];
        let mine: Vec<ScenarioOutcome> = outcomes
            .iter()
            .filter(|x| x.scenario.object == ob)
            .cloned()
            .collect();
        let sum = summarize(&mine);
        let n = mine.len();
        let feas = mine.iter().filter(|x| x.feasible).count();
        let _ = writeln!(
            s,
            "## {}: {}\n\n{} scenarios, {} feasible (some grasp planned), {} runs each.\n",
            obj.name,
            obj.description,
            n,
            feas,
            sum.values().next().map_or(0, |v| v.runs)
        );
        let _ = writeln!(
            s,
            "| Metric Type | Path Steps (paper) | Path Steps (ours) | Planning Time (paper, s) | \
             Planning Time (ours, ms) | Success (paper) | Success (ours) | Success (ours, of feasible) |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|");
        for &name in &STRATEGIES {
            let m = &sum[name];
            let paper = PAPER_TABLES[table].iter().find(|r| r.0 == name);
            let (ps, pt, pf) = paper.map_or(("—".into(), "—".into(), "—".into()), |r| {
                (
                    format!("{}", r.1),
                    format!("{}", r.2),
                    format!("{}/{}", r.3, PAPER_FEASIBLE[table]),
                )
            });
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}/{} | {}/{} |",
                paper_name(name),
                ps,
                fmt_num(m.path_steps, 1),
                pt,
                fmt_num(m.plan_time_ms, 2),
                pf,
                fmt_num(m.first_success, 1),
                n,
                fmt_num(m.first_success, 1),
                feas
            );
        }
        let _ = writeln!(
            s,
            "\nMore of ours: success within the first {} grasps tried, mean rank of the first grasp \
             that planned (0 = the top one), median planning time.\n",
            o.max_grasps_tried
        );
        let _ = writeln!(
            s,
            "| Metric Type | Any success | Mean success rank | Median planning time (ms) |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|");
        for &name in &STRATEGIES {
            let m = &sum[name];
            let _ = writeln!(
                s,
                "| {} | {}/{} | {} | {} |",
                paper_name(name),
                fmt_num(m.any_success, 1),
                n,
                fmt_num(m.success_rank, 2),
                fmt_num(m.plan_time_median_ms, 2)
            );
        }
        let failures: BTreeMap<String, usize> = mine
            .iter()
            .flat_map(|x| x.trials.iter())
            .filter(|t| t.strategy == "mg-goal" && !t.first_success)
            .fold(BTreeMap::new(), |mut m, t| {
                let why = t.first_failure.clone().unwrap_or_default();
                let key = why.split(':').next().unwrap_or("").to_string();
                *m.entry(key).or_default() += 1;
                m
            });
        if !failures.is_empty() {
            let list: Vec<String> = failures.iter().map(|(k, v)| format!("{k} ({v})")).collect();
            let _ = writeln!(
                s,
                "\nWhy m_g-at-goal's top grasp failed (trials): {}.",
                list.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "\n![first success per strategy](success_{0}.png) ![first success over the grid](grid_{0}.png)\n",
            obj.name
        );
    }
    let g = &o.grid;
    let (lo, hi) = (g.xy(0, 0), g.xy(g.nx - 1, g.ny - 1));
    let table_txt = study
        .scene()
        .spec
        .table
        .as_ref()
        .map_or(String::new(), |t| {
            format!(
                "x {:.2}…{:.2}, y {:.2}…{:.2}, top at z {:.3}",
                t.center[0] - t.size[0] / 2.0,
                t.center[0] + t.size[0] / 2.0,
                t.center[1] - t.size[1] / 2.0,
                t.center[1] + t.size[1] / 2.0,
                t.top()
            )
        });
    let _ = writeln!(
        s,
        "## Setup\n\n\
         - Robot: the embedded two-armed Panda torso (`assets/robots/bimanual.urdf`), Franka hand; arm(s) used: {arms}. \
           With one arm, its grasps are ranked; with several, each strategy ranks the union of the arms' grasps by its own score.\n\
         - Table: {table_txt}. Goal: the object resting on the table at ({gx:.2}, {gy:.2}), unrotated. \
           Starts: a {nx} × {ny} grid, {sp} m apart, x {lx:.2}…{hx:.2}, y {ly:.2}…{hy:.2} (all on the table, \
           ≥ 0.2 m from its edges){rot}.\n\
         - Objects are known superquadrics (no cloud, no fit), as the paper's simulation used known models. \
           Grasps: generated once per object, evaluated once per scenario and arm (hand collision, IK at goal and start, \
           m_g over {ik} IK solutions); every strategy re-orders the same grasps.\n\
         - Trial: a strategy and a planner seed ({runs} runs); grasps tried in rank order (at most {tried}) with the IK-BiRRT \
           (pre-grasp {pre} m, lift {lift} m, {iters} iterations per phase); *first success* = the top-ranked grasp gives \
           a full reach + transport plan. The random control's order is reseeded per run. A planner call is memoised per \
           (grasp, run) inside a scenario, so strategies that try the same grasp with the same seed share it.\n\
         - Feasible: some grasp planned in a trial, or, if none did, one of the first {fg} grasps in m_g-at-goal \
           order with the first run's seed. Scenarios with no kept grasp are infeasible.\n\
         - Planning time: the time of `plan_pick_place` for the grasp that planned (reach + transport, ms; the paper's is in s). \
           Path steps: both phases resampled at the planner's normalized step (0.2 of the joint-space extent).\n\
         - Plots (no text: no fonts on the machine): `success_OBJECT.png`, one group of bars per strategy in table order \
           (m_g start, m_g goal, m_g mean, random, generation order): grey = feasible scenarios, blue = first success, \
           light blue = success within the tried grasps, all as fractions of the scenarios (bar height 1 = all). \
           `grid_OBJECT.png`: one panel per strategy in the same order, left to right; each panel is the start grid seen \
           from above, robot at the bottom (world x up, world y to the left); a cell's colour is its first-success \
           fraction over runs{yawtxt} (green 1, red 0, black: infeasible); the goal cell has a blue dot.\n",
        arms = study.arm_names().join(", "),
        gx = o.goal_xy[0],
        gy = o.goal_xy[1],
        nx = g.nx,
        ny = g.ny,
        sp = g.spacing,
        lx = lo[0],
        hx = hi[0],
        ly = lo[1],
        hy = hi[1],
        rot = if o.rotations {
            ", each also yawed by k·π/4, k = 0…7"
        } else {
            ""
        },
        ik = study.scene().spec.options.ik_solutions,
        runs = o.runs,
        tried = o.max_grasps_tried,
        pre = study.scene().spec.options.pregrasp,
        lift = study.scene().spec.options.lift,
        iters = o.planner_iterations,
        fg = o.feasibility_grasps,
        yawtxt = if o.rotations { " and yaws" } else { "" },
    );
    s
}

fn out_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Output(e.to_string())
}

/// Draws `success_OBJECT.png` and `grid_OBJECT.png` for every object in `outcomes`
/// into `dir` (see the report's notes for how to read them).
///
/// # Errors
/// [`Error::Output`] if a file cannot be drawn or written.
pub fn write_plots(dir: &Path, study: &Study, outcomes: &[ScenarioOutcome]) -> Result<(), Error> {
    use plotters::prelude::*;
    let o = study.options();
    let mut objects: Vec<usize> = outcomes.iter().map(|x| x.scenario.object).collect();
    objects.dedup();
    for ob in objects {
        let name = &o.objects[ob].name;
        let mine: Vec<&ScenarioOutcome> = outcomes
            .iter()
            .filter(|x| x.scenario.object == ob)
            .collect();
        let owned: Vec<ScenarioOutcome> = mine.iter().map(|x| (*x).clone()).collect();
        let sum = summarize(&owned);
        let n = mine.len().max(1) as f64;
        // success bars
        let path = dir.join(format!("success_{name}.png"));
        let root = BitMapBackend::new(&path, (600, 300)).into_drawing_area();
        root.fill(&WHITE).map_err(out_err)?;
        let grey = RGBColor(170, 170, 170);
        let blue = RGBColor(30, 90, 200);
        let light = RGBColor(150, 190, 240);
        let (w, h) = (600i32, 300i32);
        let base = h - 20;
        let scale = (h - 40) as f64;
        let y = |f: f64| base - (f.clamp(0.0, 1.0) * scale) as i32;
        root.draw(&PathElement::new(vec![(10, base), (w - 10, base)], BLACK))
            .map_err(out_err)?;
        root.draw(&PathElement::new(
            vec![(10, y(1.0)), (w - 10, y(1.0))],
            grey,
        ))
        .map_err(out_err)?;
        for (k, &st) in STRATEGIES.iter().enumerate() {
            let m = &sum[st];
            let x0 = 30 + k as i32 * 112;
            let bars = [
                (m.feasible as f64 / n, grey),
                (m.first_success / n, blue),
                (m.any_success / n, light),
            ];
            for (b, (f, c)) in bars.iter().enumerate() {
                let xb = x0 + b as i32 * 28;
                root.draw(&Rectangle::new([(xb, y(*f)), (xb + 24, base)], c.filled()))
                    .map_err(out_err)?;
            }
        }
        root.present().map_err(out_err)?;
        drop(root);
        // grid panels
        let g = &o.grid;
        let cellpx = 24i32;
        let pw = g.ny as i32 * cellpx + 20;
        let ph = g.nx as i32 * cellpx + 20;
        let path = dir.join(format!("grid_{name}.png"));
        let root = BitMapBackend::new(&path, ((pw * 5) as u32, ph as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(out_err)?;
        for (k, &st) in STRATEGIES.iter().enumerate() {
            for i in 0..g.nx {
                for j in 0..g.ny {
                    let cell: Vec<&&ScenarioOutcome> =
                        mine.iter().filter(|x| x.scenario.cell == [i, j]).collect();
                    let feasible = cell.iter().filter(|x| x.feasible).count();
                    let trials: Vec<&Trial> = cell
                        .iter()
                        .flat_map(|x| x.trials.iter())
                        .filter(|t| t.strategy == st)
                        .collect();
                    let color = if feasible == 0 {
                        RGBColor(0, 0, 0)
                    } else {
                        let f = trials.iter().filter(|t| t.first_success).count() as f64
                            / trials.len().max(1) as f64;
                        RGBColor((255.0 * (1.0 - f)) as u8, (200.0 * f) as u8, 40)
                    };
                    // robot at the bottom: x up, y to the left
                    let px = k as i32 * pw + 10 + (g.ny - 1 - j) as i32 * cellpx;
                    let py = 10 + (g.nx - 1 - i) as i32 * cellpx;
                    root.draw(&Rectangle::new(
                        [(px + 1, py + 1), (px + cellpx - 1, py + cellpx - 1)],
                        color.filled(),
                    ))
                    .map_err(out_err)?;
                    let c = g.xy(i, j);
                    if (c[0] - o.goal_xy[0]).abs() < 1e-9 && (c[1] - o.goal_xy[1]).abs() < 1e-9 {
                        root.draw(&Circle::new(
                            (px + cellpx / 2, py + cellpx / 2),
                            4,
                            BLUE.filled(),
                        ))
                        .map_err(out_err)?;
                    }
                }
            }
        }
        root.present().map_err(out_err)?;
    }
    Ok(())
}
