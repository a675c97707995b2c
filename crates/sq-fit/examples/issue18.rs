//! Issue 18 measurements: the complete YCB surfaces against their meshes' boxes,
//! the real clouds under rigid motions, the recover time of the 640 × 480
//! organized mug scene, and the worst of the study's views without a table.
//!
//! `cargo run --release -p goalgrasp-sq-fit --example issue18 -- [ycb|frame|time|cases [N] [SEED]|fittime [N] [SEED]]`
//!
//! `cases` prints the 30 worst of N views (as the study's no-table views, or its
//! table views with `TABLE=1`), each with the truncated score of the truth and of
//! the fit (a fit scoring worse than the truth is a search failure, better a
//! bias of the objective); fit options are overridden from the environment for
//! tuning: `HW`, `SW` (hidden and support weights), `MINSIG`, `K`, `MAXPTS`,
//! `REFINE`, `ITERS`, `SCREENPTS`, `EPS2` (the first two exponent starts only),
//! `EPSL="e1,e2;…"` (more starts), `SIL=0` (no silhouette without a table),
//! `NOVIS`, `SHOW` (rows printed), `VARIANT=clean|noout|nonoise`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use sq_fit::{recover, RecoverOptions, TriMesh};

fn ycb() {
    for name in [
        "003_cracker_box",
        "005_tomato_soup_can",
        "006_mustard_bottle",
        "025_mug",
        "011_banana",
    ] {
        let mesh = TriMesh::load_stl(common::data(&format!("meshes/ycb/{name}.stl"))).unwrap();
        let pts = mesh.sample_surface(4000, 18);
        let mut opts = RecoverOptions {
            mirror: false,
            use_table: false,
            ..RecoverOptions::default()
        };
        if let Some(v) = std::env::var("SW").ok().and_then(|v| v.parse().ok()) {
            opts.fit.support_weight = v;
        }
        if let Ok(v) = std::env::var("SIL") {
            opts.silhouette_without_table = v != "0";
        }
        let r = recover(&pts, Point3::origin(), &opts).unwrap();
        let sq = r.fit.superquadric;
        // the mesh's box in the fitted frame
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for v in &mesh.vertices {
            let l = sq.pose.inverse_transform_point(v).coords;
            lo = lo.inf(&l);
            hi = hi.sup(&l);
        }
        let obb = (hi - lo) * 0.5;
        // the mesh's own upright box: the yaw of least area (0.1° steps), z as is
        let (mut best, mut best_ext) = (f64::MAX, Vector3::zeros());
        for k in 0..900 {
            let a = (k as f64 * 0.1f64).to_radians();
            let (c, s) = (a.cos(), a.sin());
            let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
            for v in &mesh.vertices {
                let l = Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
                lo = lo.inf(&l);
                hi = hi.sup(&l);
            }
            let e = (hi - lo) * 0.5;
            if e.x * e.y < best {
                best = e.x * e.y;
                best_ext = e;
            }
        }
        println!(
            "  upright min-area box half extents {:.4?} (vertices {})",
            best_ext.as_slice(),
            mesh.vertices.len()
        );
        println!(
            "{name}: scale {:.4?} box {:.4?} diff mm {:.1?} eps {:.2?} used {} obj {}",
            sq.scale.as_slice(),
            obb.as_slice(),
            (sq.scale - obb).map(|v| v * 1e3).as_slice(),
            sq.epsilon,
            r.fit.stats.points_used,
            r.object_points.len()
        );
    }
}

fn motion(seed: u64) -> Isometry3<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let axis = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let rot = UnitQuaternion::from_scaled_axis(axis.normalize() * rng.random_range(0.2..3.0));
    let t = Translation3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    Isometry3::from_parts(t, rot)
}

