//! Oriented planes.

use nalgebra::{Point3, Unit, Vector3};

/// The plane `{x : normal·x = offset}`; `normal` is "up" (for a table: toward the camera).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal ("up").
    pub normal: Unit<Vector3<f64>>,
    /// Signed offset along the normal: `normal·x = offset` on the plane.
    pub offset: f64,
}

impl Plane {
    /// The plane through `point` with normal `normal`.
    pub fn from_point_normal(point: &Point3<f64>, normal: Unit<Vector3<f64>>) -> Self {
        Self {
            normal,
            offset: normal.dot(&point.coords),
        }
    }

    /// Signed distance of `p` (> 0 on the normal's side, "above").
    #[inline]
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.offset
    }

    /// Orthogonal projection of `p` onto the plane.
    #[inline]
    pub fn project(&self, p: &Point3<f64>) -> Point3<f64> {
        p - self.normal.into_inner() * self.signed_distance(p)
    }

    /// The same plane with the normal reversed.
    pub fn flipped(&self) -> Self {
        Self {
            normal: -self.normal,
            offset: -self.offset,
        }
    }

    /// Mirror image of `p` about the plane.
    #[inline]
    pub fn reflect(&self, p: &Point3<f64>) -> Point3<f64> {
        p - self.normal.into_inner() * (2.0 * self.signed_distance(p))
    }
}
