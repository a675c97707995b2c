//! Parsing a URDF into a checked link/joint tree, from which chains are cut.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Point3, Unit, Vector3};

use crate::error::{Error, Result};
use crate::frame::{rpy_matrix, Frame};

/// A joint's type, as far as this crate models it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
    /// No motion.
    Fixed,
    /// Floating, planar or spherical: parsed, but not allowed inside a chain.
    Other,
}

impl JointKind {
    /// Whether the joint has one degree of freedom this crate can move.
    pub fn is_movable(self) -> bool {
        matches!(self, Self::Revolute | Self::Continuous | Self::Prismatic)
    }
}

/// A collision shape of a link, in the link's frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Axis-aligned box with these half extents.
    Box {
        /// Half extents (x, y, z).
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z, centred at the origin.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length.
        length: f64,
    },
    /// Capsule along z (cylinder part of `length`), centred.
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part.
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Triangle mesh (STL), scaled.
    Mesh {
        /// The filename as written in the URDF.
        filename: String,
        /// Where it resolved to, if it did.
        path: Option<PathBuf>,
        /// Scale per axis.
        scale: Vector3<f64>,
        /// The mesh's vertices (scaled), when the file was found and read.
        vertices: Option<Arc<Vec<Point3<f64>>>>,
        /// Why the vertices are absent, if they are.
        load_error: Option<String>,
    },
}

/// One `<collision>` element.
#[derive(Clone, Debug)]
pub struct CollisionGeometry {
    /// Shape origin in the link frame.
    pub origin: Frame,
    /// The shape.
    pub shape: Shape,
}

/// A link of the tree.
#[derive(Clone, Debug)]
pub struct LinkInfo {
    /// Name.
    pub name: String,
    /// Collision geometry.
    pub collisions: Vec<CollisionGeometry>,
    /// Joint whose child this link is (None for the root).
    pub parent_joint: Option<usize>,
    /// Joints whose parent this link is.
    pub child_joints: Vec<usize>,
}

/// A joint of the tree.
#[derive(Clone, Debug)]
pub struct JointInfo {
    /// Name.
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// URDF type name, for messages.
    pub type_name: String,
    /// Origin: child frame in the parent link frame at zero motion.
    pub origin: Frame,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (−∞ for continuous).
    pub lower: f64,
    /// Upper position limit (+∞ for continuous).
    pub upper: f64,
    /// Velocity limit (0 when not given).
    pub velocity: f64,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// The joint this one follows (URDF `<mimic joint=".."/>`), if any. A chain
    /// refuses a movable mimic joint on its path (it is not a free joint);
    /// off the path it is held like every other joint.
    pub mimic: Option<String>,
}

/// Where `package://NAME/...` URIs and relative mesh paths are looked up.
#[derive(Clone, Debug, Default)]
pub struct PackageRoots {
    /// Directories: a directory whose last component is NAME stands for the
    /// package NAME; otherwise `DIR/NAME` is tried.
    pub dirs: Vec<PathBuf>,
    /// Explicit `NAME → DIR` mappings, tried first.
    pub named: Vec<(String, PathBuf)>,
    /// Directory relative mesh paths resolve against (the URDF's folder).
    pub base_dir: Option<PathBuf>,
}

impl PackageRoots {
    /// Parses a command-line form: `DIR` or `NAME=DIR`.
    pub fn push_arg(&mut self, arg: &str) {
        match arg.split_once('=') {
            Some((name, dir)) if !name.is_empty() && !name.contains('/') => {
                self.named.push((name.to_string(), PathBuf::from(dir)))
            }
            _ => self.dirs.push(PathBuf::from(arg)),
        }
    }

    /// Resolves a URDF filename to a path, if a candidate exists.
    pub fn resolve(&self, filename: &str) -> Option<PathBuf> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (pkg, tail) = rest.split_once('/').unwrap_or((rest, ""));
            for (name, dir) in &self.named {
                if name == pkg {
                    let p = dir.join(tail);
                    if p.exists() {
                        return Some(p);
                    }
                }
            }
            for dir in &self.dirs {
                if dir.file_name().is_some_and(|n| n == pkg) {
                    let p = dir.join(tail);
                    if p.exists() {
                        return Some(p);
                    }
                }
                let p = dir.join(pkg).join(tail);
                if p.exists() {
                    return Some(p);
                }
            }
            None
        } else {
            let f = filename.strip_prefix("file://").unwrap_or(filename);
            let p = Path::new(f);
            let p = if p.is_relative() {
                self.base_dir
                    .as_ref()
                    .map_or(p.to_path_buf(), |b| b.join(p))
            } else {
                p.to_path_buf()
            };
            p.exists().then_some(p)
        }
    }
}