fn frame() {
    for (file, table) in [
        ("clouds/pcd/milk_color.pcd", false),
        ("clouds/pcd/milk_color.pcd", true),
        ("clouds/pcd/table_scene_mug_stereo_textured.pcd", true),
    ] {
        let pcd = common::read_pcd(&common::data(file)).unwrap();
        let opts = RecoverOptions {
            use_table: table,
            ..RecoverOptions::default()
        };
        let base = recover(&pcd.points, Point3::origin(), &opts).unwrap();
        let b = base.fit.superquadric;
        // py/tests/test_fit.py's strict xfail: the view's 1–99 % quantiles inside the box + 5 mm
        let mut inside = true;
        for k in 0..3 {
            let mut v: Vec<f64> = base
                .object_points
                .iter()
                .map(|p| b.pose.inverse_transform_point(p)[k])
                .collect();
            v.sort_by(f64::total_cmp);
            let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
            inside &= q(0.99) < b.scale[k] + 5e-3 && q(0.01) > -b.scale[k] - 5e-3;
        }
        println!("{file} table {table}: holds the whole view (1-99 %, 5 mm): {inside}");
        for s in 0..4 {
            let m = motion(s);
            let pts: Vec<_> = pcd.points.iter().map(|p| m * p).collect();
            let r = recover(&pts, m * Point3::origin(), &opts).unwrap();
            let f = r.fit.superquadric;
            let moved = m * b.pose;
            println!(
                "{file} table {table} motion {s}: scale {:.4?} vs {:.4?}, eps {:.2?} vs {:.2?}, centre off {:.2} mm",
                f.scale.as_slice(),
                b.scale.as_slice(),
                f.epsilon,
                b.epsilon,
                (f.pose.translation.vector - moved.translation.vector).norm() * 1e3
            );
        }
    }
}

fn cases() {
    use rayon::prelude::*;
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let mut opts = RecoverOptions {
        use_table: false,
        mirror: false,
        ..RecoverOptions::default()
    };
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("HW") {
        opts.fit.hidden_weight = v;
    }
    if let Some(v) = env("SW") {
        opts.fit.support_weight = v;
    }
    if let Some(v) = env("MINSIG") {
        opts.fit.robust.min_sigma = v;
    }
    if let Some(v) = env("K") {
        opts.fit.robust.k = v;
    }
    if let Some(v) = env("MAXPTS") {
        opts.fit.max_points = v as usize;
    }
    if let Some(v) = env("REFINE") {
        opts.fit.starts.refine = v as usize;
    }
    if let Some(v) = env("ITERS") {
        opts.fit.max_iters = v as usize;
    }
    if let Some(v) = env("EPS3") {
        opts.fit.starts.epsilon.push([v, v]);
    }
    if std::env::var("EPS2").is_ok() {
        opts.fit.starts.epsilon.truncate(2);
    }
    if let Ok(v) = std::env::var("EPSL") {
        for pair in v.split(';') {
            let e: Vec<f64> = pair.split(',').map(|x| x.parse().unwrap()).collect();
            opts.fit.starts.epsilon.push([e[0], e[1]]);
        }
    }
    if let Some(v) = env("EPS4") {
        opts.fit.starts.epsilon.push([v, 0.3]);
        opts.fit.starts.epsilon.push([0.3, v]);
    }
    if let Some(v) = env("SCREENPTS") {
        opts.fit.starts.screen_points = v as usize;
    }
    if let Some(v) = env("SIL") {
        opts.silhouette_without_table = v != 0.0;
    }
    if env("NOVIS").is_some() {
        opts.visibility_ranking = false;
    }
    let mut rows: Vec<(usize, f64, String)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7ab1e ^ ((i as u64) << 20));
            let mut copts = sq_fit::synthetic::CaseOptions {
                table_every: 0,
                outliers: rng.random_range(0.01..0.03),
                ..Default::default()
            };
            match std::env::var("VARIANT").as_deref() {
                Ok("clean") => {
                    copts.outliers = 0.0;
                    copts.noise = None;
                }
                Ok("noout") => copts.outliers = 0.0,
                Ok("nonoise") => copts.noise = None,
                _ => {}
            }
            let table = std::env::var("TABLE").is_ok();
            if table {
                copts = sq_fit::synthetic::CaseOptions::default();
            }
            let c = sq_fit::synthetic::make_case(i, seed, &copts);
            let mut opts = opts.clone();
            if table {
                opts.use_table = true;
                opts.mirror = true;
            }
            let r = sq_fit::synthetic::run_case(&c, &opts, table).unwrap();
            let f = r.recovery.fit.superquadric;
            let d = nalgebra::Unit::new_normalize(c.truth.pose.translation.vector - c.camera.position().coords);
            let ext = |s: &sq_fit::Superquadric| s.support(&d) + s.support(&-d);
            let obj = &r.recovery.object_points;
            let lo = obj.iter().map(|p| p.coords.dot(&d)).fold(f64::MAX, f64::min);
            let hi = obj.iter().map(|p| p.coords.dot(&d)).fold(f64::MIN, f64::max);
            let score = |s: &sq_fit::Superquadric| {
                obj.iter().map(|p| s.radial_distance(p).powi(2).min(1.6e-5)).sum::<f64>() / obj.len() as f64 / 1.6e-5
            };
            let line = format!(
                "score truth {:.4} fit {:.4} | case {i:3} err {:.4} depth truth {:.4} fit {:.4} seen {:.4} | truth {:.3?} eps {:.2?} | fit {:.3?} eps {:.2?} pts {}",
                score(&c.truth),
                score(&f),
                r.error,
                ext(&c.truth),
                ext(&f),
                hi - lo,
                c.truth.scale.as_slice(),
                c.truth.epsilon,
                f.scale.as_slice(),
                f.epsilon,
                obj.len()
            );
            (i, r.error, line)
        })
        .collect();
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    let show = std::env::var("SHOW")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    for r in rows.iter().take(show) {
        println!("{}", r.2);
    }
    let mut e: Vec<f64> = rows.iter().map(|r| r.1).collect();
    e.sort_by(f64::total_cmp);
    println!(
        "median {:.4} p90 {:.4}",
        e[e.len() / 2],
        e[((e.len() - 1) as f64 * 0.9).round() as usize]
    );
}

