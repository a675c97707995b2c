//! The whole method: cloud → superquadric → grasps → m_g ranking → IK-BiRRT,
//! trying grasps in rank order until one plans.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rayon::prelude::*;

use crate::error::{ArmFailure, PlanningError, SceneError};
use crate::grasp_gen::moves::Task;
use crate::grasp_gen::{self, Context, GraspSet, RankedGrasp, Rejections};
use crate::kinematics::{CollisionWorld, Geometry, IkMemo, Obstacle};
use crate::motion::{
    clearance_of_fit, object_geometry, object_shapes, plan_pick_place, try_in_rank_order,
    CarryHold, Failure, MotionError, PickPlace, PickPlaceProblem,
};
use crate::scene::{CloudFrame, Scene};
use crate::sq_fit::{
    self,
    cloud::Selector,
    fit::FitStats,
    objects::{ImageSize, Quality, SceneObject},
    Superquadric,
};
use crate::strategy::{Strategy, Validation};
use crate::Error;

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
    pub failures: Vec<Failure>,
    /// The grasps that planned but whose tool went round (rank, detour):
    /// passed over for a later one, or kept if every plan did
    /// ([`crate::motion::try_in_rank_order`]).
    pub detours: Vec<(usize, f64)>,
    /// Horizontal distance from the arm's shoulder (its first joint) to the
    /// object's start plus that to its goal (m): how far the arm has to go.
    pub shoulder_distance: f64,
    /// The arm whose plan made this one's search pointless (index into the
    /// plan's arms, [`outranks`]): this arm's grasps were ranked but not
    /// planned (or their plans discarded), so `success`, `failures` and
    /// `detours` are empty.
    pub outranked_by: Option<usize>,
}

impl ArmOutcome {
    /// The grasp that planned.
    pub fn grasp(&self) -> Option<&RankedGrasp> {
        self.success.as_ref().map(|(r, _)| &self.grasps.grasps[*r])
    }
}

/// How much lower the m_g at the goal of the nearer arm's plan may be than the
/// best arm's, as a fraction of the best, for the nearer arm to be kept.
pub const ARM_MG_MARGIN: f64 = 0.3;

/// [`choose_arm`]'s rule in words, as `plan --json` reports it.
pub fn arm_rule(max_detour: f64) -> String {
    format!(
        "of the arms that planned, those whose grasp's m_g at the goal is within {:.0} % of the best; of them those whose tool path on the reach and the transport is within {max_detour} times the straight distance (all, if none); of them the one whose shoulder is nearest the start and the goal; the other arms are not planned once the arm whose shoulder is nearest has a plan within {max_detour} times the straight distance whose m_g at the goal is within {:.0} % of the best m_g at the goal each other arm keeps (that plan is kept whatever they find)",
        ARM_MG_MARGIN * 100.0,
        ARM_MG_MARGIN * 100.0
    )
}

/// The arm a careful operator would pick among those that planned: of the arms
/// whose grasp's m_g at the goal is within [`ARM_MG_MARGIN`] of the best one's,
/// those whose motion does not go round ([`PickPlace::detour`] within
/// `max_detour`; all of them if none), and of these the one whose shoulder is
/// nearest the object's start and goal ([`ArmOutcome::shoulder_distance`]:
/// the shorter, same-side motion), ties to the higher m_g. Comfort at the goal
/// stays the criterion; it only gives way to an arm that need not swing round
/// or reach across the body when the two are close.
pub fn choose_arm(arms: &[ArmOutcome], max_detour: f64) -> Option<usize> {
    let best = arms
        .iter()
        .filter_map(|a| a.grasp().map(|g| g.m_g_goal))
        .fold(f64::NEG_INFINITY, f64::max);
    let close: Vec<(usize, f64, f64, bool)> = arms
        .iter()
        .enumerate()
        .filter_map(|(i, a)| {
            let (_, p) = a.success.as_ref()?;
            let m = a.grasp()?.m_g_goal;
            Some((i, m, a.shoulder_distance, p.detour() <= max_detour))
        })
        .filter(|c| c.1 >= (1.0 - ARM_MG_MARGIN) * best)
        .collect();
    let straight = close.iter().any(|c| c.3);
    close
        .into_iter()
        .filter(|c| c.3 || !straight)
        .min_by(|a, b| a.2.total_cmp(&b.2).then(b.1.total_cmp(&a.1)))
        .map(|c| c.0)
}

/// Whether arm `by`'s plan is the one [`choose_arm`] keeps whatever the other
/// arms would plan, so that their searches can be stopped: `by` is the arm
/// whose shoulder is strictly nearest the object ([`ArmOutcome::shoulder_distance`]),
/// its plan does not go round (within `max_detour`), and its grasp's m_g at
/// the goal is within [`ARM_MG_MARGIN`] of the best m_g at the goal among the
/// grasps each other arm keeps (`best_mg`, by arm; the most any of their plans
/// could reach). Then that plan stays among the close ones whatever the others
/// find, is straight and nearest, and is kept. It depends on `by`'s own outcome
/// and the ranked grasps alone, never on how far the others got, so the same
/// inputs give the same plan and the same report.
pub fn outranks(
    by: usize,
    m_g_goal: f64,
    detour: f64,
    shoulder_distance: &[f64],
    best_mg: &[f64],
    max_detour: f64,
) -> bool {
    detour <= max_detour
        && (0..shoulder_distance.len()).filter(|&k| k != by).all(|k| {
            shoulder_distance[by] < shoulder_distance[k]
                && m_g_goal >= (1.0 - ARM_MG_MARGIN) * best_mg[k]
        })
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
    /// The clearance the planner keeps to it (m, [`clearance_of_fit`]).
    pub clearance: f64,
    /// What the planner keeps the robot off, in the object frame
    /// ([`object_shapes`] of the fit and `clearance`): the surface the open
    /// fingers must not touch, and the same grown by the clearance. Built once
    /// per fit: finding the coarsest hull that is fine enough samples the
    /// surface 96 × 96 and projects every sample.
    pub shapes: (Geometry, Geometry),
    /// The points seen on the object, in its own frame: the open fingers must
    /// not pass through them ([`grasp_gen::seen`]).
    pub seen: grasp_gen::seen::SeenSurface,
    /// The cloud in the world frame (what was read, finite points).
    pub cloud: Vec<Point3<f64>>,
    /// The table planned with: the scene's, or the one taken from the cloud
    /// (`[table] auto = true`).
    pub table: Option<crate::scene::BoxSpec>,
    /// Clutter obstacles found on the table (convex hull points).
    pub clutter: Vec<Vec<Point3<f64>>>,
    /// The object ids of `clutter` (each is obstacle [`object_name`]`(id)`).
    pub clutter_ids: Vec<usize>,
    /// The object's id among `objects`.
    pub id: usize,
    /// For a scene's `near`, the distance of the object's centre from the point (m).
    pub near_distance: Option<f64>,
    /// Every object the cloud holds, by id (world frame), with its flags.
    pub objects: Vec<SceneObject>,
    /// The quality gate's verdict on the fit (its warnings; with
    /// `allow_partial`, its refusals too).
    pub quality: Quality,
}

