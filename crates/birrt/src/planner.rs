//! RRT-Connect between a start and a goal set whose tree grows new roots from a goal sampler
//! (IK-BiRRT), followed by shortcutting, verification and resampling.

use crate::edge::segments;
use crate::smooth::{resample, shortcut_deterministic, shortcut_random, Checker};
use crate::space::interpolate;
use crate::tree::{Tree, NONE};
use crate::{Error, GoalSampler, Limit, PlannerOptions, Result, Space, Validity};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// The goal of a planning problem.
pub enum Goal<'a> {
    /// One goal configuration.
    Configuration(Vec<f64>),
    /// A goal set: the goal tree is rooted in every valid configuration of `initial` (e.g. IK
    /// solutions of the goal pose), and, if there is a `sampler`, grows new roots from it
    /// during the search (IK-RRT, Vahrenkamp et al.; OpenRAVE's BiRRT with a goal sampler).
    Set {
        /// Initial goal configurations (may be empty if there is a sampler).
        initial: Vec<Vec<f64>>,
        /// Source of more goal configurations.
        sampler: Option<&'a dyn GoalSampler>,
    },
}

/// A planned path and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The output path: the smoothed waypoints with every edge subdivided into equal segments
    /// no longer than the resample step (the corners are kept, so each segment lies on a
    /// waypoint edge). Starts at the start configuration exactly and ends at a goal
    /// configuration exactly. With verification on, the segments of each waypoint edge are
    /// re-checked at the verification resolution; if one fails (possible only where the edge
    /// grazes an obstacle between the checked states, e.g. at a corner the shortcuts pulled
    /// the path onto), that waypoint edge is kept whole — it was verified itself.
    pub path: Vec<Vec<f64>>,
    /// The shortcut waypoints (few vertices; what a trajectory generator wants).
    pub waypoints: Vec<Vec<f64>>,
    /// The path through the two trees, before any post-processing.
    pub raw_path: Vec<Vec<f64>>,
    /// Iterations of the search.
    pub iterations: usize,
    /// Nodes in the (start, goal) trees at the end.
    pub tree_sizes: (usize, usize),
    /// Goal configurations rooted in the goal tree at the end (initial valid ones + sampled).
    pub goal_roots: usize,
    /// Which goal was reached: `i < initial.len()` is `initial[i]`, `initial.len() + k` is the
    /// `k`-th configuration accepted from the sampler (for a configuration goal: 0).
    pub goal_index: usize,
    /// The reached goal configuration (`path.last()`).
    pub goal: Vec<f64>,
    /// Path steps (the paper's measure): the sum over the waypoint edges of
    /// `ceil(edge length / (resample step · extent))`, i.e. the number of segments of `path`
    /// (unless an edge was kept whole, see [`path`](Self::path)).
    pub steps: usize,
    /// Length of `path` in the weighted joint-space metric (radians for unit weights).
    pub length: f64,
    /// Length of `raw_path`.
    pub raw_length: f64,
    /// Validity checks done (search, verification and smoothing).
    pub validity_checks: usize,
    /// Validity checks done by the search alone (comparable with OMPL's solve).
    pub search_checks: usize,
    /// Time of the search alone (comparable with OMPL's `getLastPlanComputationTime`).
    pub search_time: Duration,
    /// Total time including validation, smoothing and resampling.
    pub time: Duration,
}

const START: usize = 0;
const GOAL: usize = 1;

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

struct Search<'p, V: Validity + ?Sized> {
    space: &'p Space,
    opts: &'p PlannerOptions,
    ck: Checker<'p, V>,
    trees: [Tree; 2],
    w2: Vec<f64>,
    step_abs: f64,
    res_abs: f64,
    fine_abs: Option<f64>,
    rng: ChaCha8Rng,
    from: Vec<f64>,
    target: Vec<f64>,
    qnew: Vec<f64>,
    iterations: usize,
}

impl<'p, V: Validity + ?Sized> Search<'p, V> {
    fn nodes(&self) -> usize {
        self.trees[0].len() + self.trees[1].len()
    }

