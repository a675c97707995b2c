//! Reach and transport for one grasp: the IK-BiRRT of [`birrt`] on the collision
//! world of [`kinematics`], with a pre-grasp approach, a lift and a lowering.
//!
//! [`plan_pick_place`] runs the phases in the order that fails cheapest first:
//! the approach roots ([`phases::approach_roots`]), the lift from each root and
//! the lowering at the goal ([`phases::Vertical`]) are straight moves checked
//! before any search; only then do the reach and the transport searches run.
//! [`try_in_rank_order`] tries grasps until one plans; the pipeline and the
//! study both call it.

use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::birrt::{self, Goal, PlannerOptions, Space};
use crate::grasp_gen::RankedGrasp;
use crate::kinematics::{self, CollisionWorld, Geometry, IkOptions, Obstacle, SamplerOptions};
use crate::sq_fit::Superquadric;

mod order;
pub mod phases;

pub use order::{try_in_rank_order, Attempt, Failure};

/// Options of [`plan_pick_place`]: the task's lengths, the search, and the
/// budgets of the straight-move checks.
#[derive(Clone, Debug)]
pub struct MotionOptions {
    /// The IK-BiRRT's options (seed, budget, step, resolution).
    pub planner: PlannerOptions,
    /// Pre-grasp retreat along the tool's −z from the grasp (m); 0 plans straight to the grasp.
    pub pregrasp: f64,
    /// Lift of the object above its start, and above its goal before lowering (m).
    pub lift: f64,
    /// Links of the arm the object may touch (the hand and fingers).
    pub touch_links: Vec<String>,
    /// Name of the table obstacle the object may touch at the ends of the transport.
    pub table: Option<String>,
    /// Most roots each search end gets (approach roots, configurations above
    /// the goal): enough branches of the self-motion for the search to choose
    /// from, few enough that the checks stay cheap.
    pub max_roots: usize,
    /// The fresh IK sample of the pre-grasp pose, drawn only when no grasp IK
    /// solution leads to a free pre-grasp.
    pub pregrasp_sampler: SamplerOptions,
    /// The warm-started IK that follows a straight move from a known
    /// configuration (pre-grasp, lift, above the goal). Its first start is the
    /// nearby configuration, so the stall cut is off.
    pub warm_ik: IkOptions,
    /// Largest change of any joint a warm IK may make (rad): a larger one is a
    /// jump to another branch, which the straight move would not follow.
    pub warm_ik_window: f64,
    /// The shorter retreat tried when no root is found at [`Self::pregrasp`],
    /// as a fraction of it.
    pub pregrasp_fallback: f64,
}

impl Default for MotionOptions {
    fn default() -> Self {
        Self {
            planner: PlannerOptions {
                max_iterations: 3000,
                ..PlannerOptions::default()
            },
            pregrasp: 0.06,
            lift: 0.05,
            touch_links: Vec::new(),
            table: Some("table".into()),
            max_roots: 16,
            pregrasp_sampler: SamplerOptions {
                solutions: 24,
                branch_seeds: 3,
                ..SamplerOptions::default()
            },
            warm_ik: IkOptions {
                max_iterations: 200,
                iterations_per_start: 100,
                stall_window: 0,
                ..IkOptions::default()
            },
            warm_ik_window: 1.0,
            pregrasp_fallback: 0.5,
        }
    }
}

/// A planned pick-and-place for one grasp.
#[derive(Clone, Debug)]
pub struct PickPlace {
    /// Home → pre-grasp (planned) → grasp (straight approach).
    pub reach: Vec<Vec<f64>>,
    /// Grasp → lift (straight) → above the goal (planned) → goal (straight lowering).
    pub transport: Vec<Vec<f64>>,
    /// Path steps of both phases (the paper's measure).
    pub steps: usize,
    /// Joint-space length of both phases (rad).
    pub length: f64,
    /// Planning time.
    pub time: Duration,
}

