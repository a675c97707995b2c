//! Closing the hand on a superquadric: line–superquadric chords, finger stops,
//! centring and the palm standoff.
//!
//! Along any line the gauge `G = F^(ε1/2)` of a superquadric (`F` its
//! inside–outside function) is convex, because `G` is positively homogeneous of
//! degree one and its unit sublevel set is convex for `ε ≤ 2`. So a line meets the
//! shape in one interval: a golden-section search finds a point inside (or shows
//! that none exists), and Illinois regula falsi finds both ends.

use nalgebra::{Isometry3, Point3, Translation3, Unit, Vector3};
use sq_fit::Superquadric;

use crate::hand::Hand;

/// A finger holds the object when its pad comes within this distance (metres)
/// of the point where the finger stops.
pub const CONTACT_TOLERANCE: f64 = 0.002;

/// Largest angle between a contact's surface normal and the closing direction:
/// the friction cone of μ = 0.5 (`atan 0.5`, 26.6°). Pinching an edge or a
/// corner of an object too wide for the hand fails this.
pub const FRICTION_ANGLE: f64 = 0.463_647_609_000_806_1;

/// Ends of the chord are found to this accuracy, metres.
const CHORD_TOLERANCE: f64 = 1e-6;

/// A line passing the shape closer than about this (metres) may count as a miss.
const MISS_TOLERANCE: f64 = 1e-5;

/// Most fingers a hand has ([`Hand::fingers`] is 2 or 3).
pub const MAX_FINGERS: usize = 3;

/// Finger sample points whose reach lies within this distance (metres) of the
/// finger's stop share its contact patch: on a flat face all of them do, on a
/// curved one only the first to touch.
const PATCH_TOLERANCE: f64 = 2e-4;

/// Where one finger touches the object, in the TCP frame of the closed grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerContact {
    /// Centre of the contact patch: the mean of the finger's sample points that
    /// touch (within 0.2 mm of its stop), on the plane of its inner face.
    pub point: Point3<f64>,
    /// Unit surface normal pointing into the object, from the superquadric's
    /// analytic gradient at the patch's centre.
    pub normal: Unit<Vector3<f64>>,
}

/// How the hand closed on the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closure {
    /// Opening between the inner faces of opposing fingers at contact, metres.
    pub width: f64,
    /// How far the TCP was moved along its `x` to centre the fingers on the object.
    pub shift: f64,
    /// How far the TCP was moved back along `−z` so the palm clears the object.
    pub retreat: f64,
    /// The fingers' contacts in [`Hand::finger_places`] order; the first
    /// [`Closure::fingers`] entries are set (a fixed array, so a closure stays `Copy`).
    pub contacts: [FingerContact; MAX_FINGERS],
    /// How many entries of `contacts` hold a contact.
    pub fingers: usize,
}

impl Closure {
    /// The fingers' contacts, TCP frame ([`FingerContact`]).
    pub fn contacts(&self) -> &[FingerContact] {
        &self.contacts[..self.fingers.min(MAX_FINGERS)]
    }
}

/// The contacts `measure` found, TCP frame of the pose it measured in.
type Contacts = ([FingerContact; MAX_FINGERS], usize);

/// Why the hand cannot close on the object (all counted as "aperture" rejections).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CloseFailure {
    /// The finger (index into [`Hand::finger_places`]) does not touch the object
    /// within its pad.
    NoContact {
        /// Which finger.
        finger: usize,
    },
    /// The object is wider than the largest opening where the fingers are.
    TooWide {
        /// The width the fingers would have to span, metres.
        width: f64,
    },
    /// The object is thinner than the smallest opening.
    TooNarrow {
        /// The width at contact, metres.
        width: f64,
    },
    /// The surface normal at the finger's contact lies outside the friction
    /// cone ([`FRICTION_ANGLE`]) about the closing direction: the object would slip.
    Slip {
        /// Which finger.
        finger: usize,
    },
    /// The palm cannot be kept off the object.
    Palm,
    /// The open fingers, on their straight approach, pass through points the
    /// camera saw on the object ([`crate::seen`]): the real object stands
    /// where the fit says there is room.
    SeenSurface {
        /// Seen points inside the fingers' swept boxes (counted up to the
        /// screen's early stop).
        points: usize,
    },
}

/// The superquadric's implicit function in its own frame, with the exponents
/// precomputed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Gauge {
    inv: Vector3<f64>,
    p2: f64,
    q: f64,
    p1: f64,
    g: f64,
    half: Vector3<f64>,
    /// Lipschitz constant of `G`: `1/r` for the ball of radius
    /// `r = 1/sqrt(1/a² + 1/b² + 1/c²)` inside the octahedron the shape contains.
    lipschitz: f64,
}

