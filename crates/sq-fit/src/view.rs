//! The observed view: a range image of one object's points seen from the camera,
//! its silhouette's distance transform, and [`ViewCheck`], which judges shapes
//! against them. The symmetry search ([`crate::symmetry`]) and the fit's
//! silhouette term and ranking ([`crate::fit`]) share one.

use nalgebra::{Point3, Unit, Vector3};

use crate::knn::PointIndex;
use crate::points::{centroid, floor_i64, view_frame};
use crate::superquadric::Superquadric;

/// How the range image of a [`ViewCheck`] is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewOptions {
    /// Range-image pixel size in multiples of the typical point spacing.
    pub pixel_scale: f64,
    /// Cells grown around observed pixels before calling a pixel "seen past".
    pub dilate: usize,
    /// A point closer to the camera than the observed surface by more than this
    /// (m) violates the view.
    pub depth_tolerance: f64,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            pixel_scale: 1.0,
            dilate: 1,
            depth_tolerance: 0.006,
        }
    }
}

/// A range image of the observed points seen from the camera.
pub(crate) struct RangeImage {
    cam: Point3<f64>,
    x: Vector3<f64>,
    y: Vector3<f64>,
    z: Vector3<f64>,
    inv_pix: f64,
    u0: i64,
    v0: i64,
    w: i64,
    h: i64,
    /// lenient reference depth per cell (nearest front depth of the neighbourhood);
    /// infinity: not seen (the camera saw past the object there)
    depth: Vec<f64>,
    /// distance (cells) from each cell to the nearest seen cell: 0 on the silhouette
    dt: Vec<f64>,
}

/// Two-pass chamfer distance transform (weights 1 and √2, within 8 % of the
/// Euclidean distance): per cell, the distance in cells to the nearest finite cell.
fn distance_transform(depth: &[f64], w: usize, h: usize) -> Vec<f64> {
    const D: f64 = std::f64::consts::SQRT_2;
    let big = (w + h) as f64 * 2.0;
    let mut d: Vec<f64> = depth
        .iter()
        .map(|v| if v.is_finite() { 0.0 } else { big })
        .collect();
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let mut m = d[k];
            if i > 0 {
                m = m.min(d[k - 1] + 1.0);
            }
            if j > 0 {
                m = m.min(d[k - w] + 1.0);
                if i > 0 {
                    m = m.min(d[k - w - 1] + D);
                }
                if i + 1 < w {
                    m = m.min(d[k - w + 1] + D);
                }
            }
            d[k] = m;
        }
    }
    for j in (0..h).rev() {
        for i in (0..w).rev() {
            let k = j * w + i;
            let mut m = d[k];
            if i + 1 < w {
                m = m.min(d[k + 1] + 1.0);
            }
            if j + 1 < h {
                m = m.min(d[k + w] + 1.0);
                if i + 1 < w {
                    m = m.min(d[k + w + 1] + D);
                }
                if i > 0 {
                    m = m.min(d[k + w - 1] + D);
                }
            }
            d[k] = m;
        }
    }
    d
}