/// Why a grasp could not be planned.
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MotionError {
    /// No collision-free pre-grasp / grasp configuration with a free approach.
    #[error("no collision-free approach to the grasp at the start ({solutions} IK solutions: {no_ik} without a pre-grasp IK, {pre_blocked} pre-grasps in collision{}, {approach_blocked} approaches blocked{})", first(.pre_contact), first(.approach_contact))]
    NoApproach {
        /// Grasp IK solutions tried.
        solutions: usize,
        /// Without an IK solution of the pre-grasp near them.
        no_ik: usize,
        /// Whose pre-grasp configuration is in collision.
        pre_blocked: usize,
        /// The first contact at a pre-grasp.
        pre_contact: Option<String>,
        /// Whose straight approach is blocked.
        approach_blocked: usize,
        /// The first blocked approach's reason.
        approach_contact: Option<String>,
    },
    /// No grasp configuration with a free straight lift of the object.
    #[error("cannot lift the object from its start ({roots} grasp configurations: {} without a lift IK, {} lifted poses in collision{}, {} lifts blocked on the way)", .misses.no_ik, .misses.blocked, first(&.misses.contact), .misses.path_blocked)]
    NoLift {
        /// Grasp configurations (approach roots) tried.
        roots: usize,
        /// Why each missed: no IK of the lifted pose near it, the lifted
        /// configuration in collision, the straight lift blocked on the way.
        misses: Misses,
    },
    /// No collision-free configuration above the goal with a free lowering.
    #[error("no collision-free lowering onto the goal ({solutions} goal IK solutions: {} without an IK above the goal, {} above the goal in collision{}, {} lowerings blocked)", .misses.no_ik, .misses.blocked, first(&.misses.contact), .misses.path_blocked)]
    NoLowering {
        /// Goal IK solutions tried.
        solutions: usize,
        /// Why each missed: no IK above the goal near it, the configuration
        /// above the goal in collision, the straight lowering blocked.
        misses: Misses,
    },
    /// The reach search failed.
    #[error("reach: {0}")]
    Reach(birrt::Error),
    /// The transport search failed.
    #[error("transport: {0}")]
    Transport(birrt::Error),
    /// The world could not be built (bad geometry).
    #[error("{0}")]
    World(#[source] Arc<kinematics::Error>),
}

impl From<kinematics::Error> for MotionError {
    fn from(e: kinematics::Error) -> Self {
        MotionError::World(Arc::new(e))
    }
}

/// Why the candidates of a vertical move (lift or lowering) were dropped.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Misses {
    /// Without a warm IK solution of the moved pose near them.
    pub no_ik: usize,
    /// Whose moved configuration is in collision.
    pub blocked: usize,
    /// The first contact of a moved configuration.
    pub contact: Option<String>,
    /// Whose straight move is blocked between the ends.
    pub path_blocked: usize,
}

fn first(c: &Option<String>) -> String {
    c.as_ref()
        .map_or(String::new(), |c| format!(" (first: {c})"))
}

/// The collision geometry of a superquadric object in its own frame: the convex
/// hull of its surface sampled on a 12 × 12 (η, ω) grid. The pipeline (for the
/// fitted object) and the study (for its known objects) both check with it.
pub fn object_geometry(sq: &Superquadric) -> Geometry {
    let local = Superquadric {
        pose: Isometry3::identity(),
        ..*sq
    };
    Geometry::Convex {
        points: local.hull_points(12),
    }
}

/// One grasp's pick-and-place task.
#[derive(Clone, Copy, Debug)]
pub struct PickPlaceProblem<'a> {
    /// The robot, table and obstacles (not the object).
    pub world: &'a CollisionWorld,
    /// The object's collision geometry in its own frame.
    pub geometry: &'a Geometry,
    /// The object's frame at the start (world frame).
    pub object_start: Isometry3<f64>,
    /// The object's frame at the goal (world frame).
    pub object_goal: Isometry3<f64>,
    /// The grasp: the arm's tool frame in the object frame (what IK solves for).
    pub object_to_tool: Isometry3<f64>,
    /// IK solutions of the grasp at the start (the approach's roots come from them).
    pub start_solutions: &'a [Vec<f64>],
    /// IK solutions of the grasp at the goal (the lowering's roots).
    pub goal_solutions: &'a [Vec<f64>],
    /// The arm's configuration before the reach.
    pub home: &'a [f64],
}

