//! The superquadric: implicit function, radial distance, explicit surface, volume.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use crate::error::{invalid, Result};

/// Smallest shape exponent accepted by [`Superquadric::new`] and used by the fit.
pub const EPS_MIN: f64 = 0.1;
/// Largest shape exponent used by the fit (issue 3: ε ∈ [0.1, 1.9]).
pub const EPS_MAX: f64 = 1.9;
/// Largest shape exponent accepted by [`Superquadric::new`]: 2.0, the convexity limit.
pub const EPS_MAX_VALID: f64 = 2.0;

/// A superquadric (superellipsoid) in a rigid pose.
///
/// In its object frame the surface is
/// `F(x) = ((|x/a|^(2/ε2) + |y/b|^(2/ε2))^(ε2/ε1) + |z/c|^(2/ε1)) = 1`;
/// `pose` maps object-frame coordinates to the cloud/world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Superquadric {
    /// Object frame → cloud/world frame.
    pub pose: Isometry3<f64>,
    /// Semi-axes `a, b, c` along the object frame's x, y, z, in metres.
    pub scale: Vector3<f64>,
    /// `[ε1, ε2]`: ε1 shapes the north–south (z) profile, ε2 the east–west (xy) one.
    pub epsilon: [f64; 2],
}

/// Signed power `sign(x)·|x|^e`.
#[inline]
pub(crate) fn spow(x: f64, e: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x.signum() * x.abs().powf(e)
    }
}

/// `ln a + ln b` by log-sum-exp `ln(e^a + e^b)`, with the shares `e^a/(e^a+e^b)` and
/// `e^b/(e^a+e^b)`: one `exp` and one `ln` where the textbook form takes three.
#[inline(always)]
fn lse2(a: f64, b: f64) -> (f64, f64, f64) {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    let t = (lo - hi).exp();
    let inv = 1.0 / (1.0 + t);
    // ln(1 + t) with t ∈ (0, 1]: `ln` is exact enough here and far cheaper than `ln_1p`
    let l = hi + (1.0 + t).ln();
    if a >= b {
        (l, inv, t * inv)
    } else {
        (l, t * inv, inv)
    }
}

/// `ln F` of an object-frame point with the intermediate terms its derivatives need.
///
/// `F = (u + v)^(ε2/ε1) + w` with `u = |x/a|^(2/ε2)`, … is evaluated in log space so
/// that thin exponents (ε = 0.1 raises to the 20th power) neither overflow nor
/// underflow; eight transcendental calls in all, the cost that dominates the fit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LnF {
    /// `ln F`.
    pub lf: f64,
    /// `ln |x/a|`, `ln |y/b|` (floored).
    pub lx: f64,
    pub ly: f64,
    /// `ln(u + v)`.
    pub ls: f64,
    /// `ε2/ε1 · ln(u + v)` and `ln w`.
    pub lg: f64,
    pub lw: f64,
    /// `u/(u+v)`, `v/(u+v)`.
    pub su: f64,
    pub sv: f64,
    /// `(u+v)^(ε2/ε1)/F`, `w/F`.
    pub wg: f64,
    pub ww: f64,
    /// `|x/a|`, `|y/b|`, `|z/c|`, floored at the `tiny` given.
    pub ax: f64,
    pub ay: f64,
    pub az: f64,
}

impl LnF {
    #[inline(always)]
    pub(crate) fn new(q: &Vector3<f64>, inv_s: &Vector3<f64>, e1: f64, e2: f64, tiny: f64) -> Self {
        let ax = (q.x.abs() * inv_s.x).max(tiny);
        let ay = (q.y.abs() * inv_s.y).max(tiny);
        let az = (q.z.abs() * inv_s.z).max(tiny);
        Self::from_logs([ax, ay, az], [ax.ln(), ay.ln(), az.ln()], e1, e2)
    }