/// [`PlanningError::TableNotInCloud`] unless `found` (the plane the cloud
/// shows, in the world), if any, is the scene's table `t`: level within
/// [`crate::error::TABLE_TILT_DEG`] and within
/// [`crate::error::TABLE_HEIGHT_TOLERANCE`] of its top over its centre.
pub(crate) fn check_table(
    t: &crate::scene::BoxSpec,
    found: Option<&sq_fit::Plane>,
) -> Result<(), Error> {
    let err = |found| PlanningError::TableNotInCloud {
        name: t.name.clone(),
        top: t.top(),
        found,
    };
    // a cloud segmented elsewhere has no table to check: a warning (below)
    let Some(p) = found else {
        return Ok(());
    };
    let n = p.normal;
    let tilt = n.z.clamp(-1.0, 1.0).acos().to_degrees();
    // the plane's height over the table's centre
    let z = if n.z.abs() > 1e-9 {
        (p.offset - n.x * t.center[0] - n.y * t.center[1]) / n.z
    } else {
        f64::NAN
    };
    if tilt <= crate::error::TABLE_TILT_DEG
        && (z - t.top()).abs() <= crate::error::TABLE_HEIGHT_TOLERANCE
    {
        return Ok(());
    }
    Err(err((tilt, z)).into())
}

/// A plan that failed, with what was seen and done up to the failure (for a
/// picture or a recording of why: [`Pipeline::plan_or_failure`]).
#[derive(Debug)]
pub struct PlanFailure {
    /// Why it failed.
    pub error: Error,
    /// What the cloud holds, if it was segmented.
    pub survey: Option<sq_fit::objects::Survey>,
    /// The fitted object, if the fit was made and accepted.
    pub object: Option<FittedObject>,
    /// Every arm's outcome, if the planner ran (the grasps tried and why each failed).
    pub arms: Vec<ArmOutcome>,
}

impl PlanFailure {
    fn bare(error: Error) -> Box<Self> {
        Self::seen(error, None, None)
    }

    /// A failure once `survey` (and `object`, if fitted) were made.
    fn seen(
        error: Error,
        survey: Option<&sq_fit::objects::Survey>,
        object: Option<&FittedObject>,
    ) -> Box<Self> {
        Box::new(Self {
            error,
            survey: survey.cloned(),
            object: object.cloned(),
            arms: Vec::new(),
        })
    }
}

/// [`Pipeline::survey`]: what a cloud holds, in the world frame.
#[derive(Clone, Debug)]
pub struct SceneSurvey {
    /// The table and the objects, by id.
    pub survey: sq_fit::objects::Survey,
    /// The cloud in the world frame (as read: non-finite points too).
    pub world_points: Vec<Point3<f64>>,
    /// The camera's position in the world.
    pub camera: Point3<f64>,
    /// The recovery options the scene gives (the choice of the object among them).
    pub options: sq_fit::RecoverOptions,
}

/// The name of object `id` of a cloud when it is an obstacle (clutter): the
/// same in rejections, JSON, MCAP and the picture as `goalgrasp objects` lists.
pub fn object_name(id: usize) -> String {
    format!("object{id}")
}

/// What a sequence remembers of one task between its evaluations in the
/// worlds its orders leave it: the object, its start and goal stay, only the
/// obstacles around change.
#[derive(Debug, Default)]
pub(crate) struct TaskMemo {
    /// Per arm, the IK of the grasps' poses ([`grasp_gen::EvalOptions::ik_memo`]).
    pub ik: Vec<std::sync::Arc<IkMemo>>,
    /// The candidates, generated and held against the seen points once: they
    /// depend on the object and the hand alone.
    pub candidates: std::sync::OnceLock<Vec<grasp_gen::Candidate>>,
}

/// The result of [`Pipeline::plan`].
#[derive(Clone, Debug)]
pub struct Plan {
    /// The recovered object.
    pub object: FittedObject,
    /// Every arm's outcome.
    pub arms: Vec<ArmOutcome>,
    /// Index into `arms` of the arm whose plan is kept ([`choose_arm`]).
    pub chosen: usize,
    /// The checks the grasps passed.
    pub validation: Validation,
    /// The detour the grasps' and the arms' choice allowed (the scene's
    /// `max_detour`, [`choose_arm`]).
    pub max_detour: f64,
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
    /// The candidates the sets' grasps were chosen from (their contacts, for
    /// the holding check of the grasps the planner tries).
    candidates: Vec<grasp_gen::Candidate>,
    /// What the cloud holds (world frame), the object among them.
    pub survey: sq_fit::objects::Survey,
    /// Every arm's name and ranked grasps.
    pub arms: Vec<(String, GraspSet)>,
    /// The arms' collision worlds with the clutter, as the grasps were checked in.
    worlds: Vec<CollisionWorld>,
    /// The arms' tasks (hand, clearance geometry, links, moves' options).
    tasks: Vec<Task>,
    /// Time of the fit (preprocessing, completion, fit).
    pub fit_time: Duration,
    /// Time of grasp generation, validation and ranking (all arms).
    pub grasp_time: Duration,
}