impl<'a> PickPlaceProblem<'a> {
    /// The task of a ranked grasp (its tool pose and IK sets at both ends).
    pub fn for_grasp(
        world: &'a CollisionWorld,
        geometry: &'a Geometry,
        object_start: Isometry3<f64>,
        object_goal: Isometry3<f64>,
        grasp: &'a RankedGrasp,
        home: &'a [f64],
    ) -> Self {
        Self {
            world,
            geometry,
            object_start,
            object_goal,
            object_to_tool: object_start.inverse() * grasp.tool_start,
            start_solutions: &grasp.ik_start.solutions,
            goal_solutions: &grasp.ik_goal.solutions,
            home,
        }
    }
}

/// Plans reach and transport for one grasp.
///
/// # Errors
/// A [`MotionError`] saying which phase failed and why.
pub fn plan_pick_place(
    p: &PickPlaceProblem<'_>,
    opts: &MotionOptions,
) -> Result<PickPlace, MotionError> {
    let t0 = Instant::now();
    let model = p.world.model().as_ref();
    let space = Space::from_model(model).map_err(MotionError::Reach)?;
    let touch: Vec<&str> = opts.touch_links.iter().map(String::as_str).collect();

    // Reach world: the object is an obstacle the hand may touch only on the final approach.
    let mut reach_world = p.world.clone();
    reach_world.add_obstacle(Obstacle {
        name: "object".into(),
        pose: p.object_start,
        geometry: p.geometry.clone(),
    })?;
    let mut approach_world = reach_world.clone();
    for l in &touch {
        approach_world.allow("object", l);
    }
    let grasp_start = p.object_start * p.object_to_tool;
    let mut kd = model.data();
    let mut approaches = phases::approach_roots(
        &space,
        &reach_world,
        &approach_world,
        &grasp_start,
        p.start_solutions,
        opts,
        &mut kd,
    )?;

    // Transport world: the object rides in the hand.
    let mut carry = p.world.clone();
    carry.attach("object", p.geometry, &p.object_to_tool.inverse(), &touch)?;
    let mut carry_ends = carry.clone();
    if let Some(t) = &opts.table {
        carry_ends.allow("object", t);
    }
    let up = Isometry3::from_parts(
        Translation3::from(Vector3::new(0.0, 0.0, opts.lift)),
        Default::default(),
    );
    let mut vertical = phases::Vertical::new(&space, &carry, &carry_ends, opts, kd);
    // A grasp configuration that cannot lift the object is no goal for the reach:
    // check each root's lift before searching, so the reach ends where the
    // transport can begin (and a grasp whose every root fails costs no search).
    let mut lifts = vertical.lifts(&mut approaches, &(up * grasp_start))?;
    let lowerings =
        vertical.lowerings(p.goal_solutions, &(up * (p.object_goal * p.object_to_tool)))?;

    let reach = birrt::plan(
        &space,
        &reach_world,
        p.home,
        Goal::Set {
            initial: approaches.roots,
            sampler: None,
        },
        &opts.planner,
    )
    .map_err(MotionError::Reach)?;
    let k = reach.goal_index.min(approaches.segments.len() - 1);
    let mut reach_path = reach.path;
    reach_path.extend(approaches.segments[k].iter().skip(1).cloned());
    let (lift_q, lift_seg) = lifts.swap_remove(k);
    let transport = birrt::plan(
        &space,
        &carry,
        &lift_q,
        Goal::Set {
            initial: lowerings.above,
            sampler: None,
        },
        &opts.planner,
    )
    .map_err(MotionError::Transport)?;
    let g = transport.goal_index.min(lowerings.segments.len() - 1);
    let mut transport_path = lift_seg;
    transport_path.extend(transport.path.iter().skip(1).cloned());
    transport_path.extend(lowerings.segments[g].iter().skip(1).cloned());
    let length =
        birrt::path_length(&space, &reach_path) + birrt::path_length(&space, &transport_path);
    Ok(PickPlace {
        steps: reach_path.len().saturating_sub(1) + transport_path.len().saturating_sub(1),
        reach: reach_path,
        transport: transport_path,
        length,
        time: t0.elapsed(),
    })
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
    use crate::kinematics::{CollisionOptions, RobotDescription};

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
