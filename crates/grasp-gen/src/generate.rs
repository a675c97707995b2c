//! Candidate grasps on a superquadric (the paper's Algorithm 2, lines 1–7).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use sq_fit::Superquadric;

use crate::closing::{CloseFailure, Closure, Gauge};
use crate::error::{check_shape, invalid_arg, Result};
use crate::hand::Hand;

/// Options of [`generate`].
#[derive(Clone, Debug, PartialEq)]
pub struct GenerateOptions {
    /// Distance between neighbouring surface samples (Pilu–Fisher), metres.
    pub spacing: f64,
    /// How far the TCP is pushed into the object from the sampled surface point,
    /// along the approach, before closing (the palm standoff may take some back).
    pub depth: f64,
    /// Extra approaches tilted by `±tilt` about the TCP `x` axis (radians; 0 = none).
    pub tilt: f64,
    /// The palm face is kept at least this far from the object, metres.
    pub palm_clearance: f64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        Self {
            spacing: 0.02,
            depth: 0.02,
            tilt: 30f64.to_radians(),
            palm_clearance: 0.003,
        }
    }
}

/// One candidate grasp in the object frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Position in the generated list (stable identifier, also used for seeding).
    pub index: usize,
    /// Index of the surface sample it came from.
    pub sample: usize,
    /// Tilt about the TCP `x` axis, radians (0, `+α` or `−α`).
    pub tilt: f64,
    /// The TCP pose before closing: at the sample, pushed in by `depth`.
    pub nominal: Isometry3<f64>,
    /// The TCP pose of the grasp (object frame → TCP frame as a pose of the TCP
    /// in the object frame): `nominal` centred and backed off by the closing if
    /// the hand closes, else `nominal`.
    pub object_to_tcp: Isometry3<f64>,
    /// How the hand closed, or why it cannot.
    pub closure: std::result::Result<Closure, CloseFailure>,
}

impl Candidate {
    /// A candidate from a TCP pose of your own (object frame): the hand is
    /// closed on `sq` as in [`generate`].
    pub fn from_pose(
        index: usize,
        hand: &Hand,
        sq: &Superquadric,
        nominal: &Isometry3<f64>,
        palm_clearance: f64,
    ) -> Self {
        let (object_to_tcp, closure) = match hand.close(sq, nominal, palm_clearance) {
            Ok((pose, c)) => (pose, Ok(c)),
            Err(e) => (*nominal, Err(e)),
        };
        Candidate {
            index,
            sample: index,
            tilt: 0.0,
            nominal: *nominal,
            object_to_tcp,
            closure,
        }
    }

    /// The opening at contact, if the hand closes on the object.
    pub fn width(&self) -> Option<f64> {
        self.closure.as_ref().ok().map(|c| c.width)
    }
}

/// How close (|cos|) the smallest axis may come to the approach before the next
/// smallest is used as the closing direction.
pub const PARALLEL_COS: f64 = 0.9;

/// The TCP rotation for an outward `normal` on `sq` (object frame): `z = −normal`,
/// `x` = the smallest superquadric axis made orthogonal to `z` (the next smallest
/// when the smallest is within `acos(PARALLEL_COS)` ≈ 26° of `z`; signed to point
/// along the axis' positive direction), `y = z × x`.
pub fn approach_rotation(sq: &Superquadric, normal: &Vector3<f64>) -> UnitQuaternion<f64> {
    let z = -normal.normalize();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| sq.scale[i].total_cmp(&sq.scale[j]).then(i.cmp(&j)));
    let axes = sq.pose.rotation.to_rotation_matrix();
    let pick = order
        .iter()
        .map(|&k| axes.matrix().column(k).into_owned())
        .find(|u| u.dot(&z).abs() <= PARALLEL_COS)
        // two axes cannot both be within 26° of z; the fallback is never taken for unit axes
        .unwrap_or_else(|| axes.matrix().column(order[1]).into_owned());
    let x = (pick - z * pick.dot(&z)).normalize();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// Generates the candidate grasps of `hand` on `sq` in the object frame (the
