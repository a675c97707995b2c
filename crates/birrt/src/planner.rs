//! RRT-Connect between a start and a goal set whose tree grows new roots from a goal sampler
//! (IK-BiRRT), followed by shortcutting, verification and resampling.

use crate::edge::segments;
use crate::smooth::{
    resample, shortcut_converging, shortcut_deterministic, tighten, Checker, Shortcuts, Tighten,
};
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
    /// configuration exactly. With verification on (the default) every vertex and edge of
    /// this path passes [`check_path`](crate::check_path) at `resolution /
    /// verify_subdivision`. (If the first smoothing fails that check, the raw path is
    /// verified and smoothed again with fine checks; a waypoint edge whose subdivision then
    /// still fails — the edge grazes an obstacle between checked states — is kept whole, as it
    /// passed the check itself.)
    pub path: Vec<Vec<f64>>,
    /// The shortcut waypoints (few vertices; what a trajectory generator wants). They pass
    /// [`check_path`](crate::check_path) at the planning resolution; their subdivision
    /// [`path`](Self::path) passes the verification (re-check the waypoints with `check_path`
    /// to use them directly at the fine resolution).
    pub waypoints: Vec<Vec<f64>>,
    /// The path through the two trees, before any post-processing. It passes
    /// [`check_path`](crate::check_path) at the planning resolution (and at the verification
    /// resolution if the first smoothed path failed it).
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
    /// Time of the post-processing alone: shortcutting, tightening, verification and
    /// resampling (comparable with OMPL's `simplifySolution`), over every found path.
    pub smooth_time: Duration,
    /// Total time including validation, smoothing and resampling.
    pub time: Duration,
}

/// Edges of the tightening band: enough nodes to round a corner, few enough that a sweep
/// costs a few dozen edge checks.
const TIGHTEN_NODES: usize = 12;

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
    t0: Instant,
    iterations: usize,
    sampler: Option<&'p dyn GoalSampler>,
    n_initial: usize,
    next_goal: u32,
    draws: usize,
    failed_draws: usize,
    grow: usize,
    direct_tried: bool,
    /// Why the first invalid goal candidate was invalid.
    first_reason: Option<Option<String>>,
}

/// What post-processing produced.
struct Processed {
    raw_path: Vec<Vec<f64>>,
    waypoints: Vec<Vec<f64>>,
    path: Vec<Vec<f64>>,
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

