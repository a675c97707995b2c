//! The straight moves of a pick-and-place, checked before any search: the
//! approach from a pre-grasp to the grasp, the lift from the grasp, and the
//! lowering onto the goal. Each keeps a tally of why candidates were dropped, so
//! a grasp that fails here says which check ended it.

use nalgebra::{Isometry3, Translation3};

use super::{Misses, MotionError, MotionOptions};
use crate::birrt::{self, Space};
use crate::kinematics::{CollisionData, CollisionWorld, Data, Model};

/// Solves IK for `target` near `near`: the warm start of [`MotionOptions::warm_ik`],
/// kept only if no joint moved more than [`MotionOptions::warm_ik_window`].
fn ik_near(
    model: &Model,
    d: &mut Data,
    target: &Isometry3<f64>,
    near: &[f64],
    opts: &MotionOptions,
) -> Option<Vec<f64>> {
    model
        .ik(d, target, Some(near), &opts.warm_ik)
        .ok()
        .map(|s| s.q)
        .filter(|q| {
            q.iter()
                .zip(near)
                .all(|(a, b)| (a - b).abs() < opts.warm_ik_window)
        })
}

/// Pre-grasp configurations with a free straight approach each: `roots[i]`
/// starts `segments[i]`, which ends at a grasp configuration.
#[derive(Clone, Debug, Default)]
pub struct Approaches {
    /// Pre-grasp configurations (the reach search's goal set).
    pub roots: Vec<Vec<f64>>,
    /// The straight approach from each root to its grasp configuration.
    pub segments: Vec<Vec<Vec<f64>>>,
}

impl Approaches {
    /// The grasp configuration that root `i` approaches.
    fn grasp_q(&self, i: usize) -> &[f64] {
        self.segments[i].last().unwrap_or(&self.roots[i])
    }

    fn swap(&mut self, a: usize, b: usize) {
        self.roots.swap(a, b);
        self.segments.swap(a, b);
    }

    fn truncate(&mut self, n: usize) {
        self.roots.truncate(n);
        self.segments.truncate(n);
    }
}

/// A pre-grasp configuration and the grasp configuration it approaches, either
/// missing where its IK did not converge.
type PrePair = (Option<Vec<f64>>, Option<Vec<f64>>);

/// Finds the approach roots of a grasp at `grasp_start` (tool pose, world).
///
/// First from the grasp's own IK solutions (warm IK of the retreated pose), then,
/// if none works, from a fresh IK sample of the pre-grasp pose (warm IK back to
/// the grasp), and then at [`MotionOptions::pregrasp_fallback`] of the retreat.
/// `reach_world` has the object as an obstacle; `approach_world` lets the hand
/// touch it.
///
/// # Errors
/// [`MotionError::NoApproach`] with the tally of every candidate dropped.
pub fn approach_roots(
    space: &Space,
    reach_world: &CollisionWorld,
    approach_world: &CollisionWorld,
    grasp_start: &Isometry3<f64>,
    start_solutions: &[Vec<f64>],
    opts: &MotionOptions,
    kd: &mut Data,
) -> Result<Approaches, MotionError> {
    let model = reach_world.model().as_ref();
    let res = opts.planner.resolution;
    let mut found = Approaches::default();
    let (mut no_ik, mut pre_blocked, mut approach_blocked) = (0, 0, 0);
    let (mut pre_contact, mut approach_contact) = (None, None);
    let mut cd = reach_world.data();
    let retreats = if opts.pregrasp > 0.0 {
        vec![opts.pregrasp, opts.pregrasp * opts.pregrasp_fallback]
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
                            ik_near(model, kd, &pregrasp_pose, q, opts)
                        } else {
                            Some(q.clone())
                        };
                        (pre, Some(q.clone()))
                    })
                    .collect()
            } else if found.roots.is_empty() && retreat > 0.0 {
                reach_world
                    .ik_solutions(&pregrasp_pose, &opts.pregrasp_sampler, opts.planner.seed)
                    .map(|s| s.solutions)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|pre| {
                        let q = ik_near(model, kd, grasp_start, &pre, opts);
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
                match birrt::straight_line(space, approach_world, &pre, &q, res) {
                    Ok(seg) => {
                        found.roots.push(pre);
                        found.segments.push(seg);
                    }
                    Err(e) => {
                        approach_blocked += 1;
                        approach_contact.get_or_insert(e.to_string());
                    }
                }
                if found.roots.len() >= opts.max_roots {
                    break 'retreats;
                }
            }
        }
        if !found.roots.is_empty() {
            break;
        }
    }
    if found.roots.is_empty() {
        return Err(MotionError::NoApproach {
            solutions: start_solutions.len(),
            no_ik,
            pre_blocked,
            pre_contact,
            approach_blocked,
            approach_contact,
        });
    }
    Ok(found)
}