/// frame `sq.pose` maps into): for each Pilu–Fisher surface sample `(p, n)`, the
/// TCP frame of [`approach_rotation`], optionally tilted by `±tilt` about its
/// `x` axis (the rotation is about the sample point), and the TCP placed at
/// `p + depth·z` (pushed into the object along the approach); then
/// [`Hand::close`] centres it between the finger stops and backs it off if the
/// palm would touch. Candidates are in sample order, the untilted one first,
/// then `+tilt`, then `−tilt`; those the hand cannot close on are kept (with
/// their [`CloseFailure`]) so that evaluation can count them.
///
/// # Errors
/// [`crate::Error::InvalidShape`] for a degenerate superquadric,
/// [`crate::Error::InvalidHand`], [`crate::Error::InvalidArgument`] for a
/// non-positive spacing or negative depth/clearance, non-finite tilt.
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// let sq = sq_fit::Superquadric::new(Isometry3::identity(), Vector3::new(0.03, 0.03, 0.08), [0.2, 1.0])?;
/// let c = grasp_gen::generate(&grasp_gen::Hand::franka(), &sq, &Default::default())?;
/// assert!(c.iter().filter(|c| c.width().is_some()).count() > 20);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn generate(hand: &Hand, sq: &Superquadric, opts: &GenerateOptions) -> Result<Vec<Candidate>> {
    hand.validate()?;
    check_shape(sq)?;
    if !(opts.spacing.is_finite() && opts.spacing > 0.0) {
        return Err(invalid_arg(
            "spacing",
            format!("must be positive and finite, got {}", opts.spacing),
        ));
    }
    if !(opts.depth.is_finite() && opts.depth >= 0.0) {
        return Err(invalid_arg(
            "depth",
            format!("must be finite and >= 0, got {}", opts.depth),
        ));
    }
    if !(opts.palm_clearance.is_finite() && opts.palm_clearance >= 0.0) {
        return Err(invalid_arg(
            "palm_clearance",
            format!("must be finite and >= 0, got {}", opts.palm_clearance),
        ));
    }
    if !opts.tilt.is_finite() {
        return Err(invalid_arg("tilt", "must be finite"));
    }
    let samples = sq.sample(opts.spacing);
    let tilts: Vec<f64> = if opts.tilt != 0.0 {
        vec![0.0, opts.tilt, -opts.tilt]
    } else {
        vec![0.0]
    };
    let gauge = Gauge::new(sq);
    let per = tilts.len();
    let out: Vec<Candidate> = (0..samples.len() * per)
        .into_par_iter()
        .map(|i| {
            let (s, k) = (i / per, i % per);
            let sample = &samples[s];
            let base = approach_rotation(sq, &sample.normal);
            let rot = base * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilts[k]);
            let z = rot * Vector3::z();
            let nominal = Isometry3::from_parts(
                Translation3::from(sample.point.coords + z * opts.depth),
                rot,
            );
            let closed = hand.close_with(&gauge, sq, &nominal, opts.palm_clearance);
            let (object_to_tcp, closure) = match closed {
                Ok((pose, c)) => (pose, Ok(c)),
                Err(e) => (nominal, Err(e)),
            };
            Candidate {
                index: i,
                sample: s,
                tilt: tilts[k],
                nominal,
                object_to_tcp,
                closure,
            }
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_right_handed_with_z_against_the_normal() {
        let sq = Superquadric::new(
            Isometry3::rotation(Vector3::new(0.2, -0.4, 0.9)),
            Vector3::new(0.05, 0.02, 0.08),
            [0.6, 1.2],
        )
        .unwrap();
        for s in sq.sample(0.01) {
            let r = approach_rotation(&sq, &s.normal).to_rotation_matrix();
            let m = r.matrix();
            assert!((m.determinant() - 1.0).abs() < 1e-9);
            assert!((m.column(2) + s.normal.into_inner()).norm() < 1e-9);
        }
    }
}
