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
    let fit = sq_fit::fit::fit(&few, &Default::default()).unwrap_err();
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
