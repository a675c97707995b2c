//! The open fingers against the points the camera saw on the object.
//!
//! Every other check keeps the hand off the *fitted* superquadric. Where the
//! real object leaves that shape — a banana's curved end beyond the straight
//! fit, a bottle's shoulder — the fingers, opened for the fit, come down on
//! the object and push it away before they close. The camera saw that
//! surface: a candidate whose open fingers pass through seen points on their
//! straight approach to the grasp is refused ([`crate::CloseFailure::SeenSurface`]).
//!
//! A seen point counts if it lies deeper than [`SeenOptions::tolerance`] (the
//! sensor's noise) inside the box one finger sweeps from the pre-grasp to the
//! grasp, open to the width the moves open it to; [`SeenOptions::min_points`]
//! such points refuse the candidate, so a stray point never does. Only seen
//! points are used: the hidden side has no data and is the fit's to guess.
//! The palm and the body are left out: the fingers reach past them towards the
//! object, and the closing keeps the palm off the fit by its own clearance.

use kinematics::Geometry;
use nalgebra::{Isometry3, Point3};
use rayon::prelude::*;

use crate::closing::{CloseFailure, MAX_FINGERS};
use crate::generate::Candidate;
use crate::hand::Hand;
use crate::moves::MoveOptions;

/// How the seen points are held against the fingers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeenOptions {
    /// How deep a point must lie inside a finger's swept box to count (m): the
    /// depth noise of the sensor. The default, 2 mm, is about a Kinect's at 1 m.
    pub tolerance: f64,
    /// Fewest counted points that refuse a candidate; 0 turns the screen off.
    pub min_points: usize,
    /// How far the open fingers travel straight to the grasp (m): the moves'
    /// [`MoveOptions::pregrasp`].
    pub approach: f64,
    /// The opening beyond the grasp's width on each side while the fingers are
    /// open (m): the moves' [`MoveOptions::finger_clearance`].
    pub finger_clearance: f64,
}

/// The default tolerance (m).
pub const DEFAULT_SEEN_TOLERANCE: f64 = 0.002;
/// The default count of points that refuses a candidate.
pub const DEFAULT_SEEN_MIN_POINTS: usize = 3;

impl Default for SeenOptions {
    fn default() -> Self {
        Self::for_moves(&MoveOptions::default())
    }
}

impl SeenOptions {
    /// The default tolerance and count, with the approach and the opening of `moves`.
    pub fn for_moves(moves: &MoveOptions) -> Self {
        Self {
            tolerance: DEFAULT_SEEN_TOLERANCE,
            min_points: DEFAULT_SEEN_MIN_POINTS,
            approach: moves.pregrasp,
            finger_clearance: moves.finger_clearance,
        }
    }
}

/// The seen points of one object in its own frame, stored for the screen's
/// inner loop: one array per coordinate in single precision (the object's
/// frame is within a metre of every point, so 0.1 µm is kept), sorted along a
/// Morton curve into runs of [`RUN`] neighbouring points, each with its
/// bounding sphere, so that a finger's swept box skips the runs it cannot reach.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeenSurface {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Per run: centre x, y, z and radius.
    runs: Vec<[f32; 4]>,
}

/// The finite ones of `points`.
fn finite(points: &[Point3<f64>]) -> impl Iterator<Item = &Point3<f64>> {
    points
        .iter()
        .filter(|p| p.coords.iter().all(|c| c.is_finite()))
}

/// The fingers' boxes closed to nothing ([`Hand::finger_geometry`] at 0), swept
/// back along the approach and shrunk by the tolerance, in the TCP frame: made
/// once per hand and options, moved apart per opening.
struct Fingers {
    /// Per finger: x from, x to, y from, y to; a missing finger's box is empty
    /// (from > to), like one thinner than the tolerance, so the inner loop
    /// needs no branch per finger.
    boxes: [[f64; 4]; MAX_FINGERS],
    /// Per finger: the side it moves to as the hand opens (±1; 0 for none).
    side: [f64; MAX_FINGERS],
    /// z from, z to, the same for every finger.
    z: (f64, f64),
}

/// The boxes of [`Fingers::at`] and their z range, single precision.
type Placed = ([[f32; 4]; MAX_FINGERS], (f32, f32));