impl Grasps {
    /// The same ranked grasps, to be planned among other obstacles: `object`
    /// (the same fit, its clutter as it stands there) in `worlds`, less those
    /// with no IK solution free there at one end. The grasps were validated in
    /// the old worlds only; a plan made from them in the new ones is checked
    /// there throughout (moves, searches, timing), so a plan found is valid
    /// there, but a grasp it passes over might have planned.
    pub(crate) fn among(mut self, object: FittedObject, worlds: Vec<CollisionWorld>) -> Self {
        for ((_, set), w) in self.arms.iter_mut().zip(&worlds) {
            let mut d = w.data();
            let mut free = |qs: &[Vec<f64>]| qs.iter().any(|q| w.is_free(&mut d, q));
            set.grasps
                .retain(|g| free(&g.ik_start.solutions) && free(&g.ik_goal.solutions));
        }
        self.object = object;
        self.worlds = worlds;
        self
    }
}

/// Where the holding check ([`grasp_gen::hold`]) runs. One SOCP costs about a
/// millisecond (clarabel's interior-point iterations on 7 loads), so a plan
/// checks only the grasps it tries, in rank order: it keeps the same grasp as
/// checking every one first would (the first in rank order that holds and
/// plans), at a few milliseconds instead of tens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HoldStage {
    /// Every grasp that passes the other checks (`grasps`, the listing).
    Every,
    /// Each grasp as the planner tries it (`plan`).
    Tried,
}

/// Options the caller may override per call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanOptions {
    /// Ranking strategy (the random one is seeded by `seed`).
    pub strategy: Strategy,
    /// Seed of the sampler, the planner and the random ranking.
    pub seed: u64,
    /// The checks a grasp passes before ranking.
    pub validation: Validation,
    /// The cloud's image size if it is organized (its points in row order):
    /// the quality gate then knows which objects the image border cuts.
    pub image: Option<ImageSize>,
}

/// A scene made ready to plan in: its collision world per arm.
#[derive(Clone, Debug)]
pub struct Pipeline {
    scene: Scene,
    worlds: Vec<CollisionWorld>,
}

impl Pipeline {
    /// Prepares the collision worlds of every arm.
    ///
    /// # Errors
    /// As [`Scene::arm_worlds`].
    pub fn new(scene: Scene) -> Result<Self, Error> {
        let worlds = scene.arm_worlds()?;
        Ok(Self { scene, worlds })
    }

    /// The collision world of arm `k` (robot, table, obstacles; no clutter, no object).
    pub fn world(&self, k: usize) -> Option<&CollisionWorld> {
        self.worlds.get(k)
    }

    /// The world of arm `k` with the plan's clutter added, as the planner saw it.
    pub fn world_with_clutter(&self, k: usize, plan: &Plan) -> Option<CollisionWorld> {
        let mut w = self.worlds.get(k)?.clone();
        for (c, &id) in plan.object.clutter.iter().zip(&plan.object.clutter_ids) {
            w.add_obstacle(Obstacle {
                name: object_name(id),
                pose: Isometry3::identity(),
                geometry: Geometry::Convex { points: c.clone() },
            })
            .ok()?;
        }
        Some(w)
    }

    /// What `cloud` holds, as [`Pipeline::plan`] sees it: the cloud in the
    /// world frame, segmented with the scene's options into the table and the
    /// objects on it, with the ids the plan names them by (the chosen object,
    /// clutter `object3`). `image` is the cloud's size if it is organized.
    ///
    /// # Errors
    /// [`Error::Fit`] as [`sq_fit::objects::survey`].
    pub fn survey(
        &self,
        cloud: &[Point3<f64>],
        image: Option<ImageSize>,
    ) -> Result<SceneSurvey, Error> {
        let spec = &self.scene.spec;
        let cam = self.scene.camera_pose();
        let world_points = self.world_points(cloud);
        let select = Selector::of(spec.object.id, spec.object.near);
        let options = spec.options.recover_options(select, image);
        let camera = Point3::from(cam.translation.vector);
        let survey = sq_fit::objects::survey(&world_points, camera, &options.survey_options())?;
        Ok(SceneSurvey {
            survey,
            world_points,
            camera,
            options,
        })
    }