    /// One RRT step of tree `t` from node `from` towards `self.target`.
    fn extend(&mut self, t: usize, from: usize) -> Extend {
        self.from.copy_from_slice(self.trees[t].q(from));
        let d = self.space.distance(&self.from, &self.target);
        if d == 0.0 {
            return Extend::Reached(from);
        }
        if self.nodes() >= self.opts.max_nodes {
            return Extend::Trapped;
        }
        let reached = d <= self.step_abs;
        if reached {
            self.qnew.copy_from_slice(&self.target);
        } else {
            interpolate(&self.from, &self.target, self.step_abs / d, &mut self.qnew);
        }
        if self
            .ck
            .edge(&self.from, &self.qnew, self.res_abs, true)
            .is_err()
        {
            return Extend::Trapped;
        }
        let i = self.trees[t].push(&self.qnew, from as u32, 0);
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    }

    /// Extends tree `t` greedily towards `self.target` from its nearest node; the node equal to
    /// the target if it got there.
    fn connect(&mut self, t: usize) -> Option<usize> {
        let mut from = self.trees[t].nearest(&self.target, &self.w2);
        loop {
            match self.extend(t, from) {
                Extend::Reached(i) => return Some(i),
                Extend::Advanced(i) => from = i,
                Extend::Trapped => return None,
            }
        }
    }

    /// The (tree, node) chain from the start root to the goal root through nodes `s` (start
    /// tree) and `g` (goal tree).
    fn chain(&self, s: usize, g: usize) -> Vec<(usize, usize)> {
        let mut c = Vec::new();
        let mut i = s as u32;
        while i != NONE {
            c.push((START, i as usize));
            i = self.trees[START].parent[i as usize];
        }
        c.reverse();
        let mut i = g as u32;
        while i != NONE {
            c.push((GOAL, i as usize));
            i = self.trees[GOAL].parent[i as usize];
        }
        c
    }

    /// Verifies a chain at the fine resolution; on failure cuts the failing tree edge (if it is
    /// one) and returns false.
    fn verify_chain(&mut self, chain: &[(usize, usize)]) -> bool {
        let Some(fine) = self.fine_abs else {
            return true;
        };
        for w in chain.windows(2) {
            let ((ta, ia), (tb, ib)) = (w[0], w[1]);
            self.from.copy_from_slice(self.trees[ta].q(ia));
            if self
                .ck
                .edge(&self.from, self.trees[tb].q(ib), fine, true)
                .is_err()
            {
                if ta == tb {
                    let child = if ta == START { ib } else { ia };
                    self.trees[ta].kill_subtree(child);
                }
                return false;
            }
        }
        true
    }

    fn budget(&self, t0: Instant) -> Option<Limit> {
        if self.iterations >= self.opts.max_iterations {
            Some(Limit::Iterations)
        } else if self.nodes() >= self.opts.max_nodes {
            Some(Limit::Nodes)
        } else if self.opts.max_time.is_some_and(|m| t0.elapsed() >= m) {
            Some(Limit::Time)
        } else {
            None
        }
    }
}

