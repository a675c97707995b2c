//! The collision world: the robot's link geometry, environment obstacles and
//! objects attached to the hand, with configuration and segment queries.
//!
//! parry appears only in this module. Robot spheres and capsules (the URDF
//! "cylinder + two end spheres" idiom is fused into one capsule) are tested with
//! closed-form distances; every other pair goes through parry after a
//! bounding-sphere early-out.

use std::collections::HashSet;
use std::fmt;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, Shape as ParryShape};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::frame::Frame;
use crate::model::{Data, Model};
use crate::urdf::Shape;
use crate::{Error, Result};

/// Geometry of an obstacle or attached object, in its own frame.
#[derive(Clone, Debug)]
pub enum Geometry {
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Capsule along z: a segment of length `2·half_length` swept by `radius`.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half length of the segment.
        half_length: f64,
    },
    /// Box with these half extents.
    Box {
        /// Half extents.
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half length.
        half_length: f64,
    },
    /// Convex hull of these points (a convex mesh, a superquadric's hull).
    Convex {
        /// The points.
        points: Vec<Point3<f64>>,
    },
}

/// A named obstacle at a pose in the robot's base frame.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// Name, used in contact reports and in [`CollisionWorld::allow`].
    pub name: String,
    /// Pose in the base frame.
    pub pose: Isometry3<f64>,
    /// Geometry.
    pub geometry: Geometry,
}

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

/// Options of [`CollisionWorld::new`].
#[derive(Clone, Debug)]
pub struct CollisionOptions {
    /// Bodies closer than this (metres) are in collision.
    pub margin: f64,
    /// SRDF text whose `disable_collisions` pairs are skipped.
    pub srdf: Option<String>,
    /// Without an SRDF, sample this many random configurations to find the link
    /// pairs that never or always collide and skip them (0 = do not sample).
    pub sample_disabled_pairs: usize,
    /// Seed of that sampling.
    pub seed: u64,
    /// With sampling: link pairs in collision at this configuration are skipped
    /// too (the setup assistant's "default" pairs); `None` = the joint-range middle.
    pub default_configuration: Option<Vec<f64>>,
}

impl Default for CollisionOptions {
    fn default() -> Self {
        Self {
            margin: 0.0,
            srdf: None,
            sample_disabled_pairs: 2000,
            seed: 0,
            default_configuration: None,
        }
    }
}

#[derive(Clone)]
enum Prim {
    Sphere(f64),
    /// half length along z, radius
    Capsule(f64, f64),
    Other,
}

#[derive(Clone)]
struct Body {
    name: String,
    /// Index of the frame it rides on: robot chain frame, or usize::MAX for static
    /// obstacles, or TOOL for attached objects.
    frame: usize,
    /// Shape frame in the frame it rides on.
    offset: Frame,
    prim: Prim,
    parry: Arc<dyn ParryShape>,
    radius: f64,
    /// For robot bodies: index into model.links.
    link: usize,
}

const STATIC: usize = usize::MAX;
const TOOL: usize = usize::MAX - 1;

/// Per-thread scratch of a [`CollisionWorld`].
#[derive(Clone, Debug)]
pub struct CollisionData {
    /// Kinematics scratch (FK frames of the last query).
    pub kin: Data,
    robot: Vec<Frame>,
    attached: Vec<Frame>,
}

/// Robot + environment + attached objects, immutable once built and `Send + Sync`;
/// clone it cheaply to make a variant (another attachment, an allowed contact).
#[derive(Clone)]
pub struct CollisionWorld {
    model: Arc<Model>,
    robot: Vec<Body>,
    env: Vec<Body>,
    attached: Vec<Body>,
    margin: f64,
    disabled_links: HashSet<(usize, usize)>,
    allowed: HashSet<(String, String)>,
    self_pairs: Vec<(u32, u32)>,
    env_pairs: Vec<(u32, u32)>,
    att_env_pairs: Vec<(u32, u32)>,
    att_robot_pairs: Vec<(u32, u32)>,
}

impl fmt::Debug for CollisionWorld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CollisionWorld")
            .field("robot_bodies", &self.robot.len())
            .field(
                "obstacles",
                &self.env.iter().map(|b| b.name.as_str()).collect::<Vec<_>>(),
            )
            .field("attached", &self.attached.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("margin", &self.margin)
            .finish()
    }
}

fn to_pose(f: &Frame) -> Pose {
    use parry3d_f64::glamx::{DMat3, DQuat};
    let m = DMat3::from_cols_array(&[
        f.r[(0, 0)],
        f.r[(1, 0)],
        f.r[(2, 0)],
        f.r[(0, 1)],
        f.r[(1, 1)],
        f.r[(2, 1)],
        f.r[(0, 2)],
        f.r[(1, 2)],
        f.r[(2, 2)],
    ]);
    Pose::from_parts(
        Vector::new(f.p.x, f.p.y, f.p.z),
        DQuat::from_mat3(&m).normalize(),
    )
}

