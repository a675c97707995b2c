//! Hand descriptions: TOML files, validation, the collision geometry at an opening.
//!
//! # Frames
//! The hand's **TCP frame** has `z` along the approach (out of the palm, between
//! the fingers), `x` along the fingers' closing direction, `y = z × x`. Its origin
//! is the tool centre point. The palm is a box behind the TCP: its front face
//! (where the fingers stand) lies `palm.offset` metres along `−z`. Each finger is a
//! box standing on that face, `finger.length` long along `+z`, so the fingertips
//! are at `z = finger.length − palm.offset`.
//!
//! `tcp` is the pose of that TCP frame in the frame of the robot link named
//! `tip_link` (the link the hand is mounted on). For the bundled
//! `assets/hands/franka_hand.toml` the tip link is `panda_hand_tcp`, the last link
//! of the embedded chain `panda_link0 → panda_hand_tcp`, so `tcp` has no
//! translation; it turns by +π/2 about `z` because the Franka fingers slide along
//! `panda_hand`'s `y` axis (see `panda_finger_joint1` in `panda_arm.urdf`) while a
//! hand here closes along its TCP `x`.

use std::path::Path;

use kinematics::{Geometry, Model};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::error::{Error, Result};

/// The palm: a box behind the TCP.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Palm {
    /// Full size along the TCP frame's `x` (closing), `y` and `z` (approach), metres.
    pub size: [f64; 3],
    /// Distance from the TCP to the palm's front face along `−z`, metres.
    pub offset: f64,
}

/// The finger boxes (all fingers alike).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Finger {
    /// Size along `y`, metres.
    pub width: f64,
    /// Size along `x` (the closing direction), metres.
    pub thickness: f64,
    /// Size along `z`, from the palm face to the fingertip, metres.
    pub length: f64,
    /// Depth of the contact pad, measured back from the fingertip: a finger
    /// only holds the object if it touches it within this band, metres.
    pub depth: f64,
    /// Three fingers: centre distance along `y` of the two fingers on `+x`
    /// (the thumb on `−x` sits at `y = 0`). Two fingers: must be 0 (the default).
    #[serde(default)]
    pub spacing: f64,
}

/// One rigid part of the hand's body besides the fingers (its base, a camera
/// mount, a cable guide): what the hand collides as, on any robot.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPart {
    /// A name for messages.
    pub name: String,
    /// Its pose in the TCP frame.
    pub pose: Isometry3<f64>,
    /// Its shape.
    pub shape: PartShape,
}

/// The shape of a [`BodyPart`].
#[derive(Clone, Debug, PartialEq)]
pub enum PartShape {
    /// A box of this full size (m) along the part's x, y, z.
    Box {
        /// Full size, metres.
        size: [f64; 3],
    },
    /// The convex hull of a mesh's vertices (an STL file, scaled).
    Mesh {
        /// The file as the hand file names it.
        file: String,
        /// Its vertices, scaled, in the part's frame.
        vertices: Vec<Point3<f64>>,
    },
}

impl BodyPart {
    /// The part as a collision shape.
    pub fn geometry(&self) -> Geometry {
        match &self.shape {
            PartShape::Box { size } => Geometry::Box {
                half_extents: Vector3::from(*size) * 0.5,
            },
            PartShape::Mesh { vertices, .. } => Geometry::Convex {
                points: vertices.clone(),
            },
        }
    }
}

/// A `[[body]]` entry of a hand file: a box or an STL mesh, placed in the TCP frame.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyPartSpec {
    name: String,
    #[serde(rename = "box")]
    size: Option<[f64; 3]>,
    mesh: Option<String>,
    #[serde(default = "unit_scale")]
    scale: [f64; 3],
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

/// A pose written as `xyz` (metres) and URDF `rpy` (radians, fixed axes X then Y then Z).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseSpec {
    xyz: [f64; 3],
    rpy: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandFile {
    name: String,
    tip_link: String,
    tcp: PoseSpec,
    fingers: u8,
    min_aperture: f64,
    max_aperture: f64,
    palm: Palm,
    finger: Finger,
    #[serde(default)]
    max_grip_force: Option<f64>,
    #[serde(default)]
    body: Vec<BodyPartSpec>,
}

