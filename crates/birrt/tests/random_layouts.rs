//! Property: on random wall layouts and seeds, every returned path starts and ends where asked
//! and passes a re-check at a resolution four times finer; a failure is a named error.

mod common;

use birrt::{check_path, plan, Error, Goal, PlannerOptions};
use common::{PointWorld, Rect};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn rect() -> impl Strategy<Value = Rect> {
    (0.0..0.95f64, 0.0..0.95f64, 0.01..0.4f64, 0.01..0.6f64)
        .prop_map(|(x, y, w, h)| Rect::new(x, y, (x + w).min(1.0), (y + h).min(1.0)))
}

fn point() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..=1.0f64, 2)
}

proptest! {
    // Seeded so CI is reproducible (the saved regressions run first); change the seed to explore.
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 10000, rng_seed: RngSeed::Fixed(11), ..ProptestConfig::default() })]

    #[test]
    fn returned_paths_are_valid_at_a_finer_resolution(
        walls in prop::collection::vec(rect(), 1..6),
        start in point(),
        goals in prop::collection::vec(point(), 1..4),
        seed in any::<u64>(),
        step in 0.02..0.3f64,
        resolution in prop::sample::select(vec![0.005, 0.01, 0.03]),
    ) {
        let w = PointWorld::new(walls);
        let space = PointWorld::space();
        let inside = |q: &[f64]| w.walls.iter().any(|r| r.contains(q[0], q[1]));
        prop_assume!(!inside(&start));
        let valid_goals: Vec<bool> = goals.iter().map(|g| !inside(g)).collect();
        let o = PlannerOptions { seed, step, resolution, max_iterations: 1500, ..Default::default() };
        let r = plan(&space, &w, &start, Goal::Set { initial: goals.clone(), sampler: None }, &o);
        match r {
            Ok(p) => {
                prop_assert_eq!(p.path.first().unwrap(), &start);
                prop_assert!(valid_goals[p.goal_index]);
                prop_assert_eq!(p.path.last().unwrap(), &goals[p.goal_index]);
                prop_assert_eq!(p.raw_path.last().unwrap(), &goals[p.goal_index]);
                let c = check_path(&space, &w, &p.path, resolution / 4.0);
                prop_assert!(c.is_ok(), "{:?} on {:?}", c, p.path);
                prop_assert!(check_path(&space, &w, &p.waypoints, resolution).is_ok());
                prop_assert!(check_path(&space, &w, &p.raw_path, resolution).is_ok());
                prop_assert!(p.length <= p.raw_length * (1.0 + 1e-12));
            }
            Err(Error::NoValidGoal { .. }) => prop_assert!(valid_goals.iter().all(|v| !v)),
            Err(Error::BudgetExhausted { iterations, .. }) => prop_assert_eq!(iterations, 1500),
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }
}
