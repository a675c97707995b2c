//! A seeded slice of the synthetic study (the full 200-case study with and without
//! symmetry completion is `examples/study.rs`): random superquadrics on a table,
//! one Kinect-noise view, 2 % outliers, every fourth with the table in the cloud.

use sq_fit::synthetic::{make_case, run_case, CaseOptions};
use sq_fit::RecoverOptions;

#[test]
fn median_and_p90_shape_error_meet_the_targets() {
    let n = 32;
    let copts = CaseOptions::default();
    let opts = RecoverOptions::default();
    let mut errs: Vec<f64> = (0..n)
        .map(|i| {
            run_case(&make_case(i, 2026, &copts), &opts, true)
                .unwrap()
                .error
        })
        .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs[n / 2];
    let p90 = errs[(n as f64 * 0.9) as usize];
    println!(
        "{n} cases: median {median:.4}, p90 {p90:.4}, max {:.4}",
        errs[n - 1]
    );
    assert!(median <= 0.01, "median Chamfer/a_max {median}");
    assert!(p90 <= 0.05, "p90 Chamfer/a_max {p90}");
}
