//! Bad input to the whole chain gives clear errors, never panics.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use sq_fit::{recover, Error, RecoverOptions, Superquadric};

fn cam() -> Point3<f64> {
    Point3::new(0.5, -0.5, 0.6)
}

#[test]
fn empty_and_all_nan() {
    let o = RecoverOptions::default();
    assert_eq!(recover(&[], cam(), &o).unwrap_err(), Error::EmptyCloud);
    let nan = vec![Point3::new(f64::NAN, 1.0, f64::INFINITY); 1000];
    assert_eq!(
        recover(&nan, cam(), &o).unwrap_err(),
        Error::AllNonFinite { count: 1000 }
    );
}

#[test]
fn too_few_points_and_no_cluster() {
    let o = RecoverOptions::default();
    let few: Vec<_> = (0..5)
        .map(|i| Point3::new(0.01 * i as f64, 0.0, 0.02 * (i % 2) as f64))
        .collect();
    assert_eq!(recover(&few, cam(), &o).unwrap_err(), Error::NoCluster);
    let fit = sq_fit::fit::fit(&few, &sq_fit::fit::FitOptions::default()).unwrap_err();
    assert_eq!(fit, Error::TooFewPoints { got: 5, needed: 11 });
    let sparse: Vec<_> = (0..200)
        .map(|i| Point3::new(0.1 * i as f64, 0.0, 0.0))
        .collect();
    assert_eq!(recover(&sparse, cam(), &o).unwrap_err(), Error::NoCluster);
}

#[test]
fn collinear_and_coplanar_are_degenerate() {
    let o = RecoverOptions::default();
    let line: Vec<_> = (0..400)
        .map(|i| Point3::new(0.001 * i as f64, 0.0005 * i as f64, 0.3))
        .collect();
    assert_eq!(
        recover(&line, cam(), &o).unwrap_err(),
        Error::DegenerateCloud { rank: 1 }
    );
    // a bare square: the plane carries nothing, so it is no table; the fit sees a plane
    let flat: Vec<_> = (0..4900)
        .map(|i| Point3::new((i % 70) as f64 * 0.002, (i / 70) as f64 * 0.002, 0.0))
        .collect();
    assert_eq!(
        recover(&flat, Point3::new(0.07, 0.07, 0.8), &o).unwrap_err(),
        Error::DegenerateCloud { rank: 2 }
    );
}

#[test]
fn no_plane_is_skipped_and_a_million_points_are_downsampled() {
    // an object alone: no table, still fitted
    let sq = Superquadric::new(
        Isometry3::translation(0.0, 0.0, 0.05),
        Vector3::new(0.04, 0.03, 0.05),
        [0.5, 0.8],
    )
    .unwrap();
    // one view: the camera-facing samples
    let pts: Vec<_> = sq
        .sample(0.003)
        .iter()
        .filter(|s| s.normal.dot(&(cam() - s.point)) > 0.0)
        .map(|s| s.point)
        .collect();
    let r = recover(&pts, cam(), &RecoverOptions::default()).unwrap();
    assert!(r.table.is_none());
    // 10⁶ points: a table with the object, plus noise
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut big: Vec<Point3<f64>> = (0..900_000)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.001..0.001),
            )
        })
        .collect();
    let surf = sq.sample(0.0005);
    big.extend((0..100_000).map(|i| surf[i % surf.len()].point));
    assert_eq!(big.len(), 1_000_000);
    let r = recover(&big, cam(), &RecoverOptions::default()).unwrap();
    assert!(r.table.is_some());
    assert!(
        r.object_points.len() < 20_000,
        "downsampled: {}",
        r.object_points.len()
    );
    assert!(r.fit.stats.points_used <= 500);
    let s = r.fit.superquadric.scale;
    assert!((s.max() - 0.05).abs() < 0.01, "{s:?}");
}

/// A 0.6 m square of table at z = 0 with ±2 mm sensor noise and nothing on it.
fn bare_table(seed: u64) -> Vec<Point3<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..8000)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.002..0.002),
            )
        })
        .collect()
}

#[test]
fn a_cloud_of_only_the_table_is_rejected() {
    let o = RecoverOptions::default();
    let table = bare_table(4);
    // wherever the camera is: above, oblique, below, in the plane itself
    for cam in [
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(1.2, -0.4, 0.5),
        Point3::new(0.1, 0.1, -0.8),
        Point3::new(2.0, 0.0, 0.0),
    ] {
        let e = recover(&table, cam, &o).unwrap_err();
        assert!(
            matches!(e, Error::OnlyPlane { on_plane, points } if on_plane + 5 >= points && points > 1000),
            "camera {cam:?}: {e:?}"
        );
        assert!(
            e.to_string()
                .starts_with("the cloud holds only a plane (the table): no object stands on it"),
            "{e}"
        );
    }
    // a few stray points around it change nothing
    let mut strays = table.clone();
    strays.extend((0..10).map(|i| Point3::new(0.03 * i as f64, 0.0, 0.05 + 0.02 * i as f64)));
    assert!(matches!(
        recover(&strays, cam(), &o).unwrap_err(),
        Error::OnlyPlane { .. }
    ));
    // a known table with nothing on it
    let known = RecoverOptions {
        cloud: sq_fit::cloud::CloudOptions {
            known_table: Some(sq_fit::Plane::from_point_normal(
                &Point3::origin(),
                Vector3::z_axis(),
            )),
            ..Default::default()
        },
        ..RecoverOptions::default()
    };
    assert!(matches!(
        recover(&table, cam(), &known).unwrap_err(),
        Error::OnlyPlane { .. }
    ));
    // no table searched: the whole cloud is the cluster, and it is flat
    let no_table = RecoverOptions {
        use_table: false,
        mirror: false,
        ..RecoverOptions::default()
    };
    let e = recover(&table, cam(), &no_table).unwrap_err();
    let Error::FlatCluster { rms_mm, points } = e else {
        panic!("{e:?}");
    };
    assert!(rms_mm < 1.5 && points > 1000, "{e}");
    assert!(e.to_string().contains("flat"), "{e}");
}

/// The same table with a box on it is still a table and the box is fitted; a
/// thin object (a 1 cm book) on it too.
#[test]
fn a_table_with_something_on_it_is_still_fitted() {
    let pts = bare_table(5);
    for h in [0.08, 0.01] {
        let sq = Superquadric::new(
            Isometry3::translation(0.0, 0.0, h / 2.0),
            Vector3::new(0.05, 0.04, h / 2.0),
            [0.2, 0.2],
        )
        .unwrap();
        let mut scene = pts.clone();
        scene.extend(
            sq.sample(0.003)
                .iter()
                .filter(|s| s.normal.dot(&(cam() - s.point)) > 0.0 && s.point.z > 0.002)
                .map(|s| s.point),
        );
        let r = recover(&scene, cam(), &RecoverOptions::default()).unwrap();
        assert!(r.table.is_some(), "height {h}");
        assert!(
            (r.fit.superquadric.scale.max() - 0.05).abs() < 0.015,
            "height {h}: {:?}",
            r.fit.superquadric.scale
        );
    }
}