fn time() {
    let pcd = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    for (mirror, label) in [(true, "default"), (false, "no mirror")] {
        let opts = RecoverOptions {
            mirror,
            ..RecoverOptions::default()
        };
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t = Instant::now();
            std::hint::black_box(recover(&pcd.points, Point3::origin(), &opts).unwrap());
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
        }
        let r = recover(&pcd.points, Point3::origin(), &opts).unwrap();
        println!(
            "mug scene 640x480, {label}: recover best of 7 {best:.1} ms (2 threads); one run's stages {:?}, {} fit iterations",
            r.timings, r.fit.stats.iterations
        );
    }
}

/// The summed fit time of the study's first N views without a table, recovered
/// one after another on one thread, the best of 3 per view: the study's own
/// median ms is taken beside the other views' rendering on the same pool.
fn fittime() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(40);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let mut opts = RecoverOptions {
        use_table: false,
        mirror: false,
        ..RecoverOptions::default()
    };
    opts.fit.parallel = false;
    let (mut fit_ms, mut total_ms) = (0.0, 0.0);
    for i in 0..n {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7ab1e ^ ((i as u64) << 20));
        let copts = sq_fit::synthetic::CaseOptions {
            table_every: 0,
            outliers: rng.random_range(0.01..0.03),
            ..Default::default()
        };
        let c = sq_fit::synthetic::make_case(i, seed, &copts);
        let (mut bf, mut bt) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..3 {
            let r = recover(&c.points, c.camera.position(), &opts).unwrap();
            bf = bf.min(r.timings.fit.as_secs_f64() * 1e3);
            bt = bt.min(r.timings.total.as_secs_f64() * 1e3);
        }
        fit_ms += bf;
        total_ms += bt;
    }
    println!(
        "{n} views without a table (seed {seed}), one thread, best of 3 each: fit {:.2} ms, recover {:.2} ms per view (mean)",
        fit_ms / n as f64,
        total_ms / n as f64
    );
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("ycb") => ycb(),
        Some("frame") => frame(),
        Some("time") => time(),
        Some("cases") => cases(),
        Some("fittime") => fittime(),
        _ => {
            ycb();
            frame();
            time();
        }
    }
}
