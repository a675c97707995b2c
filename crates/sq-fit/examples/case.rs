//! Debug one synthetic case: `cargo run --release -p goalgrasp-sq-fit --example case -- <index> [seed] [mirror 0/1]`
use sq_fit::synthetic::{make_case, surface_error, CaseOptions};
use sq_fit::{recover, RecoverOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let i: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let mirror = args.get(3).is_none_or(|s| s == "1");
    let c = make_case(i, seed, &CaseOptions::default());
    let mut opts = RecoverOptions {
        mirror,
        ..RecoverOptions::default()
    };
    if !c.table_in_cloud {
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
