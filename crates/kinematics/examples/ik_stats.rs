//! IK statistics on the example-robot-data Panda (chain `panda_link0 →
//! panda_hand_tcp`): solves N FK-generated (hence reachable) poses, prints the
//! solve rate and median / mean / p90 / p99 / max time per solve, the largest
//! iteration count, and checks every solution by FK (position within 1e-5 m,
//! rotation within 1e-4 rad, joints within limits). Exits non-zero if any
//! returned solution fails the check.
//!
//! ```text
//! cargo run --release -p goalgrasp-kinematics --example ik_stats -- [N] [--init mid|random] [--seed S] [--json PATH] [--dump PATH]
//! ```
//!
//! `--dump PATH` writes every target and result bit for bit (hex of the f64s), to
//! check that an optimization leaves the arithmetic unchanged (`cmp` two dumps).
//!
//! Targets: `q` uniform within the limits from `ChaCha8Rng(seed)`, target = FK(q).
//! Initial guess: the middle of the joint ranges (TRAC-IK peer: "seed=mid-range")
//! or an independent random configuration (`--init random`). Restart seed of
//! solve `i`: `i`. Times are wall time of `Model::ik` alone (`Instant`).

use std::process::ExitCode;
use std::time::Instant;

use kinematics::{IkOptions, Model, PackageRoots, RobotDescription};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const ERD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data"
);
const PANDA_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
);
const POS_TOL: f64 = 1e-5;
const ROT_TOL: f64 = 1e-4;

struct Args {
    n: usize,
    random_init: bool,
    seed: u64,
    json: Option<String>,
    dump: Option<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        n: 10_000,
        random_init: false,
        seed: 1,
        json: None,
        dump: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        match s.as_str() {
            "--init" => match it.next().as_deref() {
                Some("mid") => a.random_init = false,
                Some("random") => a.random_init = true,
                other => return Err(format!("--init wants mid|random, got {other:?}")),
            },
            "--seed" => {
                a.seed = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--seed wants an integer")?
            }
            "--json" => a.json = Some(it.next().ok_or("--json wants a path")?),
            "--dump" => a.dump = Some(it.next().ok_or("--dump wants a path")?),
            "-h" | "--help" => return Err(
                "usage: ik_stats [N] [--init mid|random] [--seed S] [--json PATH] [--dump PATH]"
                    .into(),
            ),
            v => a.n = v.parse().map_err(|_| format!("unknown argument {v:?}"))?,
        }
    }
    if a.n == 0 {
        return Err("N must be positive".into());
    }
    Ok(a)
}

fn load() -> Result<Model, kinematics::Error> {
    let mut roots = PackageRoots::default();
    roots.dirs.push(ERD.into());
    RobotDescription::from_urdf_file(PANDA_URDF, &roots)?.chain("panda_link0", "panda_hand_tcp")
}

/// Position and rotation error of FK(q) against `target`.
fn pose_errors(
    model: &Model,
    data: &mut kinematics::Data,
    q: &[f64],
    target: &nalgebra::Isometry3<f64>,
) -> (f64, f64) {
    let Ok(pose) = model.fk(data, q) else {
        return (f64::INFINITY, f64::INFINITY);
    };
    let dp = (pose.translation.vector - target.translation.vector).norm();
    let dr = pose.rotation.angle_to(&target.rotation);
    (dp, dr)
}