    /// Verifies a chain at resolution `res`; on failure cuts the failing tree edge (if it is a
    /// tree edge) and returns false.
    fn verify_chain(&mut self, chain: &[(usize, usize)], res: f64) -> bool {
        for w in chain.windows(2) {
            let ((ta, ia), (tb, ib)) = (w[0], w[1]);
            self.from.copy_from_slice(self.trees[ta].q(ia));
            if self
                .ck
                .edge(&self.from, self.trees[tb].q(ib), res, true)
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

    fn budget(&self) -> Option<Limit> {
        if self.iterations >= self.opts.max_iterations {
            Some(Limit::Iterations)
        } else if self.nodes() >= self.opts.max_nodes {
            Some(Limit::Nodes)
        } else if self.opts.max_time.is_some_and(|m| self.t0.elapsed() >= m) {
            Some(Limit::Time)
        } else if self.opts.stop_requested() {
            Some(Limit::Stopped)
        } else {
            None
        }
    }

    fn exhausted(&self, limit: Limit) -> Error {
        Error::BudgetExhausted {
            limit,
            iterations: self.iterations,
            start_tree: self.trees[START].len(),
            goal_tree: self.trees[GOAL].len(),
            goal_roots: self.trees[GOAL].roots,
        }
    }

    fn no_valid_goal(&mut self) -> Error {
        Error::NoValidGoal {
            candidates: self.n_initial,
            draws: self.draws,
            reason: self.first_reason.take().flatten(),
        }
    }

    /// Runs (or resumes) the search until the trees connect; the chain of tree nodes from the
    /// start to a goal root. Edges are checked at the planning resolution only.
    fn search(&mut self) -> Result<Vec<(usize, usize)>> {
        let opts = self.opts;
        if opts.try_direct && !self.direct_tried && self.trees[GOAL].len() > 0 {
            // The straight edge to the nearest goal root.
            self.direct_tried = true;
            let g = self.trees[GOAL].nearest(self.trees[START].q(0), &self.w2);
            let (a, b) = (self.trees[START].q(0), self.trees[GOAL].q(g));
            if self.ck.edge(a, b, self.res_abs, false).is_ok() {
                return Ok(vec![(START, 0), (GOAL, g)]);
            }
        }
        loop {
            if let Some(limit) = self.budget() {
                if self.trees[GOAL].len() == 0 {
                    return Err(self.no_valid_goal());
                }
                return Err(self.exhausted(limit));
            }
            self.iterations += 1;
            if let Some(sm) = self.sampler {
                let empty = self.trees[GOAL].len() == 0;
                if empty || self.rng.random::<f64>() < opts.goal_sample_probability {
                    self.draws += 1;
                    let got = sm.sample(&mut self.rng, &mut self.target);
                    let ok = got && self.space.contains(&self.target) && {
                        let v = self.ck.valid(&self.target);
                        if !v && self.first_reason.is_none() {
                            self.first_reason = Some(self.ck.explain(&self.target));
                        }
                        v
                    };
                    if ok {
                        self.failed_draws = 0;
                        let g = self.trees[GOAL].push(&self.target, NONE, self.next_goal);
                        self.next_goal = self.next_goal.saturating_add(1);
                        if let Some(si) = self.connect(START) {
                            return Ok(self.chain(si, g));
                        }
                    } else if empty {
                        self.failed_draws += 1;
                        if self.failed_draws >= opts.max_goal_draws {
                            return Err(self.no_valid_goal());
                        }
                    }
                    continue;
                }
            }
            let grow = self.grow;
            let other = 1 - grow;
            self.grow = other;
            self.space.sample_uniform(&mut self.rng, &mut self.target);
            let from = self.trees[grow].nearest(&self.target, &self.w2);
            let new = match self.extend(grow, from) {
                Extend::Trapped => continue,
                Extend::Advanced(i) | Extend::Reached(i) => i,
            };
            self.target.copy_from_slice(self.trees[grow].q(new));
            if let Some(j) = self.connect(other) {
                let (si, gi) = if grow == START { (new, j) } else { (j, new) };
                return Ok(self.chain(si, gi));
            }
        }
    }

    /// The smoothing of a flat path, every check at each resolution of `res`: the
    /// deterministic pass (most of a tree path's vertices go at once), random full and
    /// partial shortcuts until the length converges, then the tightening band.
    fn smooth(&mut self, flat: &mut Vec<f64>, res: &[f64]) {
        let o = self.opts;
        let dim = self.space.dim();
        self.ck
            .keep_clearance(o.clearance, &flat[..dim], &flat[flat.len() - dim..]);
        shortcut_deterministic(&mut self.ck, flat, res);
        // a stopped search's path is discarded: the rest of the smoothing is wasted
        if o.stop_requested() {
            return;
        }
        let sc = Shortcuts {
            attempts: o.shortcut_iterations,
            passes: o.shortcut_passes,
            tolerance: o.shortcut_tolerance,
            partial: o.partial_shortcuts,
        };
        shortcut_converging(&mut self.ck, flat, &mut self.rng, &sc, res);
        if o.stop_requested() {
            return;
        }
        let tg = Tighten {
            sweeps: o.tighten_sweeps,
            tolerance: o.shortcut_tolerance,
            nodes: TIGHTEN_NODES,
        };
        tighten(&mut self.ck, flat, &tg, res);
    }

    /// Shortcuts, verifies and resamples a found chain. `None` if the raw path failed the
    /// verification (the failing tree edge has been cut, the search must go on).
    fn post_process(&mut self, chain: &[(usize, usize)]) -> Option<Processed> {
        let dim = self.space.dim();
        let mut raw_path: Vec<Vec<f64>> = Vec::with_capacity(chain.len());
        for &(t, i) in chain {
            let q = self.trees[t].q(i);
            if raw_path.last().is_none_or(|l| l.as_slice() != q) {
                raw_path.push(q.to_vec());
            }
        }
        if raw_path.len() == 1 {
            raw_path.push(raw_path[0].clone());
        }
        let opts = self.opts;
        // Shortcut at the planning resolution (cheap). With verification, check the resampled
        // result at the fine resolution; only if that fails, verify the raw path (cut it out
        // and go on searching if it fails) and shortcut it again with every check at the fine
        // resolution as well (then the waypoints are verified edge by edge, and resampled edges
        // whose segments fail are kept whole).
        let raw_flat: Vec<f64> = raw_path.iter().flatten().copied().collect();
        let mut flat = raw_flat.clone();
        let coarse = self.res_abs;
        self.smooth(&mut flat, &[coarse]);
        let rstep = opts.resample_step.unwrap_or(opts.step) * self.space.extent();
        let to_vecs = |flat: &[f64]| -> Vec<Vec<f64>> {
            flat.chunks_exact(dim).map(<[f64]>::to_vec).collect()
        };
        let mut waypoints = to_vecs(&flat);
        let Some(fine) = self.fine_abs else {
            let path = resample(&mut self.ck, &waypoints, rstep, None);
            return Some(Processed {
                raw_path,
                waypoints,
                path,
            });
        };
        let mut path = resample(&mut self.ck, &waypoints, rstep, None);
        let ok = path
            .windows(2)
            .all(|e| self.ck.edge(&e[0], &e[1], fine, true).is_ok());
        if !ok {
            if !self.verify_chain(chain, fine) {
                return None;
            }
            flat.clone_from(&raw_flat);
            self.smooth(&mut flat, &[coarse, fine]);
            waypoints = to_vecs(&flat);
            path = resample(&mut self.ck, &waypoints, rstep, Some(fine));
        }
        Some(Processed {
            raw_path,
            waypoints,
            path,
        })
    }
}

impl std::fmt::Debug for Goal<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Goal::Configuration(q) => f.debug_tuple("Configuration").field(q).finish(),
            Goal::Set { initial, sampler } => f
                .debug_struct("Set")
                .field("initial", initial)
                .field("sampler", &sampler.map(|_| "dyn GoalSampler"))
                .finish(),
        }
    }
}

