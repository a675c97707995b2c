//! Stage timings on synthetic cases, best of several repetitions, one thread:
//! `cargo run --release -p goalgrasp-sq-fit --example timing`
use std::time::Instant;

use sq_fit::synthetic::{make_case, CaseOptions};
use sq_fit::{fit, recover, RecoverOptions};

fn best<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let copts = CaseOptions {
        table_every: 0,
        ..CaseOptions::default()
    };
    for i in 1..6 {
        let c = make_case(i, 2026, &copts);
        let mut opts = RecoverOptions::default();
        opts.fit.parallel = false;
        opts.cloud.known_table = Some(c.table);
        let r = recover(&c.points, c.camera.position(), &opts).unwrap();
        let pts = r.object_points.clone();
        let fo = sq_fit::fit::FitOptions {
            table: Some(c.table),
            parallel: false,
            ..Default::default()
        };
        let t_fit = best(5, || {
            fit::fit(&pts, &fo).unwrap();
        });
        let vc = sq_fit::view::ViewCheck::new(&pts, c.camera.position(), &opts.symmetry.view());
        let t_vis = best(5, || {
            std::hint::black_box(vc.violation(&r.fit.superquadric));
        });
        let t_rec = best(5, || {
            recover(&c.points, c.camera.position(), &opts).unwrap();
        });
        let stats = fit::fit(&pts, &fo).unwrap().fit.stats;
        let tm = r.timings;
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "  stages: preprocess {:.2} ms, symmetry {:.2} ms, fit(s) {:.2} ms, mirrored kept: {}",
            ms(tm.preprocess),
            ms(tm.symmetry),
            ms(tm.fit),
            r.symmetry_plane.is_some()
        );
        println!(
            "case {i}: {} cloud pts, {} object pts; fit {:.2} ms ({} iters), violation {:.3} ms, recover {:.2} ms",
            c.points.len(),
            pts.len(),
            t_fit,
            stats.iterations,
            t_vis,
            t_rec
        );
    }
}