/// Parry cylinders run along y; URDF and our geometry along z.
fn z_to_y() -> Frame {
    Frame {
        r: crate::frame::rpy_matrix(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        p: Vector3::zeros(),
    }
}

fn finite_pos(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// Builds (offset correction, prim, parry shape, bounding radius) for a geometry.
fn build(geometry: &Geometry, what: &str) -> Result<(Frame, Prim, Arc<dyn ParryShape>, f64)> {
    let bad = |m: &str| Error::InvalidArgument(format!("{what}: {m}"));
    Ok(match geometry {
        Geometry::Sphere { radius } => {
            if !finite_pos(*radius) {
                return Err(bad("sphere radius must be finite and non-negative"));
            }
            (
                Frame::identity(),
                Prim::Sphere(*radius),
                Arc::new(Ball::new(*radius)),
                *radius,
            )
        }
        Geometry::Capsule {
            radius,
            half_length,
        } => {
            if !finite_pos(*radius) || !finite_pos(*half_length) {
                return Err(bad("capsule sizes must be finite and non-negative"));
            }
            (
                Frame::identity(),
                Prim::Capsule(*half_length, *radius),
                Arc::new(Capsule::new_z(*half_length, *radius)),
                half_length + radius,
            )
        }
        Geometry::Box { half_extents } => {
            if !half_extents.iter().all(|v| finite_pos(*v)) {
                return Err(bad("box half extents must be finite and non-negative"));
            }
            let h = half_extents;
            (
                Frame::identity(),
                Prim::Other,
                Arc::new(Cuboid::new(Vector::new(h.x, h.y, h.z))),
                h.norm(),
            )
        }
        Geometry::Cylinder {
            radius,
            half_length,
        } => {
            if !finite_pos(*radius) || !finite_pos(*half_length) {
                return Err(bad("cylinder sizes must be finite and non-negative"));
            }
            (
                z_to_y(),
                Prim::Other,
                Arc::new(Cylinder::new(*half_length, *radius)),
                (radius * radius + half_length * half_length).sqrt(),
            )
        }
        Geometry::Convex { points } => {
            if points.len() < 4
                || points
                    .iter()
                    .any(|p| !p.coords.iter().all(|c| c.is_finite()))
            {
                return Err(bad("a convex shape needs at least 4 finite points"));
            }
            let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
            let pts: Vec<Vector> = points
                .iter()
                .map(|p| Vector::new(p.x - c.x, p.y - c.y, p.z - c.z))
                .collect();
            let radius = points
                .iter()
                .map(|p| (p.coords - c).norm())
                .fold(0.0, f64::max);
            let mut cov = nalgebra::Matrix3::<f64>::zeros();
            for p in points {
                let d = p.coords - c;
                cov += d * d.transpose();
            }
            let ev = cov.symmetric_eigenvalues();
            if ev.min() <= 1e-12 * ev.max().max(1e-300) {
                return Err(bad(
                    "the points are degenerate (flat or collinear): no convex hull",
                ));
            }
            let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or_else(|| {
                bad("the points are degenerate (flat or collinear): no convex hull")
            })?;
            (
                Frame {
                    r: nalgebra::Matrix3::identity(),
                    p: c,
                },
                Prim::Other,
                Arc::new(hull),
                radius,
            )
        }
    })
}

/// Segment–segment squared distance (closed form, clamped).
#[inline]
fn seg_seg_dist2(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t);
    if a <= 1e-18 && e <= 1e-18 {
        return r.norm_squared();
    }
    if a <= 1e-18 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= 1e-18 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 1e-18 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

#[inline]
fn segment_of(prim: &Prim, f: &Frame) -> (Vector3<f64>, Vector3<f64>, f64) {
    match *prim {
        Prim::Sphere(r) => (f.p, f.p, r),
        Prim::Capsule(hl, r) => {
            let z = f.r.column(2) * hl;
            (f.p - z, f.p + z, r)
        }
        Prim::Other => (f.p, f.p, 0.0),
    }
}

#[inline]
fn bodies_collide(a: &Body, fa: &Frame, b: &Body, fb: &Frame, margin: f64) -> bool {
    let reach = a.radius + b.radius + margin;
    if (fa.p - fb.p).norm_squared() > reach * reach {
        return false;
    }
    match (&a.prim, &b.prim) {
        (Prim::Other, _) | (_, Prim::Other) => {
            let (pa, pb) = (to_pose(fa), to_pose(fb));
            if margin > 0.0 {
                parry3d_f64::query::distance(&pa, a.parry.as_ref(), &pb, b.parry.as_ref())
                    .map(|d| d.distance < margin)
                    .unwrap_or(true)
            } else {
                parry3d_f64::query::intersection_test(&pa, a.parry.as_ref(), &pb, b.parry.as_ref())
                    .map(|i| i.intersecting)
                    .unwrap_or(true)
            }
        }
        _ => {
            let (p1, q1, r1) = segment_of(&a.prim, fa);
            let (p2, q2, r2) = segment_of(&b.prim, fb);
            let lim = r1 + r2 + margin;
            seg_seg_dist2(&p1, &q1, &p2, &q2) < lim * lim
        }
    }
}

/// Parses the `disable_collisions` pairs of an SRDF.
pub fn srdf_disabled_pairs(srdf: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = srdf;
    while let Some(i) = rest.find("<disable_collisions") {
        rest = &rest[i + 1..];
        let end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..end];
        let attr = |name: &str| -> Option<String> {
            let key = format!("{name}=");
            let k = tag.find(&key)? + key.len();
            let q = tag[k..].chars().next()?;
            let v = &tag[k + 1..];
            let e = v.find(q)?;
            Some(v[..e].to_string())
        };
        if let (Some(a), Some(b)) = (attr("link1"), attr("link2")) {
            out.push((a, b));
        }
    }
    out
}

fn robot_bodies(model: &Model) -> Result<Vec<Body>> {
    let mut out = Vec::new();
    for (li, link) in model.links.iter().enumerate() {
        let cols = &link.collisions;
        let mut used = vec![false; cols.len()];
        // Fuse "cylinder + two spheres of the same radius at its ends" into a capsule.
        for (ci, c) in cols.iter().enumerate() {
            if let Shape::Cylinder { radius, length } = c.shape {
                let axis = c.origin.r.column(2).into_owned();
                let ends = [
                    c.origin.p + axis * (length * 0.5),
                    c.origin.p - axis * (length * 0.5),
                ];
                let mut found = [None, None];
                for (k, end) in ends.iter().enumerate() {
                    found[k] = cols.iter().enumerate().position(|(si, s)| {
                        !used[si] && si != ci && matches!(s.shape, Shape::Sphere { radius: r } if (r - radius).abs() < 1e-9) && (s.origin.p - end).norm() < 1e-6
                    });
                }
                if let [Some(a), Some(b)] = found {
                    if a != b {
                        used[ci] = true;
                        used[a] = true;
                        used[b] = true;
                        let g = Geometry::Capsule {
                            radius,
                            half_length: length * 0.5,
                        };
                        let (corr, prim, parry, radius) = build(&g, &link.name)?;
                        out.push(Body {
                            name: link.name.clone(),
                            frame: link.frame,
                            offset: link.offset.mul(&c.origin).mul(&corr),
                            prim,
                            parry,
                            radius,
                            link: li,
                        });
                    }
                }
            }
        }
        for (ci, c) in cols.iter().enumerate() {
            if used[ci] {
                continue;
            }
            let g = match &c.shape {
                Shape::Box { half_extents } => Geometry::Box {
                    half_extents: *half_extents,
                },
                Shape::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: *radius,
                    half_length: length * 0.5,
                },
                Shape::Capsule { radius, length } => Geometry::Capsule {
                    radius: *radius,
                    half_length: length * 0.5,
                },
                Shape::Sphere { radius } => Geometry::Sphere { radius: *radius },
                Shape::Mesh {
                    filename,
                    path,
                    vertices,
                    load_error,
                    ..
                } => match vertices {
                    Some(v) => Geometry::Convex {
                        points: v.as_ref().clone(),
                    },
                    None => {
                        return Err(Error::Mesh {
                            link: link.name.clone(),
                            path: path
                                .as_ref()
                                .map_or(filename.clone(), |p| p.display().to_string()),
                            reason: load_error.clone().unwrap_or_else(|| "not loaded".into()),
                        })
                    }
                },
            };
            let (corr, prim, parry, radius) = build(&g, &link.name).map_err(|e| match e {
                Error::InvalidArgument(m) => Error::Mesh {
                    link: link.name.clone(),
                    path: String::new(),
                    reason: m,
                },
                e => e,
            })?;
            out.push(Body {
                name: link.name.clone(),
                frame: link.frame,
                offset: link.offset.mul(&c.origin).mul(&corr),
                prim,
                parry,
                radius,
                link: li,
            });
        }
    }
    Ok(out)
}

