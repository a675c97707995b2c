//! The parallel IK sampler and situated grasp manipulability `m_g`.
//!
//! For a 7-DOF arm the redundancy is swept explicitly. The free joint (by
//! default the last one, the redundancy parameter of the Panda's analytic IK)
//! is cut into `n` strata over its range, with one seeded, jittered value per
//! stratum. A few seeded IK solves (the middle of the ranges, then random
//! configurations; in parallel) land on the self-motion manifold's branches;
//! from each one not seen yet, the sampler walks the strata up and down with the
//! free joint locked at each stratum's value, warm-starting every solve from its
//! neighbour (2–4 LM iterations), until a stratum has no solution: the edge of
//! that branch. The set is thus uniform in the free joint over every branch it
//! found, which a restart-and-deduplicate sampler is not (restarts cluster where
//! LM's basin is widest), and strata outside the feasible range cost nothing.
//! Everything depends only on the seed, not on the number of threads.
//!
//! Arms with fewer than 7 joints have a finite set of IK branches: there the
//! sampler keeps the distinct solutions of its seeded solves.

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::collision::{CollisionData, CollisionWorld};
use crate::error::{Error, Result};
use crate::frame::{check_isometry, Frame};
use crate::ik::IkOptions;
use crate::model::manipulability_of;

/// Options of the IK sampler.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplerOptions {
    /// How many solutions to aim for: the number of strata of the free joint
    /// (see [`CollisionWorld::ik_solutions`] for how many come back).
    pub solutions: usize,
    /// The joint swept over its range; `None` = the last joint for 7+ DOF
    /// chains, no sweep for fewer.
    pub free_joint: Option<usize>,
    /// Seeded IK solves that look for branches of the self-motion manifold.
    pub branch_seeds: usize,
    /// IK settings: tolerances, and the budget of each branch-seeking solve
    /// (`max_iterations`); warm-started stratum solves get `iterations_per_start`.
    pub ik: IkOptions,
    /// Solutions closer than this (max joint difference, rad) count as one.
    pub min_separation: f64,
}

impl Default for SamplerOptions {
    fn default() -> Self {
        Self {
            solutions: 100,
            free_joint: None,
            branch_seeds: 4,
            ik: IkOptions {
                max_iterations: 300,
                iterations_per_start: 12,
                ..IkOptions::default()
            },
            min_separation: 1e-3,
        }
    }
}

/// Collision-free IK solutions of one pose.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IkSet {
    /// Joint vectors, in stratum order.
    pub solutions: Vec<Vec<f64>>,
    /// Manipulability `sqrt(det(J Jᵀ))` of each solution.
    pub manipulability: Vec<f64>,
    /// IK solves attempted.
    pub attempts: usize,
    /// Solutions rejected for collision.
    pub in_collision: usize,
}

impl IkSet {
    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.solutions.len()
    }

    /// Whether there is none ("not executable here").
    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty()
    }

    /// Mean manipulability over the solutions: the situated grasp manipulability
    /// `m_g`; 0 when there is no solution.
    pub fn mean_manipulability(&self) -> f64 {
        if self.manipulability.is_empty() {
            0.0
        } else {
            self.manipulability.iter().sum::<f64>() / self.manipulability.len() as f64
        }
    }

    /// The solution of highest manipulability, if any.
    pub fn best(&self) -> Option<&[f64]> {
        self.manipulability
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| self.solutions[i].as_slice())
    }
}

/// The sampler's solutions of one pose before the collision check, in the
/// order the strata were walked.
#[derive(Clone, Debug, Default)]
struct RawIk {
    solutions: Vec<Vec<f64>>,
    attempts: usize,
}

/// A remembered pose: its bits ([`pose_bits`]) and its seed.
type MemoKey = ([u64; 7], u64);

/// IK solutions remembered across worlds for one arm and one
/// [`SamplerOptions`] ([`CollisionWorld::ik_solutions_remembered`]): the
/// sampler's solutions of a pose do not depend on the obstacles, only their
/// collision check does, so the same grasps evaluated again among other
/// obstacles (the tasks of a sequence, each in the world the earlier ones
/// left) skip the IK. The first arm and options it serves are the only ones
/// it serves; for any other it is bypassed.
#[derive(Debug, Default)]
pub struct IkMemo {
    owner: std::sync::OnceLock<(Vec<String>, SamplerOptions)>,
    raw: std::sync::Mutex<std::collections::HashMap<MemoKey, std::sync::Arc<RawIk>>>,
}