impl RangeImage {
    fn new(points: &[Point3<f64>], cam: Point3<f64>, opts: &ViewOptions) -> Option<Self> {
        let c = centroid(points);
        Unit::try_new(c - cam, 1e-9)?;
        // image axes that move with the points, so that a rigid motion of the
        // input moves the pixels with it (and the silhouette the fit answers to)
        let frame = view_frame(points.iter(), &cam)?;
        let (x, y, z) = (
            frame.column(0).into_owned(),
            frame.column(1).into_owned(),
            frame.column(2).into_owned(),
        );
        // typical spacing: median nearest-neighbour distance of a few points
        let idx = PointIndex::new(points);
        let mut nn = Vec::new();
        let step = (points.len() / 64).max(1);
        let mut buf = Vec::new();
        for p in points.iter().step_by(step) {
            idx.nearest_n_dist2(p, 2, &mut buf);
            if let Some(d) = buf.get(1) {
                nn.push(d.sqrt());
            }
        }
        if nn.is_empty() {
            return None;
        }
        nn.sort_by(f64::total_cmp);
        let spacing = nn[nn.len() / 2].max(1e-5);
        let range = (c - cam).norm();
        let pix = opts.pixel_scale * spacing / range;
        let inv_pix = 1.0 / pix;
        let proj = |p: &Point3<f64>| {
            let v = p - cam;
            let vz = v.dot(&z);
            (
                floor_i64((v.dot(&x) / vz) * inv_pix),
                floor_i64((v.dot(&y) / vz) * inv_pix),
                v.norm(),
            )
        };
        let (mut ulo, mut vlo, mut uhi, mut vhi) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for p in points {
            let (u, v, _) = proj(p);
            ulo = ulo.min(u);
            vlo = vlo.min(v);
            uhi = uhi.max(u);
            vhi = vhi.max(v);
        }
        let m = opts.dilate as i64 + 1;
        let (u0, v0) = (ulo - m, vlo - m);
        let (w, h) = (uhi - ulo + 1 + 2 * m, vhi - vlo + 1 + 2 * m);
        if w * h > 4_000_000 {
            return None;
        }
        let mut front = vec![f64::INFINITY; (w * h) as usize];
        for p in points {
            let (u, v, r) = proj(p);
            let i = ((v - v0) * w + (u - u0)) as usize;
            front[i] = front[i].min(r);
        }
        // silhouette closing (dilate then erode by `dilate` cells) fills holes without
        // growing the outline; the reference depth of a cell is the nearest front depth in its neighbourhood (lenient at steep surfaces)
        let d = opts.dilate as i64;
        let at = |u: i64, v: i64| -> Option<usize> {
            (u >= 0 && v >= 0 && u < w && v < h).then(|| (v * w + u) as usize)
        };
        let mut grown = vec![f64::INFINITY; front.len()];
        for v in 0..h {
            for u in 0..w {
                let mut best = f64::INFINITY;
                for dv in -d..=d {
                    for du in -d..=d {
                        if let Some(i) = at(u + du, v + dv) {
                            best = best.min(front[i]);
                        }
                    }
                }
                grown[(v * w + u) as usize] = best;
            }
        }
        let mut depth = vec![f64::INFINITY; front.len()];
        for v in 0..h {
            for u in 0..w {
                let mut inside = true;
                'n: for dv in -d..=d {
                    for du in -d..=d {
                        match at(u + du, v + dv) {
                            Some(i) if grown[i].is_finite() => {}
                            _ => {
                                inside = false;
                                break 'n;
                            }
                        }
                    }
                }
                if inside {
                    depth[(v * w + u) as usize] = grown[(v * w + u) as usize];
                }
            }
        }
        let dt = distance_transform(&depth, w as usize, h as usize);
        Some(Self {
            cam,
            x,
            y,
            z,
            inv_pix,
            u0,
            v0,
            w,
            h,
            depth,
            dt,
        })
    }

    /// How far (m, at the point's depth) `p` projects outside the silhouette, and
    /// the gradient of that distance w.r.t. `p`; `None` where it projects inside (or
    /// lies behind the camera).
    #[inline]
    fn outside(&self, p: &Point3<f64>) -> Option<(f64, Vector3<f64>)> {
        let v = p - self.cam;
        let vz = v.dot(&self.z);
        if vz <= 0.0 {
            return None;
        }
        let (px, py) = (v.dot(&self.x) / vz, v.dot(&self.y) / vz);
        // continuous cell coordinates of the cell centres' lattice
        let fu = px * self.inv_pix - self.u0 as f64 - 0.5;
        let fv = py * self.inv_pix - self.v0 as f64 - 0.5;
        let (wm, hm) = ((self.w - 1) as f64, (self.h - 1) as f64);
        let (cu, cv) = (fu.clamp(0.0, wm), fv.clamp(0.0, hm));
        // beyond the grid: the distance to its border plus the border's own
        let (eu, ev) = (fu - cu, fv - cv);
        let i0 = floor_i64(cu).min(self.w - 2).max(0);
        let j0 = floor_i64(cv).min(self.h - 2).max(0);
        let (tu, tv) = (cu - i0 as f64, cv - j0 as f64);
        let at =
            |i: i64, j: i64| self.dt[(j.min(self.h - 1) * self.w + i.min(self.w - 1)) as usize];
        let (d00, d10, d01, d11) = (
            at(i0, j0),
            at(i0 + 1, j0),
            at(i0, j0 + 1),
            at(i0 + 1, j0 + 1),
        );
        let inner = d00 * (1.0 - tu) * (1.0 - tv)
            + d10 * tu * (1.0 - tv)
            + d01 * (1.0 - tu) * tv
            + d11 * tu * tv;
        let mut gu = (d10 - d00) * (1.0 - tv) + (d11 - d01) * tv;
        let mut gv = (d01 - d00) * (1.0 - tu) + (d11 - d10) * tu;
        let ext = (eu * eu + ev * ev).sqrt();
        // a cell of slack: the silhouette's own outline is quantised to cells
        let d = inner + ext - 1.0;
        if d <= 0.0 {
            return None;
        }
        if ext > 0.0 {
            gu = if eu != 0.0 { eu / ext } else { gu };
            gv = if ev != 0.0 { ev / ext } else { gv };
        }
        // metres per cell at this depth
        let cell = vz / self.inv_pix;
        let dpx = (self.x - self.z * px) / vz;
        let dpy = (self.y - self.z * py) / vz;
        Some((
            d * cell,
            (dpx * gu + dpy * gv) * (self.inv_pix * cell) + self.z * (d / self.inv_pix),
        ))
    }

    /// Would the camera have seen this point (evidence against its plane)?
    #[inline]
    pub(crate) fn violates(&self, p: &Point3<f64>, tol: f64) -> bool {
        let v = p - self.cam;
        let vz = v.dot(&self.z);
        if vz <= 0.0 {
            return true;
        }
        let u = floor_i64((v.dot(&self.x) / vz) * self.inv_pix) - self.u0;
        let w = floor_i64((v.dot(&self.y) / vz) * self.inv_pix) - self.v0;
        if u < 0 || w < 0 || u >= self.w || w >= self.h {
            return true; // seen past the object
        }
        let d = self.depth[(w * self.w + u) as usize];
        // not seen (d = ∞) or in front of the observed surface
        v.norm() < d - tol
    }
}

