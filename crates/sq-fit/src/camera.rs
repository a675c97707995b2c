//! A virtual depth camera: ray-cast partial clouds of triangle meshes (STL),
//! superquadrics and a table rectangle, with an optional Kinect-like noise model.
//!
//! Meshes are ray cast with Möller–Trumbore triangle tests over a median-split
//! bounding-volume hierarchy; superquadrics exactly, by Newton's method on the
//! (convex, for ε ≤ 2) gauge function `F^(ε1/2)` along the ray.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};

use crate::error::{invalid, Result};
use crate::mesh::TriMesh;
use crate::plane::Plane;
use crate::superquadric::Superquadric;

/// Axial depth noise `σ(z) = sigma0 + sigma2·(z − z0)²` (Nguyen et al. 2012 for Kinect).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Constant term (m).
    pub sigma0: f64,
    /// Quadratic coefficient (m per m²).
    pub sigma2: f64,
    /// Depth of minimum noise (m).
    pub z0: f64,
}

impl NoiseModel {
    /// Kinect: σ = 1.2 mm + 1.9 mm·(z − 0.4 m)².
    pub fn kinect() -> Self {
        Self {
            sigma0: 0.0012,
            sigma2: 0.0019,
            z0: 0.4,
        }
    }

    /// σ at depth `z` (m).
    pub fn sigma(&self, z: f64) -> f64 {
        self.sigma0 + self.sigma2 * (z - self.z0).powi(2)
    }
}

/// A pinhole depth camera. Optical convention: z forward, x right, y down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualCamera {
    /// Camera frame → world frame.
    pub pose: Isometry3<f64>,
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Focal length x (pixels).
    pub fx: f64,
    /// Focal length y (pixels).
    pub fy: f64,
    /// Principal point x (pixels).
    pub cx: f64,
    /// Principal point y (pixels).
    pub cy: f64,
    /// Depth noise, if any.
    pub noise: Option<NoiseModel>,
}

/// Camera pose (camera → world, optical z forward, y down) at `eye` looking at
/// `target`, with image "up" as close to `up` as possible.
///
/// # Errors
/// [`crate::Error::InvalidParameter`] if `eye == target` or the view is parallel to `up`.
pub fn look_at(eye: Point3<f64>, target: Point3<f64>, up: Vector3<f64>) -> Result<Isometry3<f64>> {
    let z = Unit::try_new(target - eye, 1e-12).ok_or_else(|| invalid("target", "equals eye"))?;
    let x =
        Unit::try_new(z.cross(&up), 1e-9).ok_or_else(|| invalid("up", "parallel to the view"))?;
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x.into_inner(), y, z.into_inner()]);
    Ok(Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

impl VirtualCamera {
    /// A Kinect v1-like camera: 640 × 480, f = 525 px, with Kinect noise.
    pub fn kinect(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            noise: Some(NoiseModel::kinect()),
        }
    }

    /// Optical centre in the world frame.
    pub fn position(&self) -> Point3<f64> {
        Point3::from(self.pose.translation.vector)
    }

    /// Renders the hits as world-frame points (unorganized; misses left out).
    pub fn render(&self, scene: &Scene, seed: u64) -> Vec<Point3<f64>> {
        self.render_organized(scene, seed)
            .into_iter()
            .filter(|p| p.x.is_finite())
            .collect()
    }

    /// Renders a `width × height` organized cloud in row order, NaN where no surface
    /// is hit (as depth sensors deliver them).
    pub fn render_organized(&self, scene: &Scene, seed: u64) -> Vec<Point3<f64>> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut depth = vec![f64::INFINITY; w * h];
        let origin = self.position();
        let rot = self.pose.rotation;
        let dir_cam = |u: usize, v: usize| {
            Vector3::new(
                (u as f64 - self.cx) / self.fx,
                (v as f64 - self.cy) / self.fy,
                1.0,
            )
        };
        for shape in &scene.shapes {
            let Some([u0, v0, u1, v1]) = self.pixel_box(shape) else {
                continue;
            };
            for v in v0..v1 {
                for u in u0..u1 {
                    let dc = dir_cam(u, v);
                    let d = rot * dc;
                    if let Some(t) = shape.ray(&origin, &d) {
                        let cell = &mut depth[v * w + u];
                        if t < *cell {
                            *cell = t; // t along d, whose camera z is 1: t is the depth z
                        }
                    }
                }
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                let z = depth[v * w + u];
                if !z.is_finite() {
                    out.push(Point3::new(f64::NAN, f64::NAN, f64::NAN));
                    continue;
                }
                let z = match &self.noise {
                    Some(n) => z + n.sigma(z) * gaussian(&mut rng),
                    None => z,
                };
                out.push(self.pose * Point3::from(dir_cam(u, v) * z));
            }
        }
        out
    }

    /// Conservative pixel rectangle `[u0, v0, u1, v1)` of a shape.
    fn pixel_box(&self, shape: &Shape) -> Option<[usize; 4]> {
        let full = [0, 0, self.width as usize, self.height as usize];
        let corners = shape.corners();
        let inv = self.pose.inverse();
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for c in &corners {
            let p = inv * c;
            if p.z <= 1e-6 {
                return Some(full);
            }
            let u = self.fx * p.x / p.z + self.cx;
            let v = self.fy * p.y / p.z + self.cy;
            lo = [lo[0].min(u), lo[1].min(v)];
            hi = [hi[0].max(u), hi[1].max(v)];
        }
        let clamp_u = |x: f64| x.clamp(0.0, self.width as f64) as usize;
        let clamp_v = |x: f64| x.clamp(0.0, self.height as f64) as usize;
        let b = [
            clamp_u(lo[0].floor() - 1.0),
            clamp_v(lo[1].floor() - 1.0),
            clamp_u(hi[0].ceil() + 2.0),
            clamp_v(hi[1].ceil() + 2.0),
        ];
        (b[0] < b[2] && b[1] < b[3]).then_some(b)
    }
}

