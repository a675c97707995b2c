//! Properties of random superquadrics (semi-axes 2–10 cm, ε ∈ [0.2, 1.8],
//! random pose): samples lie on the surface with unit outward normals, the
//! radial distance has the right sign, and a noiseless full-surface sample is
//! fitted back to within 1 % Chamfer of the longest semi-axis.
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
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
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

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
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn noiseless_full_surface_is_fitted_within_one_percent(sq in shape()) {
        let longest = sq.scale.max();
        let input = points(&sq, longest / 15.0);
        let f = fit(&input, &FitOptions::default())
            .map_err(|e| TestCaseError::fail(format!("fit failed on {sq:?}: {e}")))?;
        // Dense samples of both surfaces: their own sampling gap adds ~0.3 % of the
        // longest semi-axis to the Chamfer distance of identical shapes.
        let dense = longest / 80.0;
        let ch = chamfer_distance(&points(&f.superquadric, dense), &points(&sq, dense));
        prop_assert!(ch <= 0.01 * longest,
            "Chamfer {:.3} % of the longest semi-axis: truth {sq:?}, fit {:?}",
            100.0 * ch / longest, f.superquadric);
    }
}
