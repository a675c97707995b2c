//! Point-set helpers the other modules share: centroid, principal axes, and a
//! fast floor for the cell indices of grids and range images.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

use crate::error::{Error, Result};

/// Mean of the points (origin for none).
pub fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    if points.is_empty() {
        return Point3::origin();
    }
    Point3::from(points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64)
}

/// `⌊v⌋ as i64`: `f64::floor` is a libm call on baseline x86-64 (no SSE4.1), and
/// the grids and range images call it for every point. Saturates, and maps NaN to
/// 0, as the cast does.
#[inline]
pub(crate) fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub(i64::from((t as f64) > v))
}

/// A frame seen from `eye` that moves with the points: columns `x, y, z`
/// (right-handed), `z` from `eye` toward the points' centroid, `x` their principal
/// direction across it (signed by the third moment of the points along it), for
/// the grids and range images built on the points: cells aligned with the input's
/// axes would change with the input's frame, and so would everything fitted to
/// them. `None` for no points or the eye at their centroid. A round spread across
/// the view leaves `x` to the rounding of the input.
pub(crate) fn view_frame<'a, I>(points: I, eye: &Point3<f64>) -> Option<Matrix3<f64>>
where
    I: Iterator<Item = &'a Point3<f64>> + Clone,
{
    let (sum, n) = points
        .clone()
        .fold((Vector3::zeros(), 0usize), |(s, n), p| {
            (s + (p - eye), n + 1)
        });
    if n == 0 {
        return None;
    }
    let mean = sum / n as f64;
    let z = nalgebra::Unit::try_new(mean, 1e-12)?;
    Some(frame_about(points, eye, &mean, &z))
}

/// The right-handed frame (columns `x, y, z`) whose `z` is `z` and whose `x` is
/// the principal axis of `points`' spread about `origin + mean` across `z`,
/// turned towards their longer tail (third moment). A round spread across `z`
/// leaves `x` to the rounding of the input.
pub(crate) fn frame_about<'a, I>(
    points: I,
    origin: &Point3<f64>,
    mean: &Vector3<f64>,
    z: &nalgebra::Unit<Vector3<f64>>,
) -> Matrix3<f64>
where
    I: Iterator<Item = &'a Point3<f64>> + Clone,
{
    let z = z.into_inner();
    let helper = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e = z.cross(&helper).normalize();
    let f = z.cross(&e);
    let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
    for p in points.clone() {
        let d = (p - origin) - mean;
        let (u, v) = (d.dot(&e), d.dot(&f));
        suu += u * u;
        suv += u * v;
        svv += v * v;
    }
    let ang = 0.5 * (2.0 * suv).atan2(suu - svv);
    let mut x = e * ang.cos() + f * ang.sin();
    let skew: f64 = points.map(|p| ((p - origin) - mean).dot(&x).powi(3)).sum();
    if skew < 0.0 {
        x = -x;
    }
    Matrix3::from_columns(&[x, z.cross(&x), z])
}

/// Centroid, and principal axes as columns sorted by descending spread; errors on
/// rank < 3.
pub(crate) fn principal_axes(
    points: &[Point3<f64>],
) -> Result<(Point3<f64>, Matrix3<f64>, Vector3<f64>)> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    cov /= n;
    let eig = SymmetricEigen::new(cov);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let vals = Vector3::new(
        eig.eigenvalues[idx[0]],
        eig.eigenvalues[idx[1]],
        eig.eigenvalues[idx[2]],
    );
    let scale = vals[0].max(0.0);
    let tol = scale * 1e-9 + 1e-24;
    let rank = vals.iter().filter(|v| **v > tol).count();
    if rank < 3 {
        return Err(Error::DegenerateCloud { rank });
    }
    let mut axes = Matrix3::from_columns(&[
        eig.eigenvectors.column(idx[0]).into_owned(),
        eig.eigenvectors.column(idx[1]).into_owned(),
        eig.eigenvectors.column(idx[2]).into_owned(),
    ]);
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    Ok((Point3::from(mean), axes, vals))
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    #[test]
    fn floor_i64_is_the_floor_cast() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut vals = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            -1.0,
            1.0,
            -1e-300,
            2.5e18,
            -2.5e18,
            1e30,
            -1e30,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        vals.extend((0..10_000).map(|_| rng.random_range(-1e4..1e4)));
        vals.extend((-40..40).map(|i| i as f64 * 0.25));
        for v in vals {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
        }
    }
}
