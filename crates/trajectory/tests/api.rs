//! The public API: bad input, scales, duplicate waypoints, the collision re-check, and the
//! limits on seeded random paths.

use trajectory::{
    time_parameterize, time_parameterize_checked, AccelLimit, Error, Limits, TimingOptions,
    Trajectory,
};

const PANDA_VEL: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
const PANDA_ACC: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

fn panda() -> Limits {
    Limits::new(PANDA_VEL.to_vec(), AccelLimit::PerJoint(PANDA_ACC.to_vec()))
}

fn path7() -> Vec<Vec<f64>> {
    vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.3, -0.5, 0.1, -2.0, 0.2, 1.7, 0.9],
        vec![0.6, -0.3, 0.3, -1.8, 0.1, 1.9, 0.5],
        vec![0.9, -0.6, 0.2, -2.2, -0.2, 1.6, 0.3],
        vec![1.2, -0.4, 0.0, -2.0, -0.3, 1.5, 0.6],
    ]
}

fn err(w: &[Vec<f64>], l: &Limits, o: &TimingOptions) -> String {
    match time_parameterize(w, l, o) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_waypoints_are_named() {
    let (l, o) = (panda(), TimingOptions::default());
    assert_eq!(
        err(&path7()[..1], &l, &o),
        "need at least 2 waypoints, got 1"
    );
    assert_eq!(err(&[], &l, &o), "need at least 2 waypoints, got 0");
    assert!(matches!(
        time_parameterize(&[vec![], vec![]], &l, &o),
        Err(Error::ZeroDof)
    ));
    let mut w = path7();
    w[4].pop();
    assert_eq!(err(&w, &l, &o), "waypoint 4 has 6 values, expected 7");
    let mut w = path7();
    w[2][5] = f64::NAN;
    assert_eq!(err(&w, &l, &o), "waypoint 2 is not finite (joint 5 is NaN)");
    let mut w = path7();
    w[1][0] = f64::INFINITY;
    assert!(err(&w, &l, &o).starts_with("waypoint 1 is not finite"));
}

#[test]
fn bad_limits_are_named() {
    let (w, o) = (path7(), TimingOptions::default());
    for (j, v, msg) in [
        (
            3,
            0.0,
            "velocity limit of joint 3 is 0 (must be finite and > 0)",
        ),
        (
            0,
            -1.0,
            "velocity limit of joint 0 is -1 (must be finite and > 0)",
        ),
        (
            6,
            f64::NAN,
            "velocity limit of joint 6 is NaN (must be finite and > 0)",
        ),
        (
            2,
            f64::INFINITY,
            "velocity limit of joint 2 is inf (must be finite and > 0)",
        ),
    ] {
        let mut l = panda();
        l.velocity[j] = v;
        assert_eq!(err(&w, &l, &o), msg);
    }
    let mut l = panda();
    l.velocity.pop();
    assert_eq!(
        err(&w, &l, &o),
        "6 velocity limits given, expected 7 (one per joint)"
    );
    for (j, a, msg) in [
        (
            1,
            0.0,
            "acceleration limit of joint 1 is 0 (must be finite and > 0)",
        ),
        (
            5,
            -2.0,
            "acceleration limit of joint 5 is -2 (must be finite and > 0)",
        ),
        (
            4,
            f64::NAN,
            "acceleration limit of joint 4 is NaN (must be finite and > 0)",
        ),
    ] {
        let mut acc = PANDA_ACC.to_vec();
        acc[j] = a;
        let l = Limits::new(PANDA_VEL.to_vec(), AccelLimit::PerJoint(acc));
        assert_eq!(err(&w, &l, &o), msg);
    }
    let l = Limits::new(PANDA_VEL.to_vec(), AccelLimit::PerJoint(vec![1.0; 8]));
    assert_eq!(
        err(&w, &l, &o),
        "8 acceleration limits given, expected 7 (one per joint)"
    );
    for (a, msg) in [
        (
            0.0,
            "uniform acceleration limit is 0 (must be finite and > 0)",
        ),
        (
            f64::INFINITY,
            "uniform acceleration limit is inf (must be finite and > 0)",
        ),
    ] {
        let l = Limits::new(PANDA_VEL.to_vec(), AccelLimit::Uniform(a));
        assert_eq!(err(&w, &l, &o), msg);
    }
}

#[test]
fn bad_options_are_named() {
    let (w, l) = (path7(), panda());
    let d = TimingOptions::default();
    for (s, msg) in [
        (1.5, "velocity_scale 1.5 outside (0, 1]"),
        (0.0, "velocity_scale 0 outside (0, 1]"),
        (-0.5, "velocity_scale -0.5 outside (0, 1]"),
        (f64::NAN, "velocity_scale NaN outside (0, 1]"),
    ] {
        let o = TimingOptions {
            velocity_scale: s,
            ..d.clone()
        };
        assert_eq!(err(&w, &l, &o), msg);
    }
    for (s, msg) in [
        (0.0, "acceleration_scale 0 outside (0, 1]"),
        (1.01, "acceleration_scale 1.01 outside (0, 1]"),
    ] {
        let o = TimingOptions {
            acceleration_scale: s,
            ..d.clone()
        };
        assert_eq!(err(&w, &l, &o), msg);
    }
    for p in [0.02, 0.0, -0.01, f64::NAN] {
        let o = TimingOptions {
            sample_period: p,
            ..d.clone()
        };
        assert_eq!(
            err(&w, &l, &o),
            format!("sample_period {p} s outside (0, 0.01] (samples must be at most 10 ms apart)")
        );
    }
    let o = TimingOptions {
        gridpoints_per_segment: 0,
        ..d.clone()
    };
    assert_eq!(
        err(&w, &l, &o),
        "option gridpoints_per_segment is 0 (must be >= 1)"
    );
    let o = TimingOptions {
        min_gridpoints: 0,
        ..d.clone()
    };
    assert_eq!(err(&w, &l, &o), "option min_gridpoints is 0 (must be >= 1)");
    let o = TimingOptions {
        max_grid_step: 0.0,
        ..d.clone()
    };
    assert!(err(&w, &l, &o).starts_with("option max_grid_step is 0"));
    let o = TimingOptions {
        max_deviation: f64::NAN,
        ..d.clone()
    };
    assert!(err(&w, &l, &o).starts_with("option max_deviation is NaN"));
    for r in [0.0, f64::NAN, f64::INFINITY] {
        let e = time_parameterize_checked(&w, &l, &d, |_| true, r).unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("option resolution is {r}")),
            "{e}"
        );
    }
}

