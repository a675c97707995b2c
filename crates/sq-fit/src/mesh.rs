//! Triangle meshes: superquadric tessellation, convex-hull points, STL loading.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::error::{Error, Result};
use crate::superquadric::Superquadric;

/// An indexed triangle mesh (world frame unless said otherwise).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// `n` points drawn uniformly over the mesh's area (seeded): the complete,
    /// noise-free surface, as no single view sees it.
    pub fn sample_surface(&self, n: usize, seed: u64) -> Vec<Point3<f64>> {
        use rand::{Rng, SeedableRng};
        let tris: Vec<[Point3<f64>; 3]> = (0..self.triangles.len())
            .map(|i| self.triangle(i))
            .collect();
        if tris.is_empty() {
            return Vec::new();
        }
        let mut cum = Vec::with_capacity(tris.len());
        let mut acc = 0.0;
        for t in &tris {
            acc += 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm();
            cum.push(acc);
        }
        if acc <= 0.0 {
            return Vec::new();
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let u = rng.random_range(0.0..acc);
                let i = cum.partition_point(|c| *c < u).min(tris.len() - 1);
                let (mut s, mut t): (f64, f64) = (rng.random(), rng.random());
                if s + t > 1.0 {
                    (s, t) = (1.0 - s, 1.0 - t);
                }
                let [a, b, c] = tris[i];
                a + (b - a) * s + (c - a) * t
            })
            .collect()
    }

    /// Reads a binary or ASCII STL, merging duplicate vertices.
    ///
    /// # Errors
    /// [`Error::Io`] if the data is not a readable STL.
    pub fn from_stl<R: std::io::Read + std::io::Seek>(reader: &mut R) -> Result<Self> {
        let m = stl_io::read_stl(reader).map_err(|e| Error::Io(e.to_string()))?;
        let vertices = m
            .vertices
            .iter()
            .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
            .collect();
        let triangles = m
            .faces
            .iter()
            .map(|f| {
                [
                    f.vertices[0] as u32,
                    f.vertices[1] as u32,
                    f.vertices[2] as u32,
                ]
            })
            .collect();
        Ok(Self {
            vertices,
            triangles,
        })
    }

    /// Loads an STL file.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be opened or parsed.
    pub fn load_stl(path: impl AsRef<Path>) -> Result<Self> {
        let f = std::fs::File::open(path.as_ref())
            .map_err(|e| Error::Io(format!("{}: {e}", path.as_ref().display())))?;
        Self::from_stl(&mut std::io::BufReader::new(f))
    }

    /// The mesh moved by `iso`.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Self {
        Self {
            vertices: self.vertices.iter().map(|v| iso * v).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Corners of triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Point3<f64>; 3] {
        let t = self.triangles[i];
        [
            self.vertices[t[0] as usize],
            self.vertices[t[1] as usize],
            self.vertices[t[2] as usize],
        ]
    }

    /// Enclosed volume by the divergence theorem (exact for closed, consistently
    /// oriented meshes).
    pub fn volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|i| {
                let [a, b, c] = self.triangle(i);
                a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
            })
            .sum()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|i| {
                let [a, b, c] = self.triangle(i);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }

    /// Points spread over the surface with about `spacing` between them (area-weighted
    /// deterministic sampling: every triangle gets `⌈area/spacing²⌉` barycentric points).
    pub fn surface_points(&self, spacing: f64) -> Vec<Point3<f64>> {
        let mut out = Vec::new();
        let s2 = spacing * spacing;
        for i in 0..self.triangles.len() {
            let [a, b, c] = self.triangle(i);
            let area = 0.5 * (b - a).cross(&(c - a)).norm();
            // k subdivisions per edge give k² sub-triangles
            let k = ((area / s2 * 2.0).sqrt().ceil() as usize).max(1);
            for u in 0..k {
                for v in 0..(k - u) {
                    // centroid of the sub-triangle (u, v)
                    let (fu, fv) = (
                        (u as f64 + 1.0 / 3.0) / k as f64,
                        (v as f64 + 1.0 / 3.0) / k as f64,
                    );
                    out.push(a + (b - a) * fu + (c - a) * fv);
                }
            }
        }
        out
    }

    /// Axis-aligned bounds `(min, max)`, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = *self.vertices.first()?;
        Some(
            self.vertices
                .iter()
                .fold((first, first), |(lo, hi), v| (lo.inf(v), hi.sup(v))),
        )
    }
}

impl Superquadric {
    /// World-frame closed triangle mesh: an (affinely scaled) UV sphere with
    /// `resolution` latitude bands and `2·resolution` longitudes, projected radially
    /// onto the surface. `resolution` is clamped to at least 3.
    pub fn mesh(&self, resolution: usize) -> TriMesh {
        let n = resolution.max(3);
        let m = 2 * n;
        let mut vertices = Vec::with_capacity(2 + (n - 1) * m);
        let project = |d: Vector3<f64>| -> Point3<f64> {
            let d = d.component_mul(&self.scale);
            let f = self.inside_outside_local(&Point3::from(d));
            self.pose * Point3::from(d * f.powf(-self.epsilon[0] / 2.0))
        };
        vertices.push(project(Vector3::z()));
        for i in 1..n {
            let th = PI * i as f64 / n as f64;
            for j in 0..m {
                let ph = 2.0 * PI * j as f64 / m as f64;
                vertices.push(project(Vector3::new(
                    th.sin() * ph.cos(),
                    th.sin() * ph.sin(),
                    th.cos(),
                )));
            }
        }
        vertices.push(project(-Vector3::z()));
        let south = (vertices.len() - 1) as u32;
        let idx = |i: usize, j: usize| (1 + (i - 1) * m + (j % m)) as u32;
        let mut triangles = Vec::with_capacity(2 * m * (n - 1));
        for j in 0..m {
            triangles.push([0, idx(1, j), idx(1, j + 1)]);
        }
        for i in 1..n - 1 {
            for j in 0..m {
                let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1));
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        for j in 0..m {
            triangles.push([south, idx(n - 1, j + 1), idx(n - 1, j)]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// World-frame points on the surface whose convex hull approximates the shape
    /// from inside (superquadrics with ε ≤ 2 are convex): the vertices of
    /// [`Self::mesh`] at `resolution`.
    pub fn hull_points(&self, resolution: usize) -> Vec<Point3<f64>> {
        self.mesh(resolution).vertices
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn mesh_is_closed_outward_and_volume_converges() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.2, 0.0, 0.1),
            UnitQuaternion::from_euler_angles(0.1, 0.5, 0.9),
        );
        for eps in [[0.3, 0.3], [1.0, 1.0], [1.5, 0.5], [1.9, 1.9]] {
            let s = Superquadric::new(pose, Vector3::new(0.05, 0.02, 0.08), eps).unwrap();
            let m = s.mesh(64);
            // every edge shared by exactly two triangles, in opposite directions
            let mut edges = std::collections::HashMap::new();
            for t in &m.triangles {
                for k in 0..3 {
                    *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &c) in &edges {
                assert_eq!(c, 1);
                assert_eq!(edges.get(&(b, a)), Some(&1));
            }
            let v = m.volume();
            assert!(v > 0.0, "outward orientation");
            assert!(
                (v - s.volume()).abs() / s.volume() < 0.03,
                "{eps:?}: {v} vs {}",
                s.volume()
            );
            for p in &m.vertices {
                assert!(s.radial_distance(p).abs() < 1e-9);
            }
        }
    }
}