/// Plans a collision-free joint path from `start` to `goal`.
///
/// RRT-Connect (Kuffner & LaValle) with a goal tree rooted in all valid goal configurations;
/// with a [`GoalSampler`], an iteration draws a new goal root with probability
/// [`PlannerOptions::goal_sample_probability`] and tries to connect the start tree to it.
/// Trees extend by `step · extent`; every edge is checked at `resolution · extent` in
/// bisection order ([`edge_valid`](crate::edge_valid)). A found path is verified at
/// `resolution / verify_subdivision`, shortcut (random, then deterministic passes) and
/// resampled.
///
/// # Errors
/// [`Error::InvalidSpace`], [`Error::InvalidOptions`], [`Error::InvalidInput`] (wrong length,
/// NaN), [`Error::StartOutOfLimits`], [`Error::GoalOutOfLimits`], [`Error::EmptyGoalSet`],
/// [`Error::StartInCollision`], [`Error::GoalInCollision`] (configuration goal),
/// [`Error::NoValidGoal`] (goal set), [`Error::BudgetExhausted`] with the tree sizes.
///
/// # Example
/// ```
/// use birrt::{plan, Goal, PlannerOptions, Space, Validity};
/// /// The unit square with a wall at x ∈ [0.45, 0.55] below y = 0.7.
/// struct Wall;
/// impl Validity for Wall {
///     type Scratch = ();
///     fn scratch(&self) {}
///     fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
///         !((0.45..=0.55).contains(&q[0]) && q[1] <= 0.7)
///     }
/// }
/// let space = Space::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
/// let opts = PlannerOptions { step: 0.05, ..Default::default() };
/// let p = plan(&space, &Wall, &[0.1, 0.1], Goal::Configuration(vec![0.9, 0.1]), &opts).unwrap();
/// assert_eq!(p.path.first().unwrap(), &vec![0.1, 0.1]);
/// assert_eq!(p.path.last().unwrap(), &vec![0.9, 0.1]);
/// assert!(birrt::check_path(&space, &Wall, &p.path, 0.0025).is_ok());
/// ```
pub fn plan<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    start: &[f64],
    goal: Goal<'_>,
    opts: &PlannerOptions,
) -> Result<Plan> {
    let t0 = Instant::now();
    space.validate()?;
    opts.validate()?;
    if let Some((joint, value)) = space.check_point("start", start)? {
        let (lower, upper) = (space.lower[joint], space.upper[joint]);
        return Err(Error::StartOutOfLimits {
            joint,
            value,
            lower,
            upper,
        });
    }
    let (initial, sampler, single) = match goal {
        Goal::Configuration(q) => (vec![q], None, true),
        Goal::Set { initial, sampler } => (initial, sampler, false),
    };
    if initial.is_empty() && sampler.is_none() {
        return Err(Error::EmptyGoalSet);
    }
    for (index, g) in initial.iter().enumerate() {
        if let Some((joint, value)) = space.check_point(&format!("goal {index}"), g)? {
            let (lower, upper) = (space.lower[joint], space.upper[joint]);
            return Err(Error::GoalOutOfLimits {
                index,
                joint,
                value,
                lower,
                upper,
            });
        }
    }

    let dim = space.dim();
    let extent = space.extent();
    let cap = opts.max_nodes.min(1024);
    let mut s = Search {
        space,
        opts,
        ck: Checker::new(space, validity),
        trees: [Tree::new(dim, cap), Tree::new(dim, cap)],
        w2: space.weights.iter().map(|w| w * w).collect(),
        step_abs: opts.step * extent,
        res_abs: opts.resolution * extent,
        fine_abs: (opts.verify_subdivision > 0)
            .then(|| opts.resolution / opts.verify_subdivision as f64 * extent),
        rng: ChaCha8Rng::seed_from_u64(opts.seed),
        from: vec![0.0; dim],
        target: vec![0.0; dim],
        qnew: vec![0.0; dim],
        iterations: 0,
    };

    if !s.ck.valid(start) {
        return Err(Error::StartInCollision {
            reason: s.ck.explain(start),
        });
    }
    s.trees[START].push(start, NONE, 0);
    let mut first_reason: Option<Option<String>> = None;
    for (k, g) in initial.iter().enumerate() {
        if s.ck.valid(g) {
            s.trees[GOAL].push(g, NONE, k as u32);
        } else if first_reason.is_none() {
            first_reason = Some(s.ck.explain(g));
        }
    }
    if s.trees[GOAL].len() == 0 && sampler.is_none() {
        let reason = first_reason.flatten();
        return Err(if single {
            Error::GoalInCollision { reason }
        } else {
            Error::NoValidGoal {
                candidates: initial.len(),
                draws: 0,
                reason,
            }
        });
    }

    let chain = search(&mut s, sampler, initial.len(), &mut first_reason, t0)?;
    let search_time = t0.elapsed();
    let search_checks = s.ck.checks;

    // Post-processing.
    let raw_path: Vec<Vec<f64>> = {
        let mut r: Vec<Vec<f64>> = Vec::with_capacity(chain.len());
        for &(t, i) in &chain {
            let q = s.trees[t].q(i);
            if r.last().is_none_or(|l| l.as_slice() != q) {
                r.push(q.to_vec());
            }
        }
        if r.len() == 1 {
            r.push(r[0].clone());
        }
        r
    };
    let (ts, tg) = (chain[0].0, chain[chain.len() - 1]);
    debug_assert_eq!(ts, START);
    let goal_index = s.trees[GOAL].root[tg.1] as usize;

    let mut flat: Vec<f64> = raw_path.iter().flatten().copied().collect();
    // Shortcuts are checked at the verification resolution (if any), so the waypoints are
    // verified edge by edge.
    let sres = s.fine_abs.unwrap_or(s.res_abs);
    shortcut_random(
        &mut s.ck,
        &mut flat,
        &mut s.rng,
        opts.shortcut_iterations,
        sres,
        s.fine_abs.is_some(),
    );
    shortcut_deterministic(&mut s.ck, &mut flat, sres);
    let waypoints: Vec<Vec<f64>> = flat.chunks_exact(dim).map(<[f64]>::to_vec).collect();
    let rstep = opts.resample_step.unwrap_or(opts.step) * extent;
    let path = resample(&mut s.ck, &waypoints, rstep, s.fine_abs);
    let steps = waypoints
        .windows(2)
        .map(|w| {
            let d = space.distance(&w[0], &w[1]);
            if d > 0.0 {
                segments(d, rstep)
            } else {
                0
            }
        })
        .sum();
    let length = path_length(space, &path);
    let raw_length = path_length(space, &raw_path);
    let goal = path.last().cloned().unwrap_or_default();
    Ok(Plan {
        path,
        waypoints,
        raw_path,
        iterations: s.iterations,
        tree_sizes: (s.trees[START].len(), s.trees[GOAL].len()),
        goal_roots: s.trees[GOAL].roots,
        goal_index,
        goal,
        steps,
        length,
        raw_length,
        validity_checks: s.ck.checks,
        search_checks,
        search_time,
        time: t0.elapsed(),
    })
}

