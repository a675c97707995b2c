//! Reach and transport for one grasp: the IK-BiRRT of [`birrt`] on the collision
//! world of [`kinematics`], with a pre-grasp approach, a lift and a lowering.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::birrt::{self, Goal, PlannerOptions, Space};
use crate::kinematics::{self, CollisionWorld, Data, Geometry, IkOptions, Model, SamplerOptions};

/// Options of [`plan_pick_place`].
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
#[derive(Debug, thiserror::Error)]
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
    #[error("cannot lift the object from its start ({roots} grasp configurations: {no_ik} without a lift IK, {blocked} lifted poses in collision{}, {path_blocked} lifts blocked on the way)", first(.contact))]
    NoLift {
        /// Grasp configurations (approach roots) tried.
        roots: usize,
        /// Without an IK solution of the lifted pose near them.
        no_ik: usize,
        /// Whose lifted configuration is in collision.
        blocked: usize,
        /// The first contact of a lifted configuration.
        contact: Option<String>,
        /// Whose straight lift is blocked between the ends.
        path_blocked: usize,
    },
    /// No collision-free configuration above the goal with a free lowering.
    #[error("no collision-free lowering onto the goal ({solutions} goal IK solutions: {no_ik} without an IK above the goal, {blocked} above the goal in collision{}, {path_blocked} lowerings blocked)", first(.contact))]
    NoLowering {
        /// Goal IK solutions tried.
        solutions: usize,
        /// Without an IK solution above the goal near them.
        no_ik: usize,
        /// Whose configuration above the goal is in collision.
        blocked: usize,
        /// The first contact above the goal.
        contact: Option<String>,
        /// Whose straight lowering is blocked.
        path_blocked: usize,
    },
    /// The reach search failed.
    #[error("reach: {0}")]
    Reach(birrt::Error),
    /// The transport search failed.
    #[error("transport: {0}")]
    Transport(birrt::Error),
    /// The world could not be built (bad geometry).
    #[error("{0}")]
    World(#[from] kinematics::Error),
}

/// Misses of the lift or lowering checks, by reason, for [`MotionError`].
#[derive(Default)]
struct Tally {
    no_ik: usize,
    blocked: usize,
    contact: Option<String>,
    path_blocked: usize,
}

fn first(c: &Option<String>) -> String {
    c.as_ref()
        .map_or(String::new(), |c| format!(" (first: {c})"))
}

/// Solves IK for `target` near `near` (warm start, few restarts).
/// A pre-grasp configuration and the grasp configuration it approaches, either
/// missing where its IK did not converge.
type PrePair = (Option<Vec<f64>>, Option<Vec<f64>>);

fn ik_near(model: &Model, d: &mut Data, target: &Isometry3<f64>, near: &[f64]) -> Option<Vec<f64>> {
    let opts = IkOptions {
        max_iterations: 200,
        iterations_per_start: 100,
        // the first start is the nearby guess: let it finish before any restart
        stall_window: 0,
        ..IkOptions::default()
    };
    model
        .ik(d, target, Some(near), &opts)
        .ok()
        .map(|s| s.q)
        .filter(|q| q.iter().zip(near).all(|(a, b)| (a - b).abs() < 1.0))
}