/// Limits, spacing, rest and waypoint passage of any returned trajectory.
fn assert_valid(tr: &Trajectory, w: &[Vec<f64>], vel: &[f64], acc: &[f64]) {
    let n = tr.len();
    assert_eq!(tr.t[0], 0.0);
    assert!(tr
        .t
        .windows(2)
        .all(|p| p[1] > p[0] && p[1] - p[0] <= 0.01 + 1e-12));
    for k in 0..n {
        for j in 0..tr.dof {
            assert!(tr.qd_row(k)[j].abs() <= 1.01 * vel[j], "qd[{k}][{j}]");
            assert!(tr.qdd_row(k)[j].abs() <= 1.01 * acc[j], "qdd[{k}][{j}]");
        }
    }
    assert!(tr
        .qd_row(0)
        .iter()
        .chain(tr.qd_row(n - 1))
        .all(|&v| v == 0.0));
    assert_eq!(tr.waypoint_times.len(), w.len());
    for (i, (wp, &t)) in w.iter().zip(&tr.waypoint_times).enumerate() {
        let q = tr.state_at(t).q;
        let d = q
            .iter()
            .zip(wp)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "waypoint {i}: {d}");
        if i > 0 {
            assert!(t >= tr.waypoint_times[i - 1]);
        }
    }
}

#[test]
fn halving_velocity_scale_doubles_a_velocity_bound_trajectory() {
    // A long path with huge accelerations: cruising at the velocity limit almost throughout.
    let w = vec![
        vec![0.0, 0.0, 0.0],
        vec![3.0, 1.0, -2.0],
        vec![6.0, 2.0, -3.0],
    ];
    let l = Limits::new(vec![1.0, 2.0, 1.5], AccelLimit::Uniform(200.0));
    let full = time_parameterize(&w, &l, &TimingOptions::default()).unwrap();
    let o = TimingOptions {
        velocity_scale: 0.5,
        ..Default::default()
    };
    let half = time_parameterize(&w, &l, &o).unwrap();
    let r = half.duration() / full.duration();
    assert!((1.9..=2.02).contains(&r), "ratio {r}");
    assert_valid(&half, &w, &[0.5, 1.0, 0.75], &[200.0; 3]);
}

