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
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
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
        };
        if ![tx, ty, tz, r, p, y].iter().all(|v| v.is_finite()) {
            return Err(hand.bad("tcp xyz/rpy must be finite"));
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
        Self::from_toml_str(&text)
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
    /// TCP frame: the palm first, then the fingers in [`Hand::finger_places`] order.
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
        let half = 0.5 * aperture.max(0.0);
        let [sx, sy, sz] = self.palm.size;
        let f = &self.finger;
        let mut out = Vec::with_capacity(1 + self.fingers as usize);
        out.push((
            Isometry3::translation(0.0, 0.0, -(self.palm.offset + 0.5 * sz)),
            Geometry::Box {
                half_extents: Vector3::new(0.5 * sx, 0.5 * sy, 0.5 * sz),
            },
        ));
        let zc = 0.5 * f.length - self.palm.offset;
        for p in self.finger_places() {
            out.push((
                Isometry3::translation(p.side * (half + 0.5 * f.thickness), p.y, zc),
                Geometry::Box {
                    half_extents: Vector3::new(0.5 * f.thickness, 0.5 * f.width, 0.5 * f.length),
                },
            ));
        }
        out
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
        let Some(link) = link else {
            return Err(Error::TipLinkNotInChain {
                hand: self.name.clone(),
                link: self.tip_link.clone(),
                base: model.base.clone(),
                tip: model.tip.clone(),
            });
        };
        // all three frames are given relative to the last movable joint's frame
        let tool = model.tip_offset.mul(&model.tcp).to_isometry();
        Ok(tool.inverse() * link.offset.to_isometry() * self.tcp)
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