impl IkMemo {
    /// An empty memo.
    pub fn new() -> Self {
        Self::default()
    }

    /// How many poses it holds.
    pub fn len(&self) -> usize {
        self.raw
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether it serves this arm (its joints by name) with these options:
    /// the first it is asked for.
    fn serves(&self, model: &crate::model::Model, opts: &SamplerOptions) -> bool {
        let (names, o) = self.owner.get_or_init(|| {
            (
                model.joints.iter().map(|j| j.name.clone()).collect(),
                opts.clone(),
            )
        });
        o == opts
            && names.len() == model.joints.len()
            && names.iter().zip(&model.joints).all(|(n, j)| *n == j.name)
    }
}

/// A pose's bits, as a memo's key: the same pose computed the same way.
fn pose_bits(pose: &Isometry3<f64>) -> [u64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
}

/// `m_g` of one pose with the number of solutions behind it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Situated {
    /// Mean manipulability over the collision-free solutions (0 if none).
    pub m_g: f64,
    /// How many solutions were found.
    pub count: usize,
}

fn mix(seed: u64, k: u64) -> u64 {
    // splitmix64 of (seed, k): independent streams per pose and per chunk
    let mut z = seed
        ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl CollisionWorld {
    fn free_joint(&self, opts: &SamplerOptions) -> Option<usize> {
        let n = self.model().dof();
        match opts.free_joint {
            Some(k) if k < n => Some(k),
            Some(_) => None,
            None if n >= 7 => Some(n - 1),
            None => None,
        }
    }

    /// A branch-seeking solve: seed 0 starts at the middle of the ranges.
    fn seek(
        &self,
        d: &mut CollisionData,
        target: &Frame,
        b: usize,
        opts: &SamplerOptions,
        seed: u64,
    ) -> Option<Vec<f64>> {
        let m = self.model();
        let mut rng = ChaCha8Rng::seed_from_u64(mix(seed, b as u64));
        let mut init = m.mid_configuration();
        if b > 0 {
            m.random_configuration(&mut rng, &mut init);
        }
        let ik = IkOptions {
            locked_joint: None,
            iterations_per_start: 60,
            ..opts.ik.clone()
        };
        m.ik_into(&mut d.kin, target, &init, &mut rng, &ik)
            .converged
            .then(|| m.ik_result(&d.kin).to_vec())
    }

    /// Solves with the free joint locked at `init[k]`, warm, no restarts.
    fn warm(
        &self,
        d: &mut CollisionData,
        target: &Frame,
        init: &[f64],
        k: usize,
        opts: &SamplerOptions,
    ) -> Option<Vec<f64>> {
        let m = self.model();
        let ik = IkOptions {
            locked_joint: Some(k),
            max_iterations: opts.ik.iterations_per_start,
            // a stall would restart from a random configuration, off this branch
            stall_window: 0,
            ..opts.ik.clone()
        };
        // no restarts happen within one start's budget, so the rng is never drawn
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        m.ik_into(&mut d.kin, target, init, &mut rng, &ik)
            .converged
            .then(|| m.ik_result(&d.kin).to_vec())
    }

    /// Distinct, collision-free IK solutions of the tool at `pose` (base frame),
    /// spread over the self-motion manifold: one per stratum of the free joint and
    /// per branch found through it, so usually fewer than `opts.solutions` (strata
    /// outside the feasible range of the free joint have none) and, where two
    /// branches cross the same strata, possibly more (109 for 100 strata was seen
    /// on the Panda). Non-redundant arms: the distinct seeded solutions. Deterministic
    /// for a seed whatever the number of threads. A pose out of reach gives an
    /// empty set quickly.
    ///
    /// # Errors
    /// [`Error::InvalidPose`] for a non-finite pose; [`Error::InvalidArgument`]
    /// for zero solutions or zero branch seeds.
    pub fn ik_solutions(
        &self,
        pose: &Isometry3<f64>,
        opts: &SamplerOptions,
        seed: u64,
    ) -> Result<IkSet> {
        self.ik_solutions_with(pose, opts, seed, true)
    }

    fn ik_solutions_with(
        &self,
        pose: &Isometry3<f64>,
        opts: &SamplerOptions,
        seed: u64,
        parallel: bool,
    ) -> Result<IkSet> {
        let raw = self.ik_raw(pose, opts, seed, parallel)?;
        let solutions = raw.solutions.into_iter().map(std::borrow::Cow::Owned);
        Ok(self.filtered(solutions, raw.attempts, opts))
    }

    /// The sampler's solutions of `pose` before the collision check: they
    /// depend on the arm, the pose, the options and the seed, not on the
    /// obstacles.
    fn ik_raw(
        &self,
        pose: &Isometry3<f64>,
        opts: &SamplerOptions,
        seed: u64,
        parallel: bool,
    ) -> Result<RawIk> {
        check_isometry(pose)?;
        if opts.solutions == 0 || opts.branch_seeds == 0 {
            return Err(Error::InvalidArgument(
                "sampler needs solutions > 0 and branch_seeds > 0".into(),
            ));
        }
        let m = self.model();
        let target = Frame::from_isometry(pose);
        let mut d = self.data();
        // Out of reach: one cheap solve says so, without trying every seed.
        let mut attempts = 1;
        let Some(first) = self.seek(&mut d, &target, 0, opts, seed) else {
            return Ok(RawIk {
                solutions: Vec::new(),
                attempts,
            });
        };
        let rest: Vec<Option<Vec<f64>>> = if parallel {
            (1..opts.branch_seeds)
                .into_par_iter()
                .map_init(|| self.data(), |d, b| self.seek(d, &target, b, opts, seed))
                .collect()
        } else {
            (1..opts.branch_seeds)
                .map(|b| self.seek(&mut d, &target, b, opts, seed))
                .collect()
        };
        attempts += rest.len();
        let starts: Vec<Vec<f64>> = std::iter::once(first)
            .chain(rest.into_iter().flatten())
            .collect();
        let mut raw: Vec<Vec<f64>> = Vec::new();
        match self.free_joint(opts) {
            None => raw = starts,
            Some(k) => {
                let n = opts.solutions;
                let (lo, hi) = m.joints[k].sampling_range();
                let value = |s: usize| {
                    let mut r = ChaCha8Rng::seed_from_u64(mix(seed ^ 0xA5A5, s as u64));
                    lo + (hi - lo) * ((s as f64 + r.random::<f64>()) / n as f64)
                };
                let stratum = |v: f64| {
                    ((((v - lo) / (hi - lo)) * n as f64).floor().max(0.0) as usize).min(n - 1)
                };
                let mut found: Vec<Vec<Vec<f64>>> = vec![Vec::new(); n];
                for q0 in starts {
                    let s0 = stratum(q0[k]);
                    let mut init = q0.clone();
                    init[k] = value(s0);
                    attempts += 1;
                    let Some(q) = self.warm(&mut d, &target, &init, k, opts) else {
                        continue;
                    };
                    // a branch already walked passes through this stratum
                    if found[s0]
                        .iter()
                        .any(|f| f.iter().zip(&q).all(|(a, b)| (a - b).abs() < 0.05))
                    {
                        continue;
                    }
                    found[s0].push(q.clone());
                    for dir in [1isize, -1] {
                        let mut prev = q.clone();
                        let mut s = s0 as isize + dir;
                        while s >= 0 && (s as usize) < n {
                            let mut init = prev.clone();
                            init[k] = value(s as usize);
                            attempts += 1;
                            match self.warm(&mut d, &target, &init, k, opts) {
                                Some(q) => {
                                    found[s as usize].push(q.clone());
                                    prev = q;
                                }
                                None => break,
                            }
                            s += dir;
                        }
                    }
                }
                raw.extend(found.into_iter().flatten());
            }
        }
        Ok(RawIk {
            solutions: raw,
            attempts,
        })
    }

    /// The collision-free, distinct solutions among `solutions` (the
    /// sampler's, `attempts` solves) in this world, with their
    /// manipulability: the sampler's last step, the only one that looks at the
    /// obstacles. Owned solutions are moved into the set, borrowed ones (a
    /// memo's) copied.
    fn filtered<'s>(
        &self,
        solutions: impl IntoIterator<Item = std::borrow::Cow<'s, [f64]>>,
        attempts: usize,
        opts: &SamplerOptions,
    ) -> IkSet {
        let m = self.model();
        let mut d = self.data();
        let mut set = IkSet {
            attempts,
            ..IkSet::default()
        };
        for q in solutions {
            if set.solutions.iter().any(|s| {
                s.iter()
                    .zip(q.iter())
                    .all(|(a, b)| (a - b).abs() < opts.min_separation)
            }) {
                continue;
            }
            if !self.is_free(&mut d, &q) {
                set.in_collision += 1;
                continue;
            }
            m.jacobian_from_fk(&mut d.kin);
            set.manipulability.push(manipulability_of(&d.kin.jacobian));
            set.solutions.push(q.into_owned());
        }
        set
    }

    /// [`CollisionWorld::ik_solutions_batch`] of the one pose `pose`, its IK
    /// remembered in `memo`: a pose `memo` already holds (the same pose, seed
    /// and options, solved for the same arm in any world) costs only the
    /// collision check of its solutions here. The result equals
    /// `ik_solutions_batch(&[*pose], opts, seed)[0]` whatever the memo holds.
    ///
    /// # Errors
    /// As [`CollisionWorld::ik_solutions`].
    pub fn ik_solutions_remembered(
        &self,
        pose: &Isometry3<f64>,
        opts: &SamplerOptions,
        seed: u64,
        memo: &IkMemo,
    ) -> Result<IkSet> {
        let seed = pose_seed(seed, 0);
        if !memo.serves(self.model(), opts) {
            return self.ik_solutions_with(pose, opts, seed, false);
        }
        let key = (pose_bits(pose), seed);
        let known = memo
            .raw
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .get(&key)
            .cloned();
        let raw = match known {
            Some(r) => r,
            None => {
                let r = std::sync::Arc::new(self.ik_raw(pose, opts, seed, false)?);
                memo.raw
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .insert(key, r.clone());
                r
            }
        };
        let solutions = raw
            .solutions
            .iter()
            .map(|q| std::borrow::Cow::Borrowed(&q[..]));
        Ok(self.filtered(solutions, raw.attempts, opts))
    }

    /// Situated grasp manipulability `m_g` of the tool at `pose`: the mean
    /// manipulability of a uniform set of collision-free IK solutions, with
    /// their count. Zero solutions is the value `m_g = 0, count = 0`.
    ///
    /// # Errors
    /// As [`CollisionWorld::ik_solutions`].
    pub fn situated_manipulability(
        &self,
        pose: &Isometry3<f64>,
        opts: &SamplerOptions,
        seed: u64,
    ) -> Result<Situated> {
        let set = self.ik_solutions(pose, opts, seed)?;
        Ok(Situated {
            m_g: set.mean_manipulability(),
            count: set.len(),
        })
    }

    /// IK sets of many poses at once (all grasps of an object at the start and at
    /// the goal), parallel over poses; pose `i` uses the seed `mix(seed, i)`, so the
    /// result equals calling [`CollisionWorld::ik_solutions`] pose by pose.
    ///
    /// # Errors
    /// The first error of any pose.
    pub fn ik_solutions_batch(
        &self,
        poses: &[Isometry3<f64>],
        opts: &SamplerOptions,
        seed: u64,
    ) -> Result<Vec<IkSet>> {
        poses
            .par_iter()
            .enumerate()
            .map(|(i, p)| self.ik_solutions_with(p, opts, pose_seed(seed, i), false))
            .collect()
    }

    /// `m_g` of many poses, parallel over poses (see [`CollisionWorld::ik_solutions_batch`]).
    ///
    /// # Errors
    /// The first error of any pose.
    pub fn situated_manipulability_batch(
        &self,
        poses: &[Isometry3<f64>],
        opts: &SamplerOptions,
        seed: u64,
    ) -> Result<Vec<Situated>> {
        Ok(self
            .ik_solutions_batch(poses, opts, seed)?
            .into_iter()
            .map(|s| Situated {
                m_g: s.mean_manipulability(),
                count: s.len(),
            })
            .collect())
    }
}

/// The seed pose `i` of a batch uses.
pub fn pose_seed(seed: u64, i: usize) -> u64 {
    mix(seed, i as u64 ^ 0x5EED_0000_0000)
}