/// Visibility check of shapes against one observed view (a range image of the
/// object's points from the camera).
pub struct ViewCheck {
    img: Option<RangeImage>,
    tol: f64,
    camera: Point3<f64>,
    /// Unit directions of the surface probes of [`ViewCheck::violation`], with
    /// the logarithms of their |components|.
    dirs: Vec<(Vector3<f64>, [f64; 3])>,
}

/// A UV-sphere grid of directions, projected radially onto each shape (cheap; the
/// share is what matters, not equal spacing).
fn probe_directions() -> Vec<Vector3<f64>> {
    const N: usize = 14;
    let mut v = Vec::with_capacity((N + 1) * 2 * N);
    for i in 0..=N {
        let th = std::f64::consts::PI * (i as f64 + 0.5) / (N as f64 + 1.0);
        for j in 0..2 * N {
            let ph = std::f64::consts::PI * j as f64 / N as f64;
            v.push(Vector3::new(
                th.sin() * ph.cos(),
                th.sin() * ph.sin(),
                th.cos(),
            ));
        }
    }
    v
}

impl ViewCheck {
    /// Builds the range image of `observed` seen from `camera`.
    pub fn new(observed: &[Point3<f64>], camera: Point3<f64>, opts: &ViewOptions) -> Self {
        Self {
            img: RangeImage::new(observed, camera, opts),
            tol: opts.depth_tolerance,
            camera,
            dirs: probe_directions()
                .into_iter()
                .map(|u| (u, u.map(|v| v.abs().max(1e-12).ln()).into()))
                .collect(),
        }
    }

    /// The range image; `None` if the points could not make one (too few, or
    /// spread over too many pixels).
    pub(crate) fn image(&self) -> Option<&RangeImage> {
        self.img.as_ref()
    }

    /// The camera position the view was seen from.
    pub(crate) fn camera(&self) -> Point3<f64> {
        self.camera
    }

    /// How far (m) `p` projects outside the observed silhouette, with the gradient
    /// w.r.t. `p`; `None` inside it. A convex object projects inside its own
    /// silhouette wherever its surface is, seen or hidden: a shape that pokes out
    /// grew into space the camera saw past.
    pub fn silhouette_excess(&self, p: &Point3<f64>) -> Option<(f64, Vector3<f64>)> {
        self.img.as_ref().and_then(|i| i.outside(p))
    }

    /// Would the camera have seen `p` (where it saw past the object, or in front
    /// of the observed surface)?
    pub fn violates(&self, p: &Point3<f64>) -> bool {
        self.img.as_ref().is_none_or(|i| i.violates(p, self.tol))
    }

    /// Share of the camera-facing surface samples of `sq` that violate the view:
    /// 0 is perfectly consistent; a shape grown into space the camera saw past (or
    /// standing in front of what it saw) scores high. Surface parts hidden from the
    /// camera are free.
    pub fn violation(&self, sq: &Superquadric) -> f64 {
        if self.img.is_none() {
            return 1.0;
        }
        let mut seen = 0usize;
        let mut bad = 0usize;
        let cam_local = sq.to_local(&self.camera);
        for (u, ln_u) in &self.dirs {
            let (q, n) = sq.unit_ray_point_and_normal(u, ln_u);
            if n.dot(&(cam_local - q)) <= 0.0 {
                continue;
            }
            seen += 1;
            if self.violates(&(sq.pose * q)) {
                bad += 1;
            }
        }
        if seen == 0 {
            1.0
        } else {
            bad as f64 / seen as f64
        }
    }
}