impl Gauge {
    pub(crate) fn new(sq: &Superquadric) -> Self {
        let [e1, e2] = sq.epsilon;
        Gauge {
            inv: sq.scale.map(|s| 1.0 / s),
            p2: 2.0 / e2,
            q: e2 / e1,
            p1: 2.0 / e1,
            g: 0.5 * e1,
            half: sq.scale,
            lipschitz: sq.scale.map(|s| 1.0 / (s * s)).sum().sqrt(),
        }
    }

    /// Direction of the gradient of `F` (the outward normal on the surface), shape frame.
    fn gradient(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let u = (x.x * self.inv.x).abs().powf(self.p2);
        let v = (x.y * self.inv.y).abs().powf(self.p2);
        let w = (x.z * self.inv.z).abs().powf(self.p1);
        let d = |t: f64, p: f64, c: f64| if c == 0.0 { 0.0 } else { p * t / c };
        let s = if u + v > 0.0 {
            self.q * (u + v).powf(self.q - 1.0)
        } else {
            0.0
        };
        Vector3::new(
            s * d(u, self.p2, x.x),
            s * d(v, self.p2, x.y),
            d(w, self.p1, x.z),
        )
    }

    /// `G(x) = F(x)^(ε1/2)`: 1 on the surface, convex, homogeneous of degree 1.
    #[inline]
    fn eval(&self, x: &Vector3<f64>) -> f64 {
        let u = (x.x * self.inv.x).abs().powf(self.p2);
        let v = (x.y * self.inv.y).abs().powf(self.p2);
        let w = (x.z * self.inv.z).abs().powf(self.p1);
        ((u + v).powf(self.q) + w).powf(self.g)
    }

    /// The interval `[t0, t1]` where `o + t·d` (shape frame, `d` unit) is inside,
    /// or `None` if the line misses the shape.
    pub(crate) fn chord(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<(f64, f64)> {
        // clip to the bounding box (ε ≤ 2 shapes lie inside it)
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            let h = self.half[k] * (1.0 + 1e-9);
            if d[k].abs() < 1e-15 {
                if o[k].abs() > h {
                    return None;
                }
            } else {
                let a = (-h - o[k]) / d[k];
                let b = (h - o[k]) / d[k];
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
            }
        }
        if hi <= lo || hi.is_nan() || lo.is_nan() {
            return None;
        }
        let f = |t: f64| self.eval(&(o + d * t)) - 1.0;
        // a point inside: the foot of the centre first, then golden section on G
        let foot = (-o.dot(d)).clamp(lo, hi);
        let mut inside = None;
        if f(foot) < 0.0 {
            inside = Some(foot);
        } else {
            const R: f64 = 0.618_033_988_749_894_8;
            let (mut a, mut b) = (lo, hi);
            let mut x1 = b - R * (b - a);
            let mut x2 = a + R * (b - a);
            let (mut f1, mut f2) = (f(x1), f(x2));
            for _ in 0..80 {
                if f1 < 0.0 {
                    inside = Some(x1);
                    break;
                }
                if f2 < 0.0 {
                    inside = Some(x2);
                    break;
                }
                // G > 1 on the whole bracket: every point is within b − a of x1
                if b - a < MISS_TOLERANCE || f1.min(f2) > self.lipschitz * (b - a) {
                    break;
                }
                if f1 < f2 {
                    b = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = b - R * (b - a);
                    f1 = f(x1);
                } else {
                    a = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = a + R * (b - a);
                    f2 = f(x2);
                }
            }
        }
        let m = inside?;
        Some((root(&f, lo, m), root(&f, hi, m)))
    }
}