impl Fingers {
    fn of(hand: &Hand, opts: &SeenOptions) -> Self {
        let tol = opts.tolerance.max(0.0);
        let mut f = Fingers {
            boxes: [[1.0, 0.0, 1.0, 0.0]; MAX_FINGERS],
            side: [0.0; MAX_FINGERS],
            z: (f64::INFINITY, f64::NEG_INFINITY),
        };
        for (k, (pose, g)) in hand
            .finger_geometry(0.0)
            .iter()
            .enumerate()
            .take(MAX_FINGERS)
        {
            let Geometry::Box { half_extents: h } = g else {
                continue;
            };
            let c = pose.translation.vector;
            f.boxes[k] = [
                c.x - h.x + tol,
                c.x + h.x - tol,
                c.y - h.y + tol,
                c.y + h.y - tol,
            ];
            f.side[k] = c.x.signum();
            f.z.0 = f.z.0.min(c.z - h.z - opts.approach.max(0.0) + tol);
            f.z.1 = f.z.1.max(c.z + h.z - tol);
        }
        f
    }

    /// The boxes at `opening` (each finger moved out by half of it) and the z
    /// range, in single precision; `None` if the boxes are empty along z.
    #[inline]
    fn at(&self, opening: f64) -> Option<Placed> {
        if self.z.0 >= self.z.1 {
            return None;
        }
        let half = 0.5 * opening.max(0.0);
        let mut out = [[0.0f32; 4]; MAX_FINGERS];
        for ((o, b), side) in out.iter_mut().zip(&self.boxes).zip(&self.side) {
            let dx = side * half;
            *o = [
                (b[0] + dx) as f32,
                (b[1] + dx) as f32,
                b[2] as f32,
                b[3] as f32,
            ];
        }
        Some((out, (self.z.0 as f32, self.z.1 as f32)))
    }
}

/// Points per run of [`SeenSurface`].
const RUN: usize = 32;

impl SeenSurface {
    /// The points (object frame); non-finite ones are left out.
    pub fn new(points: &[Point3<f64>]) -> Self {
        Self::of_local(finite(points).copied().collect())
    }

    /// The points `points` given in a frame where the object's frame is `object`.
    pub fn from_frame(points: &[Point3<f64>], object: &Isometry3<f64>) -> Self {
        let inv = object.inverse();
        Self::of_local(finite(points).map(|p| inv * p).collect())
    }

