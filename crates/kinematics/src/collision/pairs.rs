//! Which body pairs each query tests: the self-collision pairs left after
//! skipping adjacent links, links on one chain frame, the SRDF's (or the
//! sampled) disabled link pairs and the allowed contacts; and the robot-obstacle,
//! attached-obstacle and attached-robot pairs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::narrow::bodies_collide;
use super::world::{CollisionOptions, CollisionWorld};
use crate::error::Result;
use crate::srdf::DisabledCollision;

impl CollisionWorld {
    /// Disables the link pairs [`CollisionWorld::new`] promises to skip (adjacent
    /// links; the SRDF's pairs, or without an SRDF the sampled ones) and builds
    /// the pair lists.
    ///
    /// # Errors
    /// As [`crate::Model::check_q`], for a bad `opts.default_configuration`.
    pub(super) fn skip_link_pairs(
        &mut self,
        opts: &CollisionOptions,
        srdf: Option<&[DisabledCollision]>,
    ) -> Result<()> {
        let links = &self.model.links;
        for (i, l) in links.iter().enumerate() {
            if let Some(p) = l.parent {
                self.disabled_links.insert((i.min(p), i.max(p)));
            }
        }
        if let Some(srdf) = srdf {
            // The SRDF may name links outside this chain (the other arm): skip those.
            for pair in srdf {
                let ia = links.iter().position(|l| l.name == pair.link1);
                let ib = links.iter().position(|l| l.name == pair.link2);
                if let (Some(x), Some(y)) = (ia, ib) {
                    self.disabled_links.insert((x.min(y), x.max(y)));
                }
            }
        }
        self.rebuild_pairs();
        if srdf.is_none() && opts.sample_disabled_pairs > 0 {
            let q0 = opts
                .default_configuration
                .clone()
                .unwrap_or_else(|| self.model.mid_configuration());
            self.model.check_q(&q0)?;
            let default_pairs = self.colliding_link_pairs(&q0);
            self.disabled_links.extend(default_pairs);
            self.rebuild_pairs();
            let pairs = self.sample_never_always(opts.sample_disabled_pairs, opts.seed);
            self.disabled_links.extend(pairs);
            self.rebuild_pairs();
        }
        Ok(())
    }

    /// Links on one chain frame never move relative to each other: a contact
    /// between them would be there at every configuration.
    fn link_pair_skipped(&self, a: usize, b: usize) -> bool {
        let (la, lb) = (&self.model.links[a], &self.model.links[b]);
        a == b || la.frame == lb.frame || self.disabled_links.contains(&(a.min(b), a.max(b)))
    }

    fn is_allowed(&self, a: &str, b: &str) -> bool {
        self.allowed.contains(&(a.to_string(), b.to_string()))
            || self.allowed.contains(&(b.to_string(), a.to_string()))
    }

    /// Recomputes the four pair lists from the bodies, the disabled links and
    /// the allowed contacts; every change of those calls it.
    pub(super) fn rebuild_pairs(&mut self) {
        self.self_pairs.clear();
        for i in 0..self.robot.len() {
            for j in i + 1..self.robot.len() {
                let (a, b) = (&self.robot[i], &self.robot[j]);
                if !self.link_pair_skipped(a.link, b.link) && !self.is_allowed(&a.name, &b.name) {
                    self.self_pairs.push((i as u32, j as u32));
                }
            }
        }
        self.env_pairs.clear();
        for (i, a) in self.robot.iter().enumerate() {
            if a.frame == 0 {
                continue; // fixed to the base: never moves relative to obstacles
            }
            for (j, b) in self.env.iter().enumerate() {
                if !self.is_allowed(&a.name, &b.name) {
                    self.env_pairs.push((i as u32, j as u32));
                }
            }
        }
        self.att_env_pairs.clear();
        self.att_robot_pairs.clear();
        for (i, a) in self.attached.iter().enumerate() {
            for (j, b) in self.env.iter().enumerate() {
                if !self.is_allowed(&a.name, &b.name) {
                    self.att_env_pairs.push((i as u32, j as u32));
                }
            }
            for (j, b) in self.robot.iter().enumerate() {
                if !self.is_allowed(&a.name, &b.name) {
                    self.att_robot_pairs.push((i as u32, j as u32));
                }
            }
        }
    }

    /// Robot link pairs (indices into [`Model::links`](crate::Model::links)) in self-collision at `q`.
    pub fn colliding_link_pairs(&self, q: &[f64]) -> Vec<(usize, usize)> {
        let mut d = self.data();
        self.place(&mut d, q);
        let mut out: Vec<(usize, usize)> = self
            .self_pairs
            .iter()
            .filter(|&&(i, j)| {
                bodies_collide(
                    &self.robot[i as usize],
                    &d.robot[i as usize],
                    &self.robot[j as usize],
                    &d.robot[j as usize],
                    0.0,
                )
            })
            .map(|&(i, j)| {
                let (a, b) = (self.robot[i as usize].link, self.robot[j as usize].link);
                (a.min(b), a.max(b))
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Link pairs that never or always collide over `samples` random
    /// configurations (a robot setup assistant's test), as indices into
    /// [`Model::links`](crate::Model::links).
    pub fn sample_never_always(&self, samples: usize, seed: u64) -> Vec<(usize, usize)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut d = self.data();
        let mut q = vec![0.0; self.model.dof()];
        let mut hits = vec![0usize; self.self_pairs.len()];
        for _ in 0..samples {
            self.model.random_configuration(&mut rng, &mut q);
            self.place(&mut d, &q);
            for (k, &(i, j)) in self.self_pairs.iter().enumerate() {
                if bodies_collide(
                    &self.robot[i as usize],
                    &d.robot[i as usize],
                    &self.robot[j as usize],
                    &d.robot[j as usize],
                    0.0,
                ) {
                    hits[k] += 1;
                }
            }
        }
        // Per link pair: never (all its body pairs 0 hits) or always (some body pair hit every time).
        let mut per_link: std::collections::HashMap<(usize, usize), (usize, usize)> =
            std::collections::HashMap::new();
        for (k, &(i, j)) in self.self_pairs.iter().enumerate() {
            let (a, b) = (self.robot[i as usize].link, self.robot[j as usize].link);
            let e = per_link.entry((a.min(b), a.max(b))).or_insert((0, 0));
            e.0 += hits[k];
            e.1 = e.1.max(hits[k]);
        }
        let mut out: Vec<(usize, usize)> = per_link
            .into_iter()
            .filter(|(_, (sum, max))| *sum == 0 || *max == samples)
            .map(|(k, _)| k)
            .collect();
        out.sort_unstable();
        out
    }
}
