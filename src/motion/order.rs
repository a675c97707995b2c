//! Trying grasps in rank order until one plans: the back half of the method,
//! shared by the pipeline (one arm's ranked grasps) and the study (every
//! strategy's order over the same grasps, with its plans memoised).

use std::fmt;

use super::{MotionError, PickPlace};

/// A grasp that did not plan: its rank in the order tried and why.
#[derive(Clone, Debug)]
pub struct Failure {
    /// Rank in the order tried (0 = the first).
    pub rank: usize,
    /// Why it did not plan.
    pub error: MotionError,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "grasp {}: {}", self.rank, self.error)
    }
}

/// What trying grasps in rank order gave.
#[derive(Clone, Debug, Default)]
pub struct Attempt {
    /// The grasp kept: the first that planned without a detour, else the one
    /// whose plan detoured least; its rank and the plan.
    pub success: Option<(usize, PickPlace)>,
    /// Every grasp tried that did not plan, in rank order.
    pub failures: Vec<Failure>,
    /// The grasps that planned but whose tool went round
    /// ([`PickPlace::detour`] above the limit): rank and detour, in rank
    /// order. The kept one is among them if no plan was without a detour.
    pub detours: Vec<(usize, f64)>,
}

impl Attempt {
    /// How many grasps were tried.
    pub fn tried(&self) -> usize {
        let kept = self
            .success
            .as_ref()
            .is_some_and(|(r, _)| !self.detours.iter().any(|(d, _)| d == r));
        let planned = self
            .failures
            .iter()
            .filter(|f| !matches!(f.error, MotionError::CannotHold { .. }))
            .count();
        planned + self.detours.len() + usize::from(kept)
    }

    /// The rank of the first grasp that planned, with or without a detour.
    pub fn first_planned(&self) -> Option<usize> {
        let detoured = self.detours.first().map(|d| d.0);
        let kept = self.success.as_ref().map(|s| s.0);
        detoured.into_iter().chain(kept).min()
    }
}

/// How many grasps past the first that planned are tried for one whose plan
/// does not detour: a grasp on another branch of the arm is usually among the
/// next few, and each try costs a whole plan.
pub const DETOUR_TRIES: usize = 8;