    /// [`LnF::new`] from `|x/a|, |y/b|, |z/c|` (floored) and their logarithms, for
    /// fixed directions whose logarithms are computed once.
    #[inline(always)]
    pub(crate) fn from_logs(a: [f64; 3], l: [f64; 3], e1: f64, e2: f64) -> Self {
        let [ax, ay, az] = a;
        let [lx, ly, lz] = l;
        let k2 = 2.0 / e2;
        let (ls, su, sv) = lse2(k2 * lx, k2 * ly);
        let lg = e2 / e1 * ls;
        let lw = 2.0 / e1 * lz;
        let (lf, wg, ww) = lse2(lg, lw);
        Self {
            lf,
            lx,
            ly,
            ls,
            lg,
            lw,
            su,
            sv,
            wg,
            ww,
            ax,
            ay,
            az,
        }
    }
}

impl Superquadric {
    /// A validated superquadric.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] if any value is non-finite, a semi-axis is not
    /// positive, or an exponent lies outside `[EPS_MIN, EPS_MAX_VALID]` = `[0.1, 2.0]`
    /// (exponents up to 2 keep the shape convex; the fit itself stays in `[0.1, 1.9]`).
    ///
    /// # Example
    /// ```
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// use sq_fit::Superquadric;
    /// let sq = Superquadric::new(Isometry3::identity(), Vector3::new(0.05, 0.03, 0.1), [0.5, 1.0])?;
    /// assert!((sq.inside_outside(&Point3::new(0.05, 0.0, 0.0)) - 1.0).abs() < 1e-12);
    /// # Ok::<(), sq_fit::Error>(())
    /// ```
    pub fn new(pose: Isometry3<f64>, scale: Vector3<f64>, epsilon: [f64; 2]) -> Result<Self> {
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        if !(t.iter().all(|v| v.is_finite()) && q.iter().all(|v| v.is_finite())) {
            return Err(invalid("pose", "non-finite pose"));
        }
        if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(invalid(
                "scale",
                format!("semi-axes must be finite and > 0, got {scale:?}"),
            ));
        }
        if !epsilon
            .iter()
            .all(|e| e.is_finite() && (EPS_MIN..=EPS_MAX_VALID).contains(e))
        {
            return Err(invalid(
                "epsilon",
                format!("exponents must lie in [{EPS_MIN}, {EPS_MAX_VALID}], got {epsilon:?}"),
            ));
        }
        Ok(Self {
            pose,
            scale,
            epsilon,
        })
    }

    /// World point → object frame.
    #[inline]
    pub fn to_local(&self, p: &Point3<f64>) -> Point3<f64> {
        self.pose.inverse_transform_point(p)
    }

    /// Inside–outside function of an object-frame point (`< 1` inside, `1` on, `> 1` outside).
    #[inline]
    pub fn inside_outside_local(&self, q: &Point3<f64>) -> f64 {
        let [e1, e2] = self.epsilon;
        let u = (q.x / self.scale.x).abs().powf(2.0 / e2);
        let v = (q.y / self.scale.y).abs().powf(2.0 / e2);
        let w = (q.z / self.scale.z).abs().powf(2.0 / e1);
        (u + v).powf(e2 / e1) + w
    }

    /// Gradient of `ln F` at an object-frame point (parallel to the outward normal
    /// there); computed in log space, so it is finite far from and close to the centre.
    pub fn grad_ln_inside_outside_local(&self, q: &Point3<f64>) -> Vector3<f64> {
        let [e1, e2] = self.epsilon;
        let l = LnF::new(&q.coords, &self.scale.map(|v| 1.0 / v), e1, e2, 1e-12);
        let k1 = 2.0 / e1;
        let sg = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
        Vector3::new(
            l.wg * l.su * k1 / (l.ax * self.scale.x) * sg(q.x),
            l.wg * l.sv * k1 / (l.ay * self.scale.y) * sg(q.y),
            l.ww * k1 / (l.az * self.scale.z) * sg(q.z),
        )
    }

    /// Outward unit normal at an object-frame point, from the analytic gradient of
    /// `F` ([`Self::grad_ln_inside_outside_local`], which is parallel to it); on
    /// the surface it is the surface normal, off it the normal of the level set
    /// `F = F(q)` through `q`. The centre itself, where the gradient vanishes, gives `+z`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// use sq_fit::Superquadric;
    /// let ball = Superquadric::new(Isometry3::identity(), Vector3::repeat(0.04), [1.0, 1.0])?;
    /// let n = ball.local_normal_at(&Point3::new(0.0, 0.04, 0.0));
    /// assert!((n.into_inner() - Vector3::y()).norm() < 1e-9);
    /// # Ok::<(), sq_fit::Error>(())
    /// ```
    pub fn local_normal_at(&self, q: &Point3<f64>) -> Unit<Vector3<f64>> {
        if q.coords == Vector3::zeros() {
            return Vector3::z_axis();
        }
        Unit::try_new(self.grad_ln_inside_outside_local(q), 1e-300).unwrap_or(Vector3::z_axis())
    }

    /// Where the ray from the centre through the object-frame point `u ⊙ scale`
    /// meets the surface, and the outward normal direction there (unnormalised),
    /// given `ln max(|uᵢ|, 1e-12)`: the direction's part of `ln F` does not depend
    /// on the shape, so a fixed set of directions takes its logarithms once.
    ///
    /// One log-space evaluation serves both: `F(λx) = λ^(2/ε1)·F(x)`, so the
    /// surface point is `d·F(d)^(−ε1/2)` and `∇ln F` along the ray only shrinks.
    #[inline]
    pub(crate) fn unit_ray_point_and_normal(
        &self,
        u: &Vector3<f64>,
        ln_u: &[f64; 3],
    ) -> (Point3<f64>, Vector3<f64>) {
        let [e1, e2] = self.epsilon;
        let a = [
            u.x.abs().max(1e-12),
            u.y.abs().max(1e-12),
            u.z.abs().max(1e-12),
        ];
        let l = LnF::from_logs(a, *ln_u, e1, e2);
        let k1 = 2.0 / e1;
        let sg = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
        let n = Vector3::new(
            l.wg * l.su * k1 / (l.ax * self.scale.x) * sg(u.x),
            l.wg * l.sv * k1 / (l.ay * self.scale.y) * sg(u.y),
            l.ww * k1 / (l.az * self.scale.z) * sg(u.z),
        );
        let d = u.component_mul(&self.scale);
        (Point3::from(d * (-0.5 * e1 * l.lf).exp()), n)
    }

    /// Inside–outside function `F` of a world point: 1 on the surface, < 1 inside.
    pub fn inside_outside(&self, p: &Point3<f64>) -> f64 {
        self.inside_outside_local(&self.to_local(p))
    }

    /// Signed radial distance of a world point, in metres (> 0 outside).
    ///
    /// The distance along the ray from the centre through `p` to the surface,
    /// `|p|·(1 − F^(−ε1/2))`: it equals the Euclidean distance on spheres and
    /// approximates it elsewhere (Jaklič, Leonardis & Solina).
    pub fn radial_distance(&self, p: &Point3<f64>) -> f64 {
        let q = self.to_local(p);
        let r = q.coords.norm();
        if r == 0.0 {
            return -self.scale.min();
        }
        let [e1, e2] = self.epsilon;
        let l = LnF::new(&q.coords, &self.scale.map(|v| 1.0 / v), e1, e2, 1e-300);
        r * (1.0 - (-0.5 * e1 * l.lf).exp())
    }

    /// Object-frame surface point at latitude `eta` ∈ [−π/2, π/2] and longitude `omega`.
    #[inline]
    pub fn local_point(&self, eta: f64, omega: f64) -> Point3<f64> {
        self.local_point_cs((eta.cos(), eta.sin()), (omega.cos(), omega.sin()))
    }

    /// [`Self::local_point`] from `(cos η, sin η)` and `(cos ω, sin ω)` (exact near
    /// the corners of small-ε shapes, where the angles themselves lose precision).
    #[inline]
    pub fn local_point_cs(&self, eta: (f64, f64), omega: (f64, f64)) -> Point3<f64> {
        let [e1, e2] = self.epsilon;
        let ce = spow(eta.0, e1);
        Point3::new(
            self.scale.x * ce * spow(omega.0, e2),
            self.scale.y * ce * spow(omega.1, e2),
            self.scale.z * spow(eta.1, e1),
        )
    }

    /// Object-frame outward unit normal at `(eta, omega)`.
    #[inline]
    pub fn local_normal(&self, eta: f64, omega: f64) -> Unit<Vector3<f64>> {
        self.local_normal_cs((eta.cos(), eta.sin()), (omega.cos(), omega.sin()))
    }

    /// [`Self::local_normal`] from cosine/sine pairs.
    #[inline]
    pub fn local_normal_cs(&self, eta: (f64, f64), omega: (f64, f64)) -> Unit<Vector3<f64>> {
        let [e1, e2] = self.epsilon;
        let ce = spow(eta.0, 2.0 - e1);
        let n = Vector3::new(
            ce * spow(omega.0, 2.0 - e2) / self.scale.x,
            ce * spow(omega.1, 2.0 - e2) / self.scale.y,
            spow(eta.1, 2.0 - e1) / self.scale.z,
        );
        Unit::try_new(n, 1e-300).unwrap_or(Vector3::z_axis())
    }

    /// Object-frame surface point where the outward normal is `m` (the support point of
    /// direction `m`, exact because the shape is convex). `m` must be non-zero.
    pub fn local_support_point(&self, m: &Vector3<f64>) -> Point3<f64> {
        let [e1, e2] = self.epsilon;
        let (a, b, c) = (self.scale.x, self.scale.y, self.scale.z);
        // normal ∝ (C cos^(2-e2)ω / a, C sin^(2-e2)ω / b, sin^(2-e1)η / c)
        let p2 = 1.0 / (2.0 - e2).max(1e-9);
        let ax = (m.x * a).abs();
        let by = (m.y * b).abs();
        let omega = by.powf(p2).atan2(ax.powf(p2));
        // |(ax, by)| in the matching superellipse norm gives C·cos^(2-e1)η
        let rho = (ax.powf(2.0 * p2) + by.powf(2.0 * p2)).powf(0.5 / p2);
        let p1 = 1.0 / (2.0 - e1).max(1e-9);
        let cz = (m.z * c).abs();
        let eta = cz.powf(p1).atan2(rho.powf(p1));
        let local = self.local_point(eta, omega);
        Point3::new(
            local.x.abs() * m.x.signum(),
            local.y.abs() * m.y.signum(),
            local.z.abs() * m.z.signum(),
        )
    }

    /// Support value `max_{x ∈ SQ} n·x` of a world direction (world frame, `n` unit).
    pub fn support(&self, n: &Unit<Vector3<f64>>) -> f64 {
        let m = self.pose.rotation.inverse_transform_vector(n);
        let q = self.local_support_point(&m);
        n.dot(&(self.pose * q).coords)
    }

    /// Radius of a sphere about the centre that contains the shape.
    pub fn bounding_radius(&self) -> f64 {
        // |x| ≤ max over the box [-a,a]×[-b,b]×[-c,c]; ε ≤ 2 shapes lie inside that box.
        self.scale.norm()
    }

    /// Enclosed volume, `2abc·ε1ε2·B(ε1/2 + 1, ε1)·B(ε2/2, ε2/2)` (Jaklič et al. 2000).
    pub fn volume(&self) -> f64 {
        let [e1, e2] = self.epsilon;
        2.0 * self.scale.x
            * self.scale.y
            * self.scale.z
            * e1
            * e2
            * beta(e1 / 2.0 + 1.0, e1)
            * beta(e2 / 2.0, e2 / 2.0)
    }

    /// The world-frame centre.
    pub fn center(&self) -> Point3<f64> {
        Point3::from(self.pose.translation.vector)
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; |error| < 1e-13).
pub(crate) fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // reflection
        (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x)
    } else {
        let x = x - 1.0;
        let mut s = C[0];
        for (i, c) in C.iter().enumerate().skip(1) {
            s += c / (x + i as f64);
        }
        let t = x + G + 0.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
    }
}

