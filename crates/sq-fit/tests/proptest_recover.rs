//! `recover` on arbitrary clouds: whatever the points (any scale and offset,
//! duplicates, a few far outliers, NaN and infinities mixed in), with or without a
//! table, it returns a superquadric whose numbers are finite or one of its errors,
//! and never panics. The outlier filter's k-NN grid, the symmetry search and the
//! shared screening of the completed and the observed points all run on these.
//!
//! Seeded (`RngSeed::Fixed`) so CI is reproducible; raise `cases` to explore.
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use sq_fit::{recover, RecoverOptions};

/// A cloud: a blob of `n` points of spread `scale` around `offset` (optionally a
/// flat layer under it, a table), with duplicates, outliers and non-finite values.
fn cloud() -> impl Strategy<Value = (Vec<Point3<f64>>, Point3<f64>, bool)> {
    (
        (0usize..2500),
        // mostly object-sized blobs (they form a cluster), sometimes far off any size
        prop_oneof![4 => 0.02f64..0.15, 1 => prop_oneof![Just(1e-4), Just(0.4), Just(40.0)]],
        prop_oneof![Just(0.0), Just(1.0), Just(1e6), Just(-3e9)],
        any::<bool>(),
        (0usize..40),
        (0usize..20),
        (0usize..5),
        any::<u64>(),
    )
        .prop_map(|(n, scale, offset, table, dups, outliers, bad, seed)| {
            // a cheap deterministic generator: the strategy picks the seed
            let mut s = seed | 1;
            let mut next = move || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let o = Vector3::repeat(offset);
            let mut pts: Vec<Point3<f64>> = (0..n)
                .map(|_| {
                    let d = Vector3::new(next(), next(), next()) * scale;
                    Point3::from(o + d)
                })
                .collect();
            if table {
                pts.extend((0..n).map(|_| {
                    let d = Vector3::new(next() * 4.0, next() * 4.0, -0.6 - next() * 0.002) * scale;
                    Point3::from(o + d)
                }));
            }
            for i in 0..dups.min(pts.len()) {
                pts.push(pts[i]);
            }
            pts.extend(
                (0..outliers)
                    .map(|_| Point3::from(o + Vector3::new(next(), next(), next()) * scale * 50.0)),
            );
            let weird = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300];
            for (i, w) in weird.iter().take(bad).enumerate() {
                pts.push(Point3::new(*w, i as f64, 0.0));
            }
            let camera = Point3::from(o + Vector3::new(0.3, -0.4, 2.0) * scale);
            (pts, camera, table)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, rng_seed: RngSeed::Fixed(4), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn recover_returns_a_finite_shape_or_an_error((pts, camera, table) in cloud(), mirror in any::<bool>()) {
        let opts = RecoverOptions { use_table: table, mirror, ..RecoverOptions::default() };
        match recover(&pts, camera, &opts) {
            Ok(r) => {
                let sq = r.fit.superquadric;
                prop_assert!(sq.scale.iter().all(|v| v.is_finite() && *v > 0.0), "{sq:?}");
                prop_assert!(sq.pose.translation.vector.iter().all(|v| v.is_finite()), "{sq:?}");
                prop_assert!(sq.epsilon.iter().all(|e| (0.1..=2.0).contains(e)), "{sq:?}");
                prop_assert!(!r.object_points.is_empty());
                prop_assert!(r.fit.stats.residual.is_finite());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