fn quantile(sorted: &[f64], f: f64) -> f64 {
    sorted[((f * sorted.len() as f64) as usize).min(sorted.len() - 1)]
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let model = match load() {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: cannot load {PANDA_URDF}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut data = model.data();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let n = args.n;
    let dof = model.dof();
    let mut targets = Vec::with_capacity(n);
    let mut inits = Vec::with_capacity(n);
    let mut q = vec![0.0; dof];
    for _ in 0..n {
        model.random_configuration(&mut rng, &mut q);
        targets.push(model.fk(&mut data, &q).expect("random q is finite"));
    }
    for _ in 0..n {
        model.random_configuration(&mut rng, &mut q);
        inits.push(q.clone());
    }

    let base = IkOptions::default();
    // warm-up (page in code, caches): not timed, not counted
    for (i, t) in targets.iter().take(200).enumerate() {
        let o = IkOptions {
            seed: i as u64,
            ..base.clone()
        };
        let _ = model.ik(&mut data, t, None, &o);
    }

    let mut times = Vec::with_capacity(n);
    let mut times_ok = Vec::with_capacity(n);
    let (mut solved, mut bad, mut max_iter, mut max_restarts) = (0usize, 0usize, 0usize, 0usize);
    let (mut sum_iter, mut max_dp, mut max_dr) = (0usize, 0.0f64, 0.0f64);
    // solves by number of restarts: 0, 1, 2–4, 5+
    let mut by_restarts = [0usize; 4];
    let mut check_data = model.data();
    let mut dump = String::new();
    let hex = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:016x}", x.to_bits()))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (i, t) in targets.iter().enumerate() {
        let o = IkOptions {
            seed: i as u64,
            ..base.clone()
        };
        let init = args.random_init.then_some(inits[i].as_slice());
        let t0 = Instant::now();
        let r = model.ik(&mut data, t, init, &o);
        let dt = t0.elapsed().as_secs_f64();
        times.push(dt);
        if args.dump.is_some() {
            let (p, r4) = (t.translation.vector, t.rotation.coords);
            dump += &format!("{i} target {} {}\n", hex(p.as_slice()), hex(r4.as_slice()));
            match &r {
                Ok(s) => {
                    dump += &format!(
                        "{i} ok {} {} {} {:016x} {:016x}\n",
                        s.iterations,
                        s.restarts,
                        hex(&s.q),
                        s.position_error.to_bits(),
                        s.rotation_error.to_bits()
                    )
                }
                Err(e) => dump += &format!("{i} err {e}\n"),
            }
        }
        if let Ok(sol) = r {
            solved += 1;
            times_ok.push(dt);
            max_iter = max_iter.max(sol.iterations);
            max_restarts = max_restarts.max(sol.restarts);
            sum_iter += sol.iterations;
            by_restarts[match sol.restarts {
                0 => 0,
                1 => 1,
                2..=4 => 2,
                _ => 3,
            }] += 1;
            let (dp, dr) = pose_errors(&model, &mut check_data, &sol.q, t);
            max_dp = max_dp.max(dp);
            max_dr = max_dr.max(dr);
            if !(dp <= POS_TOL && dr <= ROT_TOL && model.within_limits(&sol.q, 0.0)) {
                bad += 1;
                if bad <= 5 {
                    eprintln!(
                        "check FAILED on target {i}: pos err {dp:.3e} m, rot err {dr:.3e} rad, q {:?}",
                        sol.q
                    );
                }
            }
        }
    }
    let mean = times.iter().sum::<f64>() / n as f64;
    times.sort_by(f64::total_cmp);
    times_ok.sort_by(f64::total_cmp);
    let us = 1e6;
    let rate = solved as f64 / n as f64;
    let init_name = if args.random_init {
        "random"
    } else {
        "mid-range"
    };
    println!(
        "Panda panda_link0 -> panda_hand_tcp, {n} FK-generated targets (seed {}), init {init_name}, IkOptions::default()",
        args.seed
    );
    println!(
        "solved {solved}/{n} ({:.2}%), failures {}",
        100.0 * rate,
        n - solved
    );
    println!(
        "time per solve (all calls): median {:.2} us, mean {:.2} us, p90 {:.2} us, p99 {:.2} us, max {:.2} us",
        quantile(&times, 0.5) * us,
        mean * us,
        quantile(&times, 0.9) * us,
        quantile(&times, 0.99) * us,
        times[n - 1] * us
    );
    if !times_ok.is_empty() {
        println!(
            "time per solve (successes): median {:.2} us, p99 {:.2} us",
            quantile(&times_ok, 0.5) * us,
            quantile(&times_ok, 0.99) * us
        );
    }
    println!(
        "iterations: max {max_iter}, mean {:.1}; restarts: max {max_restarts}",
        sum_iter as f64 / solved.max(1) as f64
    );
    println!(
        "solved after restarts 0 / 1 / 2-4 / 5+: {} / {} / {} / {} (% of N: {:.1} / {:.1} / {:.1} / {:.1})",
        by_restarts[0],
        by_restarts[1],
        by_restarts[2],
        by_restarts[3],
        100.0 * by_restarts[0] as f64 / n as f64,
        100.0 * by_restarts[1] as f64 / n as f64,
        100.0 * by_restarts[2] as f64 / n as f64,
        100.0 * by_restarts[3] as f64 / n as f64
    );
    println!(
        "FK check of every solution: max pos err {max_dp:.2e} m (tol {POS_TOL:.0e}), max rot err {max_dr:.2e} rad (tol {ROT_TOL:.0e}), failed checks {bad}"
    );
    if let Some(path) = &args.json {
        let j = serde_json::json!({
            "n": n, "seed": args.seed, "init": init_name, "solved": solved, "solve_rate": rate,
            "median_us": quantile(&times, 0.5) * us, "mean_us": mean * us,
            "p90_us": quantile(&times, 0.9) * us, "p99_us": quantile(&times, 0.99) * us,
            "max_us": times[n - 1] * us, "max_iterations": max_iter, "max_restarts": max_restarts,
            "solved_by_restarts_0_1_2to4_5plus": by_restarts,
            "max_position_error": max_dp, "max_rotation_error": max_dr, "failed_checks": bad,
        });
        if let Err(e) = std::fs::write(path, format!("{j:#}\n")) {
            eprintln!("error: cannot write {path}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if let Some(path) = &args.dump {
        if let Err(e) = std::fs::write(path, &dump) {
            eprintln!("error: cannot write {path}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if bad > 0 {
        eprintln!("error: {bad} solutions failed the FK/limits check");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