/// Plans reach and transport for one grasp.
///
/// `world` holds the robot, table and obstacles (not the object). The object of
/// `geometry` (object frame) rests at `object_start` and must go to `object_goal`;
/// `object_to_tool` is the grasp (the arm's tool frame in the object frame, what
/// IK solves for); `start_solutions` / `goal_solutions` are IK
/// solutions of the grasp at the start and at the goal (the goal set roots).
///
/// # Errors
/// A [`MotionError`] saying which phase failed and why.
pub fn plan_pick_place(
    world: &CollisionWorld,
    geometry: &Geometry,
    object_start: &Isometry3<f64>,
    object_goal: &Isometry3<f64>,
    object_to_tool: &Isometry3<f64>,
    start_solutions: &[Vec<f64>],
    goal_solutions: &[Vec<f64>],
    home: &[f64],
    opts: &MotionOptions,
) -> Result<PickPlace, MotionError> {
    let t0 = Instant::now();
    let model = world.model().as_ref();
    let space = Space::from_model(model).map_err(MotionError::Reach)?;
    let touch: Vec<&str> = opts.touch_links.iter().map(String::as_str).collect();
    let res = opts.planner.resolution;

    // Reach world: the object is an obstacle the hand may touch only on the final approach.
    let mut reach_world = world.clone();
    reach_world.add_obstacle(crate::kinematics::Obstacle {
        name: "object".into(),
        pose: *object_start,
        geometry: geometry.clone(),
    })?;
    let mut approach_world = reach_world.clone();
    for l in &touch {
        approach_world.allow("object", l);
    }
    let grasp_start = object_start * object_to_tool;
    // Pre-grasp roots, each with a free straight approach to a grasp configuration.
    // First from the grasp's own IK solutions (warm IK of the retreated pose), then,
    // if none works, from a fresh IK sample of the pre-grasp pose (warm IK back to
    // the grasp), and at half the retreat.
    let mut roots = Vec::new();
    let mut approaches = Vec::new();
    let (mut no_ik, mut pre_blocked, mut approach_blocked) = (0, 0, 0);
    let (mut pre_contact, mut approach_contact) = (None, None);
    let mut cd = reach_world.data();
    let mut kd = model.data();
    let retreats = if opts.pregrasp > 0.0 {
        vec![opts.pregrasp, opts.pregrasp * 0.5]
    } else {
        vec![0.0]
    };
    'retreats: for retreat in retreats {
        let pregrasp_pose = grasp_start
            * Isometry3::from_parts(Translation3::new(0.0, 0.0, -retreat), Default::default());
        // Stage 0: from the grasp's own IK solutions; stage 1, only if stage 0 gave no
        // root: a fresh IK sample of the pre-grasp pose, each solved back to the grasp.
        for stage in 0..2 {
            let pairs: Vec<PrePair> = if stage == 0 {
                start_solutions
                    .iter()
                    .map(|q| {
                        let pre = if retreat > 0.0 {
                            ik_near(model, &mut kd, &pregrasp_pose, q)
                        } else {
                            Some(q.clone())
                        };
                        (pre, Some(q.clone()))
                    })
                    .collect()
            } else if roots.is_empty() && retreat > 0.0 {
                let so = SamplerOptions {
                    solutions: 24,
                    branch_seeds: 3,
                    ..SamplerOptions::default()
                };
                reach_world
                    .ik_solutions(&pregrasp_pose, &so, opts.planner.seed)
                    .map(|s| s.solutions)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|pre| {
                        let q = ik_near(model, &mut kd, &grasp_start, &pre);
                        (Some(pre), q)
                    })
                    .collect()
            } else {
                break;
            };
            for (pre, grasp) in pairs {
                let (Some(pre), Some(q)) = (pre, grasp) else {
                    no_ik += 1;
                    continue;
                };
                if let Some(c) = reach_world.check(&mut cd, &pre) {
                    pre_blocked += 1;
                    pre_contact.get_or_insert(c.to_string());
                    continue;
                }
                match birrt::straight_line(&space, &approach_world, &pre, &q, res) {
                    Ok(seg) => {
                        roots.push(pre);
                        approaches.push(seg);
                    }
                    Err(e) => {
                        approach_blocked += 1;
                        approach_contact.get_or_insert(e.to_string());
                    }
                }
                if roots.len() >= 16 {
                    break 'retreats;
                }
            }
        }
        if !roots.is_empty() {
            break;
        }
    }
    if roots.is_empty() {
        return Err(MotionError::NoApproach {
            solutions: start_solutions.len(),
            no_ik,
            pre_blocked,
            pre_contact,
            approach_blocked,
            approach_contact,
        });
    }
    // Transport world: the object rides in the hand.
    let tool_to_object = object_to_tool.inverse();
    let mut carry = world.clone();
    carry.attach("object", geometry, &tool_to_object, &touch)?;
    let mut carry_ends = carry.clone();
    if let Some(t) = &opts.table {
        carry_ends.allow("object", t);
    }
    let up = Isometry3::from_parts(
        Translation3::from(Vector3::new(0.0, 0.0, opts.lift)),
        Default::default(),
    );
    // A grasp configuration that cannot lift the object is no goal for the reach:
    // check each root's lift before searching, so the reach ends where the
    // transport can begin (and a grasp whose every root fails costs no search).
    let mut carry_data = carry.data();
    // The straight vertical move between `q` and the configuration near it that
    // puts the tool at `pose` (carrying the object): that configuration and the
    // segment, from `q` when lifting, onto `q` when lowering; a miss is tallied.
    let mut vertical = |q: &[f64], pose: &Isometry3<f64>, lifting: bool, t: &mut Tally| {
        let Some(v) = ik_near(model, &mut kd, pose, q) else {
            t.no_ik += 1;
            return None;
        };
        if let Some(c) = carry.check(&mut carry_data, &v) {
            t.blocked += 1;
            t.contact.get_or_insert(c.to_string());
            return None;
        }
        let (a, b) = if lifting { (q, &v[..]) } else { (&v[..], q) };
        match birrt::straight_line(&space, &carry_ends, a, b, res) {
            Ok(seg) => Some((v, seg)),
            Err(_) => {
                t.path_blocked += 1;
                None
            }
        }
    };
    let lifted = up * grasp_start;
    let mut lifts = Vec::with_capacity(roots.len());
    let mut lift_tally = Tally::default();
    let mut kept = 0;
    for i in 0..roots.len() {
        let grasp_q = approaches[i]
            .last()
            .cloned()
            .unwrap_or_else(|| roots[i].clone());
        if let Some(l) = vertical(&grasp_q, &lifted, true, &mut lift_tally) {
            roots.swap(kept, i);
            approaches.swap(kept, i);
            lifts.push(l);
            kept += 1;
        }
    }
    if kept == 0 {
        let Tally {
            no_ik,
            blocked,
            contact,
            path_blocked,
        } = lift_tally;
        return Err(MotionError::NoLift {
            roots: roots.len(),
            no_ik,
            blocked,
            contact,
            path_blocked,
        });
    }
    roots.truncate(kept);
    approaches.truncate(kept);
    let above_goal = up * (object_goal * object_to_tool);
    let mut above = Vec::new();
    let mut lowerings = Vec::new();
    let mut lower_tally = Tally::default();
    for q in goal_solutions {
        if let Some((a, seg)) = vertical(q, &above_goal, false, &mut lower_tally) {
            above.push(a);
            lowerings.push(seg);
            if above.len() >= 16 {
                break;
            }
        }
    }
    if above.is_empty() {
        let Tally {
            no_ik,
            blocked,
            contact,
            path_blocked,
        } = lower_tally;
        return Err(MotionError::NoLowering {
            solutions: goal_solutions.len(),
            no_ik,
            blocked,
            contact,
            path_blocked,
        });
    }
    let reach = birrt::plan(
        &space,
        &reach_world,
        home,
        Goal::Set {
            initial: roots,
            sampler: None,
        },
        &opts.planner,
    )
    .map_err(MotionError::Reach)?;
    let k = reach.goal_index.min(approaches.len() - 1);
    let mut reach_path = reach.path;
    reach_path.extend(approaches[k].iter().skip(1).cloned());
    let (lift_q, lift_seg) = lifts.swap_remove(k);
    let transport = birrt::plan(
        &space,
        &carry,
        &lift_q,
        Goal::Set {
            initial: above,
            sampler: None,
        },
        &opts.planner,
    )
    .map_err(MotionError::Transport)?;
    let g = transport.goal_index.min(lowerings.len() - 1);
    let mut transport_path = lift_seg;
    transport_path.extend(transport.path.iter().skip(1).cloned());
    transport_path.extend(lowerings[g].iter().skip(1).cloned());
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
