//! Seeded synthetic cases for studies and tests: a random superquadric resting on a
//! table (upright or on its side), seen once by a Kinect-like camera, with outliers.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};

use crate::camera::{look_at, NoiseModel, Scene, TableTop, VirtualCamera};
use crate::plane::Plane;
use crate::superquadric::Superquadric;

/// How cases are drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOptions {
    /// Semi-axis range (m).
    pub size: [f64; 2],
    /// Exponent range.
    pub epsilon: [f64; 2],
    /// Camera distance range (m).
    pub distance: [f64; 2],
    /// Camera elevation range (degrees above the table).
    pub elevation_deg: [f64; 2],
    /// Share of uniformly scattered outliers added.
    pub outliers: f64,
    /// Every `table_every`-th case has the table in the cloud (0: never).
    pub table_every: usize,
    /// Probability that the object lies on its side.
    pub side_probability: f64,
    /// Depth noise (`None`: exact).
    pub noise: Option<NoiseModel>,
}

impl Default for CaseOptions {
    fn default() -> Self {
        Self {
            size: [0.02, 0.10],
            epsilon: [0.1, 1.9],
            distance: [0.6, 1.2],
            elevation_deg: [25.0, 65.0],
            outliers: 0.02,
            table_every: 4,
            side_probability: 0.3,
            noise: Some(NoiseModel::kinect()),
        }
    }
}

impl CaseOptions {
    /// Case `i` of stream `seed` of the views without a table (issue 18's
    /// hidden depth): no table in any cloud, and an outlier share drawn
    /// (seeded by `seed` and `i`) from 1–3 %.
    pub fn no_table(i: usize, seed: u64) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7ab1e ^ ((i as u64) << 20));
        Self {
            table_every: 0,
            outliers: rng.random_range(0.01..0.03),
            ..Self::default()
        }
    }
}

/// One synthetic view.
#[derive(Debug, Clone)]
pub struct Case {
    /// The true shape (resting on the plane z = 0 of the world frame).
    pub truth: Superquadric,
    /// The camera.
    pub camera: VirtualCamera,
    /// The rendered cloud (world frame) with outliers.
    pub points: Vec<Point3<f64>>,
    /// The table plane z = 0 (up = +z), whether or not it is in the cloud.
    pub table: Plane,
    /// Whether the table was rendered into the cloud.
    pub table_in_cloud: bool,
}

/// Draws case number `index` of the stream `seed`.
pub fn make_case(index: usize, seed: u64, opts: &CaseOptions) -> Case {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
        seed ^ (index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
    );
    let mut r = |lo: f64, hi: f64| {
        if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        }
    };
    let scale = Vector3::new(
        r(opts.size[0], opts.size[1]),
        r(opts.size[0], opts.size[1]),
        r(opts.size[0], opts.size[1]),
    );
    let eps = [
        r(opts.epsilon[0], opts.epsilon[1]),
        r(opts.epsilon[0], opts.epsilon[1]),
    ];
    let yaw = r(0.0, std::f64::consts::TAU);
    let side = r(0.0, 1.0) < opts.side_probability;
    let tilt = if side {
        if r(0.0, 1.0) < 0.5 {
            UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0)
        } else {
            UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0)
        }
    } else {
        UnitQuaternion::identity()
    };
    let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw) * tilt;
    let mut truth = Superquadric {
        pose: Isometry3::from_parts(Translation3::identity(), rot),
        scale,
        epsilon: eps,
    };
    let bottom = -truth.support(&-Vector3::z_axis());
    let center = Point3::new(r(-0.05, 0.05), r(-0.05, 0.05), -bottom);
    truth.pose.translation = Translation3::from(center.coords);
    let dist = r(opts.distance[0], opts.distance[1]);
    let el = r(opts.elevation_deg[0], opts.elevation_deg[1]).to_radians();
    let az = r(0.0, std::f64::consts::TAU);
    let eye = center + Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * dist;
    let pose = look_at(eye, center, Vector3::z()).unwrap_or_else(|_| Isometry3::identity());
    let camera = VirtualCamera {
        noise: opts.noise,
        ..VirtualCamera::kinect(pose)
    };
    let table = Plane {
        normal: Vector3::z_axis(),
        offset: 0.0,
    };
    let table_in_cloud = opts.table_every > 0 && index % opts.table_every == 0;
    let mut scene = Scene::new();
    scene.add_superquadric(truth);
    if table_in_cloud {
        scene.add_table(TableTop {
            plane: table,
            center: Point3::new(center.x, center.y, 0.0),
            half_extent: 0.15 + 2.0 * scale.max(),
        });
    }
    let mut points = camera.render(&scene, seed ^ index as u64);
    // outliers: uniform in the object's bounding box grown by 5 cm
    let n_out = (opts.outliers * points.len() as f64).round() as usize;
    let rad = truth.bounding_radius() + 0.05;
    for _ in 0..n_out {
        points.push(center + Vector3::new(r(-rad, rad), r(-rad, rad), r(0.0, 2.0 * rad)));
    }
    Case {
        truth,
        camera,
        points,
        table,
        table_in_cloud,
    }
}

/// Shape error: Chamfer distance between Pilu–Fisher samples of `fitted` and
/// `truth` (spacing `rel_spacing` × the true longest semi-axis), divided by the
/// true longest semi-axis. Sampling alone contributes a floor of roughly
/// 0.4 × `rel_spacing`.
pub fn surface_error(fitted: &Superquadric, truth: &Superquadric, rel_spacing: f64) -> f64 {
    let amax = truth.scale.max();
    let s = rel_spacing * amax;
    let a: Vec<Point3<f64>> = fitted.sample(s).iter().map(|x| x.point).collect();
    let b: Vec<Point3<f64>> = truth.sample(s).iter().map(|x| x.point).collect();
    crate::chamfer_distance(&a, &b) / amax
}

/// Outcome of [`run_case`].
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// [`surface_error`] of the recovered superquadric (spacing 1.25 %).
    pub error: f64,
    /// The same metric between two samplings of the true surface (its floor).
    pub floor: f64,
    /// The full recovery.
    pub recovery: crate::Recovery,
}

/// Recovers `case` with `opts`; object-only clouds get the true table plane as the
/// known table (as a calibrated robot knows its table) when `known_table` is set.
///
/// # Errors
/// Those of [`crate::recover`].
pub fn run_case(
    case: &Case,
    opts: &crate::RecoverOptions,
    known_table: bool,
) -> crate::Result<CaseResult> {
    let mut o = opts.clone();
    if known_table && !case.table_in_cloud {
        o.cloud.known_table = Some(case.table);
    }
    let r = crate::recover(&case.points, case.camera.position(), &o)?;
    let amax = case.truth.scale.max();
    let a: Vec<Point3<f64>> = case
        .truth
        .sample(0.0125 * amax)
        .iter()
        .map(|x| x.point)
        .collect();
    let b: Vec<Point3<f64>> = case
        .truth
        .sample(0.0125 * 0.93 * amax)
        .iter()
        .map(|x| x.point)
        .collect();
    Ok(CaseResult {
        error: surface_error(&r.fit.superquadric, &case.truth, 0.0125),
        floor: crate::chamfer_distance(&a, &b) / amax,
        recovery: r,
    })
}