/// The root of `f` between `out` (`f ≥ 0`) and `inn` (`f < 0`), Illinois regula falsi.
fn root(f: &impl Fn(f64) -> f64, out: f64, inn: f64) -> f64 {
    // G − 1 changes by about |t|/r per metre: 1e-10 is far below a micrometre
    const F_TOL: f64 = 1e-10;
    let (mut a, mut fa) = (out, f(out).max(0.0));
    if fa < F_TOL {
        return a;
    }
    let (mut b, mut fb) = (inn, f(inn));
    let mut side = 0i8;
    for _ in 0..100 {
        if (a - b).abs() <= CHORD_TOLERANCE {
            break;
        }
        let mut x = (a * fb - b * fa) / (fb - fa);
        if !x.is_finite() || (x - a) * (x - b) > 0.0 {
            x = 0.5 * (a + b);
        }
        let fx = f(x);
        if fx.abs() < F_TOL {
            return x;
        }
        if fx >= 0.0 {
            a = x;
            fa = fx;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = x;
            fb = fx;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    0.5 * (a + b)
}

/// The shape seen from a TCP pose: chords of lines given in TCP coordinates.
struct View<'a> {
    gauge: &'a Gauge,
    /// TCP frame → shape frame.
    m: Isometry3<f64>,
}

impl View<'_> {
    /// Chord of the line through `p` (TCP frame) along the TCP axis `axis`, in
    /// TCP coordinates along that axis.
    fn chord(&self, p: Point3<f64>, axis: usize) -> Option<(f64, f64)> {
        let o = (self.m * p).coords;
        let d = self.m.rotation * Vector3::ith(axis, 1.0);
        // t along the line from p; p's own coordinate along the axis is p[axis]
        self.gauge
            .chord(&o, &d)
            .map(|(a, b)| (a + p[axis], b + p[axis]))
    }
}

/// A closing line's chord (if it hits) and whether the line lies in the pad.
type LineChord = (Option<(f64, f64)>, bool);

/// Finger stop positions along `x` and the fingers' contacts, or why not.
fn measure(hand: &Hand, view: &View<'_>) -> Result<(f64, f64, Contacts), CloseFailure> {
    let f = &hand.finger;
    let tip = hand.tip_z();
    let pad_low = tip - f.depth;
    let base = -hand.palm.offset;
    let mut zs: Vec<(f64, bool)> = vec![(tip, true), (tip - 0.5 * f.depth, true), (pad_low, true)];
    if pad_low - base > 1e-9 {
        zs.push((base, false));
    }
    // quick reject: the fingers must at least span the chord at the pad's middle
    if let Some((a, b)) = view.chord(Point3::new(0.0, 0.0, tip - 0.5 * f.depth), 0) {
        if b - a > hand.max_aperture {
            return Err(CloseFailure::TooWide { width: b - a });
        }
    }
    let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    // per finger: its stop and the best pad reach
    let places = hand.finger_places();
    let mut stops = Vec::with_capacity(places.len());
    // chords of the lines at one finger position; opposing fingers at the same
    // y share them
    let mut lines: Vec<(f64, Vec<LineChord>)> = Vec::with_capacity(places.len());
    for place in &places {
        if !lines.iter().any(|(y, _)| *y == place.y) {
            let mut v = Vec::with_capacity(3 * zs.len());
            for dy in [-0.5 * f.width, 0.0, 0.5 * f.width] {
                for &(z, in_pad) in &zs {
                    v.push((view.chord(Point3::new(0.0, place.y + dy, z), 0), in_pad));
                }
            }
            lines.push((place.y, v));
        }
        let chords = &lines
            .iter()
            .find(|(y, _)| *y == place.y)
            .expect("just added")
            .1;
        let (mut stop, mut pad) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut at = Point3::origin();
        for (k, &(chord, in_pad)) in chords.iter().enumerate() {
            if let Some((a, b)) = chord {
                // reach measured outward from the centre: side·x
                let r = if place.side > 0.0 { b } else { -a };
                if r > stop {
                    stop = r;
                    let (dy, z) = (k / zs.len(), zs[k % zs.len()].0);
                    at = Point3::new(
                        place.side * r,
                        place.y + 0.5 * f.width * (dy as f64 - 1.0),
                        z,
                    );
                }
                if in_pad {
                    pad = pad.max(r);
                }
            }
        }
        // the patch: every sample point that reaches (nearly) as far as the stop
        let (mut sum, mut count) = (Vector3::zeros(), 0.0);
        for (k, &(chord, _)) in chords.iter().enumerate() {
            if let Some((a, b)) = chord {
                let r = if place.side > 0.0 { b } else { -a };
                if r >= stop - PATCH_TOLERANCE {
                    let (dy, z) = (k / zs.len(), zs[k % zs.len()].0);
                    sum += Vector3::new(
                        place.side * stop,
                        place.y + 0.5 * f.width * (dy as f64 - 1.0),
                        z,
                    );
                    count += 1.0;
                }
            }
        }
        let centre = if count > 0.0 {
            Point3::from(sum / count)
        } else {
            at
        };
        stops.push((stop, pad, at, centre));
    }
    let cos_cone = FRICTION_ANGLE.cos();
    let mut contacts = [FingerContact {
        point: Point3::origin(),
        normal: Vector3::x_axis(),
    }; MAX_FINGERS];
    for (i, (place, &(stop, pad, at, centre))) in places.iter().zip(&stops).enumerate() {
        if !stop.is_finite() || pad < stop - CONTACT_TOLERANCE {
            return Err(CloseFailure::NoContact { finger: i });
        }
        let n = view
            .m
            .rotation
            .inverse_transform_vector(&view.gauge.gradient(&(view.m * at).coords));
        if place.side * n.x < cos_cone * n.norm() {
            return Err(CloseFailure::Slip { finger: i });
        }
        // the patch's normal at its centre: on a flat face the first touching
        // point may sit where a box-like superquadric already rounds off
        let nc = view
            .m
            .rotation
            .inverse_transform_vector(&view.gauge.gradient(&(view.m * centre).coords));
        let inward = Unit::try_new(-nc, 1e-300).or_else(|| Unit::try_new(-n, 1e-300));
        if let (Some(slot), Some(inward)) = (contacts.get_mut(i), inward) {
            *slot = FingerContact {
                point: centre,
                normal: inward,
            };
        }
        if place.side > 0.0 {
            x_hi = x_hi.max(stop);
        } else {
            x_lo = x_lo.min(-stop);
        }
    }
    Ok((x_lo, x_hi, (contacts, places.len().min(MAX_FINGERS))))
}

