//! The whole method: cloud → superquadric → grasps → m_g ranking → IK-BiRRT,
//! trying grasps in rank order until one plans.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rayon::prelude::*;

use crate::grasp_gen::{
    self, Context, EvalOptions, GenerateOptions, GraspSet, Hand, RankedGrasp, Rejections, Strategy,
};
use crate::kinematics::{CollisionOptions, CollisionWorld, Geometry, Obstacle};
use crate::motion::{plan_pick_place, MotionOptions, PickPlace};
use crate::scene::Scene;
use crate::sq_fit::{self, cloud::Selector, fit::FitStats, RecoverOptions, Superquadric};
use crate::Error;

/// Parses a strategy name: `mg-goal`, `mg-start`, `mg-mean`, `random`, `generated`.
///
/// # Errors
/// [`Error::Scene`] for any other name.
pub fn parse_strategy(name: &str, seed: u64) -> Result<Strategy, Error> {
    Ok(match name {
        "mg-goal" => Strategy::MgGoal,
        "mg-start" => Strategy::MgStart,
        "mg-mean" => Strategy::MgMean,
        "random" => Strategy::Random(seed),
        "generated" => Strategy::Generated,
        other => {
            return Err(Error::Scene(format!(
                "unknown strategy `{other}` (mg-goal, mg-start, mg-mean, random, generated)"
            )))
        }
    })
}

/// Wall-clock time of each stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Cloud preprocessing, completion and fit.
    pub fit: Duration,
    /// Grasp generation, validation and ranking (all arms).
    pub grasps: Duration,
    /// Reach and transport planning (all grasps tried, all arms).
    pub planning: Duration,
    /// Everything.
    pub total: Duration,
}

/// What one arm did.
#[derive(Clone, Debug)]
pub struct ArmOutcome {
    /// The arm's name.
    pub arm: String,
    /// Its ranked grasps.
    pub grasps: GraspSet,
    /// The grasp that planned: its rank (0 = first) and the paths.
    pub success: Option<(usize, PickPlace)>,
    /// Why each grasp tried before the success (or all, if none) failed.
    pub failures: Vec<String>,
}

/// The recovered object: what the fit found in the cloud, where it is to go, and
/// what stands around it. [`Plan`] and [`Grasps`] both carry it.
#[derive(Clone, Debug)]
pub struct FittedObject {
    /// The fitted superquadric in the world frame.
    pub superquadric: Superquadric,
    /// Fit statistics.
    pub fit: FitStats,
    /// The object's frame at the start (= the superquadric's pose).
    pub start: Isometry3<f64>,
    /// The object's frame at the goal.
    pub goal: Isometry3<f64>,
    /// The object's collision geometry (its superquadric's hull) in the object frame.
    pub geometry: Geometry,
    /// The cloud in the world frame (what was read, finite points).
    pub cloud: Vec<Point3<f64>>,
    /// Clutter obstacles found on the table (convex hull points).
    pub clutter: Vec<Vec<Point3<f64>>>,
}

/// The result of [`Pipeline::plan`].
#[derive(Clone, Debug)]
pub struct Plan {
    /// The recovered object.
    pub object: FittedObject,
    /// Every arm's outcome.
    pub arms: Vec<ArmOutcome>,
    /// Index into `arms` of the arm whose plan is kept.
    pub chosen: usize,
    /// Timings.
    pub timings: Timings,
}

impl Plan {
    /// The kept arm's outcome.
    pub fn outcome(&self) -> &ArmOutcome {
        &self.arms[self.chosen]
    }

    /// The grasp that planned, with its rank.
    pub fn grasp(&self) -> Option<(usize, &RankedGrasp)> {
        let o = self.outcome();
        o.success.as_ref().map(|(r, _)| (*r, &o.grasps.grasps[*r]))
    }

    /// The reach and transport paths.
    pub fn paths(&self) -> Option<&PickPlace> {
        self.outcome().success.as_ref().map(|(_, p)| p)
    }
}