/// Plans a collision-free joint path from `start` to `goal`.
///
/// RRT-Connect (Kuffner & LaValle) with a goal tree rooted in all valid goal configurations;
/// with a [`GoalSampler`], an iteration draws a new goal root with probability
/// [`PlannerOptions::goal_sample_probability`] and tries to connect the start tree to it.
/// Trees extend by `step · extent`; every edge is checked at `resolution · extent` in
/// bisection order ([`edge_valid`](crate::edge_valid)). A found path is shortcut (a
/// deterministic pass, then passes of random full and partial shortcuts until the length
/// converges), tightened against the [clearance](Validity::clearance) if the validity has one,
/// verified at `resolution / verify_subdivision` (a raw path that fails
/// is cut out of its tree and the search goes on) and resampled.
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
        t0,
        iterations: 0,
        sampler,
        n_initial: initial.len(),
        next_goal: u32::try_from(initial.len()).unwrap_or(u32::MAX),
        draws: 0,
        failed_draws: 0,
        grow: START,
        direct_tried: false,
        first_reason: None,
    };

    if !s.ck.valid(start) {
        return Err(Error::StartInCollision {
            reason: s.ck.explain(start),
        });
    }
    s.trees[START].push(start, NONE, 0);
    for (k, g) in initial.iter().enumerate() {
        if s.ck.valid(g) {
            s.trees[GOAL].push(g, NONE, k as u32);
        } else if s.first_reason.is_none() {
            s.first_reason = Some(s.ck.explain(g));
        }
    }
    if s.trees[GOAL].len() == 0 && sampler.is_none() {
        let reason = s.first_reason.take().flatten();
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

    // The search time and checks include the input checks (as OMPL's solve time includes its
    // setup), and every resumption of the search after a failed verification.
    let (mut search_time, mut search_checks) = (Duration::ZERO, 0);
    let (mut since, mut checks_since) = (t0, 0);
    let mut smooth_time = Duration::ZERO;
    let (chain, out) = loop {
        let chain = s.search()?;
        search_time += since.elapsed();
        search_checks += s.ck.checks - checks_since;
        let t = Instant::now();
        let out = s.post_process(&chain);
        smooth_time += t.elapsed();
        if let Some(out) = out {
            break (chain, out);
        }
        (since, checks_since) = (Instant::now(), s.ck.checks);
    };
    // the smoothing of a stopped search was cut short: its path is no answer
    if opts.stop_requested() {
        return Err(s.exhausted(Limit::Stopped));
    }
    let goal_index = s.trees[GOAL].root[chain[chain.len() - 1].1] as usize;
    let Processed {
        raw_path,
        waypoints,
        path,
    } = out;
    let rstep = opts.resample_step.unwrap_or(opts.step) * extent;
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
        smooth_time,
        time: t0.elapsed(),
    })
}

/// Length of a path in the space's metric.
pub fn path_length(space: &Space, path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| space.distance(&w[0], &w[1])).sum()
}