/// Length of a path in the space's metric.
pub fn path_length(space: &Space, path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| space.distance(&w[0], &w[1])).sum()
}

fn search<V: Validity + ?Sized>(
    s: &mut Search<'_, V>,
    sampler: Option<&dyn GoalSampler>,
    n_initial: usize,
    first_reason: &mut Option<Option<String>>,
    t0: Instant,
) -> Result<Vec<(usize, usize)>> {
    let opts = s.opts;
    // A straight edge to the nearest goal root.
    if opts.try_direct && s.trees[GOAL].len() > 0 {
        let g = s.trees[GOAL].nearest(s.trees[START].q(0), &s.w2);
        if s.ck
            .edge(s.trees[START].q(0), s.trees[GOAL].q(g), s.res_abs, false)
            .is_ok()
        {
            let chain = vec![(START, 0), (GOAL, g)];
            if s.verify_chain(&chain) {
                return Ok(chain);
            }
        }
    }
    let mut next_goal = n_initial as u32;
    let mut draws = 0usize;
    let mut failed_draws = 0usize;
    let mut grow = START;
    loop {
        if let Some(limit) = s.budget(t0) {
            if s.trees[GOAL].len() == 0 {
                return Err(Error::NoValidGoal {
                    candidates: n_initial,
                    draws,
                    reason: first_reason.take().flatten(),
                });
            }
            return Err(Error::BudgetExhausted {
                limit,
                iterations: s.iterations,
                start_tree: s.trees[START].len(),
                goal_tree: s.trees[GOAL].len(),
                goal_roots: s.trees[GOAL].roots,
            });
        }
        s.iterations += 1;
        if let Some(sm) = sampler {
            let empty = s.trees[GOAL].len() == 0;
            if empty || s.rng.random::<f64>() < opts.goal_sample_probability {
                draws += 1;
                let got = sm.sample(&mut s.rng, &mut s.target);
                let ok = got && s.space.contains(&s.target) && {
                    let v = s.ck.valid(&s.target);
                    if !v && first_reason.is_none() {
                        *first_reason = Some(s.ck.explain(&s.target));
                    }
                    v
                };
                if ok {
                    failed_draws = 0;
                    let g = s.trees[GOAL].push(&s.target, NONE, next_goal);
                    next_goal = next_goal.saturating_add(1);
                    if let Some(si) = s.connect(START) {
                        let chain = s.chain(si, g);
                        if s.verify_chain(&chain) {
                            return Ok(chain);
                        }
                    }
                } else if empty {
                    failed_draws += 1;
                    if failed_draws >= opts.max_goal_draws {
                        return Err(Error::NoValidGoal {
                            candidates: n_initial,
                            draws,
                            reason: first_reason.take().flatten(),
                        });
                    }
                }
                continue;
            }
        }
        s.space.sample_uniform(&mut s.rng, &mut s.target);
        let from = s.trees[grow].nearest(&s.target, &s.w2);
        let other = 1 - grow;
        let new = match s.extend(grow, from) {
            Extend::Trapped => None,
            Extend::Advanced(i) | Extend::Reached(i) => Some(i),
        };
        if let Some(i) = new {
            s.target.copy_from_slice(s.trees[grow].q(i));
            if let Some(j) = s.connect(other) {
                let (si, gi) = if grow == START { (i, j) } else { (j, i) };
                let chain = s.chain(si, gi);
                if s.verify_chain(&chain) {
                    return Ok(chain);
                }
            }
        }
        grow = other;
    }
}