/// A gripper: a palm box and two (parallel jaw) or three (a thumb on `−x`
/// opposing two fingers on `+x` at `±spacing/2` along `y`, like the Schunk SDH)
/// finger boxes that close along the TCP frame's `x`.
///
/// Build one from TOML ([`Hand::from_toml_str`], [`Hand::from_file`]) or take a
/// bundled one ([`Hand::franka`], [`Hand::schunk_sdh`]). If you edit the public
/// fields, call [`Hand::validate`]; generation and evaluation do.
#[derive(Clone, Debug, PartialEq)]
pub struct Hand {
    /// A name for messages.
    pub name: String,
    /// The robot link the hand is mounted on (`tcp` is given in its frame).
    pub tip_link: String,
    /// Pose of the TCP frame in the `tip_link` frame.
    pub tcp: Isometry3<f64>,
    /// 2 or 3.
    pub fingers: u8,
    /// Smallest opening the fingers can hold (inner faces), metres.
    pub min_aperture: f64,
    /// Largest opening (inner faces), metres.
    pub max_aperture: f64,
    /// The palm.
    pub palm: Palm,
    /// The fingers.
    pub finger: Finger,
    /// Largest normal force one finger presses on the object with, in newtons
    /// (for a parallel jaw: the grip force), as the maker rates it for continuous
    /// use. The holding check ([`crate::hold`]) needs it; `None` if the file
    /// gives none.
    pub max_grip_force: Option<f64>,
    /// The body's parts (`[[body]]` in the file): the hand's own shape behind
    /// the fingers. Empty: the palm box is the body.
    pub body: Vec<BodyPart>,
}

/// Where a finger stands: its side along `x` (`+1` or `−1`) and its centre `y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPlace {
    /// `+1.0`: on `+x`, closes towards `−x`; `−1.0`: on `−x`.
    pub side: f64,
    /// Centre along `y`, metres.
    pub y: f64,
}

const FRANKA_TOML: &str = include_str!("../../../assets/hands/franka_hand.toml");
const SDH_TOML: &str = include_str!("../../../assets/hands/schunk_sdh.toml");

