use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};

use super::loss::{loss, CostSum, LnSum};
use super::model::{Eval, State, Vec11};
use super::terms::{table_gap, table_gap_grad};
use super::*;
use crate::error::Error;
use crate::plane::Plane;
use crate::view::ViewOptions;

/// The surface samples of `sq` that face `camera`.
fn seen_from(sq: &Superquadric, camera: Point3<f64>, spacing: f64) -> Vec<Point3<f64>> {
    sq.sample(spacing)
        .iter()
        .filter(|x| x.normal.dot(&(camera - x.point)) > 0.0)
        .map(|x| x.point)
        .collect()
}

fn truth(eps: [f64; 2]) -> Superquadric {
    Superquadric::new(
        Isometry3::from_parts(
            Translation3::new(0.2, -0.1, 0.7),
            UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2),
        ),
        Vector3::new(0.03, 0.05, 0.08),
        eps,
    )
    .unwrap()
}

#[test]
fn table_gap_gradient_matches_finite_differences() {
    let plane = Plane {
        normal: nalgebra::Unit::new_normalize(Vector3::new(0.1, -0.2, 1.0)),
        offset: 0.3,
    };
    for e in [[0.3, 0.3], [1.0, 1.0], [1.6, 0.5]] {
        let s = State {
            rot: UnitQuaternion::from_euler_angles(0.5, -0.4, 0.9),
            t: Vector3::new(0.01, 0.02, 0.5),
            ln_s: Vector3::new(0.04f64.ln(), 0.03f64.ln(), 0.06f64.ln()),
            e,
        };
        let (g, j) = table_gap_grad(&s, &plane);
        assert!((g - table_gap(&s, &plane)).abs() < 1e-12);
        for i in 0..11 {
            let h = 1e-6;
            let mut d = Vec11::zeros();
            d[i] = h;
            let sp = s.step(&d, f64::MIN, f64::MAX);
            d[i] = -h;
            let sm = s.step(&d, f64::MIN, f64::MAX);
            let fd = (table_gap(&sp, &plane) - table_gap(&sm, &plane)) / (2.0 * h);
            assert!(
                (fd - j[i]).abs() < 1e-5,
                "eps {e:?} param {i}: {fd} vs {}",
                j[i]
            );
        }
    }
}

