//! The whole robot as a viewer sees it: every joint's transform of the URDF
//! tree at given joint values ([`RobotDescription::joint_transforms`]), and the
//! URDF text with its mesh URIs made absolute ([`absolute_mesh_uris`]).
//!
//! A chain ([`crate::Model`]) knows only its own links; a viewer (ROS 2 `/tf`,
//! Foxglove's URDF layer) poses every link through its parent link, so it
//! needs the tree.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::urdf::{JointInfo, JointKind, PackageRoots, RobotDescription};

impl JointInfo {
    /// The joint's motion at position `q` (rad or m): a rotation about the axis
    /// for revolute and continuous joints, a translation along it for prismatic
    /// ones, none for fixed and unsupported ones. The child link sits at
    /// `origin · motion(q)` in the parent link's frame.
    pub fn motion(&self, q: f64) -> Frame {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => Frame {
                r: Frame::rotation(&self.axis, q),
                p: Vector3::zeros(),
            },
            JointKind::Prismatic => Frame {
                r: Matrix3::identity(),
                p: self.axis.into_inner() * q,
            },
            JointKind::Fixed | JointKind::Other => Frame::identity(),
        }
    }
}

/// One joint's transform: its child link placed in its parent link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTransform<'a> {
    /// The joint's name.
    pub joint: &'a str,
    /// The parent link's name.
    pub parent: &'a str,
    /// The child link's name.
    pub child: &'a str,
    /// The child link's frame in the parent link's frame.
    pub pose: Isometry3<f64>,
    /// Whether the joint can move (revolute, continuous or prismatic): a
    /// transform that may change over time.
    pub movable: bool,
}

impl RobotDescription {
    /// Every joint's transform, in file order, at the position `position`
    /// gives each movable joint (fixed joints are not asked). With the root
    /// link placed in the world, these transforms pose every link, as ROS 2's
    /// `robot_state_publisher` does on `/tf`.
    pub fn joint_transforms(
        &self,
        position: impl Fn(&JointInfo) -> f64,
    ) -> Vec<JointTransform<'_>> {
        self.joints
            .iter()
            .map(|j| {
                let movable = j.kind.is_movable();
                let q = if movable { position(j) } else { 0.0 };
                JointTransform {
                    joint: &j.name,
                    parent: &self.links[j.parent].name,
                    child: &self.links[j.child].name,
                    pose: j.origin.mul(&j.motion(q)).to_isometry(),
                    movable,
                }
            })
            .collect()
    }

    /// The root link's name.
    pub fn root_name(&self) -> &str {
        &self.links[self.root].name
    }

    /// The pose of link `link` in the root link's frame, at the joint positions
    /// `position` gives.
    ///
    /// # Errors
    /// [`Error::UnknownLink`] if there is no such link.
    pub fn link_in_root(
        &self,
        link: &str,
        position: impl Fn(&JointInfo) -> f64,
    ) -> Result<Isometry3<f64>> {
        let mut at = self
            .link_id(link)
            .ok_or_else(|| Error::UnknownLink(link.into()))?;
        let mut pose = Frame::identity();
        // up the tree: the tree was checked on load, so this ends at the root
        while let Some(ji) = self.links[at].parent_joint {
            let j = &self.joints[ji];
            let q = if j.kind.is_movable() {
                position(j)
            } else {
                0.0
            };
            pose = j.origin.mul(&j.motion(q)).mul(&pose);
            at = j.parent;
        }
        Ok(pose.to_isometry())
    }
}

/// A URDF's text with its mesh URIs made absolute: what [`absolute_mesh_uris`]
/// returns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AbsoluteUrdf {
    /// The text, unchanged but for the `filename` of every `<mesh>` that resolved.
    pub text: String,
    /// The `package://` and relative mesh filenames that did not resolve, as
    /// written (left as they are; other URIs, `http://` ones, are left too).
    pub unresolved: Vec<String>,
}

