//! The immutable chain [`Model`], cut from a [`RobotDescription`]: forward
//! kinematics, the geometric Jacobian and Yoshikawa manipulability, computed
//! into a per-thread [`Data`].

use nalgebra::{Isometry3, Matrix6, Matrix6xX, Vector3};
use rand::Rng;

use crate::data::Data;
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::urdf::{CollisionGeometry, JointKind, PackageRoots, RobotDescription};

/// A movable joint of a chain.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    /// URDF name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Joint frame in the previous movable joint's moving frame (fixed joints folded in).
    pub origin: Frame,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Lower limit (−∞ for continuous joints).
    pub lower: f64,
    /// Upper limit (+∞ for continuous joints).
    pub upper: f64,
    /// Velocity limit (0 when the URDF gives none).
    pub velocity: f64,
}

impl ChainJoint {
    /// Whether the joint wraps around (continuous).
    pub fn is_continuous(&self) -> bool {
        self.kind == JointKind::Continuous
    }

    /// The interval random configurations are drawn from: the limits, or [−π, π]
    /// for a continuous joint.
    pub fn sampling_range(&self) -> (f64, f64) {
        if self.is_continuous() {
            (-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            (self.lower, self.upper)
        }
    }
}

/// A link that moves with the chain (or is fixed to its base), for collision work.
#[derive(Clone, Debug)]
pub struct ChainLink {
    /// URDF name.
    pub name: String,
    /// Which chain frame carries it: 0 is the base, `k` the frame after movable joint `k − 1`.
    pub frame: usize,
    /// The link frame in that chain frame.
    pub offset: Frame,
    /// Index (in [`Model::links`]) of the link it hangs from, if any.
    pub parent: Option<usize>,
    /// Its collision geometry, in the link frame.
    pub collisions: Vec<CollisionGeometry>,
}

/// An immutable kinematic chain from a base link to a tip link, with a tool
/// frame on the tip. `Send + Sync`: share one by reference across threads and
/// give each thread its own [`Data`] from [`Model::data`].
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name from the URDF.
    pub robot_name: String,
    /// Base link name.
    pub base: String,
    /// Tip link name.
    pub tip: String,
    /// Movable joints, base to tip.
    pub joints: Vec<ChainJoint>,
    /// Fixed transform from the last movable joint's frame to the tip link.
    pub tip_offset: Frame,
    /// Tool frame (TCP) in the tip link frame.
    pub tcp: Frame,
    /// Links carried by the chain, including those fixed to the base and the
    /// subtrees hanging from chain links (held at their neutral joint values).
    pub links: Vec<ChainLink>,
    tool: Frame,
    reach: f64,
}

/// Neutral value of a joint held still: 0 clamped into its limits.
fn neutral(lower: f64, upper: f64) -> f64 {
    0.0_f64.clamp(lower.min(upper), upper.max(lower))
}

impl RobotDescription {
    /// Cuts the chain from `base` to `tip` (tool frame = tip link origin).
    ///
    /// # Errors
    /// [`Error::UnknownLink`], [`Error::NotAChain`], [`Error::UnsupportedJoint`] for
    /// floating/planar/spherical joints on the path, [`Error::MimicJoint`] for a
    /// movable joint on the path that follows another, [`Error::NoMovableJoint`].
    pub fn chain(&self, base: &str, tip: &str) -> Result<Model> {
        self.chain_with_positions(base, tip, &[])
    }

