//! Real sensor clouds from PCL's test data (Kinect / stereo), camera optical frame.

mod common;

use nalgebra::{Point3, Vector3};
use sq_fit::cloud::{segment, CloudOptions};
use sq_fit::{recover, RecoverOptions};

#[test]
fn milk_carton_fits_a_box_with_its_visible_extents() {
    let pcd = common::read_pcd(&common::data("clouds/pcd/milk_color.pcd")).unwrap();
    assert_eq!(pcd.points.len(), 13_704);
    // segmented object without a table: no table, the carton is the one cluster
    let opts = RecoverOptions::default();
    let r = recover(&pcd.points, Point3::origin(), &opts).unwrap();
    assert!(
        r.table.is_none(),
        "a carton face must not be taken for a table"
    );
    let sq = r.fit.superquadric;
    println!(
        "milk: {:?} stats {:?} timings {:?}",
        sq, r.fit.stats, r.timings
    );
    assert!(
        sq.epsilon[0] < 0.5 && sq.epsilon[1] < 0.5,
        "box exponents, got {:?}",
        sq.epsilon
    );
    // visible extents of the cloud along the fitted axes (the carton is seen from
    // its front: two faces visible, the depth axis is only half seen)
    let rot = sq.pose.rotation;
    let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
    for p in &r.object_points {
        let l = rot.inverse_transform_vector(&p.coords);
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    let visible = (hi - lo) * 0.5;
    println!("visible half extents {visible:?} fitted {:?}", sq.scale);
    // Issue 3: sizes within 1 cm of the visible extents on every axis. Without a
    // table there is no mirroring and no resting constraint: the hidden depth is
    // bounded by the fit's unsupported-extent term, which keeps it at what is seen.
    for k in 0..3 {
        assert!(
            (sq.scale[k] - visible[k]).abs() <= 0.01,
            "axis {k}: fitted {} vs visible {}",
            sq.scale[k],
            visible[k]
        );
    }
    // Not asserted (a strict xfail in py/tests/test_fit.py): the box does not hold the
    // whole view, one end of the long axis (~2.5 cm of it) lies outside.
    // for comparison: the Solina–Bajcsy cost
    let sb = RecoverOptions {
        fit: sq_fit::fit::FitOptions {
            cost: sq_fit::fit::Cost::SolinaBajcsy,
            robust: sq_fit::fit::Robust {
                min_sigma: 1e-9,
                ..Default::default()
            },
            ..Default::default()
        },
        ..RecoverOptions::default()
    };
    let r2 = recover(&pcd.points, Point3::origin(), &sb).unwrap();
    println!(
        "milk, Solina-Bajcsy cost: scale {:?} eps {:?}",
        r2.fit.superquadric.scale, r2.fit.superquadric.epsilon
    );
    assert!(r2.fit.superquadric.epsilon.iter().all(|e| *e < 0.5));
    assert!(r.fit.stats.inlier_share > 0.8, "{:?}", r.fit.stats);
}

#[test]
fn mug_table_scene_finds_table_and_mug() {
    let pcd = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    assert_eq!((pcd.width, pcd.height), (640, 480));
    let nan = pcd.points.iter().filter(|p| !p.x.is_finite()).count();
    assert!(nan > 10_000, "organized cloud with holes");
    // the scene's background (a floor ~2 m away) is a bigger plane than the table:
    // crop to 1.5 m as PCL's cylinder-segmentation tutorial does with this file
    let copts = CloudOptions {
        max_distance: 1.5,
        ..CloudOptions::default()
    };
    let seg = segment(&pcd.points, Point3::origin(), &copts).unwrap();
    assert_eq!(seg.dropped_nonfinite, nan);
    let table = seg.table.expect("table plane");
    // normal toward the camera (at the origin of the optical frame)
    assert!(table.signed_distance(&Point3::origin()) > 0.3);
    println!(
        "table {table:?}, {} inliers; clusters {:?}",
        seg.table_inliers,
        seg.clusters.iter().map(|c| c.len()).collect::<Vec<_>>()
    );
    // the mug: a cluster a few cm across, standing on the table, roughly 8–12 cm tall
    let mug = seg
        .clusters
        .iter()
        .find(|c| {
            let h = c
                .iter()
                .map(|p| table.signed_distance(p))
                .fold(f64::MIN, f64::max);
            let cen = sq_fit::cloud::centroid(c);
            let r = c
                .iter()
                .map(|p| (table.project(p) - table.project(&cen)).norm())
                .fold(0.0, f64::max);
            (0.06..0.15).contains(&h) && (0.03..0.12).contains(&r)
        })
        .expect("a mug-sized cluster on the table");
    let ropts = RecoverOptions {
        cloud: copts,
        ..RecoverOptions::default()
    };
    let r = recover(&pcd.points, Point3::origin(), &ropts).unwrap();
    println!(
        "mug cluster {} points; recovered {:?} stats {:?} timings {:?}",
        mug.len(),
        r.fit.superquadric,
        r.fit.stats,
        r.timings
    );
    assert!(r.table.is_some());
}

/// The table of PCL's mug scene with the mug (everything above the table) cut
/// away: a real table with nothing on it is rejected, not fitted.
#[test]
fn the_real_table_alone_is_rejected() {
    let pcd = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    let copts = CloudOptions {
        max_distance: 1.5,
        ..CloudOptions::default()
    };
    let seg = segment(&pcd.points, Point3::origin(), &copts).unwrap();
    let table = seg.table.expect("table plane");
    let near: Vec<Point3<f64>> = pcd
        .points
        .iter()
        .filter(|p| p.coords.norm() <= 1.5 && table.signed_distance(p) < 0.008)
        .copied()
        .collect();
    println!("table part: {} points", near.len());
    assert!(near.len() > 50_000, "{}", near.len());
    let ropts = RecoverOptions {
        cloud: copts,
        ..RecoverOptions::default()
    };
    let e = recover(&near, Point3::origin(), &ropts).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, sq_fit::Error::OnlyPlane { .. }),
        "the bare real table: {e:?}"
    );
    // without the table search, the same points are a flat cluster
    let e = recover(
        &near,
        Point3::origin(),
        &RecoverOptions {
            use_table: false,
            mirror: false,
            ..ropts.clone()
        },
    )
    .unwrap_err();
    println!("{e}");
    assert!(matches!(e, sq_fit::Error::FlatCluster { .. }), "{e:?}");
}