/// A parsed, checked URDF: a tree of links and joints. Cut chains from it with
/// [`RobotDescription::chain`].
#[derive(Clone, Debug)]
pub struct RobotDescription {
    /// The robot's name.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<LinkInfo>,
    /// Joints, in file order.
    pub joints: Vec<JointInfo>,
    /// Index of the root link.
    pub root: usize,
    link_index: HashMap<String, usize>,
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `urdf_rs::read_from_string`, with its XML layer's panics turned into errors: on an
/// attribute whose namespace prefix it cannot bind, RustyXML 0.3 panics ("No namespace
/// prefix bound") while urdf-rs re-serialises the document (found by fuzzing;
/// `fuzz/regressions/urdf/unbound-namespace-prefix.urdf`).
/// Deepest element nesting a URDF may have. Real ones nest five deep
/// (`robot/link/collision/geometry/mesh`); urdf-rs recurses once per level
/// (skipping unknown elements too), so 20,000 nested elements overflowed the
/// stack. Checked by [`xml_too_deep`] before urdf-rs sees the text.
pub const MAX_XML_DEPTH: usize = 100;

/// The line and tag of the first element nested deeper than `max`, if any. A
/// linear scan of the markup that needs no well-formed XML (urdf-rs reports
/// what else is wrong): comments, CDATA, processing instructions, the DOCTYPE
/// and quoted attribute values are skipped, end tags and `/>` close a level.
fn xml_too_deep(text: &str, max: usize) -> Option<(usize, String)> {
    let b = text.as_bytes();
    let find = |from: usize, pat: &[u8]| -> usize {
        b.get(from..)
            .and_then(|rest| rest.windows(pat.len()).position(|w| w == pat))
            .map_or(b.len(), |k| from + k + pat.len())
    };
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(k) = b
        .get(i..)
        .and_then(|rest| rest.iter().position(|&c| c == b'<'))
    {
        i += k;
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // A DOCTYPE's internal subset holds `>`s of its own.
            let gt = find(i + 2, b">");
            let bracket = find(i + 2, b"[");
            i = if bracket < gt {
                find(bracket, b"]")
            } else {
                gt
            };
            i = find(i, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            let mut j = i + 1;
            let mut quote = None;
            while j < b.len() {
                let c = b[j];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => break,
                    None => {}
                }
                j += 1;
            }
            if j > 0 && b.get(j - 1) != Some(&b'/') {
                depth += 1;
                if depth > max {
                    let line = 1 + b[..i].iter().filter(|&&c| c == b'\n').count();
                    let tag: String = text[i + 1..]
                        .chars()
                        .take_while(|c| !c.is_whitespace() && *c != '/' && *c != '>')
                        .take(40)
                        .collect();
                    return Some((line, tag));
                }
            }
            i = j + 1;
        }
    }
    None
}

fn parse_urdf(text: &str) -> Result<urdf_rs::Robot> {
    if let Some((line, tag)) = xml_too_deep(text, MAX_XML_DEPTH) {
        return Err(Error::MalformedUrdf(format!(
            "elements nested more than {MAX_XML_DEPTH} deep (line {line}, `<{tag}>`)"
        )));
    }
    match std::panic::catch_unwind(|| urdf_rs::read_from_string(text)) {
        Ok(r) => r.map_err(|e| Error::MalformedUrdf(e.to_string())),
        Err(p) => {
            let why = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(Error::MalformedUrdf(format!(
                "the XML parser failed: {why}"
            )))
        }
    }
}

fn pose_frame(p: &urdf_rs::Pose) -> Option<Frame> {
    if !finite3(&p.xyz.0) || !finite3(&p.rpy.0) {
        return None;
    }
    Some(Frame {
        r: rpy_matrix(p.rpy[0], p.rpy[1], p.rpy[2]),
        p: Vector3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    })
}