impl Hand {
    /// Parses and validates a hand description.
    ///
    /// ```toml
    /// name = "franka_hand"
    /// tip_link = "panda_hand_tcp"
    /// fingers = 2
    /// min_aperture = 0.0
    /// max_aperture = 0.08
    /// tcp = { xyz = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 1.5707963267948966] }
    /// palm = { size = [0.21, 0.066, 0.0584], offset = 0.045 }
    /// finger = { width = 0.022, thickness = 0.0272, length = 0.054, depth = 0.054 }
    /// max_grip_force = 70.0   # N per finger; optional, the holding check needs it
    /// ```
    ///
    /// # Errors
    /// [`Error::MalformedHand`] for bad TOML, a missing or unknown field;
    /// [`Error::InvalidHand`] for an out-of-range value (see [`Hand::validate`]).
    ///
    /// # Example
    /// ```
    /// let text = std::fs::read_to_string(concat!(
    ///     env!("CARGO_MANIFEST_DIR"), "/../../assets/hands/franka_hand.toml"))?;
    /// let hand = grasp_gen::Hand::from_toml_str(&text)?;
    /// assert_eq!(hand.fingers, 2);
    /// assert!((hand.max_aperture - 0.08).abs() < 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::from_toml_str_in(text, None)
    }

    /// As [`Hand::from_toml_str`], with the `[[body]]` meshes' relative paths
    /// resolved against `dir` (the hand file's folder); without one a mesh
    /// must be given by an absolute path.
    ///
    /// ```toml
    /// [[body]]            # a box: full size along the part's x, y, z
    /// name = "base"
    /// box = [0.14, 0.10, 0.09]
    /// xyz = [0.0, 0.0, -0.165]   # its pose in the TCP frame (default: the TCP)
    /// rpy = [0.0, 0.0, 0.0]
    ///
    /// [[body]]            # a mesh: the convex hull of an STL's vertices
    /// name = "camera"
    /// mesh = "meshes/camera_mount.stl"
    /// scale = [0.001, 0.001, 0.001]
    /// ```
    ///
    /// # Errors
    /// As [`Hand::from_toml_str`]; [`Error::InvalidHand`] for a body part that
    /// is neither one box nor one mesh, or whose mesh cannot be read.
    pub fn from_toml_str_in(text: &str, dir: Option<&Path>) -> Result<Self> {
        let f: HandFile =
            toml::from_str(text).map_err(|e| Error::MalformedHand(e.message().to_string()))?;
        let [r, p, y] = f.tcp.rpy;
        let [tx, ty, tz] = f.tcp.xyz;
        let hand = Hand {
            tcp: Isometry3::from_parts(
                Translation3::new(tx, ty, tz),
                UnitQuaternion::from_euler_angles(r, p, y),
            ),
            name: f.name,
            tip_link: f.tip_link,
            fingers: f.fingers,
            min_aperture: f.min_aperture,
            max_aperture: f.max_aperture,
            palm: f.palm,
            finger: f.finger,
            max_grip_force: f.max_grip_force,
            body: Vec::new(),
        };
        if ![tx, ty, tz, r, p, y].iter().all(|v| v.is_finite()) {
            return Err(hand.bad("tcp xyz/rpy must be finite"));
        }
        let mut hand = hand;
        for b in f.body {
            let part = hand.body_part(b, dir)?;
            hand.body.push(part);
        }
        hand.validate()?;
        Ok(hand)
    }

    /// Reads a hand description file (see [`Hand::from_toml_str`]).
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be read, otherwise as [`Hand::from_toml_str`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str_in(&text, path.parent())
    }

    fn body_part(&self, b: BodyPartSpec, dir: Option<&Path>) -> Result<BodyPart> {
        let what = |r: String| self.bad(format!("body part `{}`: {r}", b.name));
        if ![b.xyz, b.rpy, b.scale]
            .iter()
            .flatten()
            .all(|v| v.is_finite())
        {
            return Err(what("xyz, rpy and scale must be finite".into()));
        }
        let shape = match (b.size, b.mesh) {
            (Some(size), None) => PartShape::Box { size },
            (None, Some(file)) => {
                let path = match dir {
                    Some(d) => d.join(&file),
                    None => std::path::PathBuf::from(&file),
                };
                if !path.is_absolute() && dir.is_none() {
                    return Err(what(format!(
                        "mesh `{file}` is a relative path, and this hand has no folder to resolve it in (an embedded or in-memory hand file): give an absolute path"
                    )));
                }
                let scale = Vector3::from(b.scale);
                let vertices = kinematics::read_stl_vertices(&path, &scale)
                    .map_err(|e| what(format!("mesh `{}`: {e}", path.display())))?;
                PartShape::Mesh { file, vertices }
            }
            _ => {
                return Err(what(
                    "give either `box = [x, y, z]` or `mesh = \"file.stl\"`".into(),
                ))
            }
        };
        let [r, p, y] = b.rpy;
        Ok(BodyPart {
            name: b.name,
            pose: Isometry3::from_parts(
                Translation3::from(Vector3::from(b.xyz)),
                UnitQuaternion::from_euler_angles(r, p, y),
            ),
            shape,
        })
    }

    /// The bundled Franka Emika hand (`assets/hands/franka_hand.toml`), mounted on
    /// `panda_hand_tcp`.
    pub fn franka() -> Self {
        Self::from_toml_str(FRANKA_TOML).expect("the bundled franka_hand.toml is valid")
    }

    /// The bundled Schunk SDH in its parallel three-finger posture
    /// (`assets/hands/schunk_sdh.toml`), mounted on the Panda flange `panda_link8`.
    pub fn schunk_sdh() -> Self {
        Self::from_toml_str(SDH_TOML).expect("the bundled schunk_sdh.toml is valid")
    }

    fn bad(&self, reason: impl Into<String>) -> Error {
        Error::InvalidHand {
            hand: self.name.clone(),
            reason: reason.into(),
        }
    }

    /// Checks every value: positive finite sizes, `0 ≤ min_aperture ≤ max_aperture`,
    /// `0 < finger.depth ≤ finger.length`, 2 or 3 fingers, a finite TCP pose, a
    /// positive finite `max_grip_force` if given, and for three fingers a spacing
    /// that keeps the two `+x` fingers apart.
    ///
    /// # Errors
    /// [`Error::InvalidHand`] naming the first bad value.
    pub fn validate(&self) -> Result<()> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.name.trim().is_empty() {
            return Err(self.bad("name is empty"));
        }
        if self.tip_link.trim().is_empty() {
            return Err(self.bad("tip_link is empty"));
        }
        crate::error::check_pose("tcp", &self.tcp).map_err(|e| self.bad(e.to_string()))?;
        if !(self.fingers == 2 || self.fingers == 3) {
            return Err(self.bad(format!("fingers must be 2 or 3, got {}", self.fingers)));
        }
        if !self.palm.size.iter().all(|v| pos(*v)) {
            return Err(self.bad(format!(
                "palm.size must be positive and finite, got {:?}",
                self.palm.size
            )));
        }
        if !(self.palm.offset.is_finite() && self.palm.offset >= 0.0) {
            return Err(self.bad(format!(
                "palm.offset must be finite and >= 0, got {}",
                self.palm.offset
            )));
        }
        let f = &self.finger;
        for (name, v) in [
            ("finger.width", f.width),
            ("finger.thickness", f.thickness),
            ("finger.length", f.length),
            ("finger.depth", f.depth),
        ] {
            if !pos(v) {
                return Err(self.bad(format!("{name} must be positive and finite, got {v}")));
            }
        }
        if f.depth > f.length {
            return Err(self.bad(format!(
                "finger.depth {} exceeds finger.length {}",
                f.depth, f.length
            )));
        }
        if !(self.min_aperture.is_finite() && self.min_aperture >= 0.0) {
            return Err(self.bad(format!(
                "min_aperture must be finite and >= 0, got {}",
                self.min_aperture
            )));
        }
        if !pos(self.max_aperture) {
            return Err(self.bad(format!(
                "max_aperture must be positive and finite, got {}",
                self.max_aperture
            )));
        }
        if self.min_aperture > self.max_aperture {
            return Err(self.bad(format!(
                "min_aperture {} exceeds max_aperture {}",
                self.min_aperture, self.max_aperture
            )));
        }
        if let Some(v) = self.max_grip_force {
            if !pos(v) {
                return Err(self.bad(format!(
                    "max_grip_force must be positive and finite (N), got {v}"
                )));
            }
        }
        for b in &self.body {
            match &b.shape {
                PartShape::Box { size } if !size.iter().all(|v| pos(*v)) => {
                    return Err(self.bad(format!(
                        "body part `{}`: box must be positive and finite, got {size:?}",
                        b.name
                    )));
                }
                PartShape::Mesh { file, vertices } if vertices.len() < 4 => {
                    return Err(self.bad(format!(
                        "body part `{}`: mesh `{file}` has {} vertices, too few for a solid",
                        b.name,
                        vertices.len()
                    )));
                }
                _ => {}
            }
            crate::error::check_pose("body part", &b.pose).map_err(|e| self.bad(e.to_string()))?;
        }
        if !f.spacing.is_finite() || f.spacing < 0.0 {
            return Err(self.bad(format!(
                "finger.spacing must be finite and >= 0, got {}",
                f.spacing
            )));
        }
        match self.fingers {
            2 if f.spacing != 0.0 => {
                return Err(self.bad("finger.spacing is only for three fingers; use 0"));
            }
            3 if f.spacing < f.width => {
                return Err(self.bad(format!(
                    "finger.spacing {} must be at least finger.width {} (the +x fingers overlap)",
                    f.spacing, f.width
                )));
            }
            _ => {}
        }
        Ok(())
    }

    /// `z` of the fingertips in the TCP frame.
    pub fn tip_z(&self) -> f64 {
        self.finger.length - self.palm.offset
    }

    /// The fingers: a two-finger hand has one on each side at `y = 0`; a
    /// three-finger hand has the thumb on `−x` at `y = 0` and two on `+x` at
    /// `y = ±spacing/2`.
    pub fn finger_places(&self) -> Vec<FingerPlace> {
        if self.fingers == 3 {
            let h = 0.5 * self.finger.spacing;
            vec![
                FingerPlace { side: -1.0, y: 0.0 },
                FingerPlace { side: 1.0, y: -h },
                FingerPlace { side: 1.0, y: h },
            ]
        } else {
            vec![
                FingerPlace { side: -1.0, y: 0.0 },
                FingerPlace { side: 1.0, y: 0.0 },
            ]
        }
    }

    /// The hand's collision shapes at an opening `aperture` (distance between the
    /// inner faces of opposing fingers, clamped at 0), each with its pose in the
    /// TCP frame: the body first ([`Hand::body_geometry`]: the palm box unless
    /// the file gives `[[body]]` parts), then the fingers in
    /// [`Hand::finger_places`] order ([`Hand::finger_geometry`]).
    ///
    /// # Example
    /// ```
    /// let hand = grasp_gen::Hand::franka();
    /// let parts = hand.geometry(0.05);
    /// assert_eq!(parts.len(), 3);
    /// // the +x finger's inner face is at x = 0.025
    /// let (pose, geometry) = &parts[2];
    /// let kinematics::Geometry::Box { half_extents } = geometry else { panic!() };
    /// assert!((pose.translation.x - half_extents.x - 0.025).abs() < 1e-12);
    /// ```
    pub fn geometry(&self, aperture: f64) -> Vec<(Isometry3<f64>, Geometry)> {
        let mut out = self.body_geometry();
        out.extend(self.finger_geometry(aperture));
        out
    }

    /// The body's collision shapes (the [`Hand::body`] parts, or the palm box
    /// if the file gives none), each with its pose in the TCP frame: what the
    /// hand is behind its fingers, on the robot ([`Hand::mount`]) and in the
    /// grasp checks alike.
    pub fn body_geometry(&self) -> Vec<(Isometry3<f64>, Geometry)> {
        if !self.body.is_empty() {
            return self.body.iter().map(|b| (b.pose, b.geometry())).collect();
        }
        let [sx, sy, sz] = self.palm.size;
        vec![(
            Isometry3::translation(0.0, 0.0, -(self.palm.offset + 0.5 * sz)),
            Geometry::Box {
                half_extents: Vector3::new(0.5 * sx, 0.5 * sy, 0.5 * sz),
            },
        )]
    }

    /// The fingers' opening while they are open around a grasp of `width`:
    /// `clearance` beyond it on each side, at most the hand's largest opening
    /// (what the moves open them to, and what [`crate::seen`] sweeps).
    pub fn opening_for(&self, width: f64, clearance: f64) -> f64 {
        (width + 2.0 * clearance).min(self.max_aperture)
    }

    /// The fingers' collision shapes at an opening `aperture` (clamped at 0),
    /// in [`Hand::finger_places`] order, with their poses in the TCP frame.
    pub fn finger_geometry(&self, aperture: f64) -> Vec<(Isometry3<f64>, Geometry)> {
        let half = 0.5 * aperture.max(0.0);
        let f = &self.finger;
        let zc = 0.5 * f.length - self.palm.offset;
        self.finger_places()
            .into_iter()
            .map(|p| {
                (
                    Isometry3::translation(p.side * (half + 0.5 * f.thickness), p.y, zc),
                    Geometry::Box {
                        half_extents: Vector3::new(
                            0.5 * f.thickness,
                            0.5 * f.width,
                            0.5 * f.length,
                        ),
                    },
                )
            })
            .collect()
    }

    /// Pose of the hand's TCP in the tool frame of `model` (the frame its IK
    /// solves for: the chain tip link with the model's own TCP applied).
    ///
    /// The hand's `tip_link` must be a link the chain carries on its last
    /// movable joint: the chain's tip itself, another link fixed to it (the
    /// Panda's `panda_link8` or `panda_hand` for a chain ending at
    /// `panda_hand_tcp`), or such a link with an arm prefix (`left_panda_hand_tcp`
    /// for `panda_hand_tcp` in the bimanual robot; the match must be unique).
    ///
    /// # Errors
    /// [`Error::TipLinkNotInChain`].
    pub fn tcp_in_tool(&self, model: &Model) -> Result<Isometry3<f64>> {
        let link = self.mount_link(model)?;
        // all three frames are given relative to the last movable joint's frame
        let tool = model.tip_offset.mul(&model.tcp).to_isometry();
        Ok(tool.inverse() * link.offset.to_isometry() * self.tcp)
    }

    /// `model` with this hand's geometry in place of the robot's own hand
    /// mounted on the link named `mount` (the arm's own hand, carried by the
    /// last joint, or another arm's, fixed at its home in this arm's chain):
    /// the collision shapes of the links named in `hand_links` (the robot's
    /// hand) and `finger_links` (its fingers) are removed, and the hand's body
    /// ([`Hand::body_geometry`]) becomes the collision geometry of the first
    /// hand link fixed to `mount` (so the SRDF's pairs of that link still
    /// apply), else of `mount` itself. Returns the model and the name of the
    /// link that carries the body. The fingers are not added: they move, and
    /// the checks place them at each opening ([`Hand::finger_geometry`]).
    /// [`Hand::mount_link_name`] names the `mount` of an arm's own chain.
    ///
    /// # Errors
    /// [`Error::TipLinkNotInChain`] if `model` has no link `mount`.
    pub fn mount(
        &self,
        model: &Model,
        mount: &str,
        hand_links: &[String],
        finger_links: &[String],
    ) -> Result<(Model, String)> {
        use kinematics::{CollisionGeometry, Frame, Shape};
        let Some(m) = model.links.iter().position(|l| l.name == mount) else {
            return Err(Error::TipLinkNotInChain {
                hand: self.name.clone(),
                link: mount.to_string(),
                base: model.base.clone(),
                tip: model.tip.clone(),
            });
        };
        let frame = model.links[m].frame;
        let tcp_in_frame = model.links[m].offset.to_isometry() * self.tcp;
        let host = hand_links
            .iter()
            .find_map(|n| {
                model
                    .links
                    .iter()
                    .position(|l| &l.name == n && l.frame == frame)
            })
            .unwrap_or(m);
        let mut out = model.clone();
        for l in out.links.iter_mut() {
            if hand_links.contains(&l.name) || finger_links.contains(&l.name) {
                l.collisions.clear();
            }
        }
        let host_inv = out.links[host].offset.to_isometry().inverse();
        out.links[host].collisions = self
            .body_geometry()
            .into_iter()
            .zip(self.body_names())
            .map(|((pose, g), name)| CollisionGeometry {
                origin: Frame::from_isometry(&(host_inv * tcp_in_frame * pose)),
                shape: match g {
                    Geometry::Box { half_extents } => Shape::Box { half_extents },
                    Geometry::Convex { points } => Shape::Mesh {
                        filename: name,
                        path: None,
                        scale: Vector3::repeat(1.0),
                        vertices: Some(std::sync::Arc::new(points)),
                        load_error: None,
                    },
                    // body_geometry gives the palm box, [[body]] boxes and mesh hulls only
                    other => unreachable!("a hand body part is a box or a hull, not {other:?}"),
                },
            })
            .collect();
        let name = out.links[host].name.clone();
        Ok((out, name))
    }

    /// Names of the [`Hand::body_geometry`] parts, in order.
    fn body_names(&self) -> Vec<String> {
        if self.body.is_empty() {
            vec![format!("{} palm", self.name)]
        } else {
            self.body.iter().map(|b| b.name.clone()).collect()
        }
    }

    /// The name of the link of `model` (an arm's chain) the hand is mounted
    /// on: its `tip_link`, or the one link carried by the last joint whose name
    /// ends with `_` + `tip_link` (see [`Hand::tcp_in_tool`]).
    ///
    /// # Errors
    /// [`Error::TipLinkNotInChain`].
    pub fn mount_link_name(&self, model: &Model) -> Result<String> {
        Ok(self.mount_link(model)?.name.clone())
    }

    /// The link of `model` the hand is mounted on (see [`Hand::tcp_in_tool`]).
    fn mount_link<'m>(&self, model: &'m Model) -> Result<&'m kinematics::ChainLink> {
        let last = model.dof();
        let carried = |name: &str| {
            model
                .links
                .iter()
                .find(|l| l.name == name && l.frame == last)
        };
        let link = carried(&self.tip_link).or_else(|| {
            let suffix = format!("_{}", self.tip_link);
            let mut it = model
                .links
                .iter()
                .filter(|l| l.frame == last && l.name.ends_with(&suffix));
            match (it.next(), it.next()) {
                (Some(l), None) => Some(l),
                _ => None,
            }
        });
        link.ok_or_else(|| Error::TipLinkNotInChain {
            hand: self.name.clone(),
            link: self.tip_link.clone(),
            base: model.base.clone(),
            tip: model.tip.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_hands_are_valid() {
        let f = Hand::franka();
        assert_eq!(f.fingers, 2);
        assert_eq!(f.finger_places().len(), 2);
        let s = Hand::schunk_sdh();
        assert_eq!(s.fingers, 3);
        assert!(s.max_aperture > 0.13);
        assert_eq!(s.geometry(0.1).len(), 4);
    }

    #[test]
    fn geometry_places_fingers_on_the_palm_face() {
        let h = Hand::franka();
        let parts = h.geometry(0.06);
        let (palm, Geometry::Box { half_extents: ph }) = &parts[0] else {
            panic!("palm is a box")
        };
        // palm front face at −offset
        assert!((palm.translation.z + ph.z + h.palm.offset).abs() < 1e-12);
        for (pose, g) in &parts[1..] {
            let Geometry::Box { half_extents } = g else {
                panic!("fingers are boxes")
            };
            // finger base on the palm face, tip at tip_z
            assert!((pose.translation.z - half_extents.z + h.palm.offset).abs() < 1e-12);
            assert!((pose.translation.z + half_extents.z - h.tip_z()).abs() < 1e-12);
            // inner face at ±aperture/2
            assert!((pose.translation.x.abs() - half_extents.x - 0.03).abs() < 1e-12);
        }
    }
}