/// The result of [`Pipeline::grasps_with`]: everything before motion planning.
#[derive(Clone, Debug)]
pub struct Grasps {
    /// The recovered object.
    pub object: FittedObject,
    /// Every arm's name and ranked grasps.
    pub arms: Vec<(String, GraspSet)>,
    /// The arms' collision worlds with the clutter, as the grasps were checked in.
    worlds: Vec<CollisionWorld>,
    /// Time of the fit (preprocessing, completion, fit).
    pub fit_time: Duration,
    /// Time of grasp generation, validation and ranking (all arms).
    pub grasp_time: Duration,
}

/// Options the caller may override per call.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// Ranking strategy.
    pub strategy: Strategy,
    /// Seed of the sampler and planner.
    pub seed: u64,
}

/// A scene made ready to plan in: hand, worlds per arm.
#[derive(Clone, Debug)]
pub struct Pipeline {
    scene: Scene,
    hand: Hand,
    worlds: Vec<CollisionWorld>,
}

impl Pipeline {
    /// Prepares the collision worlds of every arm.
    ///
    /// # Errors
    /// [`Error::Grasp`] for an invalid hand, [`Error::Kinematics`] for robot geometry.
    pub fn new(scene: Scene) -> Result<Self, Error> {
        let hand = Hand::from_toml_str(&scene.hand_toml)?;
        let mut worlds = Vec::new();
        for arm in &scene.arms {
            hand.tcp_in_tool(&arm.model)?;
            let opts = CollisionOptions {
                margin: scene.spec.options.margin,
                srdf: scene.srdf.clone(),
                ..CollisionOptions::default()
            };
            let mut w = CollisionWorld::new(arm.model.clone(), &opts)?;
            for o in scene.obstacles() {
                w.add_obstacle(o)?;
            }
            let mut d = w.data();
            if let Some(c) = w.check(&mut d, &arm.home) {
                return Err(Error::Scene(format!(
                    "arm `{}` home configuration is in collision: {c}",
                    arm.name
                )));
            }
            worlds.push(w);
        }
        Ok(Self {
            scene,
            hand,
            worlds,
        })
    }

    /// The collision world of arm `k` (robot, table, obstacles; no clutter, no object).
    pub fn world(&self, k: usize) -> Option<&CollisionWorld> {
        self.worlds.get(k)
    }