/// Deepest indentation of [`RobotDescription::tree_string`] (levels of four
/// spaces): deeper lines keep it, so a chain of n links prints O(n) text, not
/// O(n²) (200 MB for 10,000 links).
pub const TREE_MAX_INDENT: usize = 16;

/// Largest URDF file read (bytes); real ones are a few hundred kB.
const MAX_URDF_BYTES: u64 = 64 << 20;

/// The file's size if it is a regular file; devices (`/dev/zero` reads forever),
/// FIFOs (opening one blocks), sockets and directories are refused unopened.
fn check_regular(path: &Path) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        return Ok(meta.len());
    }
    let t = meta.file_type();
    let mut kind = if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            kind = "a character device";
        } else if t.is_block_device() {
            kind = "a block device";
        } else if t.is_fifo() {
            kind = "a FIFO (named pipe)";
        } else if t.is_socket() {
            kind = "a socket";
        }
    }
    let msg = if kind.starts_with("not") {
        kind.to_string()
    } else {
        format!("{kind}, not a regular file")
    };
    Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, msg))
}

/// A regular UTF-8 file of at most [`MAX_URDF_BYTES`], read no further than its
/// size when looked at.
fn read_regular_text(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let len = check_regular(path)?;
    if len > MAX_URDF_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("the file has {len} bytes, more than the limit of {MAX_URDF_BYTES}"),
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(len)
        .read_to_string(&mut text)?;
    Ok(text)
}

/// Largest mesh file read (bytes): a binary STL of 2.7 million triangles.
/// Collision meshes have thousands; the limit keeps a huge (or sparse) file
/// from being read whole, which `stl_io` does looking for the first line.
pub const MAX_MESH_BYTES: u64 = 128 << 20;

/// Most triangles a mesh may have (a binary STL's header claims its count,
/// which is checked against this and the file's size before reading).
pub const MAX_MESH_TRIANGLES: u64 = 2_000_000;

/// Reads the vertices of a binary or ASCII STL file, scaled. The file must be
/// regular, at most [`MAX_MESH_BYTES`] and [`MAX_MESH_TRIANGLES`].
///
/// # Errors
/// A message saying why the file is not a usable STL mesh.
pub fn read_stl_vertices(
    path: &Path,
    scale: &Vector3<f64>,
) -> std::result::Result<Vec<Point3<f64>>, String> {
    use std::io::Read as _;
    let len = check_regular(path).map_err(|e| format!("cannot open: {e}"))?;
    if len > MAX_MESH_BYTES {
        return Err(format!(
            "the file has {len} bytes, more than the limit of {MAX_MESH_BYTES} for a mesh"
        ));
    }
    let mut file = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let mut bytes = Vec::with_capacity(84);
    (&mut file)
        .take(84)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    // A binary STL: 80-byte header, u32 triangle count, 50 bytes per triangle;
    // its count is checked before the rest is read. ASCII ones start with
    // `solid ` (so may binary headers: then the size decides).
    let claimed = bytes
        .get(80..84)
        .map(|b| u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])));
    let binary = claimed.filter(|&n| 84 + 50 * n == len || !bytes.starts_with(b"solid "));
    if let Some(n) = binary.filter(|&n| n > MAX_MESH_TRIANGLES) {
        return Err(format!(
            "STL file claims {n} triangles, more than the limit of {MAX_MESH_TRIANGLES}"
        ));
    }
    bytes.reserve_exact(len.saturating_sub(84) as usize);
    file.take(len.saturating_sub(84))
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes))
        .map_err(|e| format!("not a readable STL file: {e}"))?;
    if mesh.faces.len() as u64 > MAX_MESH_TRIANGLES {
        return Err(format!(
            "STL file has {} triangles, more than the limit of {MAX_MESH_TRIANGLES}",
            mesh.faces.len()
        ));
    }
    if mesh.vertices.is_empty() {
        return Err("STL file has no vertices".into());
    }
    let verts: Vec<Point3<f64>> = mesh
        .vertices
        .iter()
        .map(|v| {
            Point3::new(
                f64::from(v[0]) * scale.x,
                f64::from(v[1]) * scale.y,
                f64::from(v[2]) * scale.z,
            )
        })
        .collect();
    if verts
        .iter()
        .any(|v| !v.coords.iter().all(|c| c.is_finite()))
    {
        return Err("STL file has non-finite vertices".into());
    }
    Ok(verts)
}

