//! Debug one synthetic case: `cargo run --release -p goalgrasp-sq-fit --example case -- <index> [seed] [mirror 0/1|notable]`
//!
//! `notable`: the case as the study's no-table views draw and recover it (no table
//! in the cloud, none known, an outlier share of 1–3 %, no mirroring).
//! `EPSL="e1,e2;…"` adds exponent starts.
use sq_fit::synthetic::{make_case, surface_error, CaseOptions};
use sq_fit::{recover, RecoverOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let i: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let notable = args.get(3).is_some_and(|s| s == "notable");
    let mirror = !notable && args.get(3).is_none_or(|s| s == "1");
    let copts = if notable {
        CaseOptions::no_table(i, seed)
    } else {
        CaseOptions::default()
    };
    let c = make_case(i, seed, &copts);
    let mut opts = RecoverOptions {
        mirror,
        use_table: !notable,
        ..RecoverOptions::default()
    };
    if let Ok(v) = std::env::var("EPSL") {
        // more exponent starts, "e1,e2;e1,e2"
        for pair in v.split(';') {
            let e: Vec<f64> = pair.split(',').filter_map(|x| x.parse().ok()).collect();
            if let [e1, e2] = e[..] {
                opts.fit.starts.epsilon.push([e1, e2]);
            }
        }
    }
    if !c.table_in_cloud && !notable {
        opts.cloud.known_table = Some(c.table);
    }
    println!(
        "truth: t {:.3?} scale {:.4?} eps {:.2?} rot {:.2?}",
        c.truth.pose.translation.vector.as_slice(),
        c.truth.scale.as_slice(),
        c.truth.epsilon,
        c.truth.pose.rotation.euler_angles()
    );
    println!(
        "camera {:.3?}, {} points, table in cloud {}",
        c.camera.position().coords.as_slice(),
        c.points.len(),
        c.table_in_cloud
    );
    match recover(&c.points, c.camera.position(), &opts) {
        Ok(r) => {
            let s = r.fit.superquadric;
            println!(
                "fit:   t {:.3?} scale {:.4?} eps {:.2?} rot {:.2?}",
                s.pose.translation.vector.as_slice(),
                s.scale.as_slice(),
                s.epsilon,
                s.pose.rotation.euler_angles()
            );
            println!("stats {:?}", r.fit.stats);
            println!(
                "table {:?} sym plane {:?} score {:?}",
                r.table, r.symmetry_plane, r.symmetry_score
            );
            println!(
                "object pts {} fitted {} others {:?}",
                r.object_points.len(),
                r.fitted_points.len(),
                r.other_clusters.iter().map(|c| c.len()).collect::<Vec<_>>()
            );
            println!("timings {:?}", r.timings);
            println!("err {:.4}", surface_error(&s, &c.truth, 0.0125));
            let vc = sq_fit::view::ViewCheck::new(
                &r.object_points,
                c.camera.position(),
                &opts.symmetry.view(),
            );
            println!(
                "visibility violation fit {:.4} truth {:.4}",
                vc.violation(&s),
                vc.violation(&c.truth)
            );
            if let Some(pl) = r.symmetry_plane {
                println!(
                    "true center signed distance to sym plane: {:.4}",
                    pl.signed_distance(&c.truth.center())
                );
            }
        }
        Err(e) => println!("error {e}"),
    }
}