#[test]
fn silhouette_gradient_matches_finite_differences() {
    // the view: a thin box seen from above its front; the shape probed is
    // thicker, so its back pokes out of the silhouette
    let seen = Superquadric::new(
        Isometry3::translation(0.0, 0.0, 0.8),
        Vector3::new(0.08, 0.03, 0.1),
        [0.2, 0.2],
    )
    .unwrap();
    let camera = Point3::new(0.0, -0.6, 1.3);
    let pts = seen_from(&seen, camera, 0.003);
    let view = ViewCheck::new(&pts, camera, &ViewOptions::default());
    let opts = FitOptions::default();
    let pr = Problem {
        points: &pts,
        probes: &SILHOUETTE_PROBES,
        opts: &opts,
        view: Some(&view),
        ln_min: f64::MIN,
        ln_max: f64::MAX,
        support: true,
    };
    for e in [[0.3, 0.3], [1.0, 0.6]] {
        let s = State {
            rot: UnitQuaternion::from_euler_angles(0.05, -0.1, 0.2),
            t: Vector3::new(0.003, 0.02, 0.79),
            ln_s: Vector3::new(0.09f64.ln(), 0.08f64.ln(), 0.11f64.ln()),
            e,
        };
        let energy = |s: &State| {
            let mut c = 0.0;
            pr.silhouette(s, |r, _| c += 0.5 * r * r);
            c
        };
        let mut grad = Vec11::zeros();
        let mut n = 0;
        pr.silhouette(&s, |r, j| {
            grad.axpy(r, j, 1.0);
            n += 1;
        });
        assert!(n >= 5, "{n} probes outside");
        for i in 0..11 {
            let h = 1e-6;
            let mut d = Vec11::zeros();
            d[i] = h;
            let cp = energy(&s.step(&d, f64::MIN, f64::MAX));
            d[i] = -h;
            let cm = energy(&s.step(&d, f64::MIN, f64::MAX));
            let fd = (cp - cm) / (2.0 * h);
            assert!(
                (fd - grad[i]).abs() <= 1e-3 * grad.amax() + 1e-9,
                "eps {e:?} param {i}: analytic {} vs fd {fd}",
                grad[i]
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    for cost in [Cost::Radial, Cost::SolinaBajcsy] {
        let s = State {
            rot: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
            t: Vector3::new(0.01, 0.02, 0.5),
            ln_s: Vector3::new(0.04f64.ln(), 0.03f64.ln(), 0.06f64.ln()),
            e: [0.7, 1.3],
        };
        let ev = Eval::new(&s, cost);
        for p in [
            Point3::new(0.05, 0.03, 0.52),
            Point3::new(-0.02, 0.06, 0.45),
            Point3::new(0.0, -0.01, 0.58),
        ] {
            let mut j = Vec11::zeros();
            ev.residual(&p, Some(&mut j));
            for i in 0..11 {
                let h = 1e-6;
                let mut d = Vec11::zeros();
                d[i] = h;
                let rp = Eval::new(&s.step(&d, -50.0, 50.0), cost).residual(&p, None);
                d[i] = -h;
                let rm = Eval::new(&s.step(&d, -50.0, 50.0), cost).residual(&p, None);
                let num = (rp - rm) / (2.0 * h);
                assert!(
                    (num - j[i]).abs() <= 1e-5 * (1.0 + num.abs()),
                    "{cost:?} param {i}: analytic {} numeric {num}",
                    j[i]
                );
            }
        }
    }
}

#[test]
fn recovers_clean_full_samples() {
    for eps in [[0.2, 0.2], [0.5, 1.0], [1.0, 1.0], [1.5, 0.3], [1.9, 1.9]] {
        let t = truth(eps);
        let pts: Vec<_> = t.sample(0.004).iter().map(|s| s.point).collect();
        let f = fit(&pts, &FitOptions::default()).unwrap().fit;
        let est = f.superquadric;
        let cd = crate::chamfer_distance(
            &est.sample(0.002)
                .iter()
                .map(|s| s.point)
                .collect::<Vec<_>>(),
            &t.sample(0.002).iter().map(|s| s.point).collect::<Vec<_>>(),
        );
        assert!(cd < 0.001, "{eps:?}: chamfer {cd} fit {:?}", est);
        assert!(f.stats.residual < 5e-4, "{eps:?} {:?}", f.stats);
        assert!(f.stats.inlier_share > 0.99);
    }
}

#[test]
fn a_pair_is_fitted_from_one_screening() {
    // as recover uses it: a whole object, and the part of it one camera sees;
    // the starts screened on the first serve the second
    for eps in [[0.3, 0.3], [0.8, 1.0]] {
        let t = truth(eps);
        let camera = t.pose * Point3::new(0.3, -0.4, 0.25);
        let whole: Vec<Point3<f64>> = t.sample(0.003).iter().map(|s| s.point).collect();
        let seen = seen_from(&t, camera, 0.003);
        let view = ViewCheck::new(&seen, camera, &ViewOptions::default());
        let opts = FitOptions::default();
        let pair = fit(
            &whole,
            FitRequest::new(&opts).in_view(&view).with_second(&seen),
        )
        .unwrap();
        let (fw, fs) = (pair.fit, pair.second.unwrap());
        let truth_pts: Vec<Point3<f64>> = t.sample(0.002).iter().map(|s| s.point).collect();
        let cd = |f: &Fit| {
            let p: Vec<Point3<f64>> = f
                .superquadric
                .sample(0.002)
                .iter()
                .map(|s| s.point)
                .collect();
            crate::chamfer_distance(&p, &truth_pts)
        };
        assert!(cd(&fw) < 0.001, "{eps:?}: {:?}", fw.superquadric);
        assert!(fs.stats.residual < 5e-4, "{eps:?}: {:?}", fs.stats);
        assert_eq!(fs.stats.points_used, opts.max_points.min(seen.len()));
        let alone = fit(&seen, FitRequest::new(&opts).in_view(&view))
            .unwrap()
            .fit;
        assert!(
            fs.stats.residual <= 2.0 * alone.stats.residual + 2e-4,
            "{eps:?}: {:?} vs {:?}",
            fs.stats,
            alone.stats
        );
    }
}

#[test]
fn solina_bajcsy_cost_also_recovers() {
    let t = truth([0.6, 0.8]);
    let pts: Vec<_> = t.sample(0.004).iter().map(|s| s.point).collect();
    let opts = FitOptions {
        cost: Cost::SolinaBajcsy,
        robust: Robust {
            min_sigma: 1e-9,
            ..Robust::default()
        },
        ..FitOptions::default()
    };
    let f = fit(&pts, &opts).unwrap().fit;
    assert!(f.stats.residual < 1e-3, "{:?}", f);
}

#[test]
fn table_constraint_puts_the_object_on_the_plane() {
    let t = Superquadric::new(
        Isometry3::translation(0.0, 0.0, 0.05),
        Vector3::new(0.04, 0.03, 0.05),
        [0.3, 0.3],
    )
    .unwrap();
    // only the top half is seen
    let pts: Vec<_> = t
        .sample(0.003)
        .iter()
        .map(|s| s.point)
        .filter(|p| p.z > 0.06)
        .collect();
    let table = Plane {
        normal: Vector3::z_axis(),
        offset: 0.0,
    };
    let f = fit(
        &pts,
        &FitOptions {
            table: Some(table),
            ..FitOptions::default()
        },
    )
    .unwrap()
    .fit;
    assert!(f.stats.table_gap.abs() < 2e-3, "{:?}", f.stats);
    assert!(
        (f.superquadric.scale.max() - 0.05).abs() < 0.005,
        "{:?}",
        f.superquadric
    );
}

#[test]
fn log_sums_match_the_sum_of_logarithms() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    // factors from 1 to 1e300: a plain product would overflow after two
    let xs: Vec<f64> = (0..2000)
        .map(|_| 10f64.powf(rng.random_range(0.0..300.0)))
        .collect();
    let mut s = LnSum::new();
    for x in &xs {
        s.add(*x);
    }
    let direct: f64 = xs.iter().map(|x| x.ln()).sum();
    assert!(
        (s.value() - direct).abs() <= 1e-12 * direct,
        "{} vs {direct}",
        s.value()
    );
    let mut one = LnSum::new();
    one.add(1.0);
    assert_eq!(one.value(), 0.0);
    for bad in [f64::INFINITY, f64::NAN] {
        let mut b = LnSum::new();
        b.add(2.0);
        b.add(bad);
        b.add(3.0);
        assert!(!b.value().is_finite());
    }
    // the Cauchy cost summed through it is the textbook one
    let (k, rs) = (0.003, [0.0, 1e-4, -0.002, 0.05, 3.0]);
    let mut c = CostSum::new(Loss::Cauchy, k);
    let ws: Vec<f64> = rs.iter().map(|r| c.add(*r)).collect();
    let direct: f64 = rs.iter().map(|r| loss(Loss::Cauchy, *r, k).0).sum();
    assert!((c.value() - direct).abs() <= 1e-12 * direct);
    for (w, r) in ws.iter().zip(rs) {
        assert_eq!(*w, loss(Loss::Cauchy, r, k).1);
    }
}

#[test]
fn bad_inputs_give_clear_errors() {
    let o = FitOptions::default();
    assert_eq!(fit(&[], &o).unwrap_err(), Error::EmptyCloud);
    let few: Vec<_> = (0..5).map(|i| Point3::new(i as f64, 0.0, 1.0)).collect();
    assert!(matches!(
        fit(&few, &o),
        Err(Error::TooFewPoints { got: 5, .. })
    ));
    let line: Vec<_> = (0..50)
        .map(|i| Point3::new(i as f64 * 0.01, 0.0, 1.0))
        .collect();
    assert_eq!(
        fit(&line, &o).unwrap_err(),
        Error::DegenerateCloud { rank: 1 }
    );
    let plane: Vec<_> = (0..100)
        .map(|i| Point3::new((i % 10) as f64 * 0.01, (i / 10) as f64 * 0.01, 1.0))
        .collect();
    assert_eq!(
        fit(&plane, &o).unwrap_err(),
        Error::DegenerateCloud { rank: 2 }
    );
    let mut nan = plane.clone();
    nan[3].x = f64::NAN;
    assert!(matches!(fit(&nan, &o), Err(Error::InvalidParameter { .. })));
}