    /// The points of `cloud` (in the scene's cloud frame) in the world frame.
    pub fn world_points(&self, cloud: &[Point3<f64>]) -> Vec<Point3<f64>> {
        let cam = self.scene.camera_pose();
        match self.scene.spec.camera.cloud_frame {
            CloudFrame::Camera => cloud.iter().map(|p| cam * p).collect(),
            CloudFrame::World => cloud.to_vec(),
        }
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// This pipeline choosing the object by `id` or the world point `near`
    /// instead of the scene's `[object] id` / `near` (both `None`: the
    /// largest). The collision worlds are cloned, not rebuilt, so a per-call
    /// choice (Python's `object=` / `near=`) costs no set-up.
    ///
    /// # Errors
    /// As a scene file with them ([`crate::limits::check_scene`]): both `id`
    /// and `near` (two choices of the object), a `near` not finite.
    pub fn choosing(&self, id: Option<usize>, near: Option<[f64; 3]>) -> Result<Self, Error> {
        let mut scene = self.scene.clone();
        scene.spec.object.id = id;
        scene.spec.object.near = near;
        crate::limits::check_scene(&scene)?;
        Ok(Self {
            scene,
            worlds: self.worlds.clone(),
        })
    }

    /// The scene's default per-call options.
    pub fn default_options(&self) -> PlanOptions {
        let o = &self.scene.spec.options;
        PlanOptions {
            strategy: o.strategy,
            seed: o.seed,
            validation: o.validation,
            image: None,
        }
    }

    /// Plans with the scene's options.
    ///
    /// # Errors
    /// As [`Pipeline::plan_with`].
    pub fn plan(&self, cloud: &[Point3<f64>]) -> Result<Plan, Error> {
        self.plan_with(cloud, &self.default_options())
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
        self.grasps_checked(cloud, po, HoldStage::Every)
            .map_err(|f| f.error)
    }

    /// [`Pipeline::grasps_with`], with the holding check on every kept grasp
    /// or left to the planner (which checks the grasps it tries).
    fn grasps_checked(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
        hold: HoldStage,
    ) -> Result<Grasps, Box<PlanFailure>> {
        let t0 = Instant::now();
        let spec = &self.scene.spec;
        let sv = self.survey(cloud, po.image).map_err(PlanFailure::bare)?;
        let seen = |e: Error, sv: &SceneSurvey| PlanFailure::seen(e, Some(&sv.survey), None);
        if let Some(name) = &spec.table_from_cloud {
            // the table the cloud shows, in a pipeline of its own for this cloud
            let seg = &sv.survey.segmentation;
            let table = crate::scene::table_from_cloud(name, seg.table.as_ref(), &seg.table_points)
                .map_err(|e| seen(e.into(), &sv))?;
            let mut scene = self.scene.clone();
            scene.spec.table = Some(table);
            scene.spec.table_from_cloud = None;
            let with_table = Pipeline::new(scene).map_err(|e| seen(e, &sv))?;
            return with_table.grasps_surveyed(sv, po, hold, t0);
        }
        if let Some(t) = &spec.table {
            check_table(t, sv.survey.segmentation.table.as_ref()).map_err(|e| seen(e, &sv))?;
        }
        self.grasps_surveyed(sv, po, hold, t0)
    }

    /// [`Pipeline::grasps_checked`] once the cloud is surveyed (at `t0`).
    fn grasps_surveyed(
        &self,
        sv: SceneSurvey,
        po: &PlanOptions,
        hold: HoldStage,
        t0: Instant,
    ) -> Result<Grasps, Box<PlanFailure>> {
        let spec = &self.scene.spec;
        let seen = |e: Error, sv: &SceneSurvey| PlanFailure::seen(e, Some(&sv.survey), None);
        // A scene with a table and a cloud without one: the object was segmented
        // elsewhere, and its outline is their cut, not where the camera saw
        // past it (RecoverOptions::silhouette_without_table).
        let segmented_elsewhere = spec.table.is_some() && sv.survey.segmentation.table.is_none();
        let mut options = sv.options.clone();
        options.silhouette_without_table &= !segmented_elsewhere;
        let mut rec = sq_fit::recover_in(&sv.survey, sv.camera, &options, t0)
            .map_err(|e| seen(e.into(), &sv))?;
        if segmented_elsewhere {
            rec.quality
                .warnings
                .push(sq_fit::objects::Concern::NoTableSeen);
        }
        let SceneSurvey {
            survey,
            world_points,
            ..
        } = sv;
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
        let bare = |e: Error| PlanFailure::seen(e, Some(&survey), None);
        let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)
            .map_err(|e| bare(e.into()))?;
        let geometry = object_geometry(&local);
        // Clutter: other clusters on the table, as convex hulls.
        let mut clutter = Vec::new();
        let mut clutter_ids = Vec::new();
        let mut worlds = self.worlds.clone();
        let obstacles: Vec<Obstacle> = rec
            .other_clusters
            .iter()
            .zip(&rec.other_ids)
            .map(|(c, &id)| Obstacle {
                name: object_name(id),
                pose: Isometry3::identity(),
                geometry: Geometry::Convex { points: c.clone() },
            })
            .collect();
        // All at once (the collision pairs are built once, not per cluster);
        // a cluster whose hull cannot be built is then left out one by one.
        let batch = worlds
            .iter_mut()
            .try_for_each(|w| w.add_obstacles(obstacles.iter().cloned()));
        if batch.is_ok() {
            clutter.extend(rec.other_clusters.iter().cloned());
            clutter_ids.extend(rec.other_ids.iter().copied());
        } else {
            worlds = self.worlds.clone();
            for ((o, c), &id) in obstacles
                .into_iter()
                .zip(&rec.other_clusters)
                .zip(&rec.other_ids)
            {
                let mut ok = true;
                for w in &mut worlds {
                    ok &= w.add_obstacle(o.clone()).is_ok();
                }
                if ok {
                    clutter.push(c.clone());
                    clutter_ids.push(id);
                }
            }
        }
        let clearance = clearance_of_fit(rec.fit.stats.residual);
        let shapes = object_shapes(&local, clearance).map_err(|e| bare(e.into()))?;
        let object = FittedObject {
            superquadric: sq,
            fit: rec.fit.stats,
            start: object_start,
            goal: object_goal,
            geometry: geometry.clone(),
            clearance,
            shapes,
            seen: grasp_gen::seen::SeenSurface::from_frame(&rec.object_points, &object_start),
            cloud: world_points
                .into_iter()
                .filter(|p| p.coords.iter().all(|c| c.is_finite()))
                .collect(),
            table: spec.table.clone(),
            clutter,
            clutter_ids,
            id: rec.object_id,
            near_distance: rec.near_distance,
            objects: rec.objects,
            quality: rec.quality,
        };
        self.grasps_of(object, survey, worlds, po, hold, fit_time, None)
    }

