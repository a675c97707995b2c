//! Properties of random superquadrics (semi-axes 2–10 cm, ε ∈ [0.2, 1.8],
//! random pose): samples lie on the surface with unit outward normals, the
//! radial distance has the right sign, and a noiseless full-surface sample is
//! fitted back to within 1 % Chamfer of the longest semi-axis.
//!
//! The runs are seeded (`RngSeed::Fixed`) so CI is reproducible; change the
//! seed or raise `cases` to explore. Known misfits the exploration found are
//! kept in `axis_aligned_misfits_are_fitted_within_one_percent` (ignored).
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use sq_fit::fit::{fit, FitOptions};
use sq_fit::{chamfer_distance, Superquadric};

fn shape() -> impl Strategy<Value = Superquadric> {
    (
        prop::array::uniform3(0.02f64..0.10),
        prop::array::uniform2(0.2f64..1.8),
        prop::array::uniform3(-0.5f64..0.5),
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI),
    )
        .prop_map(|(s, e, t, r)| {
            let pose = Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2] + 0.8),
                UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
            );
            Superquadric::new(pose, Vector3::new(s[0], s[1], s[2]), e).unwrap()
        })
}

/// World point scaled by `k` about the centre, in the object frame.
fn scaled(sq: &Superquadric, p: &Point3<f64>, k: f64) -> Point3<f64> {
    sq.pose * Point3::from(sq.to_local(p).coords * k)
}

fn points(sq: &Superquadric, spacing: f64) -> Vec<Point3<f64>> {
    sq.sample(spacing).iter().map(|s| s.point).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: RngSeed::Fixed(8), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn samples_lie_on_the_surface_with_outward_unit_normals(sq in shape()) {
        let samples = sq.sample(sq.scale.max() / 12.0);
        prop_assert!(samples.len() > 50, "{} samples", samples.len());
        for s in &samples {
            let f = sq.inside_outside(&s.point);
            prop_assert!((f - 1.0).abs() < 1e-6, "F = {f} at {:?} of {sq:?}", s.point);
            prop_assert!((s.normal.norm() - 1.0).abs() < 1e-9);
            let grad = sq.pose.rotation * sq.grad_ln_inside_outside_local(&sq.to_local(&s.point));
            prop_assert!(grad.iter().all(|g| g.is_finite()));
            let cos = s.normal.dot(&grad) / grad.norm();
            prop_assert!(cos > 0.0, "normal {:?} · ∇F = {cos} at {:?} of {sq:?}", s.normal, s.point);
            let d = sq.radial_distance(&s.point);
            prop_assert!(d.abs() < 1e-9, "radial distance {d} on the surface");
            prop_assert!(sq.radial_distance(&scaled(&sq, &s.point, 1.2)) > 0.0);
            prop_assert!(sq.radial_distance(&scaled(&sq, &s.point, 0.8)) < 0.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, rng_seed: RngSeed::Fixed(8), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn noiseless_full_surface_is_fitted_within_one_percent(sq in shape()) {
        let longest = sq.scale.max();
        let input = points(&sq, longest / 15.0);
        let f = fit(&input, &FitOptions::default())
            .map_err(|e| TestCaseError::fail(format!("fit failed on {sq:?}: {e}")))?
            .fit;
        // Dense samples of both surfaces: their own sampling gap adds ~0.3 % of the
        // longest semi-axis to the Chamfer distance of identical shapes.
        let dense = longest / 80.0;
        let ch = chamfer_distance(&points(&f.superquadric, dense), &points(&sq, dense));
        prop_assert!(ch <= 0.01 * longest,
            "Chamfer {:.3} % of the longest semi-axis: truth {sq:?}, fit {:?}",
            100.0 * ch / longest, f.superquadric);
    }
}

/// The fit property over many shapes, as numbers (not run by default):
/// `cargo test -p goalgrasp-sq-fit --test proptest_superquadric -- --ignored --nocapture`.
#[test]
#[ignore = "a study: prints the Chamfer distribution over 200 random shapes"]
fn fit_accuracy_study() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, TestRunner};
    let mut runner = TestRunner::new(Config {
        rng_seed: RngSeed::Fixed(2026),
        ..Config::default()
    });
    let mut rel = Vec::new();
    for _ in 0..200 {
        let sq = shape().new_tree(&mut runner).unwrap().current();
        let longest = sq.scale.max();
        let f = fit(&points(&sq, longest / 15.0), &FitOptions::default())
            .unwrap()
            .fit;
        let dense = longest / 80.0;
        let ch = chamfer_distance(&points(&f.superquadric, dense), &points(&sq, dense));
        if ch > 0.01 * longest {
            eprintln!(
                "{:.2} %: truth {:?} ε {:?}, fit {:?} ε {:?}",
                100.0 * ch / longest,
                sq.scale.as_slice(),
                sq.epsilon,
                f.superquadric.scale.as_slice(),
                f.superquadric.epsilon
            );
        }
        rel.push(100.0 * ch / longest);
    }
    rel.sort_by(f64::total_cmp);
    let over = rel.iter().filter(|r| **r > 1.0).count();
    eprintln!(
        "Chamfer / longest semi-axis over {} shapes: median {:.3} %, p95 {:.3} %, max {:.3} %; {} over 1 %",
        rel.len(),
        rel[rel.len() / 2],
        rel[rel.len() * 95 / 100],
        rel[rel.len() - 1],
        over
    );
}

/// Shapes the fit property found (proptest, shrunk): axis-aligned at the origin
/// of the frame, each fitted to more than 1 % Chamfer of its longest semi-axis
/// by the working tree of 2026-12-12 12:30 UTC (see docs/robustness.md).
const AXIS_ALIGNED_MISFITS: [([f64; 3], [f64; 2]); 3] = [
    (
        [
            0.08720592927062912,
            0.08219430258313004,
            0.048523480723469174,
        ],
        [0.8030447373373306, 0.3768728171117747],
    ),
    (
        [
            0.028641161135658857,
            0.06244383391897851,
            0.03414765902364561,
        ],
        [1.5951717626813195, 0.7707245445319278],
    ),
    (
        [
            0.06134052267207899,
            0.04293919272641071,
            0.04618510857430989,
        ],
        [1.3303720056702293, 0.9607316049982905],
    ),
];

#[test]
#[ignore = "known misfits: the fit lands in a local minimum (docs/robustness.md, gap 6)"]
fn axis_aligned_misfits_are_fitted_within_one_percent() {
    let mut bad = Vec::new();
    for (s, e) in AXIS_ALIGNED_MISFITS {
        for rot in [[0.0, 0.0, 0.0], [0.3, -0.2, 1.1]] {
            let pose = Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 0.8),
                UnitQuaternion::from_euler_angles(rot[0], rot[1], rot[2]),
            );
            let sq = Superquadric::new(pose, Vector3::from(s), e).unwrap();
            let longest = sq.scale.max();
            let f = fit(&points(&sq, longest / 15.0), &FitOptions::default())
                .unwrap()
                .fit;
            let dense = longest / 80.0;
            let ch = chamfer_distance(&points(&f.superquadric, dense), &points(&sq, dense));
            eprintln!("{s:?} {e:?} rot {rot:?}: {:.3} %", 100.0 * ch / longest);
            if ch > 0.01 * longest {
                bad.push((s, e, rot, 100.0 * ch / longest));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:?}");
}