#[test]
fn quartering_acceleration_scale_doubles_an_acceleration_bound_trajectory() {
    // A short path with low accelerations never reaches the velocity limits.
    let w = vec![vec![0.0, 0.0], vec![0.1, 0.05], vec![0.2, 0.0]];
    let l = Limits::new(vec![10.0, 10.0], AccelLimit::PerJoint(vec![1.0, 2.0]));
    let full = time_parameterize(&w, &l, &TimingOptions::default()).unwrap();
    let o = TimingOptions {
        acceleration_scale: 0.25,
        ..Default::default()
    };
    let quarter = time_parameterize(&w, &l, &o).unwrap();
    let r = quarter.duration() / full.duration();
    assert!((1.98..=2.02).contains(&r), "ratio {r}");
    assert_valid(&quarter, &w, &[10.0; 2], &[0.25, 0.5]);
}

#[test]
fn duplicate_waypoints_are_one_knot() {
    let w = path7();
    let mut dup = Vec::new();
    for (i, q) in w.iter().enumerate() {
        dup.push(q.clone());
        if i % 2 == 0 {
            dup.push(q.clone());
            dup.push(q.clone());
        }
    }
    let (l, o) = (panda(), TimingOptions::default());
    let a = time_parameterize(&w, &l, &o).unwrap();
    let b = time_parameterize(&dup, &l, &o).unwrap();
    assert_eq!(a.duration(), b.duration());
    assert_eq!(a.q, b.q);
    assert_eq!(b.waypoint_times.len(), dup.len());
    assert_eq!(b.waypoint_times[0], b.waypoint_times[1]);
    assert_eq!(b.waypoint_times[1], b.waypoint_times[2]);
    assert_eq!(b.waypoint_times[3], a.waypoint_times[1]);
    assert_valid(&b, &dup, &PANDA_VEL, &PANDA_ACC);

    // A path that does not move: one sample at rest.
    let still = vec![w[0].clone(); 3];
    let tr = time_parameterize(&still, &l, &o).unwrap();
    assert_eq!(tr.len(), 1);
    assert_eq!(tr.duration(), 0.0);
    assert_eq!(tr.waypoint_times, vec![0.0; 3]);
    assert_eq!(tr.q_row(0), &w[0][..]);
    assert_eq!(tr.state_at(1.0).q, w[0]);
}

#[test]
fn two_waypoints_and_uniform_acceleration() {
    let w = vec![path7()[0].clone(), path7()[4].clone()];
    let l = Limits::new(PANDA_VEL.to_vec(), AccelLimit::Uniform(5.0));
    let tr = time_parameterize(&w, &l, &TimingOptions::default()).unwrap();
    assert_valid(&tr, &w, &PANDA_VEL, &[5.0; 7]);
    // Uniform spacing, the last sample exactly at the end.
    let h = tr.t[1] - tr.t[0];
    assert!(tr.t.windows(2).all(|p| ((p[1] - p[0]) - h).abs() < 1e-9));
    assert_eq!(*tr.t.last().unwrap(), tr.duration());
    assert_eq!(*tr.waypoint_times.last().unwrap(), tr.duration());
}

#[test]
fn shorter_sample_period_samples_the_same_motion() {
    let (w, l) = (path7(), panda());
    let a = time_parameterize(&w, &l, &TimingOptions::default()).unwrap();
    let o = TimingOptions {
        sample_period: 0.001,
        ..Default::default()
    };
    let b = time_parameterize(&w, &l, &o).unwrap();
    assert!(b.len() > 9 * a.len());
    assert!(b.t.windows(2).all(|p| p[1] - p[0] <= 0.001 + 1e-12));
    assert!((a.duration() - b.duration()).abs() < 1e-9 * a.duration());
    assert_valid(&b, &w, &PANDA_VEL, &PANDA_ACC);
}

/// A tiny deterministic generator.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

#[test]
fn random_paths_never_exceed_the_limits() {
    random_paths(TimingOptions::default());
}

#[test]
fn a_coarse_grid_is_refined_until_the_samples_meet_the_limits() {
    // One interval per segment: the first solve overshoots between gridpoints, and the
    // refinement / shrinking rounds must bring every sample back within 1 %.
    random_paths(TimingOptions {
        gridpoints_per_segment: 1,
        min_gridpoints: 1,
        max_grid_step: f64::INFINITY,
        ..Default::default()
    });
}