/// Lowest `z` (TCP frame) of the object within the palm's footprint, if it
/// reaches there at all.
fn palm_reach(hand: &Hand, sq: &Superquadric, tcp: &Isometry3<f64>, view: &View<'_>) -> f64 {
    // exact lower bound over the whole object first: the support along −z
    let z = tcp.rotation * Vector3::z();
    let zmin_all = -sq.support(&Unit::new_unchecked(-z)) - z.dot(&tcp.translation.vector);
    let face = -hand.palm.offset;
    if zmin_all >= face {
        return zmin_all;
    }
    let [sx, sy, _] = hand.palm.size;
    let mut zmin = f64::INFINITY;
    for i in 0..5 {
        let x = sx * (i as f64 / 4.0 - 0.5);
        for j in 0..3 {
            let y = sy * (j as f64 / 2.0 - 0.5);
            if let Some((a, _)) = view.chord(Point3::new(x, y, 0.0), 2) {
                zmin = zmin.min(a);
            }
        }
    }
    zmin
}

impl Hand {
    /// Closes the hand on `sq` (in the same frame as `tcp`, the TCP pose).
    ///
    /// The fingers close along the TCP `x` until they touch the shape along
    /// their whole inner face (chords along `x` at 3 × 4 points of each finger:
    /// its edges and centre in `y`; the fingertip, pad middle, pad end and finger
    /// base in `z`); the TCP is then centred between the two stops (a
    /// wrist or object that yields to the closing fingers), and moved back along
    /// `−z` if the object would come closer than `palm_clearance` to the palm face
    /// within the palm's footprint (a hand stopped by the palm while approaching).
    /// Each finger must touch within its pad (`finger.depth` from the tip,
    /// [`CONTACT_TOLERANCE`]) with the surface normal there inside the friction
    /// cone about the closing direction ([`FRICTION_ANGLE`]), and the width must
    /// lie in the aperture range.
    ///
    /// Returns the adjusted TCP pose and the closure.
    pub fn close(
        &self,
        sq: &Superquadric,
        tcp: &Isometry3<f64>,
        palm_clearance: f64,
    ) -> Result<(Isometry3<f64>, Closure), CloseFailure> {
        let gauge = Gauge::new(sq);
        self.close_with(&gauge, sq, tcp, palm_clearance)
    }

