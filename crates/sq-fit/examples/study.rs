//! The synthetic study of issue 3: random superquadrics on a table, one noisy view,
//! recovered with and without symmetry completion; and (issue 18) the same shapes
//! seen without a table: no table in the cloud, none known, 1–3 % outliers.
//!
//! `cargo run --release -p goalgrasp-sq-fit --example study -- [cases] [seed] [table|notable|both]`
//! (default 200 cases, seed 2026, both; `VERBOSE=1` prints every case).

use std::time::Instant;

use rayon::prelude::*;
use sq_fit::synthetic::{make_case, run_case, CaseOptions};
use sq_fit::RecoverOptions;

fn pct(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

struct Row {
    error: f64,
    floor: f64,
    ms: [f64; 4],
    mirrored: bool,
}

fn run(
    label: &str,
    n: usize,
    seed: u64,
    copts: &(dyn Fn(usize) -> CaseOptions + Sync),
    opts: &RecoverOptions,
    known_table: bool,
) {
    let verbose = std::env::var("VERBOSE").is_ok();
    let t = Instant::now();
    let rows: Vec<(usize, Result<Row, String>)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let c = make_case(i, seed, &copts(i));
            let r = run_case(&c, opts, known_table).map(|r| {
                let tm = r.recovery.timings;
                Row {
                    error: r.error,
                    floor: r.floor,
                    ms: [tm.preprocess, tm.symmetry, tm.fit, tm.total]
                        .map(|d| d.as_secs_f64() * 1e3),
                    mirrored: r.recovery.symmetry_plane.is_some(),
                }
            });
            (i, r.map_err(|e| e.to_string()))
        })
        .collect();
    let ok: Vec<&Row> = rows.iter().filter_map(|r| r.1.as_ref().ok()).collect();
    for (i, r) in &rows {
        match r {
            Ok(r) if verbose => {
                let c = make_case(*i, seed, &copts(*i));
                println!(
                    "case {i:3} err {:.4} mirrored {} table_in_cloud {} eps {:.2?} scale {:.3?} total {:.1} ms",
                    r.error, r.mirrored, c.table_in_cloud, c.truth.epsilon, c.truth.scale.as_slice(), r.ms[3]
                );
            }
            Ok(_) => {}
            Err(e) => println!("case {i}: error {e}"),
        }
    }
    let errs: Vec<f64> = ok.iter().map(|r| r.error).collect();
    let floors: Vec<f64> = ok.iter().map(|r| r.floor).collect();
    let col = |k: usize| pct(&ok.iter().map(|r| r.ms[k]).collect::<Vec<_>>(), 0.5);
    println!(
        "{label}: {n} cases (seed {seed}), {} failed; Chamfer/a_max median {:.4} p90 {:.4} max {:.4} (metric floor median {:.4}); mirrored {}; median ms: preprocess {:.2} symmetry {:.2} fit {:.2} total {:.2} (wall {:.1} s, 2 threads)",
        n - ok.len(),
        pct(&errs, 0.5),
        pct(&errs, 0.9),
        errs.iter().cloned().fold(0.0, f64::max),
        pct(&floors, 0.5),
        ok.iter().filter(|r| r.mirrored).count(),
        col(0),
        col(1),
        col(2),
        col(3),
        t.elapsed().as_secs_f64()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let mode = args.get(3).map_or("both", String::as_str);
    if mode != "notable" {
        let copts = CaseOptions::default();
        for (mirror, ranking) in [(true, true), (false, true), (false, false)] {
            let opts = RecoverOptions {
                mirror,
                visibility_ranking: ranking,
                ..RecoverOptions::default()
            };
            let label = format!("table: mirror={mirror} visibility_ranking={ranking}");
            run(&label, n, seed, &|_| copts.clone(), &opts, true);
        }
    }
    if mode != "table" {
        // as `fit --no-table` runs: no table looked for, none known, no mirroring
        let opts = RecoverOptions {
            use_table: false,
            mirror: false,
            ..RecoverOptions::default()
        };
        run(
            "no table (1-3 % outliers, camera known)",
            n,
            seed,
            &|i| CaseOptions::no_table(i, seed),
            &opts,
            false,
        );
    }
}
