//! The clearance query: the smallest signed distance between the moving bodies
//! and what they must not touch, for planners that keep a path off the obstacles.

use super::narrow::{bodies_collide, bodies_distance};
use super::world::{CollisionData, CollisionWorld};

impl CollisionWorld {
    /// The clearance at configuration `q` (m): the smallest signed distance over
    /// the pairs the collision queries test between a robot body and an
    /// obstacle, an attached object and an obstacle, and an attached object and
    /// a robot body — the gap between the two surfaces, or minus the
    /// penetration depth of the deepest overlap. The world's margin is not
    /// subtracted (`q` is in collision when this is below [`margin`](Self::margin)).
    ///
    /// Any clearance of at least `up_to` may be reported as a value of at least
    /// `up_to` (a pair whose bounding spheres are that far apart is not measured
    /// exactly; pass `f64::INFINITY` for the exact value). With no such pair the
    /// result is `f64::INFINITY`.
    ///
    /// Self-collision pairs are left out: the arm's own links pass centimetres
    /// from each other by design, and a planner keeping a clearance to them
    /// would be held back where the validity check is enough.
    /// `q` must have the model's length and be finite; no allocation.
    pub fn clearance(&self, d: &mut CollisionData, q: &[f64], up_to: f64) -> f64 {
        self.place(d, q);
        // The smallest distance found so far (at most `up_to`) bounds the pairs
        // worth measuring exactly.
        let mut best = f64::INFINITY;
        let mut bound = up_to;
        let env = self.env_pairs.iter().map(|&(i, j)| {
            let e = &self.env[j as usize];
            (&self.robot[i as usize], &d.robot[i as usize], e, &e.offset)
        });
        let att_env = self.att_env_pairs.iter().map(|&(i, j)| {
            let e = &self.env[j as usize];
            (
                &self.attached[i as usize],
                &d.attached[i as usize],
                e,
                &e.offset,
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
        for (a, fa, b, fb) in env.chain(att_env).chain(att_robot) {
            let dist = bodies_distance(a, fa, b, fb, bound);
            if dist < best {
                best = dist;
                bound = bound.min(dist);
            }
        }
        best
    }
}

impl CollisionWorld {
    /// Whether `q` is collision-free ([`is_free`](Self::is_free)) and, beyond that,
    /// every pair [`clearance`](Self::clearance) measures is at least `clearance`
    /// (m) farther apart than the margin: the test a planner's smoother puts new
    /// edges to, so that they keep off the obstacles. One FK and one pass over
    /// the pairs (the pairs a clearance applies to are tested first, at the
    /// larger margin); no allocation.
    pub fn is_free_with_clearance(&self, d: &mut CollisionData, q: &[f64], clearance: f64) -> bool {
        self.place(d, q);
        let far = self.margin + clearance.max(0.0);
        let env = self.env_pairs.iter().any(|&(i, j)| {
            let e = &self.env[j as usize];
            bodies_collide(
                &self.robot[i as usize],
                &d.robot[i as usize],
                e,
                &e.offset,
                far,
            )
        });
        if env {
            return false;
        }
        let att_env = self.att_env_pairs.iter().any(|&(i, j)| {
            let e = &self.env[j as usize];
            bodies_collide(
                &self.attached[i as usize],
                &d.attached[i as usize],
                e,
                &e.offset,
                far,
            )
        });
        let att_robot = att_env
            || self.att_robot_pairs.iter().any(|&(i, j)| {
                bodies_collide(
                    &self.attached[i as usize],
                    &d.attached[i as usize],
                    &self.robot[j as usize],
                    &d.robot[j as usize],
                    far,
                )
            });
        !att_robot
            && !self.self_pairs.iter().any(|&(i, j)| {
                bodies_collide(
                    &self.robot[i as usize],
                    &d.robot[i as usize],
                    &self.robot[j as usize],
                    &d.robot[j as usize],
                    self.margin,
                )
            })
    }
}
