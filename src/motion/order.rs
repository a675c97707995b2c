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
    /// The first grasp that planned: its rank and the plan.
    pub success: Option<(usize, PickPlace)>,
    /// Every grasp tried before it (all tried, if none planned), in rank order.
    pub failures: Vec<Failure>,
}

impl Attempt {
    /// How many grasps were tried.
    pub fn tried(&self) -> usize {
        self.failures.len() + usize::from(self.success.is_some())
    }
}

/// Tries the grasps of `order` (best first), at most `max_tried` of them, with
/// `plan(rank, grasp)`, and stops at the first that plans.
pub fn try_in_rank_order<G>(
    order: impl IntoIterator<Item = G>,
    max_tried: usize,
    mut plan: impl FnMut(usize, G) -> Result<PickPlace, MotionError>,
) -> Attempt {
    let mut attempt = Attempt::default();
    for (rank, g) in order.into_iter().enumerate().take(max_tried) {
        match plan(rank, g) {
            Ok(p) => {
                attempt.success = Some((rank, p));
                break;
            }
            Err(error) => attempt.failures.push(Failure { rank, error }),
        }
    }
    attempt
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    fn plan_of(steps: usize) -> PickPlace {
        PickPlace {
            reach: Vec::new(),
            transport: Vec::new(),
            retreat: Vec::new(),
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
            smoothing: Duration::ZERO,
            timing: Duration::ZERO,
            time: Duration::ZERO,
        }
    }

    fn fail() -> MotionError {
        MotionError::Reach(birrt::Error::InvalidInput("test".into()))
    }

    #[test]
    fn stops_at_the_first_success_and_keeps_the_failures_before_it() {
        let mut asked = Vec::new();
        let a = try_in_rank_order([7, 8, 9, 10], 10, |rank, g| {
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
        let a = try_in_rank_order(0..100, 5, |_, _| Err(fail()));
        assert!(a.success.is_none());
        assert_eq!(a.tried(), 5);
        let a = try_in_rank_order(0..100, 0, |_, _| Ok(plan_of(0)));
        assert_eq!(a.tried(), 0);
    }
}
