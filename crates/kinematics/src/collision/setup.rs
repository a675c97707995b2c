//! Building a [`CollisionWorld`] and changing what is in it: obstacles,
//! attached objects, allowed contacts. Every change rebuilds the pair lists, so
//! queries never filter pairs.

use std::collections::HashSet;
use std::sync::Arc;

use nalgebra::Isometry3;

use super::geometry::{build, finite_pos, Body, Geometry, Obstacle, STATIC, TOOL};
use super::robot::robot_bodies;
use super::world::{CollisionOptions, CollisionWorld};
use crate::error::{Error, Result};
use crate::frame::{check_isometry, Frame};
use crate::model::Model;
use crate::srdf::parse_disabled_collisions;

impl CollisionWorld {
    /// Builds the robot's collision model: link shapes, and the self-collision pairs
    /// to test (adjacent links, links that never move relative to each other and
    /// the SRDF's — or the sampled — never/always pairs are skipped).
    ///
    /// # Errors
    /// [`Error::Mesh`] naming the link whose collision mesh is missing or not STL;
    /// [`Error::InvalidArgument`] for a negative or non-finite margin;
    /// [`Error::MalformedSrdf`] for SRDF text that is not well-formed XML, not a
    /// `<robot>`, or has a `disable_collisions` without both links; the errors of
    /// [`Model::check_q`] for a bad `default_configuration`.
    pub fn new(model: Arc<Model>, opts: &CollisionOptions) -> Result<Self> {
        if !finite_pos(opts.margin) {
            return Err(Error::InvalidArgument(
                "collision margin must be finite and non-negative".into(),
            ));
        }
        let robot = robot_bodies(&model)?;
        let srdf = opts
            .srdf
            .as_deref()
            .map(parse_disabled_collisions)
            .transpose()?;
        let mut world = Self {
            model,
            robot,
            env: Vec::new(),
            attached: Vec::new(),
            margin: opts.margin,
            disabled_links: HashSet::new(),
            allowed: HashSet::new(),
            self_pairs: Vec::new(),
            env_pairs: Vec::new(),
            att_env_pairs: Vec::new(),
            att_robot_pairs: Vec::new(),
        };
        world.skip_link_pairs(opts, srdf.as_deref())?;
        Ok(world)
    }

    /// Adds an obstacle fixed in the base frame. To add many, use
    /// [`CollisionWorld::add_obstacles`]: each call rebuilds the pair lists.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for bad sizes, degenerate convex points or a non-finite pose.
    pub fn add_obstacle(&mut self, obstacle: Obstacle) -> Result<()> {
        self.add_obstacles([obstacle])
    }

    /// Adds obstacles fixed in the base frame, rebuilding the pair lists once:
    /// linear in their number, where adding them one by one is quadratic
    /// (10,000 boxes took over a minute). All or none are added.
    ///
    /// # Errors
    /// As [`CollisionWorld::add_obstacle`], for the first bad obstacle.
    pub fn add_obstacles(&mut self, obstacles: impl IntoIterator<Item = Obstacle>) -> Result<()> {
        let mut bodies = Vec::new();
        for obstacle in obstacles {
            bodies.push(Body::fixed(
                obstacle.name,
                &obstacle.geometry,
                &obstacle.pose,
            )?);
        }
        self.env.extend(bodies);
        self.rebuild_pairs();
        Ok(())
    }

    /// Removes the obstacles of this name; returns how many were removed.
    pub fn remove_obstacle(&mut self, name: &str) -> usize {
        let n = self.env.len();
        self.env.retain(|b| b.name != name);
        self.rebuild_pairs();
        n - self.env.len()
    }

    /// Attaches an object to the tool frame at `tool_to_object`; it may touch the
    /// links named in `touching` (the hand, the fingers) but nothing else.
    ///
    /// # Errors
    /// As [`CollisionWorld::add_obstacle`].
    pub fn attach(
        &mut self,
        name: &str,
        geometry: &Geometry,
        tool_to_object: &Isometry3<f64>,
        touching: &[&str],
    ) -> Result<()> {
        check_isometry(tool_to_object)?;
        let (corr, prim, parry, radius) = build(geometry, name)?;
        self.attached.push(Body {
            name: name.to_string(),
            frame: TOOL,
            offset: Frame::from_isometry(tool_to_object).mul(&corr),
            prim,
            parry,
            radius,
            link: usize::MAX,
            corr,
        });
        for t in touching {
            self.allowed.insert((name.to_string(), (*t).to_string()));
        }
        self.rebuild_pairs();
        Ok(())
    }