    /// Cuts the chain `base → tip`, holding the joints that are not on it (the
    /// other arm of a bimanual robot, the fingers) at the given positions by
    /// name; unnamed ones stay at 0 clamped into their limits.
    ///
    /// # Errors
    /// As [`RobotDescription::chain`], and [`Error::InvalidArgument`] for a
    /// non-finite position.
    pub fn chain_with_positions(
        &self,
        base: &str,
        tip: &str,
        positions: &[(String, f64)],
    ) -> Result<Model> {
        if let Some((n, _)) = positions.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "position of joint `{n}` is not finite"
            )));
        }
        let held = |name: &str, lower: f64, upper: f64| {
            positions.iter().find(|(n, _)| n == name).map_or_else(
                || neutral(lower, upper),
                |(_, v)| v.clamp(lower.min(upper), upper.max(lower)),
            )
        };
        let path = self.path(base, tip)?;
        let mut joints = Vec::new();
        let mut acc = Frame::identity();
        // chain frame index of every link on the path, with its offset in that frame
        let base_id = self
            .link_id(base)
            .ok_or_else(|| Error::UnknownLink(base.into()))?;
        let mut on_path: Vec<(usize, usize, Frame)> = vec![(base_id, 0, Frame::identity())];
        for &ji in &path {
            let j = &self.joints[ji];
            match j.kind {
                JointKind::Fixed => {
                    acc = acc.mul(&j.origin);
                }
                JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                    // Planned as free it would move apart from the joint it
                    // follows: refused rather than silently decoupled.
                    if let Some(followed) = &j.mimic {
                        return Err(Error::MimicJoint {
                            joint: j.name.clone(),
                            follows: followed.clone(),
                        });
                    }
                    joints.push(ChainJoint {
                        name: j.name.clone(),
                        kind: j.kind,
                        origin: acc.mul(&j.origin),
                        axis: j.axis.into_inner(),
                        lower: j.lower,
                        upper: j.upper,
                        velocity: j.velocity,
                    });
                    acc = Frame::identity();
                }
                JointKind::Other => {
                    return Err(Error::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: j.type_name.clone(),
                    })
                }
            }
            on_path.push((j.child, joints.len(), acc));
        }
        if joints.is_empty() {
            return Err(Error::NoMovableJoint {
                base: base.into(),
                tip: tip.into(),
            });
        }
        // Links: the path, then everything hanging off it (depth first), held at neutral values.
        let mut links: Vec<ChainLink> = Vec::new();
        let mut index_of = vec![usize::MAX; self.links.len()];
        for (k, &(li, frame, offset)) in on_path.iter().enumerate() {
            index_of[li] = links.len();
            links.push(ChainLink {
                name: self.links[li].name.clone(),
                frame,
                offset,
                parent: if k == 0 { None } else { Some(links.len() - 1) },
                collisions: self.links[li].collisions.clone(),
            });
        }
        let mut stack: Vec<usize> = on_path.iter().map(|&(li, _, _)| li).collect();
        while let Some(li) = stack.pop() {
            let parent_idx = index_of[li];
            let (frame, offset) = (links[parent_idx].frame, links[parent_idx].offset);
            for &ji in &self.links[li].child_joints {
                let j = &self.joints[ji];
                if index_of[j.child] != usize::MAX {
                    continue;
                }
                let motion = j.motion(if j.kind.is_movable() {
                    held(&j.name, j.lower, j.upper)
                } else {
                    0.0
                });
                index_of[j.child] = links.len();
                links.push(ChainLink {
                    name: self.links[j.child].name.clone(),
                    frame,
                    offset: offset.mul(&j.origin).mul(&motion),
                    parent: Some(parent_idx),
                    collisions: self.links[j.child].collisions.clone(),
                });
                stack.push(j.child);
            }
        }
        let tip_offset = acc;
        let reach = reach_bound(&joints, &tip_offset);
        Ok(Model {
            robot_name: self.name.clone(),
            base: base.into(),
            tip: tip.into(),
            joints,
            tip_offset,
            tcp: Frame::identity(),
            links,
            tool: tip_offset,
            reach,
        })
    }
}