/// Standard normal deviate (Box–Muller).
pub(crate) fn gaussian<R: Rng>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A square table top: the part of `plane` within `half_extent` of `center`
/// (measured along two in-plane axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableTop {
    /// The supporting plane (normal up).
    pub plane: Plane,
    /// Centre of the square (on the plane).
    pub center: Point3<f64>,
    /// Half side length (m).
    pub half_extent: f64,
}

/// `mesh` standing on a table (a square 0.5 m a side at its lowest point) and
/// the virtual Kinect looking at its box's centre from view `k` of `views`
/// on a ring around it: azimuth `k·2π/views + 0.2` rad, `elevation` (rad) up,
/// `distance` (m) away. How the YCB studies and tests see an object.
///
/// # Errors
/// [`crate::Error::InvalidParameter`] for an empty mesh, a distance that is not
/// positive, no views, or a camera straight above the object.
pub fn ring_view(
    mesh: &TriMesh,
    k: usize,
    views: usize,
    elevation: f64,
    distance: f64,
) -> Result<(Scene, VirtualCamera)> {
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| invalid("mesh", "has no vertices"))?;
    if !(distance.is_finite() && distance > 0.0) {
        return Err(invalid(
            "distance",
            format!("{distance} is not a positive length"),
        ));
    }
    if views == 0 {
        return Err(invalid("views", "needs at least one view"));
    }
    let center = Point3::from((lo.coords + hi.coords) * 0.5);
    let az = k as f64 * std::f64::consts::TAU / views as f64 + 0.2;
    let eye = center
        + Vector3::new(
            elevation.cos() * az.cos(),
            elevation.cos() * az.sin(),
            elevation.sin(),
        ) * distance;
    let cam = VirtualCamera::kinect(look_at(eye, center, Vector3::z())?);
    let mut scene = Scene::new();
    scene.add_mesh(mesh.clone()).add_table(TableTop {
        plane: Plane {
            normal: Vector3::z_axis(),
            offset: lo.z,
        },
        center: Point3::new(center.x, center.y, lo.z),
        half_extent: 0.25,
    });
    Ok((scene, cam))
}

/// What a [`VirtualCamera`] sees.
#[derive(Debug, Default)]
pub struct Scene {
    shapes: Vec<Shape>,
}

#[derive(Debug)]
enum Shape {
    Sq(Superquadric),
    Mesh(RayMesh),
    Table(TableTop, Vector3<f64>, Vector3<f64>),
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a superquadric.
    pub fn add_superquadric(&mut self, sq: Superquadric) -> &mut Self {
        self.shapes.push(Shape::Sq(sq));
        self
    }

    /// Adds a triangle mesh (world frame); builds its BVH.
    pub fn add_mesh(&mut self, mesh: TriMesh) -> &mut Self {
        self.shapes.push(Shape::Mesh(RayMesh::new(mesh)));
        self
    }

    /// Adds a square table top.
    pub fn add_table(&mut self, table: TableTop) -> &mut Self {
        let n = table.plane.normal.into_inner();
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = n.cross(&helper).normalize();
        let v = n.cross(&u);
        self.shapes.push(Shape::Table(table, u, v));
        self
    }