    pub(crate) fn close_with(
        &self,
        gauge: &Gauge,
        sq: &Superquadric,
        tcp: &Isometry3<f64>,
        palm_clearance: f64,
    ) -> Result<(Isometry3<f64>, Closure), CloseFailure> {
        let inv_sq = sq.pose.inverse();
        let mut pose = *tcp;
        let (mut shift, mut retreat) = (0.0, 0.0);
        let need = -self.palm.offset + palm_clearance;
        for _ in 0..4 {
            let view = View {
                gauge,
                m: inv_sq * pose,
            };
            let (x_lo, x_hi, (mut contacts, fingers)) = measure(self, &view)?;
            let width = x_hi - x_lo;
            let mid = 0.5 * (x_lo + x_hi);
            pose *= Translation3::new(mid, 0.0, 0.0);
            shift += mid;
            for c in &mut contacts {
                c.point.x -= mid;
            }
            let view = View {
                gauge,
                m: inv_sq * pose,
            };
            let zmin = palm_reach(self, sq, &pose, &view);
            if zmin >= need - 1e-7 {
                if width > self.max_aperture {
                    return Err(CloseFailure::TooWide { width });
                }
                if width < self.min_aperture {
                    return Err(CloseFailure::TooNarrow { width });
                }
                return Ok((
                    pose,
                    Closure {
                        width,
                        shift,
                        retreat,
                        contacts,
                        fingers,
                    },
                ));
            }
            let back = need - zmin;
            pose *= Translation3::new(0.0, 0.0, -back);
            retreat += back;
        }
        Err(CloseFailure::Palm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, UnitQuaternion};

    fn sq(scale: [f64; 3], eps: [f64; 2]) -> Superquadric {
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1),
        );
        Superquadric::new(pose, Vector3::from(scale), eps).unwrap()
    }

    #[test]
    fn chords_end_on_the_surface_and_agree_with_dense_sampling() {
        for eps in [[0.1, 0.1], [0.5, 1.5], [1.0, 1.0], [1.9, 0.3], [2.0, 2.0]] {
            let s = sq([0.05, 0.03, 0.08], eps);
            let g = Gauge::new(&s);
            let mut hits = 0;
            for k in 0..60 {
                let kf = k as f64;
                let o = Vector3::new(
                    0.06 * (kf * 0.37).sin(),
                    0.04 * (kf * 0.91).cos(),
                    0.09 * (kf * 0.13).sin(),
                );
                let d =
                    Vector3::new((kf * 1.7).cos(), (kf * 0.3).sin(), 0.5 - kf / 60.0).normalize();
                // dense reference
                let inside: Vec<f64> = (-4000..=4000)
                    .map(|i| i as f64 * 5e-5)
                    .filter(|t| s.inside_outside_local(&Point3::from(o + d * *t)) < 1.0)
                    .collect();
                match g.chord(&o, &d) {
                    Some((a, b)) => {
                        hits += 1;
                        for t in [a, b] {
                            let p = Point3::from(o + d * t);
                            let rd = s.radial_distance(&(s.pose * p));
                            assert!(
                                rd.abs() < 1e-5,
                                "{eps:?} k={k} t={t} a={a} b={b} rd={rd} F={}",
                                s.inside_outside_local(&p)
                            );
                        }
                        if let (Some(lo), Some(hi)) = (inside.first(), inside.last()) {
                            assert!((lo - a).abs() < 1e-4 && (hi - b).abs() < 1e-4, "{eps:?}");
                        }
                    }
                    None => assert!(inside.len() <= 2, "{eps:?}: missed a chord"),
                }
            }
            assert!(hits > 10, "{eps:?}: only {hits} hits");
        }
    }

    #[test]
    fn parallel_jaw_closes_on_a_box_width() {
        let hand = Hand::franka();
        let b = Superquadric::new(
            Isometry3::identity(),
            Vector3::new(0.08, 0.03, 0.105),
            [0.1, 0.1],
        )
        .unwrap();
        // from the top, closing along y, TCP 2 cm below the top face, 1 cm off centre
        let rot = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
            * UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let tcp = Isometry3::from_parts(Translation3::new(0.0, 0.01, 0.085), rot);
        // x axis of the TCP is along ±y of the object
        assert!((tcp.rotation * Vector3::x()).y.abs() > 0.999);
        let (pose, c) = hand.close(&b, &tcp, 0.003).unwrap();
        assert!((c.width - 0.06).abs() < 1e-3, "width {}", c.width);
        assert!((c.shift.abs() - 0.01).abs() < 1e-3, "shift {}", c.shift);
        assert!(pose.translation.y.abs() < 1e-3);
        assert_eq!(c.retreat, 0.0);
        // the long side does not fit
        let rot2 = rot * UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let tcp2 = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.085), rot2);
        match hand.close(&b, &tcp2, 0.003) {
            Err(CloseFailure::TooWide { width }) => assert!((width - 0.16).abs() < 1e-3),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn palm_standoff_moves_the_hand_back() {
        let hand = Hand::franka();
        let b = Superquadric::new(
            Isometry3::identity(),
            Vector3::new(0.08, 0.03, 0.105),
            [0.1, 0.1],
        )
        .unwrap();
        let rot = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
            * UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        // TCP 6 cm deep: the palm face (4.5 cm behind the TCP) would be inside
        let tcp = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.045), rot);
        let (pose, c) = hand.close(&b, &tcp, 0.003).unwrap();
        assert!((c.retreat - 0.018).abs() < 1e-4, "retreat {}", c.retreat);
        assert!((pose.translation.z - 0.063).abs() < 1e-4);
        // a pose whose pad cannot reach: the hand 4 cm above the top face
        let far = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.145), rot);
        assert!(matches!(
            hand.close(&b, &far, 0.003),
            Err(CloseFailure::NoContact { .. })
        ));
    }
}