impl Model {
    /// Loads a URDF file and cuts the chain `base → tip`.
    ///
    /// # Errors
    /// As [`RobotDescription::from_urdf_file`] and [`RobotDescription::chain`].
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        base: &str,
        tip: &str,
        roots: &PackageRoots,
    ) -> Result<Self> {
        RobotDescription::from_urdf_file(path, roots)?.chain(base, tip)
    }

    /// Parses URDF text and cuts the chain `base → tip`.
    ///
    /// # Errors
    /// As [`RobotDescription::from_urdf_str`] and [`RobotDescription::chain`].
    pub fn from_urdf_str(text: &str, base: &str, tip: &str) -> Result<Self> {
        RobotDescription::from_urdf_str(text, &PackageRoots::default())?.chain(base, tip)
    }

    /// The same chain with a tool frame (TCP) `tcp` given in the tip link frame.
    pub fn with_tcp(mut self, tcp: &Isometry3<f64>) -> Self {
        self.tcp = Frame::from_isometry(tcp);
        self.tool = self.tip_offset.mul(&self.tcp);
        self.reach = reach_bound(&self.joints, &self.tool);
        self
    }

    /// An upper bound on the distance from the first joint's origin to the tool
    /// origin over all configurations: targets beyond it are rejected at once.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Origin of the first joint in the base frame (the centre of [`Model::reach`]).
    pub fn reach_centre(&self) -> Vector3<f64> {
        self.joints[0].origin.p
    }

    /// Number of movable joints.
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Names of the movable joints, base to tip.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// Lower limits.
    pub fn lower(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.lower).collect()
    }

    /// Upper limits.
    pub fn upper(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.upper).collect()
    }

    /// Fresh scratch for this model.
    pub fn data(&self) -> Data {
        Data::new(self.dof(), self.links.len())
    }

    /// Checks a joint vector's length and finiteness.
    ///
    /// # Errors
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(index) = q.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteJoints { index });
        }
        Ok(())
    }

    /// Whether `q` is within the joint limits (with slack `tol`).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| j.is_continuous() || (v >= j.lower - tol && v <= j.upper + tol))
    }

    /// Clamps `q` into the limits in place (continuous joints wrap to (−π, π]).
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q.iter_mut()) {
            if j.is_continuous() {
                *v = wrap_angle(*v);
            } else {
                *v = v.clamp(j.lower, j.upper);
            }
        }
    }

    /// A configuration drawn uniformly within the limits.
    pub fn random_configuration<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(out.iter_mut()) {
            let (lo, hi) = j.sampling_range();
            *v = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
    }

    /// The middle of the joint ranges (0 for continuous joints).
    pub fn mid_configuration(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                if j.is_continuous() {
                    0.0
                } else {
                    0.5 * (j.lower + j.upper)
                }
            })
            .collect()
    }

    /// Forward kinematics without checks: fills `data.frames`, axes, origins and
    /// `data.tool`. `q` must have [`Model::dof`] entries.
    #[inline]
    pub fn fk_unchecked(&self, data: &mut Data, q: &[f64]) {
        let n = self.joints.len();
        // one bounds check per buffer instead of one per joint
        let frames = &mut data.frames[..n + 1];
        let axes = &mut data.axes[..n];
        let origins = &mut data.origins[..n];
        let q = &q[..n];
        let mut cur = Frame::identity();
        frames[0] = cur;
        for (k, j) in self.joints.iter().enumerate() {
            let m = compose(&cur, &j.origin);
            let mc = &m.r.data.0; // columns
            cur = match j.kind {
                JointKind::Prismatic => {
                    let axis_w = m.r * j.axis;
                    axes[k] = axis_w;
                    origins[k] = m.p;
                    Frame {
                        r: m.r,
                        p: m.p + axis_w * q[k],
                    }
                }
                _ if j.axis.z == 1.0 => {
                    // z axes are the common case (DH-style URDFs): the world axis is
                    // the third column, and the rotation mixes the first two.
                    axes[k] = Vector3::new(mc[2][0], mc[2][1], mc[2][2]);
                    origins[k] = m.p;
                    let (s, c) = q[k].sin_cos();
                    let (c0, c1) = (mc[0], mc[1]);
                    let mut r = m.r;
                    for i in 0..3 {
                        r.data.0[0][i] = c0[i] * c + c1[i] * s;
                        r.data.0[1][i] = c1[i] * c - c0[i] * s;
                    }
                    Frame { r, p: m.p }
                }
                _ => {
                    axes[k] = m.r * j.axis;
                    origins[k] = m.p;
                    Frame {
                        r: m.r * Frame::rotation(&j.axis, q[k]),
                        p: m.p,
                    }
                }
            };
            frames[k + 1] = cur;
        }
        data.tool = compose(&cur, &self.tool);
    }

    /// Fills `data.jacobian` from the last FK (call [`Model::fk_unchecked`] first).
    #[inline]
    pub fn jacobian_from_fk(&self, data: &mut Data) {
        let pt = data.tool.p;
        for (k, j) in self.joints.iter().enumerate() {
            let a = data.axes[k];
            let mut col = data.jacobian.column_mut(k);
            if j.kind == JointKind::Prismatic {
                col.fixed_rows_mut::<3>(0).copy_from(&a);
                col.fixed_rows_mut::<3>(3).fill(0.0);
            } else {
                let lin = a.cross(&(pt - data.origins[k]));
                col.fixed_rows_mut::<3>(0).copy_from(&lin);
                col.fixed_rows_mut::<3>(3).copy_from(&a);
            }
        }
    }

    /// Pose of the tool frame in the base frame.
    ///
    /// # Errors
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
    pub fn fk(&self, data: &mut Data, q: &[f64]) -> Result<Isometry3<f64>> {
        self.check_q(q)?;
        self.fk_unchecked(data, q);
        Ok(data.tool.to_isometry())
    }

    /// Geometric Jacobian (6×n, of the tool origin, in the base frame, linear rows first).
    ///
    /// # Errors
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
    pub fn jacobian<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<&'d Matrix6xX<f64>> {
        self.check_q(q)?;
        self.fk_unchecked(data, q);
        self.jacobian_from_fk(data);
        Ok(&data.jacobian)
    }

    /// Yoshikawa manipulability `sqrt(det(J Jᵀ))` at `q` (0 for chains of fewer than 6 joints).
    ///
    /// # Errors
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
    pub fn manipulability(&self, data: &mut Data, q: &[f64]) -> Result<f64> {
        self.jacobian(data, q)?;
        Ok(manipulability_of(&data.jacobian))
    }

    /// Frames of every link in [`Model::links`] from the last FK, into `data.link_frames`.
    pub fn link_frames_from_fk(&self, data: &mut Data) {
        for (i, l) in self.links.iter().enumerate() {
            data.link_frames[i] = data.frames[l.frame].mul(&l.offset);
        }
    }

    /// Poses of every link in [`Model::links`], in the base frame.
    ///
    /// # Errors
    /// [`Error::WrongDof`], [`Error::NonFiniteJoints`].
    pub fn link_poses(&self, data: &mut Data, q: &[f64]) -> Result<Vec<(String, Isometry3<f64>)>> {
        self.check_q(q)?;
        self.fk_unchecked(data, q);
        self.link_frames_from_fk(data);
        Ok(self
            .links
            .iter()
            .zip(&data.link_frames)
            .map(|(l, f)| (l.name.clone(), f.to_isometry()))
            .collect())
    }
}