    /// Nearest hit distance along the ray `o + t·d` (`d` need not be unit; `t` in
    /// units of `|d|`), over all shapes.
    pub fn ray(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
        self.shapes
            .iter()
            .filter_map(|s| s.ray(o, d))
            .min_by(f64::total_cmp)
    }
}

impl Shape {
    fn corners(&self) -> Vec<Point3<f64>> {
        let cube = |c: Point3<f64>, r: f64| {
            (0..8)
                .map(|i| {
                    c + Vector3::new(
                        if i & 1 == 0 { -r } else { r },
                        if i & 2 == 0 { -r } else { r },
                        if i & 4 == 0 { -r } else { r },
                    )
                })
                .collect()
        };
        match self {
            Shape::Sq(s) => cube(s.center(), s.bounding_radius()),
            Shape::Mesh(m) => {
                let (lo, hi) = (m.nodes[0].lo, m.nodes[0].hi);
                (0..8)
                    .map(|i| {
                        Point3::new(
                            if i & 1 == 0 { lo.x } else { hi.x },
                            if i & 2 == 0 { lo.y } else { hi.y },
                            if i & 4 == 0 { lo.z } else { hi.z },
                        )
                    })
                    .collect()
            }
            Shape::Table(t, u, v) => {
                let e = t.half_extent;
                [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .iter()
                    .map(|(a, b)| t.center + u * (a * e) + v * (b * e))
                    .collect()
            }
        }
    }

    fn ray(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
        match self {
            Shape::Sq(s) => ray_superquadric(s, o, d),
            Shape::Mesh(m) => m.ray(o, d),
            Shape::Table(t, u, v) => {
                let n = t.plane.normal;
                let den = n.dot(d);
                if den.abs() < 1e-12 {
                    return None;
                }
                let tt = -t.plane.signed_distance(o) / den;
                if tt <= 0.0 {
                    return None;
                }
                let p = o + d * tt - t.center;
                (p.dot(u).abs() <= t.half_extent && p.dot(v).abs() <= t.half_extent).then_some(tt)
            }
        }
    }
}

/// First intersection of the ray `o + t·d`, `t > 0`, with a superquadric.
pub fn ray_superquadric(s: &Superquadric, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let lo = s.to_local(o);
    let ld = s.pose.rotation.inverse_transform_vector(d);
    // slab test against the bounding box
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let e = s.scale[k];
        if ld[k].abs() < 1e-300 {
            if lo[k].abs() > e {
                return None;
            }
            continue;
        }
        let (a, b) = ((-e - lo[k]) / ld[k], (e - lo[k]) / ld[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    if t0 > t1 {
        return None;
    }
    let [e1, e2] = s.epsilon;
    // gauge G = F^(e1/2), convex along the ray; Newton from the entry side
    let gauge = |t: f64| -> (f64, f64) {
        let q = lo + ld * t;
        let ax = (q.x / s.scale.x).abs().max(1e-12);
        let ay = (q.y / s.scale.y).abs().max(1e-12);
        let az = (q.z / s.scale.z).abs().max(1e-12);
        let lu = 2.0 / e2 * ax.ln();
        let lv = 2.0 / e2 * ay.ln();
        let lw = 2.0 / e1 * az.ln();
        let m = lu.max(lv);
        let ls = m + ((lu - m).exp() + (lv - m).exp()).ln();
        let lg = e2 / e1 * ls;
        let m2 = lg.max(lw);
        let lf = m2 + ((lg - m2).exp() + (lw - m2).exp()).ln();
        let g = (0.5 * e1 * lf).exp();
        let wg = (lg - lf).exp();
        let ww = (lw - lf).exp();
        let su = (lu - ls).exp();
        let sv = (lv - ls).exp();
        let k1 = 2.0 / e1;
        let sg = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
        let grad = Vector3::new(
            wg * su * k1 / (ax * s.scale.x) * sg(q.x),
            wg * sv * k1 / (ay * s.scale.y) * sg(q.y),
            ww * k1 / (az * s.scale.z) * sg(q.z),
        );
        (g, g * 0.5 * e1 * grad.dot(&ld))
    };
    let mut t = t0;
    for _ in 0..60 {
        let (g, dg) = gauge(t);
        if g <= 1.0 + 1e-12 {
            return Some(t);
        }
        if dg >= 0.0 {
            return None; // past the minimum of a convex function, still outside
        }
        let next = t - (g - 1.0) / dg;
        if next > t1 {
            return None;
        }
        if (next - t).abs() <= 1e-13 * (1.0 + t.abs()) {
            return Some(next);
        }
        t = next;
    }
    let (g, _) = gauge(t);
    (g <= 1.0 + 1e-6).then_some(t)
}

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Point3<f64>,
    hi: Point3<f64>,
    /// leaf: first triangle index; inner: right child (left is next)
    a: u32,
    /// leaf: triangle count; inner: 0
    n: u32,
}

/// A triangle mesh with a BVH for ray casting.
#[derive(Debug, Clone)]
pub struct RayMesh {
    mesh: TriMesh,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl RayMesh {
    /// Builds the BVH (median split on the longest axis, ≤ 4 triangles per leaf).
    pub fn new(mesh: TriMesh) -> Self {
        let cents: Vec<Point3<f64>> = (0..mesh.triangles.len())
            .map(|i| {
                let [a, b, c] = mesh.triangle(i);
                Point3::from((a.coords + b.coords + c.coords) / 3.0)
            })
            .collect();
        let mut order: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * order.len().max(1));
        if order.is_empty() {
            nodes.push(Node {
                lo: Point3::origin(),
                hi: Point3::origin(),
                a: 0,
                n: 0,
            });
        } else {
            build(&mesh, &cents, &mut order, 0, &mut nodes);
        }
        Self { mesh, order, nodes }
    }

    /// The mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Nearest hit `t > 0` along `o + t·d`.
    pub fn ray(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
        if self.mesh.triangles.is_empty() {
            return None;
        }
        let inv = d.map(|v| 1.0 / v);
        let mut best = f64::INFINITY;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let ni = stack[sp];
            let node = self.nodes[ni as usize];
            if !slab(&node.lo, &node.hi, o, &inv, best) {
                continue;
            }
            if node.n > 0 {
                for k in node.a..node.a + node.n {
                    let [p0, p1, p2] = self.mesh.triangle(self.order[k as usize] as usize);
                    if let Some(t) = moller_trumbore(o, d, &p0, &p1, &p2) {
                        best = best.min(t);
                    }
                }
            } else if sp + 2 <= stack.len() {
                // pre-order layout: the left child follows its parent
                stack[sp] = ni + 1;
                stack[sp + 1] = node.a;
                sp += 2;
            }
        }
        best.is_finite().then_some(best)
    }
}

fn build(
    mesh: &TriMesh,
    cents: &[Point3<f64>],
    order: &mut [u32],
    start: u32,
    nodes: &mut Vec<Node>,
) -> u32 {
    let (mut lo, mut hi) = (
        Point3::from(Vector3::repeat(f64::MAX)),
        Point3::from(Vector3::repeat(f64::MIN)),
    );
    let (mut clo, mut chi) = (lo, hi);
    for &t in order.iter() {
        for p in mesh.triangle(t as usize) {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        clo = clo.inf(&cents[t as usize]);
        chi = chi.sup(&cents[t as usize]);
    }
    let me = nodes.len() as u32;
    nodes.push(Node {
        lo,
        hi,
        a: start,
        n: order.len() as u32,
    });
    if order.len() <= 4 {
        return me;
    }
    let ext = chi - clo;
    let axis = ext.imax();
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |a, b| {
        cents[*a as usize][axis].total_cmp(&cents[*b as usize][axis])
    });
    let (l, r) = order.split_at_mut(mid);
    build(mesh, cents, l, start, nodes);
    let right = build(mesh, cents, r, start + mid as u32, nodes);
    nodes[me as usize].a = right;
    nodes[me as usize].n = 0;
    me
}

#[inline]
fn slab(
    lo: &Point3<f64>,
    hi: &Point3<f64>,
    o: &Point3<f64>,
    inv: &Vector3<f64>,
    tmax: f64,
) -> bool {
    let mut t0 = 0.0f64;
    let mut t1 = tmax;
    for k in 0..3 {
        let a = (lo[k] - o[k]) * inv[k];
        let b = (hi[k] - o[k]) * inv[k];
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        // NaN (0·∞) keeps the bound: max/min ignore NaN
        t0 = t0.max(a);
        t1 = t1.min(b);
    }
    t0 <= t1
}

/// Möller–Trumbore ray–triangle intersection, `t > 0`.
#[inline]
fn moller_trumbore(
    o: &Point3<f64>,
    d: &Vector3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> Option<f64> {
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-18 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(&p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(&q) * inv;
    (t > 1e-12).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(eye: Point3<f64>) -> VirtualCamera {
        VirtualCamera {
            noise: None,
            ..VirtualCamera::kinect(
                look_at(eye, Point3::new(0.0, 0.0, 0.05), Vector3::z()).unwrap(),
            )
        }
    }

    #[test]
    fn look_at_points_optical_axis_at_target() {
        let p = look_at(Point3::new(1.0, 0.0, 1.0), Point3::origin(), Vector3::z()).unwrap();
        let z = p.rotation * Vector3::z();
        assert!((z - Vector3::new(-1.0, 0.0, -1.0).normalize()).norm() < 1e-12);
        // image y (down) points downward in the world
        assert!((p.rotation * Vector3::y()).z < 0.0);
    }

    #[test]
    fn superquadric_render_lies_on_visible_surface() {
        for eps in [[0.1, 0.1], [1.0, 1.0], [1.9, 0.5]] {
            let sq = Superquadric::new(
                Isometry3::translation(0.0, 0.0, 0.05),
                Vector3::new(0.04, 0.03, 0.05),
                eps,
            )
            .unwrap();
            let c = cam(Point3::new(0.5, 0.3, 0.5));
            let mut scene = Scene::new();
            scene.add_superquadric(sq);
            let pts = c.render(&scene, 1);
            assert!(pts.len() > 1000, "{}", pts.len());
            for p in &pts {
                assert!(sq.radial_distance(p).abs() < 1e-7, "{eps:?}");
                // first hit: the way back to the camera stays outside
                let eye = c.position();
                for k in 1..50 {
                    let x = p + (eye - p) * (k as f64 / 50.0);
                    assert!(sq.inside_outside(&x) > 1.0);
                }
            }
        }
    }

    #[test]
    fn mesh_and_superquadric_renders_agree() {
        let sq = Superquadric::new(
            Isometry3::translation(0.0, 0.0, 0.05),
            Vector3::new(0.04, 0.03, 0.05),
            [0.8, 1.0],
        )
        .unwrap();
        let c = cam(Point3::new(0.4, -0.5, 0.6));
        let mut a = Scene::new();
        a.add_superquadric(sq);
        let mut b = Scene::new();
        b.add_mesh(sq.mesh(96));
        let pa = c.render(&a, 0);
        let pb = c.render(&b, 0);
        assert!((pa.len() as f64 - pb.len() as f64).abs() < 0.03 * pa.len() as f64);
        assert!(crate::chamfer_distance(&pa, &pb) < 5e-4);
    }

    #[test]
    fn table_occlusion_and_noise() {
        let sq = Superquadric::new(
            Isometry3::translation(0.0, 0.0, 0.05),
            Vector3::new(0.04, 0.03, 0.05),
            [0.5, 0.5],
        )
        .unwrap();
        let table = TableTop {
            plane: Plane {
                normal: Vector3::z_axis(),
                offset: 0.0,
            },
            center: Point3::origin(),
            half_extent: 0.2,
        };
        let mut s = Scene::new();
        s.add_superquadric(sq).add_table(table);
        let mut c = cam(Point3::new(0.0, -0.7, 0.6));
        let clean = c.render(&s, 0);
        assert!(clean
            .iter()
            .all(|p| p.z > -1e-9 && (p.z.abs() < 1e-9 || sq.radial_distance(p).abs() < 1e-6)));
        // every table point sees the camera: no segment to the eye enters the object
        let eye = c.position();
        let mut hidden_checked = 0;
        for p in clean.iter().filter(|p| p.z.abs() < 1e-9) {
            for k in 1..200 {
                let x = p + (eye - p) * (k as f64 / 200.0);
                assert!(sq.inside_outside(&x) > 1.0, "table point {p:?} is occluded");
            }
            hidden_checked += 1;
        }
        assert!(hidden_checked > 1000);
        c.noise = Some(NoiseModel::kinect());
        let noisy = c.render(&s, 5);
        let table_z: Vec<f64> = noisy
            .iter()
            .filter(|p| p.x.abs() > 0.08 || p.y > 0.08)
            .map(|p| p.z)
            .collect();
        let rms = (table_z.iter().map(|z| z * z).sum::<f64>() / table_z.len() as f64).sqrt();
        // σ ≈ 1.2 mm + 1.9 mm·(0.9 − 0.4)² ≈ 1.7 mm along rays inclined ~45°: ~1.2 mm in z
        assert!(rms > 0.0007 && rms < 0.0025, "{rms}");
        let org = c.render_organized(&s, 5);
        assert_eq!(org.len(), 640 * 480);
        assert!(org.iter().filter(|p| p.x.is_nan()).count() > 100_000);
    }
}