/// Rewrites the `filename` of every `<mesh>` (visual and collision) that
/// `roots` resolves ([`PackageRoots::resolve`], the lookup the robot was
/// loaded with) into an absolute `file://` URI, so that a viewer on this
/// machine finds the meshes whatever its working directory and without the
/// ROS package path. The rest of the text is kept byte for byte: only the
/// attribute values are replaced (found by a real XML parser, with their
/// positions in the text).
///
/// # Errors
/// [`Error::MalformedUrdf`] if the text is not XML.
pub fn absolute_mesh_uris(text: &str, roots: &PackageRoots) -> Result<AbsoluteUrdf> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts)
        .map_err(|e| Error::MalformedUrdf(e.to_string()))?;
    let mut edits = Vec::new();
    let mut unresolved = Vec::new();
    for node in doc.descendants().filter(|n| n.has_tag_name("mesh")) {
        let Some(attr) = node.attributes().find(|a| a.name() == "filename") else {
            continue;
        };
        let filename = attr.value();
        let ours = filename.starts_with("package://")
            || filename.starts_with("file://")
            || !filename.contains("://");
        if !ours {
            continue;
        }
        match roots.resolve(filename) {
            Some(p) => edits.push((attr.range_value(), file_uri(&p))),
            None => unresolved.push(filename.to_string()),
        }
    }
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for (range, uri) in edits {
        out.push_str(&text[at..range.start]);
        out.push_str(&uri);
        at = range.end;
    }
    out.push_str(&text[at..]);
    Ok(AbsoluteUrdf {
        text: out,
        unresolved,
    })
}

/// `file://` URI of an existing path: made absolute (symbolic links resolved)
/// and percent-encoded, so that it is also a valid XML attribute value.
fn file_uri(path: &Path) -> String {
    let abs = std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let s = abs.to_string_lossy().replace('\\', "/");
    // Windows' verbatim prefix is not part of a URI path
    let s = s.strip_prefix("//?/").unwrap_or(&s);
    let mut uri = String::from("file://");
    if !s.starts_with('/') {
        uri.push('/');
    }
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/:".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<?xml version="1.0"?>
<!-- a comment with <mesh filename="x"/> in it -->
<robot name="r">
  <link name="base">
    <visual><geometry><mesh filename="package://pkg/meshes/base.stl"/></geometry></visual>
    <collision><geometry><mesh filename='meshes/base.stl' scale="1 1 1"/></geometry></collision>
  </link>
  <link name="l1">
    <visual><geometry><mesh filename="package://missing/l1.dae"/></geometry></visual>
    <visual><geometry><mesh filename="https://example.com/l1.dae"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#;

    fn dir(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("kin-tree-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("pkg dir/meshes")).unwrap();
        d
    }

    #[test]
    fn mesh_uris_that_resolve_become_absolute_file_uris_and_nothing_else_changes() {
        let d = dir("uris");
        let pkg = d.join("pkg dir");
        std::fs::write(pkg.join("meshes/base.stl"), b"solid x\nendsolid x\n").unwrap();
        let roots = PackageRoots {
            named: vec![("pkg".into(), pkg.clone())],
            base_dir: Some(pkg.clone()),
            ..PackageRoots::default()
        };
        let out = absolute_mesh_uris(URDF, &roots).unwrap();
        let canon = std::fs::canonicalize(pkg.join("meshes/base.stl")).unwrap();
        let want = format!("file://{}", canon.to_string_lossy().replace(' ', "%20"));
        assert_eq!(out.text.matches(&want).count(), 2, "{}", out.text);
        assert_eq!(out.unresolved, ["package://missing/l1.dae"]);
        // the comment, the unresolved and the http URIs are kept as written
        assert!(out.text.contains(r#"<mesh filename="x"/>"#));
        assert!(out.text.contains("package://missing/l1.dae"));
        assert!(out.text.contains("https://example.com/l1.dae"));
        assert!(!out.text.contains("package://pkg/"));
        // still the same robot
        let r = RobotDescription::from_urdf_str(&out.text, &PackageRoots::default()).unwrap();
        assert_eq!(r.links.len(), 2);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn joint_transforms_and_link_poses_follow_the_positions() {
        let r = RobotDescription::from_urdf_str(URDF, &PackageRoots::default()).unwrap();
        let q = std::f64::consts::FRAC_PI_2;
        let t = r.joint_transforms(|j| if j.name == "j1" { q } else { 0.0 });
        assert_eq!(t.len(), 1);
        assert_eq!(
            (t[0].parent, t[0].child, t[0].movable),
            ("base", "l1", true)
        );
        assert!((t[0].pose.translation.vector - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        assert!((t[0].pose.rotation.angle() - q).abs() < 1e-12);
        let p = r.link_in_root("l1", |_| q).unwrap();
        assert!((p.rotation.angle() - q).abs() < 1e-12);
        assert_eq!(r.root_name(), "base");
        assert!(r.link_in_root("nope", |_| 0.0).is_err());
    }
}