impl CollisionWorld {
    /// Builds the robot's collision model: link shapes, and the self-collision pairs
    /// to test (adjacent links, links that never move relative to each other and
    /// the SRDF's — or the sampled — never/always pairs are skipped).
    ///
    /// # Errors
    /// [`Error::Mesh`] naming the link whose collision mesh is missing or not STL;
    /// [`Error::InvalidArgument`] for a negative or non-finite margin.
    pub fn new(model: Arc<Model>, opts: &CollisionOptions) -> Result<Self> {
        if !finite_pos(opts.margin) {
            return Err(Error::InvalidArgument(
                "collision margin must be finite and non-negative".into(),
            ));
        }
        let robot = robot_bodies(&model)?;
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
        let links = &world.model.links;
        for (i, l) in links.iter().enumerate() {
            if let Some(p) = l.parent {
                world.disabled_links.insert((i.min(p), i.max(p)));
            }
        }
        if let Some(srdf) = &opts.srdf {
            for (a, b) in srdf_disabled_pairs(srdf) {
                let ia = links.iter().position(|l| l.name == a);
                let ib = links.iter().position(|l| l.name == b);
                if let (Some(x), Some(y)) = (ia, ib) {
                    world.disabled_links.insert((x.min(y), x.max(y)));
                }
            }
        }
        world.rebuild_pairs();
        if opts.srdf.is_none() && opts.sample_disabled_pairs > 0 {
            let q0 = opts
                .default_configuration
                .clone()
                .unwrap_or_else(|| world.model.mid_configuration());
            world.model.check_q(&q0)?;
            let default_pairs = world.colliding_link_pairs(&q0);
            world.disabled_links.extend(default_pairs);
            world.rebuild_pairs();
            let pairs = world.sample_never_always(opts.sample_disabled_pairs, opts.seed);
            world.disabled_links.extend(pairs);
            world.rebuild_pairs();
        }
        Ok(world)
    }