fn random_paths(base: TimingOptions) {
    let mut rng = Lcg(42);
    let mut timed = 0;
    for case in 0..60 {
        let dof = 1 + case % 7;
        let n = 2 + (case * 7) % 30;
        let step = [0.01, 0.1, 0.5, 1.5][case % 4];
        let mut q: Vec<f64> = (0..dof).map(|_| rng.next()).collect();
        let mut w = vec![q.clone()];
        for _ in 1..n {
            for v in q.iter_mut() {
                *v += step * rng.next();
            }
            w.push(q.clone());
        }
        let vel: Vec<f64> = (0..dof).map(|_| 0.2 + 3.0 * (1.0 + rng.next())).collect();
        let acc: Vec<f64> = (0..dof).map(|_| 0.5 + 20.0 * (1.0 + rng.next())).collect();
        let o = TimingOptions {
            velocity_scale: 0.3 + 0.35 * (1.0 + rng.next()),
            acceleration_scale: 0.3 + 0.35 * (1.0 + rng.next()),
            ..base.clone()
        };
        let l = Limits::new(vel.clone(), AccelLimit::PerJoint(acc.clone()));
        let v: Vec<f64> = vel.iter().map(|v| v * o.velocity_scale).collect();
        let a: Vec<f64> = acc.iter().map(|a| a * o.acceleration_scale).collect();
        match time_parameterize(&w, &l, &o) {
            Ok(tr) => {
                assert_valid(&tr, &w, &v, &a);
                timed += 1;
            }
            Err(Error::LimitsNotMet { .. }) => {}
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    assert!(timed >= 55, "only {timed} of 60 timed");
}

// ---- the collision re-check -------------------------------------------------------------

/// An L-shaped 2-dof path whose spline overshoots before and after the corner, and a box
/// where it overshoots (the polyline itself stays clear of it).
fn corner() -> (Vec<Vec<f64>>, impl Fn(&[f64]) -> bool + Copy) {
    let w = vec![
        vec![0.0, 0.0],
        vec![1.0, 0.0],
        vec![1.0, 1.0],
        vec![2.0, 1.0],
    ];
    let forbidden = |q: &[f64]| q[0] > 0.6 && q[0] < 0.95 && q[1] > -0.2 && q[1] < -0.03;
    (w, forbidden)
}

/// Every configuration at 1 ms steps of the continuous trajectory, and every sample.
fn all_states_valid(tr: &Trajectory, valid: impl Fn(&[f64]) -> bool) -> bool {
    let n = (tr.duration() / 0.001).ceil() as usize;
    (0..=n).all(|k| valid(&tr.state_at(k as f64 * 0.001).q))
        && (0..tr.len()).all(|k| valid(tr.q_row(k)))
}

#[test]
fn recheck_inserts_waypoints_where_the_spline_cuts_a_forbidden_region() {
    let (w, forbidden) = corner();
    let valid = |q: &[f64]| !forbidden(q);
    let l = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
    let o = TimingOptions {
        max_deviation: f64::INFINITY,
        ..Default::default()
    };
    // The raw spline does cut through the region.
    let raw = time_parameterize(&w, &l, &o).unwrap();
    assert!(!all_states_valid(&raw, valid));
    let mut calls = 0;
    let tr = time_parameterize_checked(
        &w,
        &l,
        &o,
        |q| {
            calls += 1;
            valid(q)
        },
        0.01,
    )
    .unwrap();
    assert!(calls > 100);
    assert!(all_states_valid(&tr, valid));
    assert_valid(&tr, &w, &[1.0, 1.0], &[3.0, 3.0]);
    // Hugging the corner costs time.
    assert!(tr.duration() > raw.duration());
}

/// A planner checks an edge at discrete states (here 1/3 and 2/3 of the first
/// segment), which its midpoint need not be: a polyline rejected at exactly
/// its midpoint (a sliver no discrete check sees) is still timed, the waypoint
/// inserted where the chord is valid (a third of the way) instead.
#[test]
fn recheck_inserts_beside_an_invalid_midpoint_where_the_chord_is_valid() {
    let (w, forbidden) = corner();
    let sliver = |q: &[f64]| (q[0] - 0.5).abs() < 1e-9 && q[1].abs() < 1e-9;
    let valid = |q: &[f64]| !forbidden(q) && !sliver(q);
    assert!(valid(&[1.0 / 3.0, 0.0]) && valid(&[2.0 / 3.0, 0.0]) && !valid(&[0.5, 0.0]));
    let l = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
    let o = TimingOptions {
        max_deviation: f64::INFINITY,
        ..Default::default()
    };
    let tr = time_parameterize_checked(&w, &l, &o, valid, 0.01).unwrap();
    assert!(all_states_valid(&tr, |q| !forbidden(q)));
    assert_valid(&tr, &w, &[1.0, 1.0], &[3.0, 3.0]);
    // the inserted waypoint is the chord's third: the path passes through it
    let n = (tr.duration() / 0.001).ceil() as usize;
    let nearest = (0..=n)
        .map(|k| {
            let q = tr.state_at(k as f64 * 0.001).q;
            ((q[0] - 1.0 / 3.0).powi(2) + q[1].powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(nearest < 2e-3, "{nearest}");
}

#[test]
fn recheck_bounds_the_deviation_from_the_polyline() {
    let (w, _) = corner();
    let l = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
    let tol = 0.01;
    let o = TimingOptions {
        max_deviation: tol,
        ..Default::default()
    };
    let tr = time_parameterize_checked(&w, &l, &o, |_| true, 0.005).unwrap();
    // Distance to the polyline (its nearest segment).
    let dist = |q: &[f64]| {
        w.windows(2)
            .map(|s| {
                let (a, b) = (&s[0], &s[1]);
                let d = [b[0] - a[0], b[1] - a[1]];
                let lam = (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1])
                    / (d[0] * d[0] + d[1] * d[1]))
                    .clamp(0.0, 1.0);
                ((q[0] - a[0] - lam * d[0]).powi(2) + (q[1] - a[1] - lam * d[1]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let n = (tr.duration() / 0.001).ceil() as usize;
    let worst = (0..=n)
        .map(|k| dist(&tr.state_at(k as f64 * 0.001).q))
        .fold(0.0, f64::max);
    // Within the tolerance, up to the sampling of the check (0.005 rad steps).
    assert!(worst <= tol + 1e-3, "deviation {worst}");
    assert_eq!(tr.waypoint_times.len(), w.len());
}

#[test]
fn recheck_errors_are_named() {
    let (w, forbidden) = corner();
    let l = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
    let o = TimingOptions {
        max_deviation: f64::INFINITY,
        max_recheck_rounds: 0,
        ..Default::default()
    };
    let e = time_parameterize_checked(&w, &l, &o, |q| !forbidden(q), 0.01).unwrap_err();
    assert!(
        matches!(
            e,
            Error::RecheckFailed {
                rounds: 0,
                from: 0,
                to: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("after 0 round(s) of waypoint insertion"),
        "{e}"
    );

    // A waypoint the callback rejects.
    let e = time_parameterize_checked(&w, &l, &o, |q| q[1] < 0.9, 0.01).unwrap_err();
    assert_eq!(
        e.to_string(),
        "waypoint 2 is invalid (the validity callback rejects it)"
    );

    // The polyline itself is invalid: the midpoint of the first segment is in the box.
    let blocked = |q: &[f64]| q[0] > 0.45 && q[0] < 0.55 && q[1].abs() < 0.1;
    let o = TimingOptions {
        max_deviation: f64::INFINITY,
        ..Default::default()
    };
    let e = time_parameterize_checked(&w, &l, &o, |q| !blocked(q), 0.01).unwrap_err();
    assert!(
        matches!(e, Error::InvalidPolyline { from: 0, to: 1 }),
        "{e}"
    );
}

#[test]
fn recheck_with_duplicate_waypoints_reports_every_input_waypoint() {
    let (w, forbidden) = corner();
    let dup = vec![
        w[0].clone(),
        w[1].clone(),
        w[1].clone(),
        w[2].clone(),
        w[3].clone(),
        w[3].clone(),
    ];
    let valid = |q: &[f64]| !forbidden(q);
    let l = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
    let tr = time_parameterize_checked(&dup, &l, &TimingOptions::default(), valid, 0.01).unwrap();
    assert!(all_states_valid(&tr, valid));
    assert_valid(&tr, &dup, &[1.0, 1.0], &[3.0, 3.0]);
    assert_eq!(tr.waypoint_times[1], tr.waypoint_times[2]);
    assert_eq!(tr.waypoint_times[4], tr.waypoint_times[5]);
    assert!(tr.waypoint_times[2] < tr.waypoint_times[3]);
}

#[test]
fn recheck_keeps_a_clean_path_unchanged() {
    let (w, l) = (path7(), panda());
    let o = TimingOptions {
        max_deviation: f64::INFINITY,
        ..Default::default()
    };
    let a = time_parameterize(&w, &l, &o).unwrap();
    let b = time_parameterize_checked(&w, &l, &o, |_| true, 0.01).unwrap();
    assert_eq!(a.q, b.q);
    assert_eq!(a.waypoint_times, b.waypoint_times);
}
