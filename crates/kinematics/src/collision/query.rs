//! Queries on a built world: the first contact at a configuration, along a
//! joint-space segment, and of a lone shape against the obstacles.

use std::fmt;

use nalgebra::Isometry3;

use super::geometry::{Body, Geometry};
use super::narrow::bodies_collide;
use super::world::{CollisionData, CollisionWorld};
use crate::error::Result;

/// Which two bodies touch.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Contact {
    /// First body (a robot link or an attached object).
    pub a: String,
    /// Second body (a link, an obstacle or an attached object).
    pub b: String,
}

impl fmt::Display for Contact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} vs {}", self.a, self.b)
    }
}

impl CollisionWorld {
    /// The first colliding pair at the placed configuration, as the two bodies,
    /// without allocating. Order: robot–obstacle, attached–obstacle, self, attached–robot
    /// (obstacle contacts are the most likely, so they are tested first).
    fn first_contact(&self, d: &CollisionData) -> Option<(&Body, &Body)> {
        let m = self.margin;
        let env = self.env_pairs.iter().map(|&(i, j)| {
            (
                &self.robot[i as usize],
                &d.robot[i as usize],
                &self.env[j as usize],
                &self.env[j as usize].offset,
            )
        });
        let att_env = self.att_env_pairs.iter().map(|&(i, j)| {
            (
                &self.attached[i as usize],
                &d.attached[i as usize],
                &self.env[j as usize],
                &self.env[j as usize].offset,
            )
        });
        let own = self.self_pairs.iter().map(|&(i, j)| {
            (
                &self.robot[i as usize],
                &d.robot[i as usize],
                &self.robot[j as usize],
                &d.robot[j as usize],
            )
        });
        let att_robot = self.att_robot_pairs.iter().map(|&(i, j)| {
            (
                &self.attached[i as usize],
                &d.attached[i as usize],
                &self.robot[j as usize],
                &d.robot[j as usize],
            )
        });
        env.chain(att_env)
            .chain(own)
            .chain(att_robot)
            .find(|(a, fa, b, fb)| bodies_collide(a, fa, b, fb, m))
            .map(|(a, _, b, _)| (a, b))
    }

    /// The first contact at configuration `q`, or `None` if it is collision-free.
    /// `q` must have the model's length and be finite (see [`Model::check_q`](crate::Model::check_q)).
    pub fn check(&self, d: &mut CollisionData, q: &[f64]) -> Option<Contact> {
        self.place(d, q);
        self.first_contact(d).map(|(a, b)| Contact {
            a: a.name.clone(),
            b: b.name.clone(),
        })
    }

    /// Whether `q` is collision-free (no allocation).
    pub fn is_free(&self, d: &mut CollisionData, q: &[f64]) -> bool {
        self.place(d, q);
        self.first_contact(d).is_none()
    }

    /// Checked form of [`CollisionWorld::check`].
    ///
    /// # Errors
    /// [`crate::Error::WrongDof`], [`crate::Error::NonFiniteJoints`].
    pub fn check_checked(&self, d: &mut CollisionData, q: &[f64]) -> Result<Option<Contact>> {
        self.model.check_q(q)?;
        Ok(self.check(d, q))
    }

    /// Checks the straight joint-space segment `a → b` at `resolution` radians
    /// (largest joint step between checks), in bisection order so that a
    /// collision is usually found after few checks. Returns the first contact
    /// found and its parameter `t ∈ [0, 1]`, or `None` if the segment is free.
    pub fn check_segment(
        &self,
        d: &mut CollisionData,
        a: &[f64],
        b: &[f64],
        resolution: f64,
        buf: &mut Vec<f64>,
    ) -> Option<(f64, Contact)> {
        let n = a.len();
        let span = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        let steps = ((span / resolution.max(1e-9)).ceil() as usize).max(1);
        buf.resize(n, 0.0);
        let at = |t: f64, buf: &mut Vec<f64>| {
            for k in 0..n {
                buf[k] = a[k] + (b[k] - a[k]) * t;
            }
        };
        for &t in &[0.0, 1.0] {
            at(t, buf);
            if let Some(c) = self.check(d, buf) {
                return Some((t, c));
            }
        }
        // Breadth-first bisection over the interior sample indices 1..steps-1.
        let mut stride = steps.next_power_of_two();
        while stride > 1 {
            let half = stride / 2;
            let mut i = half;
            while i < steps {
                let t = i as f64 / steps as f64;
                at(t, buf);
                if !self.is_free(d, buf) {
                    let c = self.check(d, buf).unwrap_or(Contact {
                        a: "?".into(),
                        b: "?".into(),
                    });
                    return Some((t, c));
                }
                i += stride;
            }
            stride = half;
        }
        None
    }

    /// Whether a body of `geometry` at `pose` (base frame) touches any obstacle,
    /// ignoring the names in `ignore`; returns the obstacle's name. For hand
    /// checks without the arm.
    ///
    /// # Errors
    /// As [`CollisionWorld::add_obstacle`].
    pub fn shape_hits_obstacle(
        &self,
        geometry: &Geometry,
        pose: &Isometry3<f64>,
        ignore: &[&str],
    ) -> Result<Option<String>> {
        let body = Body::fixed("query".into(), geometry, pose)?;
        Ok(self
            .env
            .iter()
            .find(|e| {
                !ignore.contains(&e.name.as_str())
                    && bodies_collide(&body, &body.offset, e, &e.offset, self.margin)
            })
            .map(|e| e.name.clone()))
    }
}