    /// The kinematic model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The safety margin.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of self-collision body pairs tested per query.
    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// Names of the obstacles.
    pub fn obstacle_names(&self) -> Vec<&str> {
        self.env.iter().map(|b| b.name.as_str()).collect()
    }

    fn link_pair_skipped(&self, a: usize, b: usize) -> bool {
        let (la, lb) = (&self.model.links[a], &self.model.links[b]);
        a == b || la.frame == lb.frame || self.disabled_links.contains(&(a.min(b), a.max(b)))
    }

    fn is_allowed(&self, a: &str, b: &str) -> bool {
        self.allowed.contains(&(a.to_string(), b.to_string()))
            || self.allowed.contains(&(b.to_string(), a.to_string()))
    }

    fn rebuild_pairs(&mut self) {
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

    /// Adds an obstacle fixed in the base frame.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for bad sizes, degenerate convex points or a non-finite pose.
    pub fn add_obstacle(&mut self, obstacle: Obstacle) -> Result<()> {
        crate::frame::check_isometry(&obstacle.pose)?;
        let (corr, prim, parry, radius) = build(&obstacle.geometry, &obstacle.name)?;
        self.env.push(Body {
            name: obstacle.name,
            frame: STATIC,
            offset: Frame::from_isometry(&obstacle.pose).mul(&corr),
            prim,
            parry,
            radius,
            link: usize::MAX,
        });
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
        crate::frame::check_isometry(tool_to_object)?;
        let (corr, prim, parry, radius) = build(geometry, name)?;
        self.attached.push(Body {
            name: name.to_string(),
            frame: TOOL,
            offset: Frame::from_isometry(tool_to_object).mul(&corr),
            prim,
            parry,
            radius,
            link: usize::MAX,
        });
        for t in touching {
            self.allowed.insert((name.to_string(), (*t).to_string()));
        }
        self.rebuild_pairs();
        Ok(())
    }

    /// Allows contact between two named bodies (links, obstacles, attached objects).
    pub fn allow(&mut self, a: &str, b: &str) {
        self.allowed.insert((a.to_string(), b.to_string()));
        self.rebuild_pairs();
    }

    /// Fresh per-thread scratch.
    pub fn data(&self) -> CollisionData {
        CollisionData {
            kin: self.model.data(),
            robot: vec![Frame::identity(); self.robot.len()],
            attached: vec![Frame::identity(); self.attached.len()],
        }
    }

    fn place(&self, d: &mut CollisionData, q: &[f64]) {
        self.model.fk_unchecked(&mut d.kin, q);
        for (b, f) in self.robot.iter().zip(d.robot.iter_mut()) {
            *f = d.kin.frames[b.frame].mul(&b.offset);
        }
        for (b, f) in self.attached.iter().zip(d.attached.iter_mut()) {
            *f = d.kin.tool.mul(&b.offset);
        }
    }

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
    /// `q` must have the model's length and be finite (see [`Model::check_q`]).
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
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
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

    /// Robot link pairs (indices into [`Model::links`]) in self-collision at `q`.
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
    /// [`Model::links`].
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
        crate::frame::check_isometry(pose)?;
        let (corr, prim, parry, radius) = build(geometry, "query")?;
        let body = Body {
            name: String::new(),
            frame: STATIC,
            offset: Frame::from_isometry(pose).mul(&corr),
            prim,
            parry,
            radius,
            link: usize::MAX,
        };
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