    /// Moves the attached bodies named `name` to `tool_to_object` (what
    /// [`CollisionWorld::attach`] took) without rebuilding the pair lists: one
    /// world serves every grasp of an object, or every opening of the fingers.
    /// Returns how many bodies moved.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a non-finite pose.
    pub fn move_attached(&mut self, name: &str, tool_to_object: &Isometry3<f64>) -> Result<usize> {
        check_isometry(tool_to_object)?;
        let at = Frame::from_isometry(tool_to_object);
        let mut n = 0;
        for b in self.attached.iter_mut().filter(|b| b.name == name) {
            b.offset = at.mul(&b.corr);
            n += 1;
        }
        Ok(n)
    }

    /// Removes the robot's own bodies of the named links (e.g. the URDF's
    /// fingers, held still at one opening, when the hand's own geometry is
    /// attached at the opening of each move instead). Returns how many bodies
    /// were removed; unknown names remove nothing.
    pub fn remove_links(&mut self, names: &[&str]) -> usize {
        let n = self.robot.len();
        self.robot.retain(|b| !names.contains(&b.name.as_str()));
        self.rebuild_pairs();
        n - self.robot.len()
    }

    /// Allows contact between two named bodies (links, obstacles, attached objects).
    pub fn allow(&mut self, a: &str, b: &str) {
        self.allowed.insert((a.to_string(), b.to_string()));
        self.rebuild_pairs();
    }
}

impl CollisionWorld {
    /// Puts another arm of the same robot where it stands: `other` is that
    /// arm's world (its chain, with whatever is attached to its tool), `q` its
    /// configuration. This world's bodies of the links that move in `other`
    /// (held still at their home in this chain) are removed, and `other`'s
    /// moving bodies, placed at `q`, become obstacles: its links under their
    /// own names, its attached bodies under `prefix` + their name. Attached
    /// bodies `skip` names are left out (the object both arms hold, which
    /// this world has on its own). Both chains must share the base frame.
    /// Returns the obstacles added.
    ///
    /// # Errors
    /// The errors of [`Model::check_q`] for a bad `q`; [`Error::InvalidArgument`]
    /// for chains on different bases.
    pub fn place_other_arm(
        &mut self,
        other: &CollisionWorld,
        q: &[f64],
        prefix: &str,
        skip: &[&str],
    ) -> Result<usize> {
        other.model.check_q(q)?;
        if other.model.base != self.model.base {
            return Err(Error::InvalidArgument(format!(
                "the other arm's chain starts at {}, this one's at {}",
                other.model.base, self.model.base
            )));
        }
        let mut d = other.data();
        other.place(&mut d, q);
        let moving: HashSet<&str> = other
            .model
            .links
            .iter()
            .filter(|l| l.frame > 0)
            .map(|l| l.name.as_str())
            .collect();
        // a link that moves in this chain too is this arm's own (a shared torso joint)
        self.robot
            .retain(|b| b.frame > 0 || !moving.contains(b.name.as_str()));
        let mut added = 0;
        for (b, f) in other.robot.iter().zip(&d.robot) {
            if b.frame == 0 {
                continue;
            }
            self.env.push(Body {
                frame: STATIC,
                offset: *f,
                link: usize::MAX,
                ..b.clone()
            });
            added += 1;
        }
        for (b, f) in other.attached.iter().zip(&d.attached) {
            if skip.contains(&b.name.as_str()) {
                continue;
            }
            self.env.push(Body {
                name: format!("{prefix}{}", b.name),
                frame: STATIC,
                offset: *f,
                link: usize::MAX,
                ..b.clone()
            });
            added += 1;
        }
        self.rebuild_pairs();
        Ok(added)
    }
}

/// Collision shapes placed in one frame, built once to be tested against
/// another such set at many relative poses (two hands on one object).
#[derive(Clone)]
pub struct ShapeSet {
    bodies: Vec<Body>,
}

impl std::fmt::Debug for ShapeSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShapeSet")
            .field("shapes", &self.bodies.len())
            .finish()
    }
}

impl ShapeSet {
    /// The shapes `parts`, each at its pose in the set's frame.
    ///
    /// # Errors
    /// As [`CollisionWorld::add_obstacle`].
    pub fn new(parts: &[(Isometry3<f64>, Geometry)]) -> Result<Self> {
        let bodies = parts
            .iter()
            .map(|(pose, g)| Body::fixed("shape set".into(), g, pose))
            .collect::<Result<_>>()?;
        Ok(Self { bodies })
    }

    /// Whether this set at `pose` and `other` at `other_pose` come closer than
    /// `margin` (m) anywhere.
    pub fn collides(
        &self,
        pose: &Isometry3<f64>,
        other: &ShapeSet,
        other_pose: &Isometry3<f64>,
        margin: f64,
    ) -> bool {
        let (fa, fb) = (Frame::from_isometry(pose), Frame::from_isometry(other_pose));
        self.bodies.iter().any(|a| {
            let pa = fa.mul(&a.offset);
            other.bodies.iter().any(|b| {
                let pb = fb.mul(&b.offset);
                super::narrow::bodies_collide(a, &pa, b, &pb, margin)
            })
        })
    }
}
