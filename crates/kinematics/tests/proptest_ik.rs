//! Properties of the embedded Panda (`assets/robots/panda_arm.urdf`,
//! `panda_link0 → panda_hand_tcp`) at random configurations: IK of an FK pose
//! comes back within limits and reaches the pose; the geometric Jacobian agrees
//! with central finite differences of FK.
use kinematics::{IkOptions, Model};
use nalgebra::{Isometry3, UnitQuaternion};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn panda() -> Model {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/panda_arm.urdf"
    ))
    .unwrap();
    Model::from_urdf_str(&text, "panda_link0", "panda_hand_tcp").unwrap()
}

/// A configuration strictly inside the limits, from unit fractions.
fn config(m: &Model, u: &[f64]) -> Vec<f64> {
    let (lo, hi) = (m.lower(), m.upper());
    u.iter()
        .zip(lo.iter().zip(&hi))
        .map(|(t, (l, h))| l + (h - l) * (0.02 + 0.96 * t))
        .collect()
}

fn rotation_angle(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: RngSeed::Fixed(7), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn ik_of_fk_reaches_the_pose(u in prop::collection::vec(0.0f64..1.0, 7), seed in 0u64..1000) {
        let m = panda();
        let mut d = m.data();
        let q = config(&m, &u);
        let target = m.fk(&mut d, &q).unwrap();
        let opts = IkOptions { seed, ..IkOptions::default() };
        let sol = m.ik(&mut d, &target, None, &opts)
            .map_err(|e| TestCaseError::fail(format!("IK failed at q = {q:?}: {e}")))?;
        prop_assert!(m.within_limits(&sol.q, 1e-9), "solution outside limits: {:?}", sol.q);
        let reached = m.fk(&mut d, &sol.q).unwrap();
        let dp = (reached.translation.vector - target.translation.vector).norm();
        let dr = rotation_angle(&reached, &target);
        prop_assert!(dp <= opts.position_tolerance * 1.0001, "position error {dp:e}");
        prop_assert!(dr <= opts.rotation_tolerance * 1.0001, "rotation error {dr:e}");
        prop_assert!((sol.position_error - dp).abs() < 1e-9);
    }

    #[test]
    fn jacobian_matches_finite_differences(u in prop::collection::vec(0.0f64..1.0, 7)) {
        let m = panda();
        let mut d = m.data();
        let q = config(&m, &u);
        let j = m.jacobian(&mut d, &q).unwrap().clone();
        let h = 1e-6;
        for k in 0..m.dof() {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let tp = m.fk(&mut d, &qp).unwrap();
            let tm = m.fk(&mut d, &qm).unwrap();
            let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            // the rotation from qm to qp, in the base frame: R(qp)·R(qm)ᵀ = exp([ω]·2h)
            let w: UnitQuaternion<f64> = tp.rotation * tm.rotation.inverse();
            let ang = w.scaled_axis() / (2.0 * h);
            for r in 0..3 {
                prop_assert!((j[(r, k)] - lin[r]).abs() < 1e-6,
                    "J[{r},{k}] = {} vs FD {}", j[(r, k)], lin[r]);
                prop_assert!((j[(r + 3, k)] - ang[r]).abs() < 1e-6,
                    "J[{},{k}] = {} vs FD {}", r + 3, j[(r + 3, k)], ang[r]);
            }
        }
    }
}