    /// [`Pipeline::grasps_surveyed`] once the object is fitted: its grasps
    /// generated, validated and ranked per arm in `worlds` (each arm's world
    /// with everything that stands around the object). A sequence of tasks
    /// ([`crate::sequence`]) calls it with the world as it is at each task,
    /// and with `memo`, in which its candidates and each arm's IK of the
    /// grasps is remembered for the task's next evaluation
    /// ([`grasp_gen::EvalOptions::ik_memo`]).
    fn grasps_of(
        &self,
        object: FittedObject,
        survey: sq_fit::objects::Survey,
        worlds: Vec<CollisionWorld>,
        po: &PlanOptions,
        hold: HoldStage,
        fit_time: Duration,
        memo: Option<&TaskMemo>,
    ) -> Result<Grasps, Box<PlanFailure>> {
        let spec = &self.scene.spec;
        let geometry = object.geometry.clone();
        let (object_start, object_goal) = (object.start, object.goal);
        // what fails from here on is shown with the fitted object
        let fail = |e: Error| PlanFailure::seen(e, Some(&survey), Some(&object));
        let sq = object.superquadric;
        let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)
            .map_err(|e| fail(e.into()))?;
        // The object must fit at its goal: say so before any grasp is generated.
        if let Some(w) = self.worlds.first() {
            let blocked = self
                .scene
                .goal_collision(w, &geometry, &object_goal)
                .map_err(fail)?;
            if let Some(blocker) = blocked {
                let t = object_goal.translation.vector;
                return Err(fail(
                    PlanningError::GoalBlocked {
                        goal: [t.x, t.y, t.z],
                        blocker,
                    }
                    .into(),
                ));
            }
        }
        let t1 = Instant::now();
        let hand = &self.scene.hand;
        let tasks: Vec<Task> = self
            .scene
            .arms
            .iter()
            .map(|a| self.scene.task(a, object.shapes.clone(), po.seed))
            .collect();
        let candidates = match memo.and_then(|m| m.candidates.get()) {
            Some(c) => c.clone(),
            None => {
                let mut c = grasp_gen::generate(hand, &local, &spec.options.generate_options())
                    .map_err(|e| fail(e.into()))?;
                crate::limits::check_ik_work(
                    c.len(),
                    spec.options.grasp_spacing,
                    spec.options.ik_solutions,
                )
                .map_err(|e| fail(SceneError::Limit(e).into()))?;
                // the open fingers against what the camera saw of the object:
                // the same for every arm (the hand's, in the object's frame)
                let moves = spec.options.move_options(po.seed);
                grasp_gen::seen::screen(
                    &mut c,
                    hand,
                    &object.seen,
                    &spec.options.seen_options(po.validation, &moves),
                );
                if let Some(m) = memo {
                    // another thread may have set it: the same candidates
                    let _ = m.candidates.set(c.clone());
                }
                c
            }
        };
        let sets: Vec<GraspSet> = worlds
            .iter()
            .zip(&tasks)
            .enumerate()
            .map(|(arm, (w, task))| {
                let mut eopts = spec.options.eval_options(
                    po.strategy.ranking(po.seed),
                    po.seed,
                    po.validation,
                    task,
                );
                eopts.ik_memo = memo.and_then(|m| m.ik.get(arm).cloned());
                if hold == HoldStage::Tried {
                    eopts.hold = None;
                }
                grasp_gen::evaluate(
                    &candidates,
                    hand,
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
            .collect::<Result<_, _>>()
            .map_err(|e| fail(e.into()))?;
        let grasp_time = t1.elapsed();
        Ok(Grasps {
            candidates,
            object,
            survey,
            arms: self
                .scene
                .arms
                .iter()
                .map(|a| a.name.clone())
                .zip(sets)
                .collect(),
            worlds,
            tasks,
            fit_time,
            grasp_time,
        })
    }

    /// The holding of grasp `g` of `object`, from the contacts of the
    /// candidate it came from, by `solver`: set up on the first grasp an arm
    /// tries (the object at its start and goal orientations) and reused for the
    /// next, as [`grasp_gen::evaluate`] reuses one per job.
    fn holding_of(
        &self,
        solver: &mut Option<grasp_gen::hold::HoldSolver>,
        candidates: &[grasp_gen::Candidate],
        object: &FittedObject,
        g: &grasp_gen::RankedGrasp,
        opts: &grasp_gen::hold::HoldOptions,
    ) -> Result<grasp_gen::hold::Holding, MotionError> {
        let failed = |e: &dyn std::fmt::Display| MotionError::Holding(e.to_string());
        let contacts = crate::motion::carry::grasp_contacts(candidates, g)?;
        let solver = match solver {
            Some(s) => s,
            None => {
                let hand = &self.scene.hand;
                let sq = &object.superquadric;
                let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)
                    .map_err(|e| failed(&e))?;
                let limit = grasp_gen::hold::grip_limit(hand).map_err(|e| failed(&e))?;
                let orientations = [object.start.rotation, object.goal.rotation];
                solver.insert(
                    grasp_gen::hold::HoldSolver::new(
                        usize::from(hand.fingers),
                        &local,
                        &orientations,
                        limit,
                        opts,
                    )
                    .map_err(|e| failed(&e))?,
                )
            }
        };
        solver.solve(&contacts).map_err(|e| failed(&e))
    }

    /// Runs the whole method on a cloud in the scene's cloud frame.
    ///
    /// # Errors
    /// As [`Pipeline::grasps_with`], and [`Error::Planning`] if no grasp of any arm
    /// plans (the message has the rejection counts and the planner's reasons).
    pub fn plan_with(&self, cloud: &[Point3<f64>], po: &PlanOptions) -> Result<Plan, Error> {
        self.plan_or_failure(cloud, po).map_err(|f| f.error)
    }

    /// [`Pipeline::plan_with`], returning on failure what was seen and tried
    /// besides the error.
    ///
    /// # Errors
    /// As [`Pipeline::plan_with`], in a [`PlanFailure`].
    pub fn plan_or_failure(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
    ) -> Result<Plan, Box<PlanFailure>> {
        match self.plan_inner(cloud, po, Handing::Never)? {
            Planned::Arm(plan) => Ok(*plan),
            Planned::Handover(_) => unreachable!("no handover was asked for"),
        }
    }

    /// Plans with one arm and, where no arm plans and the scene's
    /// [`HandoverMode`](crate::handover::HandoverMode) allows it (the
    /// default, with two arms or more), hands the object over between two
    /// ([`crate::handover`]): the plan `goalgrasp plan` prints.
    ///
    /// # Errors
    /// As [`Pipeline::plan_or_failure`]; where the handover was tried too,
    /// [`PlanningError::NoHandover`] saying which arm reaches which end.
    pub fn plan_any(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
    ) -> Result<Planned, Box<PlanFailure>> {
        let mode = self.scene.spec.options.handover;
        let handing = if mode == crate::handover::HandoverMode::Never || self.scene.arms.len() < 2 {
            Handing::Never
        } else {
            Handing::IfNoArm
        };
        self.plan_inner(cloud, po, handing)
    }

    /// Hands the object over between two arms whether or not one arm could
    /// do it alone (the single-arm plans are not tried).
    ///
    /// # Errors
    /// As [`Pipeline::grasps_with`]; [`PlanningError::NoHandover`].
    pub fn plan_handover(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
    ) -> Result<HandoverPlanned, Box<PlanFailure>> {
        match self.plan_inner(cloud, po, Handing::Only)? {
            Planned::Handover(h) => Ok(*h),
            Planned::Arm(_) => unreachable!("only a handover was asked for"),
        }
    }

    fn plan_inner(
        &self,
        cloud: &[Point3<f64>],
        po: &PlanOptions,
        handing: Handing,
    ) -> Result<Planned, Box<PlanFailure>> {
        let t0 = Instant::now();
        let g = self.grasps_checked(cloud, po, HoldStage::Tried)?;
        self.plan_grasps_handing(g, po, t0, handing, false)
    }

    /// The grasps of a fitted object ([`Pipeline::grasps_of`], the holding
    /// checked as the planner tries them) in `worlds`: what
    /// [`Pipeline::plan_step_grasps`] plans from.
    pub(crate) fn grasps_for_plan(
        &self,
        object: FittedObject,
        survey: sq_fit::objects::Survey,
        worlds: Vec<CollisionWorld>,
        po: &PlanOptions,
        fit_time: Duration,
        memo: &TaskMemo,
    ) -> Result<Grasps, Box<PlanFailure>> {
        self.grasps_of(
            object,
            survey,
            worlds,
            po,
            HoldStage::Tried,
            fit_time,
            Some(memo),
        )
    }

    /// Whether a sequence step's `plan`, made in the world another order left
    /// (other objects placed), is also collision-free in `worlds` (every
    /// arm's, for the same object): [`crate::motion::recheck`] of the kept
    /// arm's motion with its hand on its grasp and the plan's object, as
    /// [`Pipeline::plan_step_grasps`] planned it (back home at the end).
    ///
    /// # Errors
    /// Why it is not, in words.
    pub(crate) fn recheck_step(
        &self,
        plan: &Plan,
        worlds: &[CollisionWorld],
        po: &PlanOptions,
    ) -> Result<(), String> {
        let (Some((_, grasp)), Some(motion)) = (plan.grasp(), plan.paths()) else {
            return Err("the plan holds no motion".into());
        };
        let k = plan.chosen;
        let (Some(arm), Some(world)) = (self.scene.arms.get(k), worlds.get(k)) else {
            return Err(format!("the plan's arm {k} is not in the scene"));
        };
        let object = &plan.object;
        let task = self.scene.task(arm, object.shapes.clone(), po.seed);
        let mut problem =
            PickPlaceProblem::for_grasp(world, &task, object.start, object.goal, grasp, &arm.home);
        problem.return_home = true;
        let mopts = self
            .scene
            .motion_options(po.seed, self.scene.spec.options.planner_iterations);
        crate::motion::recheck(&problem, motion, &mopts)
    }

    /// A task of a sequence once its grasps are ranked (`t0`: when the task
    /// started): as [`Pipeline::plan_or_failure`], every arm tries its grasps
    /// in rank order and the arm [`choose_arm`] picks is kept, and each plan
    /// ends back at home ([`crate::motion::Phase::Return`]), where the next
    /// task starts.
    pub(crate) fn plan_step_grasps(
        &self,
        g: Grasps,
        po: &PlanOptions,
        t0: Instant,
    ) -> Result<Plan, Box<PlanFailure>> {
        match self.plan_grasps_handing(g, po, t0, Handing::Never, true)? {
            Planned::Arm(plan) => Ok(*plan),
            Planned::Handover(_) => unreachable!("no handover was asked for"),
        }
    }

    /// The rank-order loop of every arm and the choice of the arm, handing the
    /// object over as `handing` says and going back home after the retreat
    /// if `return_home`.
    fn plan_grasps_handing(
        &self,
        g: Grasps,
        po: &PlanOptions,
        t0: Instant,
        handing: Handing,
        return_home: bool,
    ) -> Result<Planned, Box<PlanFailure>> {
        let spec = &self.scene.spec;
        let Grasps {
            candidates,
            object,
            survey,
            arms: sets,
            worlds,
            tasks,
            fit_time,
            grasp_time,
        } = g;
        let sq = &object.superquadric;
        let t2 = Instant::now();
        let hand_over = |arms: Vec<ArmOutcome>, single: Option<Error>| {
            let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon)
                .map_err(|e| PlanFailure::seen(e.into(), Some(&survey), Some(&object)))?;
            let problem = crate::handover::HandoverProblem {
                scene: &self.scene,
                worlds: &worlds,
                tasks: &tasks,
                candidates: &candidates,
                object: &local,
                start: object.start,
                goal: object.goal,
                seed: po.seed,
                validation: po.validation,
            };
            match crate::handover::plan_handover(
                &problem,
                &crate::handover::HandoverOptions::default(),
            ) {
                Ok(handover) => Ok(Planned::Handover(Box::new(HandoverPlanned {
                    object: object.clone(),
                    arms,
                    handover,
                    validation: po.validation,
                    timings: Timings {
                        fit: fit_time,
                        grasps: grasp_time,
                        planning: t2.elapsed(),
                        total: t0.elapsed(),
                    },
                }))),
                Err(e) => {
                    let error = match (e, single) {
                        (Error::Planning(PlanningError::NoHandover(mut f)), Some(s)) => {
                            f.single = Some(s.to_string());
                            PlanningError::NoHandover(f).into()
                        }
                        (e, _) => e,
                    };
                    // what the single arms tried stays in the failure's picture and recording
                    Err(Box::new(PlanFailure {
                        error,
                        survey: Some(survey.clone()),
                        object: Some(object.clone()),
                        arms,
                    }))
                }
            }
        };
        if handing == Handing::Only {
            return hand_over(Vec::new(), None);
        }
        let max_detour = spec.options.max_detour;
        let shoulders: Vec<f64> = self
            .scene
            .arms
            .iter()
            .map(|arm| {
                let shoulder = arm
                    .model
                    .joints
                    .first()
                    .map_or(nalgebra::Vector3::zeros(), |j| j.origin.p);
                let flat = |t: &nalgebra::Translation3<f64>| (t.vector - shoulder).xy().norm();
                flat(&object.start.translation) + flat(&object.goal.translation)
            })
            .collect();
        let best_mg: Vec<f64> = sets
            .iter()
            .map(|(_, set)| {
                set.grasps
                    .iter()
                    .map(|g| g.m_g_goal)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        let outranking = |k: usize, success: Option<&(usize, PickPlace)>, set: &GraspSet| {
            success.is_some_and(|(rank, p)| {
                outranks(
                    k,
                    set.grasps[*rank].m_g_goal,
                    p.detour(),
                    &shoulders,
                    &best_mg,
                    max_detour,
                )
            })
        };
        // the arms plan side by side; once one has a plan no other can beat
        // (`outranks`), the others' searches stop
        let stop = crate::birrt::Stop::new();
        let mut tried: Vec<(ArmOutcome, Vec<(usize, grasp_gen::hold::Holding)>)> = sets
            .into_par_iter()
            .enumerate()
            .map(|(k, (_, set))| {
                let arm = &self.scene.arms[k];
                let mut mopts = self
                    .scene
                    .motion_options(po.seed, spec.options.planner_iterations);
                mopts.planner.stop = Some(stop.clone());
                let hold = spec.options.hold_options(&self.scene.hand);
                let mut solver = None;
                let mut holdings = Vec::new();
                let attempt = try_in_rank_order(
                    set.grasps.iter().take_while(|_| !stop.requested()),
                    spec.options.max_grasps_tried,
                    mopts.max_detour,
                    |rank, g| {
                        if let Some(h) = &hold {
                            let held = self.holding_of(&mut solver, &candidates, &object, g, h)?;
                            holdings.push((rank, held));
                            if held.margin < h.min_margin {
                                return Err(MotionError::CannotHold {
                                    margin: held.margin,
                                    min: h.min_margin,
                                });
                            }
                        }
                        let carried = hold
                            .as_ref()
                            .map(|h| {
                                CarryHold::of(
                                    &candidates,
                                    &object.superquadric,
                                    g,
                                    &self.scene.hand,
                                    h,
                                )
                            })
                            .transpose()?;
                        let mut problem = PickPlaceProblem::for_grasp(
                            &worlds[k],
                            &tasks[k],
                            object.start,
                            object.goal,
                            g,
                            &arm.home,
                        );
                        problem.return_home = return_home;
                        problem.hold = carried.as_ref();
                        plan_pick_place(&problem, &mopts)
                    },
                );
                if outranking(k, attempt.success.as_ref(), &set) {
                    stop.request();
                }
                let outcome = ArmOutcome {
                    arm: arm.name.clone(),
                    grasps: set,
                    success: attempt.success,
                    failures: attempt.failures,
                    detours: attempt.detours,
                    shoulder_distance: shoulders[k],
                    outranked_by: None,
                };
                (outcome, holdings)
            })
            .collect();
        // The arms another outranks report no plan, whether their search was
        // stopped or had ended first: the report does not depend on the timing.
        let by = (0..tried.len()).find(|&k| {
            let (a, _) = &tried[k];
            outranking(k, a.success.as_ref(), &a.grasps)
        });
        let arms: Vec<ArmOutcome> = tried
            .drain(..)
            .enumerate()
            .map(|(k, (mut a, holdings))| {
                if by.is_some_and(|b| b != k) {
                    a.success = None;
                    a.failures.clear();
                    a.detours.clear();
                    a.outranked_by = by;
                } else {
                    for (rank, held) in holdings {
                        if let Some(g) = a.grasps.grasps.get_mut(rank) {
                            g.holding = Some(held);
                        }
                    }
                }
                a
            })
            .collect();
        let plan_time = t2.elapsed();
        let Some(chosen) = choose_arm(&arms, max_detour) else {
            let error: Error = PlanningError::NoGrasp {
                scale: sq.scale.into(),
                epsilon: sq.epsilon,
                arms: arms
                    .iter()
                    .map(|a| ArmFailure::new(&a.arm, &a.grasps, &a.failures))
                    .collect(),
            }
            .into();
            if handing == Handing::IfNoArm {
                return hand_over(arms, Some(error));
            }
            return Err(Box::new(PlanFailure {
                error,
                survey: Some(survey),
                object: Some(object),
                arms,
            }));
        };
        Ok(Planned::Arm(Box::new(Plan {
            object,
            arms,
            chosen,
            validation: po.validation,
            max_detour,
            timings: Timings {
                fit: fit_time,
                grasps: grasp_time,
                planning: plan_time,
                total: t0.elapsed(),
            },
        })))
    }
}

/// Whether [`Pipeline::plan_inner`] hands the object over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Handing {
    /// One arm only.
    Never,
    /// Where no arm plans alone.
    IfNoArm,
    /// Always (no single-arm plan).
    Only,
}

/// What [`Pipeline::plan_any`] planned.
#[derive(Clone, Debug)]
pub enum Planned {
    /// One arm does both ends.
    Arm(Box<Plan>),
    /// One arm hands the object to another.
    Handover(Box<HandoverPlanned>),
}

/// A handover planned on a cloud.
#[derive(Clone, Debug)]
pub struct HandoverPlanned {
    /// The recovered object.
    pub object: FittedObject,
    /// The single-arm attempts that failed before it (empty from
    /// [`Pipeline::plan_handover`]).
    pub arms: Vec<ArmOutcome>,
    /// The handover.
    pub handover: crate::handover::HandoverPlan,
    /// The checks the grasps passed.
    pub validation: Validation,
    /// Timings (planning: the single-arm attempts and the handover).
    pub timings: Timings,
}

/// Rejection counts by reason, as the CLI, the JSON summary and Python print
/// them: `aperture` (the hand's closing, all its reasons), then every
/// [`Reason`](grasp_gen::Reason) by its key.
pub fn rejection_counts(r: &Rejections) -> Vec<(&'static str, usize)> {
    std::iter::once(("aperture", r.aperture()))
        .chain(r.counts().into_iter().map(|(k, n)| (k.key(), n)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp_gen::Reason;

    #[test]
    fn an_arm_outranks_the_others_only_when_nearest_straight_and_close_to_their_best() {
        let (near, far) = (0.7, 1.4);
        let m = 1.0 - ARM_MG_MARGIN;
        // nearest, straight, m_g at the margin of the other's best: outranks
        assert!(outranks(1, m * 0.1, 1.2, &[far, near], &[0.1, 0.05], 2.0));
        // just below the margin: the other arm could still be kept
        assert!(!outranks(
            1,
            m * 0.1 - 1e-9,
            1.2,
            &[far, near],
            &[0.1, 0.05],
            2.0
        ));
        // its motion goes round: a straight plan of the other could win
        assert!(!outranks(1, 0.1, 2.5, &[far, near], &[0.1, 0.1], 2.0));
        // not the nearest, or tied: the other would be kept if it planned straight
        assert!(!outranks(0, 0.1, 1.2, &[far, near], &[0.1, 0.1], 2.0));
        assert!(!outranks(0, 0.1, 1.2, &[near, near], &[0.1, 0.1], 2.0));
        // three arms: every other must be farther and within reach of the margin
        assert!(outranks(
            0,
            0.1,
            1.0,
            &[0.5, 0.9, 1.3],
            &[0.1, 0.12, 0.14],
            2.0
        ));
        assert!(!outranks(
            0,
            0.1,
            1.0,
            &[0.5, 0.9, 1.3],
            &[0.1, 0.12, 0.15],
            2.0
        ));
        // an arm that keeps no grasp cannot be kept
        assert!(outranks(
            0,
            0.01,
            1.0,
            &[0.5, 0.9],
            &[0.01, f64::NEG_INFINITY],
            2.0
        ));
    }

    #[test]
    fn choosing_another_object_is_checked_as_a_scene_file_is() {
        let scene = Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, std::path::Path::new("."))
            .expect("the demo scene loads");
        let p = Pipeline::new(scene).expect("the demo pipeline builds");
        let by_id = p.choosing(Some(1), None).expect("an id alone is a choice");
        assert_eq!(by_id.scene().spec.object.id, Some(1));
        assert_eq!(by_id.scene().spec.object.near, None);
        // the scene's own choice is replaced, not added to
        let back = by_id
            .choosing(None, Some([0.5, -0.3, 0.8]))
            .expect("a point alone");
        assert_eq!(back.scene().spec.object.id, None);
        assert_eq!(back.worlds.len(), p.worlds.len());
        let both = p.choosing(Some(1), Some([0.5, -0.3, 0.8])).unwrap_err();
        assert!(
            both.to_string().contains("not together with object.near"),
            "{both}"
        );
        let nan = p.choosing(None, Some([f64::NAN, 0.0, 0.0])).unwrap_err();
        assert!(nan.to_string().contains("object.near.x"), "{nan}");
    }

    #[test]
    fn rejection_counts_name_every_reason_once_and_add_up() {
        let r = Rejections {
            too_wide: 1,
            too_narrow: 2,
            no_contact: 3,
            slip: 4,
            palm: 5,
            hand_collision_goal: 6,
            hand_collision_start: 7,
            no_ik_goal: 8,
            no_ik_start: 9,
            ..Rejections::default()
        };
        let c = rejection_counts(&r);
        assert_eq!(c.len(), 1 + Reason::ALL.len());
        assert_eq!(c[0], ("aperture", 15));
        assert!(c.contains(&("slip", 4)));
        assert_eq!(c[1..].iter().map(|(_, n)| n).sum::<usize>(), r.total());
    }
}