    /// The world of arm `k` with the plan's clutter added, as the planner saw it.
    pub fn world_with_clutter(&self, k: usize, plan: &Plan) -> Option<CollisionWorld> {
        let mut w = self.worlds.get(k)?.clone();
        for (i, c) in plan.object.clutter.iter().enumerate() {
            w.add_obstacle(Obstacle {
                name: format!("clutter{i}"),
                pose: Isometry3::identity(),
                geometry: Geometry::Convex { points: c.clone() },
            })
            .ok()?;
        }
        Some(w)
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene's default per-call options.
    pub fn default_options(&self) -> Result<PlanOptions, Error> {
        let o = &self.scene.spec.options;
        Ok(PlanOptions {
            strategy: parse_strategy(&o.strategy, o.seed)?,
            seed: o.seed,
        })
    }

    /// Plans with the scene's options.
    ///
    /// # Errors
    /// As [`Pipeline::plan_with`].
    pub fn plan(&self, cloud: &[Point3<f64>]) -> Result<Plan, Error> {
        self.plan_with(cloud, &self.default_options()?)
    }

    /// The method up to the ranked grasps, without motion planning: the fit, the
    /// clutter, and every arm's candidates validated at the start and the goal
    /// and ranked (what `goalgrasp grasps` prints).
    ///
    /// # Errors
    /// [`Error::Fit`] if no object can be recovered, [`Error::Planning`] if the
    /// object at its goal would be inside an obstacle or the table
    /// ([`Scene::goal_collision`], checked before any grasp is generated).
    pub fn grasps_with(&self, cloud: &[Point3<f64>], po: &PlanOptions) -> Result<Grasps, Error> {
        let t0 = Instant::now();
        let spec = &self.scene.spec;
        let cam = self.scene.camera_pose();
        let world_points: Vec<Point3<f64>> = if spec.camera.cloud_frame == "camera" {
            cloud.iter().map(|p| cam * p).collect()
        } else {
            cloud.to_vec()
        };
        let select = spec.object.near.map_or(Selector::Largest, |p| {
            Selector::NearestTo(Point3::new(p[0], p[1], p[2]))
        });
        let ropts = RecoverOptions {
            mirror: spec.options.mirror,
            select,
            ..RecoverOptions::default()
        };
        let rec = sq_fit::recover(&world_points, Point3::from(cam.translation.vector), &ropts)?;
        let fit_time = t0.elapsed();
        let sq = rec.fit.superquadric;
        let object_start = sq.pose;
        let goal = &spec.object.goal;
        let object_goal = Isometry3::from_parts(
            Translation3::new(
                goal.xy[0],
                goal.xy[1],
                goal.z.unwrap_or(object_start.translation.z),
            ),
            UnitQuaternion::from_euler_angles(0.0, 0.0, goal.yaw) * object_start.rotation,
        );
        let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)?;
        let geometry = Geometry::Convex {
            points: local.hull_points(12),
        };
        // The object must fit at its goal: say so before any grasp is generated.
        if let Some(w) = self.worlds.first() {
            if let Some(why) = self.scene.goal_collision(w, &geometry, &object_goal)? {
                return Err(Error::Planning(why));
            }
        }
        // Clutter: other clusters on the table, as convex hulls.
        let mut clutter = Vec::new();
        let mut worlds = self.worlds.clone();
        for (i, c) in rec.other_clusters.iter().enumerate() {
            let o = Obstacle {
                name: format!("clutter{i}"),
                pose: Isometry3::identity(),
                geometry: Geometry::Convex { points: c.clone() },
            };
            let mut ok = true;
            for w in &mut worlds {
                ok &= w.add_obstacle(o.clone()).is_ok();
            }
            if ok {
                clutter.push(c.clone());
            }
        }
        let t1 = Instant::now();
        let gopts = GenerateOptions {
            spacing: spec.options.grasp_spacing,
            tilt: spec.options.tilt_deg.to_radians(),
            ..GenerateOptions::default()
        };
        let candidates = grasp_gen::generate(&self.hand, &local, &gopts)?;
        let mut eopts = EvalOptions {
            strategy: po.strategy,
            seed: po.seed,
            ..EvalOptions::default()
        };
        eopts.sampler.solutions = spec.options.ik_solutions.max(1);
        let sets: Vec<GraspSet> = worlds
            .iter()
            .map(|w| {
                grasp_gen::evaluate(
                    &candidates,
                    &self.hand,
                    &local,
                    &Context {
                        start: w,
                        goal: w,
                        object_start,
                        object_goal,
                    },
                    &eopts,
                )
            })
            .collect::<Result<_, _>>()?;
        let grasp_time = t1.elapsed();
        Ok(Grasps {
            object: FittedObject {
                superquadric: sq,
                fit: rec.fit.stats,
                start: object_start,
                goal: object_goal,
                geometry,
                cloud: world_points
                    .into_iter()
                    .filter(|p| p.coords.iter().all(|c| c.is_finite()))
                    .collect(),
                clutter,
            },
            arms: self
                .scene
                .arms
                .iter()
                .map(|a| a.name.clone())
                .zip(sets)
                .collect(),
            worlds,
            fit_time,
            grasp_time,
        })
    }