    /// Sorts finite points of the object frame into runs.
    fn of_local(mut pts: Vec<Point3<f64>>) -> Self {
        if pts.is_empty() {
            return Self::default();
        }
        // Morton order on a 2¹⁰ grid over the points' box
        let (lo, hi) = pts.iter().fold(
            (
                Point3::from([f64::INFINITY; 3]),
                Point3::from([f64::NEG_INFINITY; 3]),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        let span = (hi - lo).max().max(1e-9);
        let cell = |c: f64, l: f64| (((c - l) / span * 1023.0).round() as u64).min(1023);
        let spread = |mut v: u64| {
            v = (v | (v << 16)) & 0x0300_00ff;
            v = (v | (v << 8)) & 0x0300_f00f;
            v = (v | (v << 4)) & 0x030c_30c3;
            (v | (v << 2)) & 0x0924_9249
        };
        pts.sort_by_cached_key(|p| {
            spread(cell(p.x, lo.x))
                | (spread(cell(p.y, lo.y)) << 1)
                | (spread(cell(p.z, lo.z)) << 2)
        });
        let mut s = Self::default();
        for run in pts.chunks(RUN) {
            let c = run
                .iter()
                .fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords)
                / run.len() as f64;
            let r = run
                .iter()
                .map(|p| (p.coords - c).norm())
                .fold(0.0f64, f64::max);
            // the radius rounded up past single precision's error
            s.runs.push([
                c.x as f32,
                c.y as f32,
                c.z as f32,
                (r * (1.0 + 1e-5) + 1e-6) as f32,
            ]);
            for p in run {
                s.x.push(p.x as f32);
                s.y.push(p.y as f32);
                s.z.push(p.z as f32);
            }
        }
        s
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// How many points lie deeper than `opts.tolerance` inside a finger of
    /// `hand` swept from the pre-grasp to the grasp `object_to_tcp` (TCP in the
    /// object frame), the fingers open to `width` plus the clearance a side
    /// (at most the hand's largest opening). Counting stops once a run of
    /// points brings it to `stop` or more.
    pub fn points_in_fingers(
        &self,
        hand: &Hand,
        object_to_tcp: &Isometry3<f64>,
        width: f64,
        opts: &SeenOptions,
        stop: usize,
    ) -> usize {
        let fingers = Fingers::of(hand, opts);
        self.count(
            &fingers,
            object_to_tcp,
            hand.opening_for(width, opts.finger_clearance),
            stop,
        )
    }

    /// [`SeenSurface::points_in_fingers`] with the fingers' boxes made, at `opening`.
    fn count(
        &self,
        fingers: &Fingers,
        object_to_tcp: &Isometry3<f64>,
        opening: f64,
        stop: usize,
    ) -> usize {
        let Some((boxes, (zl, zh))) = fingers.at(opening) else {
            return 0;
        };
        // p_tcp = Rᵀ (p − t): the rows of Rᵀ are R's columns
        let r = object_to_tcp.rotation.to_rotation_matrix();
        let m = r.matrix();
        let t = object_to_tcp.translation.vector;
        let col = |j: usize| [m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32];
        let (cx, cy, cz) = (col(0), col(1), col(2));
        let (tx, ty, tz) = (t.x as f32, t.y as f32, t.z as f32);
        let inside =
            |b: &[f32; 4], u: f32, v: f32| (u > b[0]) & (u < b[1]) & (v > b[2]) & (v < b[3]);
        // a run can reach a box only if its sphere meets the box grown by its radius
        let near = |b: &[f32; 4], u: f32, v: f32, r: f32| {
            (u > b[0] - r) & (u < b[1] + r) & (v > b[2] - r) & (v < b[3] + r)
        };
        let mut count = 0;
        for (k, run) in self.runs.iter().enumerate() {
            let (dx, dy, dz) = (run[0] - tx, run[1] - ty, run[2] - tz);
            let u = cx[0] * dx + cx[1] * dy + cx[2] * dz;
            let v = cy[0] * dx + cy[1] * dy + cy[2] * dz;
            let w = cz[0] * dx + cz[1] * dy + cz[2] * dz;
            let r = run[3];
            let reaches = (w > zl - r)
                & (w < zh + r)
                & (near(&boxes[0], u, v, r) | near(&boxes[1], u, v, r) | near(&boxes[2], u, v, r));
            if !reaches {
                continue;
            }
            let range = k * RUN..((k + 1) * RUN).min(self.x.len());
            let (xs, ys, zs) = (
                &self.x[range.clone()],
                &self.y[range.clone()],
                &self.z[range],
            );
            let mut n: u32 = 0;
            for ((&px, &py), &pz) in xs.iter().zip(ys).zip(zs) {
                let (dx, dy, dz) = (px - tx, py - ty, pz - tz);
                let u = cx[0] * dx + cx[1] * dy + cx[2] * dz;
                let v = cy[0] * dx + cy[1] * dy + cy[2] * dz;
                let w = cz[0] * dx + cz[1] * dy + cz[2] * dz;
                let hit = (w > zl)
                    & (w < zh)
                    & (inside(&boxes[0], u, v) | inside(&boxes[1], u, v) | inside(&boxes[2], u, v));
                n += u32::from(hit);
            }
            count += n as usize;
            if count >= stop {
                break;
            }
        }
        count
    }
}

/// Refuses the closing candidates whose open fingers pass through `seen`
/// ([`SeenSurface::points_in_fingers`] reaching [`SeenOptions::min_points`]):
/// their closure becomes [`CloseFailure::SeenSurface`]. Returns how many were
/// refused. Nothing is refused with `min_points` 0 or no points.
pub fn screen(
    candidates: &mut [Candidate],
    hand: &Hand,
    seen: &SeenSurface,
    opts: &SeenOptions,
) -> usize {
    if opts.min_points == 0 || seen.is_empty() {
        return 0;
    }
    let fingers = Fingers::of(hand, opts);
    candidates
        .par_iter_mut()
        .map(|c| {
            let Ok(cl) = &c.closure else { return 0 };
            let opening = hand.opening_for(cl.width, opts.finger_clearance);
            let n = seen.count(&fingers, &c.object_to_tcp, opening, opts.min_points);
            if n >= opts.min_points {
                c.closure = Err(CloseFailure::SeenSurface { points: n });
                1
            } else {
                0
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// A top grasp of the hand at the origin: TCP z down into the object.
    fn top_grasp() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    #[test]
    fn a_point_counts_only_inside_a_finger_swept_box_beyond_the_tolerance() {
        let hand = Hand::franka();
        let opts = SeenOptions::default();
        let g = top_grasp();
        let width = 0.04;
        // open to 0.06: the +x finger spans x in [0.03, 0.0572] of the TCP frame
        let x_mid = 0.03 + 0.5 * hand.finger.thickness;
        let tcp = |x: f64, y: f64, z: f64| g * Point3::new(x, y, z);
        let tip = hand.tip_z();
        let inside = [
            tcp(x_mid, 0.0, tip - 0.01),
            tcp(-x_mid, 0.005, tip - 0.02),
            // on the approach, behind the finger's place at the grasp
            tcp(x_mid, 0.0, tip - hand.finger.length - 0.5 * opts.approach),
        ];
        let outside = [
            // between the fingers: the object
            tcp(0.0, 0.0, 0.0),
            tcp(0.025, 0.0, tip - 0.01),
            // inside, but within the tolerance of the inner face
            tcp(0.03 + 0.5 * opts.tolerance, 0.0, tip - 0.01),
            // beyond the tip, beside the finger, beyond the approach
            tcp(x_mid, 0.0, tip + 0.002),
            tcp(x_mid, 0.5 * hand.finger.width + 0.001, tip - 0.01),
            tcp(x_mid, 0.0, tip - hand.finger.length - opts.approach - 0.005),
        ];
        for p in inside {
            let s = SeenSurface::new(&[p]);
            assert_eq!(s.points_in_fingers(&hand, &g, width, &opts, 10), 1, "{p}");
        }
        for p in outside {
            let s = SeenSurface::new(&[p]);
            assert_eq!(s.points_in_fingers(&hand, &g, width, &opts, 10), 0, "{p}");
        }
        let all: Vec<_> = inside.iter().chain(&outside).copied().collect();
        let s = SeenSurface::new(&all);
        assert_eq!(s.points_in_fingers(&hand, &g, width, &opts, 10), 3);
        // the count stops at `stop` only at a run's end: all three are in one
        assert_eq!(s.points_in_fingers(&hand, &g, width, &opts, 1), 3);
    }

    #[test]
    fn a_three_finger_hand_counts_each_finger_at_its_place() {
        let hand = Hand::schunk_sdh();
        let opts = SeenOptions::default();
        let g = Isometry3::identity();
        let width = 0.04;
        let opening = (width + 2.0 * opts.finger_clearance).min(hand.max_aperture);
        let x_mid = 0.5 * opening + 0.5 * hand.finger.thickness;
        let z = hand.tip_z() - 0.01;
        let h = 0.5 * hand.finger.spacing;
        let at = |x: f64, y: f64| SeenSurface::new(&[Point3::new(x, y, z)]);
        assert_eq!(
            at(x_mid, h).points_in_fingers(&hand, &g, width, &opts, 9),
            1
        );
        assert_eq!(
            at(x_mid, -h).points_in_fingers(&hand, &g, width, &opts, 9),
            1
        );
        assert_eq!(
            at(-x_mid, 0.0).points_in_fingers(&hand, &g, width, &opts, 9),
            1
        );
        // between the two fingers on +x, and behind the thumb's side
        if h > 0.5 * hand.finger.width + opts.tolerance {
            assert_eq!(
                at(x_mid, 0.0).points_in_fingers(&hand, &g, width, &opts, 9),
                0
            );
        }
        assert_eq!(
            at(-x_mid, h).points_in_fingers(&hand, &g, width, &opts, 9),
            0
        );
    }
}