/// Euler beta function.
pub(crate) fn beta(x: f64, y: f64) -> f64 {
    (ln_gamma(x) + ln_gamma(y) - ln_gamma(x + y)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn sq(eps: [f64; 2]) -> Superquadric {
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1),
        );
        Superquadric::new(pose, Vector3::new(0.05, 0.03, 0.08), eps).unwrap()
    }

    #[test]
    fn gamma_matches_known_values() {
        assert!((ln_gamma(1.0)).abs() < 1e-12);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn surface_points_have_f_one_and_zero_radial_distance() {
        for e1 in [0.1, 0.5, 1.0, 1.5, 1.9] {
            for e2 in [0.1, 0.7, 1.0, 1.9] {
                let s = sq([e1, e2]);
                for i in 0..20 {
                    let eta = -1.5 + 0.15 * i as f64;
                    let om = -3.0 + 0.31 * i as f64;
                    let p = s.pose * s.local_point(eta, om);
                    assert!((s.inside_outside(&p) - 1.0).abs() < 1e-8, "{e1} {e2}");
                    assert!(s.radial_distance(&p).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn radial_distance_is_euclidean_on_a_sphere() {
        let s = Superquadric::new(Isometry3::identity(), Vector3::repeat(0.1), [1.0, 1.0]).unwrap();
        assert!((s.radial_distance(&Point3::new(0.3, 0.0, 0.0)) - 0.2).abs() < 1e-12);
        assert!((s.radial_distance(&Point3::new(0.0, 0.05, 0.0)) + 0.05).abs() < 1e-12);
    }

    #[test]
    fn volume_matches_closed_forms_and_monte_carlo() {
        let sphere = Superquadric::new(
            Isometry3::identity(),
            Vector3::new(1.0, 2.0, 3.0),
            [1.0, 1.0],
        )
        .unwrap();
        assert!((sphere.volume() - 4.0 / 3.0 * std::f64::consts::PI * 6.0).abs() < 1e-9);
        // Monte Carlo over the box for a few shapes.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for eps in [[0.2, 0.3], [1.5, 0.6], [1.9, 1.9]] {
            let s =
                Superquadric::new(Isometry3::identity(), Vector3::new(1.0, 0.5, 2.0), eps).unwrap();
            let n = 200_000;
            let inside = (0..n)
                .filter(|_| {
                    let p = Point3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-2.0..2.0),
                    );
                    s.inside_outside(&p) <= 1.0
                })
                .count();
            let mc = 8.0 * inside as f64 / n as f64;
            assert!((mc - s.volume()).abs() / s.volume() < 0.01, "{eps:?}");
        }
    }

    #[test]
    fn support_point_maximises_direction() {
        for eps in [[0.1, 0.1], [0.5, 1.2], [1.0, 1.0], [1.9, 0.3]] {
            let s = sq(eps);
            for k in 0..10 {
                let dir = Unit::new_normalize(Vector3::new(
                    (k as f64 * 1.3).sin(),
                    (k as f64 * 0.7).cos(),
                    0.4 - 0.1 * k as f64,
                ));
                let h = s.support(&dir);
                let mut best = f64::MIN;
                for i in 0..=200 {
                    for j in 0..400 {
                        let eta =
                            -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 200.0;
                        let om = std::f64::consts::TAU * j as f64 / 400.0;
                        best = best.max(dir.dot(&(s.pose * s.local_point(eta, om)).coords));
                    }
                }
                assert!(h >= best - 1e-9, "{eps:?}: {h} < {best}");
                assert!(h - best < 2e-3 * s.scale.max(), "{eps:?}: {h} vs {best}");
            }
        }
    }

    #[test]
    fn new_rejects_bad_parameters() {
        let id = Isometry3::identity();
        assert!(Superquadric::new(id, Vector3::new(0.0, 1.0, 1.0), [1.0, 1.0]).is_err());
        assert!(Superquadric::new(id, Vector3::new(1.0, f64::NAN, 1.0), [1.0, 1.0]).is_err());
        assert!(Superquadric::new(id, Vector3::repeat(1.0), [0.05, 1.0]).is_err());
        assert!(Superquadric::new(id, Vector3::repeat(1.0), [1.0, 2.5]).is_err());
        assert!(Superquadric::new(id, Vector3::repeat(1.0), [2.0, 0.1]).is_ok());
    }
}
