//! Side by side with EMS (Liu et al., CVPR 2022), issue 3: the same clouds —
//! synthetic single views of random superquadrics with Kinect noise and 2 %
//! outliers, no table, 1,500 points each — fitted by EMS (its own Python code,
//! fetched beside the project and run by `scripts/peer_ems.py`) and by us.
//!
//! ```text
//! cargo run --release -p goalgrasp-sq-fit --example ems_compare -- write DIR [N] [SEED]
//! python scripts/peer_ems.py DIR --ems PATH/TO/EMS-superquadric_fitting/Python/src
//! cargo run --release -p goalgrasp-sq-fit --example ems_compare -- score DIR
//! ```
//! `write` puts `cloud_<i>.npy` and `truth.json` (the true superquadrics) in DIR;
//! `score` fits each cloud with [`sq_fit::recover`] (no table, one thread; the
//! best of 3 timings) and prints the Chamfer distance between fitted and true
//! surfaces over the longest true semi-axis, median and 90th percentile, and the
//! median times of both, from DIR/ems.json.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use sq_fit::synthetic::{make_case, surface_error, CaseOptions};
use sq_fit::{recover, RecoverOptions, Superquadric};

const POINTS: usize = 1500;

fn write_npy(path: &Path, pts: &[Point3<f64>]) -> std::io::Result<()> {
    let mut header = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, 3), }}",
        pts.len()
    );
    // magic (6) + version (2) + length (2) + header, padded to 64 with a newline
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for p in pts {
        for v in [p.x, p.y, p.z] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, out)
}

fn read_npy(path: &Path) -> Vec<Point3<f64>> {
    let b = std::fs::read(path).expect("cloud file");
    let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
    b[10 + hl..]
        .chunks_exact(24)
        .map(|c| {
            let f = |k: usize| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap());
            Point3::new(f(0), f(1), f(2))
        })
        .collect()
}

fn rows(iso: &Isometry3<f64>) -> Vec<Vec<f64>> {
    let m = iso.to_homogeneous();
    (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect()
}

fn sq_of(v: &Value) -> Superquadric {
    let f = |k: &str, i: usize| v[k][i].as_f64().unwrap();
    let p = &v["pose"];
    let m = Matrix3::from_fn(|r, c| p[r][c].as_f64().unwrap());
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m));
    let t = Translation3::new(
        p[0][3].as_f64().unwrap(),
        p[1][3].as_f64().unwrap(),
        p[2][3].as_f64().unwrap(),
    );
    // EMS may return exponents a little beyond 2 (it bounds them at 2): clamp to valid
    let e = |i: usize| f("epsilon", i).clamp(0.1, 2.0);
    Superquadric::new(
        Isometry3::from_parts(t, rot),
        Vector3::new(f("scale", 0), f("scale", 1), f("scale", 2)),
        [e(0), e(1)],
    )
    .expect("a valid superquadric")
}

fn pct(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn write(dir: &Path, n: usize, seed: u64) {
    std::fs::create_dir_all(dir).unwrap();
    let copts = CaseOptions {
        table_every: 0,
        ..CaseOptions::default()
    };
    let mut truth = Vec::new();
    for i in 0..n {
        let c = make_case(i, seed, &copts);
        // a seeded subset of POINTS points (all of them if fewer)
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ i as u64);
        let mut pts = c.points.clone();
        for k in 0..pts.len().min(POINTS) {
            let j = rng.random_range(k..pts.len());
            pts.swap(k, j);
        }
        pts.truncate(POINTS);
        write_npy(&dir.join(format!("cloud_{i}.npy")), &pts).unwrap();
        let t = &c.truth;
        truth.push(json!({
            "cloud": format!("cloud_{i}.npy"),
            "camera": [c.camera.position().x, c.camera.position().y, c.camera.position().z],
            "scale": [t.scale.x, t.scale.y, t.scale.z],
            "epsilon": t.epsilon,
            "pose": rows(&t.pose),
        }));
    }
    std::fs::write(dir.join("truth.json"), Value::Array(truth).to_string()).unwrap();
    println!("{n} clouds of up to {POINTS} points in {}", dir.display());
}

fn score(dir: &Path) {
    let truth: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let ems: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ems.json")).unwrap()).unwrap();
    let mut opts = RecoverOptions {
        use_table: false,
        mirror: false,
        ..RecoverOptions::default()
    };
    opts.fit.parallel = false;
    let (mut e_ours, mut e_ems, mut t_ours, mut t_ems) = (vec![], vec![], vec![], vec![]);
    for (t, e) in truth.iter().zip(&ems) {
        let tr = sq_of(t);
        let pts = read_npy(&dir.join(t["cloud"].as_str().unwrap()));
        let cam = Point3::new(
            t["camera"][0].as_f64().unwrap(),
            t["camera"][1].as_f64().unwrap(),
            t["camera"][2].as_f64().unwrap(),
        );
        let mut best = f64::INFINITY;
        let mut fit = None;
        for _ in 0..3 {
            let t0 = Instant::now();
            let r = recover(&pts, cam, &opts);
            best = best.min(t0.elapsed().as_secs_f64() * 1e3);
            fit = Some(r);
        }
        let ours = match fit.unwrap() {
            Ok(r) => surface_error(&r.fit.superquadric, &tr, 0.0125),
            Err(_) => f64::INFINITY,
        };
        let theirs = surface_error(&sq_of(e), &tr, 0.0125);
        println!(
            "{}: ours {:.4} in {:.2} ms, EMS {:.4} in {:.1} ms",
            t["cloud"].as_str().unwrap(),
            ours,
            best,
            theirs,
            e["time_ms"].as_f64().unwrap()
        );
        e_ours.push(ours);
        e_ems.push(theirs);
        t_ours.push(best);
        t_ems.push(e["time_ms"].as_f64().unwrap());
    }
    let (mo, me) = (pct(&t_ours, 0.5), pct(&t_ems, 0.5));
    println!(
        "{} clouds: Chamfer/a_max median ours {:.4} EMS {:.4}, p90 ours {:.4} EMS {:.4}; median time ours {:.2} ms EMS {:.1} ms: {:.0}x faster",
        e_ours.len(),
        pct(&e_ours, 0.5),
        pct(&e_ems, 0.5),
        pct(&e_ours, 0.9),
        pct(&e_ems, 0.9),
        mo,
        me,
        me / mo
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(args.get(2).map_or("target/ems", String::as_str));
    match args.get(1).map(String::as_str) {
        Some("write") => write(
            &dir,
            args.get(3).and_then(|s| s.parse().ok()).unwrap_or(20),
            args.get(4).and_then(|s| s.parse().ok()).unwrap_or(2026),
        ),
        Some("score") => score(&dir),
        _ => eprintln!("usage: ems_compare write DIR [N] [SEED] | score DIR"),
    }
}