/// `a ∘ b`, as [`Frame::mul`] but written out on the arrays: nalgebra's generic
/// 3×3 product costs about twice the instructions here. The same operations in
/// the same order, so the result is the same to the bit.
#[inline(always)]
fn compose(a: &Frame, b: &Frame) -> Frame {
    let (ar, br, bp) = (&a.r.data.0, &b.r.data.0, &b.p.data.0[0]);
    let mut r = [[0.0; 3]; 3];
    for (rc, bc) in r.iter_mut().zip(br) {
        for i in 0..3 {
            rc[i] = ar[0][i] * bc[0] + ar[1][i] * bc[1] + ar[2][i] * bc[2];
        }
    }
    let mut p = a.p;
    for i in 0..3 {
        p[i] = ar[0][i] * bp[0] + ar[1][i] * bp[1] + ar[2][i] * bp[2] + a.p[i];
    }
    Frame {
        r: nalgebra::Matrix3::from_data(nalgebra::ArrayStorage(r)),
        p,
    }
}

/// Sum of the link lengths after the first joint, plus prismatic travel.
fn reach_bound(joints: &[ChainJoint], tool: &Frame) -> f64 {
    let links: f64 = joints.iter().skip(1).map(|j| j.origin.p.norm()).sum();
    let travel: f64 = joints
        .iter()
        .filter(|j| j.kind == JointKind::Prismatic)
        .map(|j| j.lower.abs().max(j.upper.abs()))
        .filter(|v| v.is_finite())
        .sum();
    let unbounded = joints
        .iter()
        .any(|j| j.kind == JointKind::Prismatic && !(j.lower.is_finite() && j.upper.is_finite()));
    if unbounded {
        f64::INFINITY
    } else {
        links + travel + tool.p.norm()
    }
}

/// `sqrt(det(J Jᵀ))` of a 6×n Jacobian.
pub fn manipulability_of(j: &Matrix6xX<f64>) -> f64 {
    if j.ncols() < 6 {
        return 0.0;
    }
    let mut jjt = Matrix6::<f64>::zeros();
    for c in 0..j.ncols() {
        let col = j.fixed_view::<6, 1>(0, c);
        jjt += col * col.transpose();
    }
    let det = match jjt.cholesky() {
        Some(ch) => {
            let d = ch.l_dirty().diagonal();
            d.iter().map(|x| x * x).product::<f64>()
        }
        None => jjt.determinant(),
    };
    det.max(0.0).sqrt()
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r += TAU;
    }
    r
}