impl RobotDescription {
    /// Reads and checks a URDF file; mesh paths resolve against its folder and `roots`.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read, then as [`RobotDescription::from_urdf_str`].
    pub fn from_urdf_file(path: impl AsRef<Path>, roots: &PackageRoots) -> Result<Self> {
        let path = path.as_ref();
        let text = read_regular_text(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut roots = roots.clone();
        if roots.base_dir.is_none() {
            roots.base_dir = path.parent().map(Path::to_path_buf);
        }
        Self::from_urdf_str(&text, &roots)
    }

    /// Parses and checks URDF text.
    ///
    /// Collision meshes that resolve to a readable STL are loaded; a mesh that is
    /// absent or unreadable is recorded on its [`Shape::Mesh`] (visual geometry is
    /// never read, so absent visual meshes do not matter).
    ///
    /// # Errors
    /// [`Error::MalformedUrdf`] for XML/URDF syntax, [`Error::InvalidTree`] for
    /// duplicate names, dangling links, several roots or loops, and
    /// [`Error::InvalidJoint`] for zero axes, non-finite origins or bad limits.
    pub fn from_urdf_str(text: &str, roots: &PackageRoots) -> Result<Self> {
        let robot = parse_urdf(text)?;
        let mut link_index = HashMap::new();
        let mut links = Vec::with_capacity(robot.links.len());
        for l in &robot.links {
            if link_index.insert(l.name.clone(), links.len()).is_some() {
                return Err(Error::InvalidTree(format!(
                    "link `{}` is defined twice",
                    l.name
                )));
            }
            let mut collisions = Vec::new();
            for c in &l.collision {
                let origin = pose_frame(&c.origin).ok_or_else(|| {
                    Error::InvalidTree(format!(
                        "link `{}` has a non-finite collision origin",
                        l.name
                    ))
                })?;
                let bad = |what: &str| Error::InvalidTree(format!("link `{}`: {what}", l.name));
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => {
                        if !finite3(&size.0) || size.iter().any(|s| *s < 0.0) {
                            return Err(bad("box size must be finite and non-negative"));
                        }
                        Shape::Box {
                            half_extents: Vector3::new(size[0], size[1], size[2]) * 0.5,
                        }
                    }
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        if !(radius.is_finite()
                            && length.is_finite()
                            && *radius >= 0.0
                            && *length >= 0.0)
                        {
                            return Err(bad(
                                "cylinder radius/length must be finite and non-negative",
                            ));
                        }
                        Shape::Cylinder {
                            radius: *radius,
                            length: *length,
                        }
                    }
                    urdf_rs::Geometry::Capsule { radius, length } => {
                        if !(radius.is_finite()
                            && length.is_finite()
                            && *radius >= 0.0
                            && *length >= 0.0)
                        {
                            return Err(bad(
                                "capsule radius/length must be finite and non-negative",
                            ));
                        }
                        Shape::Capsule {
                            radius: *radius,
                            length: *length,
                        }
                    }
                    urdf_rs::Geometry::Sphere { radius } => {
                        if !(radius.is_finite() && *radius >= 0.0) {
                            return Err(bad("sphere radius must be finite and non-negative"));
                        }
                        Shape::Sphere { radius: *radius }
                    }
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let s = scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| {
                            Vector3::new(s[0], s[1], s[2])
                        });
                        if !s.iter().all(|v| v.is_finite()) {
                            return Err(bad("mesh scale must be finite"));
                        }
                        let path = roots.resolve(filename);
                        let (vertices, load_error) = match &path {
                            None => (
                                None,
                                Some("file not found (check --package-root)".to_string()),
                            ),
                            Some(p) => match read_stl_vertices(p, &s) {
                                Ok(v) => (Some(Arc::new(v)), None),
                                Err(e) => (None, Some(e)),
                            },
                        };
                        Shape::Mesh {
                            filename: filename.clone(),
                            path,
                            scale: s,
                            vertices,
                            load_error,
                        }
                    }
                };
                collisions.push(CollisionGeometry { origin, shape });
            }
            links.push(LinkInfo {
                name: l.name.clone(),
                collisions,
                parent_joint: None,
                child_joints: Vec::new(),
            });
        }
        if links.is_empty() {
            return Err(Error::InvalidTree("the URDF has no link".into()));
        }
        let mut joints = Vec::with_capacity(robot.joints.len());
        let mut joint_names = HashMap::new();
        for j in &robot.joints {
            if joint_names.insert(j.name.clone(), ()).is_some() {
                return Err(Error::InvalidTree(format!(
                    "joint `{}` is defined twice",
                    j.name
                )));
            }
            let parent = *link_index.get(&j.parent.link).ok_or_else(|| {
                Error::InvalidTree(format!(
                    "joint `{}` names parent link `{}`, which does not exist",
                    j.name, j.parent.link
                ))
            })?;
            let child = *link_index.get(&j.child.link).ok_or_else(|| {
                Error::InvalidTree(format!(
                    "joint `{}` names child link `{}`, which does not exist",
                    j.name, j.child.link
                ))
            })?;
            let invalid = |reason: String| Error::InvalidJoint {
                joint: j.name.clone(),
                reason,
            };
            let (kind, type_name) = match j.joint_type {
                urdf_rs::JointType::Revolute => (JointKind::Revolute, "revolute"),
                urdf_rs::JointType::Continuous => (JointKind::Continuous, "continuous"),
                urdf_rs::JointType::Prismatic => (JointKind::Prismatic, "prismatic"),
                urdf_rs::JointType::Fixed => (JointKind::Fixed, "fixed"),
                urdf_rs::JointType::Floating => (JointKind::Other, "floating"),
                urdf_rs::JointType::Planar => (JointKind::Other, "planar"),
                urdf_rs::JointType::Spherical => (JointKind::Other, "spherical"),
            };
            let origin =
                pose_frame(&j.origin).ok_or_else(|| invalid("non-finite origin".into()))?;
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            let axis = if kind.is_movable() {
                if !a.iter().all(|v| v.is_finite()) || a.norm() < 1e-12 {
                    return Err(invalid(format!(
                        "axis {:?} is zero or not finite",
                        j.axis.xyz.0
                    )));
                }
                Unit::new_normalize(a)
            } else {
                Unit::new_normalize(if a.norm() > 1e-12 && a.iter().all(|v| v.is_finite()) {
                    a
                } else {
                    Vector3::x()
                })
            };
            let (mut lower, mut upper) = (j.limit.lower, j.limit.upper);
            match kind {
                JointKind::Continuous => {
                    lower = f64::NEG_INFINITY;
                    upper = f64::INFINITY;
                }
                JointKind::Revolute | JointKind::Prismatic
                    if lower.is_nan() || upper.is_nan() || lower > upper =>
                {
                    return Err(invalid(format!(
                        "limits lower={lower} upper={upper} are not an interval"
                    )));
                }
                _ => {}
            }
            let velocity = if j.limit.velocity.is_finite() {
                j.limit.velocity
            } else {
                0.0
            };
            joints.push(JointInfo {
                name: j.name.clone(),
                kind,
                type_name: type_name.to_string(),
                origin,
                axis,
                lower,
                upper,
                velocity,
                parent,
                child,
                mimic: j.mimic.as_ref().map(|m| m.joint.clone()),
            });
        }
        for (ji, j) in joints.iter().enumerate() {
            if j.parent == j.child {
                return Err(Error::InvalidTree(format!(
                    "joint `{}` connects link `{}` to itself",
                    j.name, links[j.child].name
                )));
            }
            if let Some(prev) = links[j.child].parent_joint {
                return Err(Error::InvalidTree(format!(
                    "link `{}` is the child of two joints (`{}` and `{}`): a loop or a second parent",
                    links[j.child].name, joints[prev].name, j.name
                )));
            }
            links[j.child].parent_joint = Some(ji);
            links[j.parent].child_joints.push(ji);
        }
        let roots_found: Vec<usize> = (0..links.len())
            .filter(|&i| links[i].parent_joint.is_none())
            .collect();
        let root = match roots_found.as_slice() {
            [r] => *r,
            [] => {
                return Err(Error::InvalidTree(
                    "every link has a parent: the joints form a loop".into(),
                ))
            }
            many => {
                return Err(Error::InvalidTree(format!(
                    "several root links ({}): the tree is not connected",
                    many.iter()
                        .map(|&i| links[i].name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )))
            }
        };
        // One root and one parent per link: it is a tree iff every link is reached from the root.
        let mut seen = vec![false; links.len()];
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            seen[l] = true;
            for &j in &links[l].child_joints {
                stack.push(joints[j].child);
            }
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            return Err(Error::InvalidTree(format!(
                "link `{}` is not connected to the root (a joint loop)",
                links[i].name
            )));
        }
        Ok(Self {
            name: robot.name,
            links,
            joints,
            root,
            link_index,
        })
    }

    /// Index of a link by name.
    pub fn link_id(&self, name: &str) -> Option<usize> {
        self.link_index.get(name).copied()
    }

    /// The joints from `base` down to `tip`, in order.
    ///
    /// # Errors
    /// [`Error::UnknownLink`], or [`Error::NotAChain`] if `tip` is not below `base`.
    pub fn path(&self, base: &str, tip: &str) -> Result<Vec<usize>> {
        let b = self
            .link_id(base)
            .ok_or_else(|| Error::UnknownLink(base.to_string()))?;
        let t = self
            .link_id(tip)
            .ok_or_else(|| Error::UnknownLink(tip.to_string()))?;
        let mut path = Vec::new();
        let mut cur = t;
        while cur != b {
            let Some(j) = self.links[cur].parent_joint else {
                return Err(Error::NotAChain {
                    base: base.into(),
                    tip: tip.into(),
                });
            };
            path.push(j);
            cur = self.joints[j].parent;
        }
        path.reverse();
        Ok(path)
    }

    /// Chains from the root to every leaf that has at least one movable joint on the way,
    /// as `(root, leaf, movable joint count)`.
    pub fn movable_chains(&self) -> Vec<(String, String, usize)> {
        let root = &self.links[self.root].name;
        let mut out = Vec::new();
        for (i, l) in self.links.iter().enumerate() {
            if l.child_joints.is_empty() && i != self.root {
                if let Ok(path) = self.path(root, &l.name) {
                    let n = path
                        .iter()
                        .filter(|&&j| self.joints[j].kind.is_movable())
                        .count();
                    if n > 0 {
                        out.push((root.clone(), l.name.clone(), n));
                    }
                }
            }
        }
        out
    }

    /// The link/joint tree as indented text, like urdfdom's `check_urdf`;
    /// indented by at most [`TREE_MAX_INDENT`] levels.
    pub fn tree_string(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "robot name is: {}", self.name);
        let _ = writeln!(s, "---------- Successfully Parsed XML ---------------");
        let _ = writeln!(
            s,
            "root Link: {} has {} child(ren)",
            self.links[self.root].name,
            self.links[self.root].child_joints.len()
        );
        self.write_children(&mut s, self.root);
        s
    }

    /// Depth-first, with a stack of its own (a 30,000-link chain overflowed the
    /// recursive version), one line per joint; the indentation stops growing at
    /// [`TREE_MAX_INDENT`] levels so the text stays linear in the number of
    /// links (`child(N)` still gives the depth).
    fn write_children(&self, s: &mut String, root: usize) {
        // (link, index of its next child joint, depth of its children)
        let mut stack = vec![(root, 0usize, 1usize)];
        while let Some(top) = stack.last_mut() {
            let (link, next, depth) = *top;
            let Some(&j) = self.links[link].child_joints.get(next) else {
                stack.pop();
                continue;
            };
            top.1 += 1;
            let joint = &self.joints[j];
            let child = &self.links[joint.child];
            let indent = "    ".repeat(depth.min(TREE_MAX_INDENT));
            let limits = match joint.kind {
                JointKind::Revolute | JointKind::Prismatic => {
                    format!(" [{:.4}, {:.4}]", joint.lower, joint.upper)
                }
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "{indent}child({}):  {}  via {} joint `{}`{limits}",
                depth, child.name, joint.type_name, joint.name
            );
            stack.push((joint.child, 0, depth + 1));
        }
    }
}
