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
            check_isometry(&obstacle.pose)?;
            let (corr, prim, parry, radius) = build(&obstacle.geometry, &obstacle.name)?;
            bodies.push(Body {
                name: obstacle.name,
                frame: STATIC,
                offset: Frame::from_isometry(&obstacle.pose).mul(&corr),
                prim,
                parry,
                radius,
                link: usize::MAX,
                corr,
            });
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