/// The straight vertical moves with the object in the hand: the lift from a
/// grasp configuration and the lowering onto a goal configuration.
pub struct Vertical<'w> {
    space: &'w Space,
    /// The object attached to the hand.
    carry: &'w CollisionWorld,
    /// As `carry`, with the object allowed to touch the table (where it rests).
    carry_ends: &'w CollisionWorld,
    opts: &'w MotionOptions,
    kd: Data,
    cd: CollisionData,
}

/// A configuration reached by a vertical move and the move's segment.
pub type Move = (Vec<f64>, Vec<Vec<f64>>);

/// Configurations above the goal with a free straight lowering each:
/// `segments[i]` goes from `above[i]` down to a goal configuration.
#[derive(Clone, Debug, Default)]
pub struct Lowerings {
    /// Configurations with the tool above the goal (the transport's goal set).
    pub above: Vec<Vec<f64>>,
    /// The straight lowering from each onto its goal configuration.
    pub segments: Vec<Vec<Vec<f64>>>,
}

impl<'w> Vertical<'w> {
    /// The checker on the carrying worlds; `kd` is the arm's kinematic scratch.
    pub fn new(
        space: &'w Space,
        carry: &'w CollisionWorld,
        carry_ends: &'w CollisionWorld,
        opts: &'w MotionOptions,
        kd: Data,
    ) -> Self {
        Self {
            space,
            carry,
            carry_ends,
            opts,
            kd,
            cd: carry.data(),
        }
    }

    /// The straight vertical move between `q` and the configuration near it that
    /// puts the tool at `pose` (carrying the object): that configuration and the
    /// segment, from `q` when lifting, onto `q` when lowering; a miss is tallied.
    fn vertical(
        &mut self,
        q: &[f64],
        pose: &Isometry3<f64>,
        lifting: bool,
        t: &mut Misses,
    ) -> Option<Move> {
        let model = self.carry.model().as_ref();
        let Some(v) = ik_near(model, &mut self.kd, pose, q, self.opts) else {
            t.no_ik += 1;
            return None;
        };
        if let Some(c) = self.carry.check(&mut self.cd, &v) {
            t.blocked += 1;
            t.contact.get_or_insert(c.to_string());
            return None;
        }
        let (a, b) = if lifting { (q, &v[..]) } else { (&v[..], q) };
        match birrt::straight_line(
            self.space,
            self.carry_ends,
            a,
            b,
            self.opts.planner.resolution,
        ) {
            Ok(seg) => Some((v, seg)),
            Err(_) => {
                t.path_blocked += 1;
                None
            }
        }
    }

    /// Keeps the approaches whose grasp configuration can lift the tool to
    /// `lifted`, in their order, and returns each one's lift.
    ///
    /// # Errors
    /// [`MotionError::NoLift`] when none can.
    pub fn lifts(
        &mut self,
        approaches: &mut Approaches,
        lifted: &Isometry3<f64>,
    ) -> Result<Vec<Move>, MotionError> {
        let n = approaches.roots.len();
        let mut lifts = Vec::with_capacity(n);
        let mut tally = Misses::default();
        let mut kept = 0;
        for i in 0..n {
            let grasp_q = approaches.grasp_q(i).to_vec();
            if let Some(l) = self.vertical(&grasp_q, lifted, true, &mut tally) {
                approaches.swap(kept, i);
                lifts.push(l);
                kept += 1;
            }
        }
        if kept == 0 {
            return Err(MotionError::NoLift {
                roots: n,
                misses: tally,
            });
        }
        approaches.truncate(kept);
        Ok(lifts)
    }

    /// Configurations with the tool at `above_goal` from which a straight
    /// lowering reaches one of `goal_solutions` (at most
    /// [`MotionOptions::max_roots`]), and each one's lowering.
    ///
    /// # Errors
    /// [`MotionError::NoLowering`] when none does.
    pub fn lowerings(
        &mut self,
        goal_solutions: &[Vec<f64>],
        above_goal: &Isometry3<f64>,
    ) -> Result<Lowerings, MotionError> {
        let mut found = Lowerings::default();
        let mut tally = Misses::default();
        for q in goal_solutions {
            if let Some((a, seg)) = self.vertical(q, above_goal, false, &mut tally) {
                found.above.push(a);
                found.segments.push(seg);
                if found.above.len() >= self.opts.max_roots {
                    break;
                }
            }
        }
        if found.above.is_empty() {
            return Err(MotionError::NoLowering {
                solutions: goal_solutions.len(),
                misses: tally,
            });
        }
        Ok(found)
    }
}
