//! Test configuration spaces with real geometry: a point among axis-aligned boxes and a planar
//! 3-link arm whose links are segments checked against boxes.
#![allow(dead_code)]

use birrt::{GoalSampler, Space, Validity};
use rand::{Rng, RngCore};
use std::sync::atomic::{AtomicUsize, Ordering};

pub mod panda;

/// Axis-aligned rectangle `[x0, x1] × [y0, y1]`.
#[derive(Debug, Clone, Copy)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Rect { x0, y0, x1, y1 }
    }
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.x0 <= x && x <= self.x1 && self.y0 <= y && y <= self.y1
    }
    /// Whether the segment p → q meets the (closed) rectangle (Liang–Barsky clipping).
    pub fn hits_segment(&self, p: [f64; 2], q: [f64; 2]) -> bool {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (pp, qq) in [
            (-dx, p[0] - self.x0),
            (dx, self.x1 - p[0]),
            (-dy, p[1] - self.y0),
            (dy, self.y1 - p[1]),
        ] {
            if pp == 0.0 {
                if qq < 0.0 {
                    return false;
                }
            } else {
                let r = qq / pp;
                if pp < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

/// A point in the unit square (or cube: the third coordinate is free) among rectangles.
pub struct PointWorld {
    pub walls: Vec<Rect>,
    pub calls: AtomicUsize,
}

impl PointWorld {
    pub fn new(walls: Vec<Rect>) -> Self {
        PointWorld {
            walls,
            calls: AtomicUsize::new(0),
        }
    }
    pub fn space() -> Space {
        Space::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap()
    }
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::Relaxed)
    }
    /// A vertical wall at x ∈ [0.45, 0.55] from y = 0 to 0.8 (a gap above).
    pub fn wall_with_gap() -> Self {
        Self::new(vec![Rect::new(0.45, 0.0, 0.55, 0.8)])
    }
}

impl Validity for PointWorld {
    type Scratch = ();
    fn scratch(&self) {}
    fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
        self.calls.fetch_add(1, Ordering::Relaxed);
        !self.walls.iter().any(|w| w.contains(q[0], q[1]))
    }
    fn explain(&self, _: &mut (), q: &[f64]) -> Option<String> {
        self.walls
            .iter()
            .position(|w| w.contains(q[0], q[1]))
            .map(|k| format!("point vs wall {k}"))
    }
}

/// A planar arm with revolute joints at the origin and along its links (absolute angle of
/// link i = q_0 + … + q_i), links as segments, checked against rectangles; the scratch holds
/// the joint positions.
pub struct PlanarArm {
    pub lengths: Vec<f64>,
    pub boxes: Vec<Rect>,
}

impl PlanarArm {
    pub fn space(&self) -> Space {
        let n = self.lengths.len();
        Space::new(
            vec![-std::f64::consts::PI; n],
            vec![std::f64::consts::PI; n],
        )
        .unwrap()
    }
    fn joints(&self, q: &[f64], pts: &mut Vec<[f64; 2]>) {
        pts.clear();
        let (mut x, mut y, mut a) = (0.0, 0.0, 0.0);
        pts.push([x, y]);
        for (l, qi) in self.lengths.iter().zip(q) {
            a += qi;
            x += l * a.cos();
            y += l * a.sin();
            pts.push([x, y]);
        }
    }
    /// Three links (0.4, 0.3, 0.2) and a box on the right at x ∈ [0.5, 0.7], |y| ≤ 0.15.
    pub fn three_link() -> Self {
        PlanarArm {
            lengths: vec![0.4, 0.3, 0.2],
            boxes: vec![Rect::new(0.5, -0.15, 0.7, 0.15)],
        }
    }
}

impl Validity for PlanarArm {
    type Scratch = Vec<[f64; 2]>;
    fn scratch(&self) -> Self::Scratch {
        Vec::with_capacity(self.lengths.len() + 1)
    }
    fn is_valid(&self, pts: &mut Self::Scratch, q: &[f64]) -> bool {
        self.joints(q, pts);
        !pts.windows(2)
            .any(|s| self.boxes.iter().any(|b| b.hits_segment(s[0], s[1])))
    }
    fn explain(&self, pts: &mut Self::Scratch, q: &[f64]) -> Option<String> {
        self.joints(q, pts);
        for (i, s) in pts.windows(2).enumerate() {
            if let Some(k) = self.boxes.iter().position(|b| b.hits_segment(s[0], s[1])) {
                return Some(format!("link{i} vs box{k}"));
            }
        }
        None
    }
}

/// Draws goals uniformly from a rectangle (some draws fail on purpose: returns false for u < fail).
pub struct RectSampler {
    pub region: Rect,
    pub fail: f64,
    pub calls: AtomicUsize,
}

impl RectSampler {
    pub fn new(region: Rect, fail: f64) -> Self {
        RectSampler {
            region,
            fail,
            calls: AtomicUsize::new(0),
        }
    }
}

impl GoalSampler for RectSampler {
    fn sample(&self, rng: &mut dyn RngCore, out: &mut [f64]) -> bool {
        self.calls.fetch_add(1, Ordering::Relaxed);
        if rng.random::<f64>() < self.fail {
            return false;
        }
        out[0] = rng.random_range(self.region.x0..self.region.x1);
        out[1] = rng.random_range(self.region.y0..self.region.y1);
        true
    }
}
