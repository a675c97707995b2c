//! A rigid transform stored as a rotation matrix and a translation.
//!
//! Why not `Isometry3` inside the hot loops: composing unit quaternions and then
//! rotating vectors costs more than 3×3 products, and FK/Jacobian only ever need
//! the matrix form. Public APIs still speak `Isometry3`.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};

/// Rigid transform `x ↦ r·x + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation.
    pub r: Matrix3<f64>,
    /// Translation.
    pub p: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::identity()
    }
}

impl Frame {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }

    /// `self ∘ other`.
    #[inline]
    pub fn mul(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Frame {
        let rt = self.r.transpose();
        Frame {
            r: rt,
            p: -(rt * self.p),
        }
    }

    /// Applies the transform to a point.
    #[inline]
    pub fn transform_point(&self, x: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.r * x.coords + self.p)
    }

    /// Converts from an isometry.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Frame {
        Frame {
            r: *iso.rotation.to_rotation_matrix().matrix(),
            p: iso.translation.vector,
        }
    }

    /// Converts to an isometry (re-orthonormalizes through the quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.r);
        Isometry3::from_parts(
            Translation3::from(self.p),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Rotation about a unit `axis` by `angle`, no translation.
    #[inline]
    pub fn rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
        let (s, c) = angle.sin_cos();
        let t = 1.0 - c;
        let (x, y, z) = (axis.x, axis.y, axis.z);
        Matrix3::new(
            t * x * x + c,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            t * y * y + c,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            t * z * z + c,
        )
    }

    /// The 4×4 homogeneous matrix, row-major nested.
    pub fn to_rows(&self) -> [[f64; 4]; 4] {
        let mut m = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = self.r[(i, j)];
            }
            m[i][3] = self.p[i];
        }
        m[3][3] = 1.0;
        m
    }
}

/// URDF `rpy` (fixed-axis roll about x, then pitch about y, then yaw about z) to a matrix.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    *Rotation3::from_euler_angles(roll, pitch, yaw).matrix()
}

/// Rotation vector (axis·angle) of `r`, robust near 0 and π.
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    let rot = Rotation3::from_matrix_unchecked(*r);
    rot.scaled_axis()
}

/// Builds an isometry from a 4×4 row-major homogeneous matrix, checking that it is
/// finite, that its last row is `0 0 0 1` and that its rotation is orthonormal
/// with determinant +1 (tolerance `1e-6`).
///
/// # Errors
/// [`Error::InvalidPose`] saying which check failed.
pub fn isometry_from_rows(m: &[[f64; 4]; 4]) -> Result<Isometry3<f64>> {
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::InvalidPose("non-finite entry".into()));
    }
    let last = m[3];
    if last[0].abs() > 1e-9
        || last[1].abs() > 1e-9
        || last[2].abs() > 1e-9
        || (last[3] - 1.0).abs() > 1e-9
    {
        return Err(Error::InvalidPose("last row is not [0, 0, 0, 1]".into()));
    }
    let r = Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    );
    let err = (r.transpose() * r - Matrix3::identity()).abs().max();
    if err > 1e-6 {
        return Err(Error::InvalidPose(format!(
            "rotation is not orthonormal (|RᵀR − I| = {err:.2e})"
        )));
    }
    if r.determinant() < 0.0 {
        return Err(Error::InvalidPose(
            "rotation has determinant −1 (a reflection)".into(),
        ));
    }
    let f = Frame {
        r,
        p: Vector3::new(m[0][3], m[1][3], m[2][3]),
    };
    Ok(f.to_isometry())
}

/// Checks an isometry for finiteness and a unit quaternion.
///
/// # Errors
/// [`Error::InvalidPose`].
pub fn check_isometry(iso: &Isometry3<f64>) -> Result<()> {
    let q = iso.rotation.quaternion();
    if !(iso.translation.vector.iter().all(|v| v.is_finite())
        && q.coords.iter().all(|v| v.is_finite()))
    {
        return Err(Error::InvalidPose("non-finite pose".into()));
    }
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(Error::InvalidPose(
            "rotation is not a unit quaternion".into(),
        ));
    }
    Ok(())
}