/// A seeded rigid motion: a rotation of 0.2–3 rad about a random axis and a
/// translation of up to 1 m per coordinate.
fn random_motion(seed: u64) -> nalgebra::Isometry3<f64> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut r = || rng.random_range(-1.0..1.0);
    let axis = Vector3::new(r(), r(), r()).normalize();
    let angle = 1.6 + 1.4 * r();
    let t = nalgebra::Translation3::new(r(), r(), r());
    nalgebra::Isometry3::from_parts(t, nalgebra::UnitQuaternion::from_scaled_axis(axis * angle))
}

/// Issue 18: the same scan fitted in another frame (the camera's, the world's)
/// must give the same shape, its pose moved by the motion. Each fitted axis is
/// matched to the axis of the other fit nearest in direction (a superquadric's
/// x and y may trade places): within 1°, the sizes within 1 mm, the centres
/// within 1 mm, the exponents within 0.01.
#[test]
fn a_rigid_motion_of_a_real_cloud_moves_the_fit_with_it() {
    let milk = common::read_pcd(&common::data("clouds/pcd/milk_color.pcd")).unwrap();
    let mug = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    // Mirrored, as recover does by default: the mug (its handle) is no
    // superquadric, and its fits in two frames used to end in local minima a
    // rounding apart (sizes 4.9 and 5.7 cm), until the fit was worked out in the
    // data's own frame on a grid (`FitFrame`)
    let mug_opts = RecoverOptions {
        cloud: CloudOptions {
            max_distance: 1.5,
            ..CloudOptions::default()
        },
        ..RecoverOptions::default()
    };
    let no_table = RecoverOptions {
        use_table: false,
        ..RecoverOptions::default()
    };
    for (name, points, opts) in [
        ("milk", &milk.points, RecoverOptions::default()),
        ("milk, no table", &milk.points, no_table),
        ("mug scene", &mug.points, mug_opts),
    ] {
        let base = recover(points, Point3::origin(), &opts).unwrap();
        for seed in 0..20 {
            let m = random_motion(seed);
            let moved: Vec<_> = points.iter().map(|p| m * p).collect();
            let r = recover(&moved, m * Point3::origin(), &opts).unwrap();
            let (f, b) = (r.fit.superquadric, base.fit.superquadric);
            let pose = m * b.pose;
            let off = (f.pose.translation.vector - pose.translation.vector).norm();
            assert!(off <= 1e-3, "{name}, motion {seed}: centres {off} m apart");
            for k in 0..3 {
                let a = pose.rotation * Vector3::ith(k, 1.0);
                let (j, cos) = (0..3)
                    .map(|j| (j, a.dot(&(f.pose.rotation * Vector3::ith(j, 1.0))).abs()))
                    .max_by(|x, y| x.1.total_cmp(&y.1))
                    .unwrap();
                let deg = cos.min(1.0).acos().to_degrees();
                assert!(deg <= 1.0, "{name}, motion {seed}: axis {k} turned {deg}°");
                assert!(
                    (f.scale[j] - b.scale[k]).abs() <= 1e-3,
                    "{name}, motion {seed}: size {k} {} vs {}",
                    b.scale[k],
                    f.scale[j]
                );
                assert!(
                    k != 2 || j == 2,
                    "{name}, motion {seed}: z axis moved to {j}"
                );
            }
            for e in 0..2 {
                assert!(
                    (f.epsilon[e] - b.epsilon[e]).abs() <= 0.01,
                    "{name}, motion {seed}: exponents {:?} vs {:?}",
                    b.epsilon,
                    f.epsilon
                );
            }
        }
    }
}