    /// Runs the whole method on a cloud in the scene's cloud frame.
    ///
    /// # Errors
    /// As [`Pipeline::grasps_with`], and [`Error::Planning`] if no grasp of any arm
    /// plans (the message has the rejection counts and the planner's reasons).
    pub fn plan_with(&self, cloud: &[Point3<f64>], po: &PlanOptions) -> Result<Plan, Error> {
        let t0 = Instant::now();
        let spec = &self.scene.spec;
        let g = self.grasps_with(cloud, po)?;
        let Grasps {
            object,
            arms: sets,
            worlds,
            fit_time,
            grasp_time,
        } = g;
        let (sq, geometry) = (&object.superquadric, &object.geometry);
        let (object_start, object_goal) = (object.start, object.goal);
        let t2 = Instant::now();
        let arms: Vec<ArmOutcome> = sets
            .into_par_iter()
            .enumerate()
            .map(|(k, (_, set))| {
                let arm = &self.scene.arms[k];
                let mopts = MotionOptions {
                    planner: birrt::PlannerOptions {
                        seed: po.seed,
                        max_iterations: spec.options.planner_iterations,
                        ..MotionOptions::default().planner
                    },
                    pregrasp: spec.options.pregrasp,
                    lift: spec.options.lift,
                    touch_links: arm.touch_links.clone(),
                    table: spec.table.as_ref().map(|t| t.name.clone()),
                };
                let mut failures = Vec::new();
                let mut success = None;
                for (rank, g) in set
                    .grasps
                    .iter()
                    .enumerate()
                    .take(spec.options.max_grasps_tried)
                {
                    let object_to_tool = object_start.inverse() * g.tool_start;
                    match plan_pick_place(
                        &worlds[k],
                        geometry,
                        &object_start,
                        &object_goal,
                        &object_to_tool,
                        &g.ik_start.solutions,
                        &g.ik_goal.solutions,
                        &arm.home,
                        &mopts,
                    ) {
                        Ok(p) => {
                            success = Some((rank, p));
                            break;
                        }
                        Err(e) => failures.push(format!("grasp {rank}: {e}")),
                    }
                }
                ArmOutcome {
                    arm: arm.name.clone(),
                    grasps: set,
                    success,
                    failures,
                }
            })
            .collect();
        let plan_time = t2.elapsed();
        // Keep the arm whose successful grasp has the higher m_g at the goal.
        let chosen = arms
            .iter()
            .enumerate()
            .filter_map(|(i, a)| {
                a.success
                    .as_ref()
                    .map(|(r, _)| (i, a.grasps.grasps[*r].m_g_goal))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        let Some(chosen) = chosen else {
            let why: Vec<String> = arms
                .iter()
                .map(|a| {
                    let tried = a
                        .failures
                        .first()
                        .map_or(String::new(), |f| format!("; first failure: {f}"));
                    format!("arm `{}`: {}{tried}", a.arm, a.grasps.summary())
                })
                .collect();
            return Err(Error::Planning(format!(
                "no grasp could be planned for the fitted superquadric (scale [{:.3}, {:.3}, {:.3}] m, epsilon [{:.2}, {:.2}]): {}",
                sq.scale.x,
                sq.scale.y,
                sq.scale.z,
                sq.epsilon[0],
                sq.epsilon[1],
                why.join("; ")
            )));
        };
        Ok(Plan {
            object,
            arms,
            chosen,
            timings: Timings {
                fit: fit_time,
                grasps: grasp_time,
                planning: plan_time,
                total: t0.elapsed(),
            },
        })
    }
}

/// Rejection counts by reason, as the CLI and the JSON summary print them.
pub fn rejection_counts(r: &Rejections) -> Vec<(&'static str, usize)> {
    vec![
        ("aperture", r.aperture()),
        ("too_wide", r.too_wide),
        ("too_narrow", r.too_narrow),
        ("no_contact", r.no_contact),
        ("palm", r.palm),
        ("hand_collision_goal", r.hand_collision_goal),
        ("hand_collision_start", r.hand_collision_start),
        ("no_ik_goal", r.no_ik_goal),
        ("no_ik_start", r.no_ik_start),
    ]
}