/// Tries the grasps of `order` (best first), at most `max_tried` of them, with
/// `plan(rank, grasp)`, and stops at the first that plans with a tool path
/// within `max_detour` ([`PickPlace::detour`]; `f64::INFINITY` takes the
/// first that plans). A plan that detours is kept aside and up to
/// [`DETOUR_TRIES`] more grasps are tried; if none plans without a detour the
/// plan that detoured least is kept: the robot reaches the object either way,
/// but a careful operator runs the motion that does not swing the arm round.
/// A grasp `plan` passes over with [`MotionError::CannotHold`] (the holding
/// check, before any planning) is a failure of its rank but no try.
pub fn try_in_rank_order<G>(
    order: impl IntoIterator<Item = G>,
    max_tried: usize,
    max_detour: f64,
    mut plan: impl FnMut(usize, G) -> Result<PickPlace, MotionError>,
) -> Attempt {
    let mut attempt = Attempt::default();
    let mut aside: Option<(usize, PickPlace)> = None;
    // Grasps passed over because they cannot hold the object cost no planning
    // and count neither towards `max_tried` nor towards the tries past a detour.
    let mut tried = 0;
    let mut first_detour_at: Option<usize> = None;
    for (rank, g) in order.into_iter().enumerate() {
        if tried >= max_tried || first_detour_at.is_some_and(|at| tried > at + DETOUR_TRIES) {
            break;
        }
        let result = plan(rank, g);
        if !matches!(result, Err(MotionError::CannotHold { .. })) {
            tried += 1;
        }
        match result {
            Ok(p) => {
                let detour = p.detour();
                if detour <= max_detour {
                    attempt.success = Some((rank, p));
                    return attempt;
                }
                attempt.detours.push((rank, detour));
                first_detour_at.get_or_insert(tried - 1);
                if aside.as_ref().is_none_or(|(_, a)| detour < a.detour()) {
                    aside = Some((rank, p));
                }
            }
            Err(error) => attempt.failures.push(Failure { rank, error }),
        }
    }
    attempt.success = aside;
    attempt
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::super::{Phase, PhaseStats, TimedPhase, MAX_DETOUR};
    use super::*;

    fn plan_of(steps: usize) -> PickPlace {
        PickPlace {
            reach: Vec::new(),
            transport: Vec::new(),
            retreat: Vec::new(),
            return_path: Vec::new(),
            approach_len: 0,
            lift_len: 0,
            lowering_len: 0,
            opening: 0.0,
            width: 0.0,
            steps,
            length: 0.0,
            carry_clearance: 0.0,
            trajectory: super::super::TimedMotion {
                joint_names: Vec::new(),
                phases: Vec::new(),
            },
            holding: None,
            smoothing: Duration::ZERO,
            timing: Duration::ZERO,
            time: Duration::ZERO,
        }
    }

    /// A plan whose transport's tool goes `path` m for 0.3 m straight.
    fn transport_of(steps: usize, path: f64) -> PickPlace {
        let mut p = plan_of(steps);
        p.trajectory.phases.push(TimedPhase {
            phase: Phase::Transport,
            start: 0.0,
            trajectory: crate::trajectory::Trajectory::hold(&[0.0], 0.0, 0.01).unwrap(),
            gripper: [0.0, 0.0],
            stats: PhaseStats {
                joint_path: 1.0,
                joint_straight: 1.0,
                tcp_path: path,
                tcp_straight: 0.3,
                line_error: None,
            },
        });
        p
    }

    #[test]
    fn passes_over_a_detour_for_a_later_grasp_and_keeps_the_least_one_if_all_detour() {
        // ranks 1 and 2 plan round about (5x, 3x the straight 0.3 m), rank 3 straight
        let paths = [None, Some(1.5), Some(0.9), Some(0.33)];
        let plan = |_: usize, g: usize| paths[g].map(|l| transport_of(g, l)).ok_or_else(fail);
        let a = try_in_rank_order(0..4, 10, MAX_DETOUR, plan);
        let (rank, p) = a.success.as_ref().unwrap();
        assert_eq!(*rank, 3);
        assert!((p.detour() - 1.1).abs() < 1e-12);
        assert_eq!(a.detours.iter().map(|d| d.0).collect::<Vec<_>>(), [1, 2]);
        assert_eq!((a.tried(), a.first_planned()), (4, Some(1)));
        // without rank 3, the 3x detour of rank 2 is kept
        let a = try_in_rank_order(0..3, 10, MAX_DETOUR, plan);
        assert_eq!(a.success.as_ref().unwrap().0, 2);
        assert_eq!((a.tried(), a.first_planned()), (3, Some(1)));
        // no limit: the first that plans
        let a = try_in_rank_order(0..4, 10, f64::INFINITY, plan);
        assert_eq!((a.success.as_ref().unwrap().0, a.tried()), (1, 2));
    }

    #[test]
    fn looks_at_most_detour_tries_past_the_first_plan() {
        let mut asked = 0;
        let a = try_in_rank_order(0..100, 100, MAX_DETOUR, |_, g| {
            asked += 1;
            Ok(transport_of(g, 3.0))
        });
        assert_eq!(asked, DETOUR_TRIES + 1);
        assert_eq!(a.success.unwrap().0, 0);
    }

    #[test]
    fn grasps_that_cannot_hold_cost_no_try() {
        // ranks 0-4 cannot hold; rank 5 fails to plan, rank 6 plans: with two
        // tries allowed, rank 6 is reached
        let plan = |_: usize, g: usize| match g {
            0..=4 => Err(MotionError::CannotHold {
                margin: 0.5,
                min: 1.5,
            }),
            5 => Err(fail()),
            _ => Ok(plan_of(g)),
        };
        let a = try_in_rank_order(0..10, 2, MAX_DETOUR, plan);
        assert_eq!(a.success.as_ref().map(|s| s.0), Some(6));
        assert_eq!((a.failures.len(), a.tried()), (6, 2));
        // one try: rank 5's failure is the last
        let a = try_in_rank_order(0..10, 1, MAX_DETOUR, plan);
        assert!(a.success.is_none());
        assert_eq!((a.failures.len(), a.tried()), (6, 1));
    }

    fn fail() -> MotionError {
        MotionError::Reach(birrt::Error::InvalidInput("test".into()))
    }

    #[test]
    fn stops_at_the_first_success_and_keeps_the_failures_before_it() {
        let mut asked = Vec::new();
        let a = try_in_rank_order([7, 8, 9, 10], 10, MAX_DETOUR, |rank, g| {
            asked.push((rank, g));
            if g == 9 {
                Ok(plan_of(g))
            } else {
                Err(fail())
            }
        });
        assert_eq!(asked, [(0, 7), (1, 8), (2, 9)]);
        let (rank, p) = a.success.as_ref().unwrap();
        assert_eq!((*rank, p.steps), (2, 9));
        assert_eq!(
            a.failures.iter().map(|f| f.rank).collect::<Vec<_>>(),
            [0, 1]
        );
        assert_eq!(a.tried(), 3);
        assert_eq!(
            a.failures[0].to_string(),
            "grasp 0: reach: invalid input: test"
        );
    }

    #[test]
    fn tries_at_most_max_and_none_when_zero() {
        let a = try_in_rank_order(0..100, 5, MAX_DETOUR, |_, _| Err(fail()));
        assert!(a.success.is_none());
        assert_eq!(a.tried(), 5);
        let a = try_in_rank_order(0..100, 0, MAX_DETOUR, |_, _| Ok(plan_of(0)));
        assert_eq!(a.tried(), 0);
    }
}
