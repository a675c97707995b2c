//! Agreement with the `toppra` PyPI package on seeded random Panda paths
//! (`tests/fixtures/toppra.json`, made by `scripts/make_toppra_fixtures.py`): same spline,
//! same limits, toppra on the crate's default grid and on its own default grid.

use serde_json::Value;
use trajectory::{time_parameterize, AccelLimit, Limits, TimingOptions, Trajectory};

const FIXTURE: &str = include_str!("fixtures/toppra.json");

/// Allowed duration ratio against toppra.
const MAX_RATIO: f64 = 1.05;
/// Limits must hold at every sample within 1 %.
const LIMIT_SLACK: f64 = 1.01;
/// `q(waypoint_time)` must be this close to the waypoint (rad).
const WAYPOINT_TOL: f64 = 1e-6;

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

struct Case {
    name: String,
    waypoints: Vec<Vec<f64>>,
    limits: Limits,
    opts: TimingOptions,
    toppra: f64,
    toppra_default_grid: f64,
}

fn cases() -> (Value, Vec<Case>) {
    let root: Value = serde_json::from_str(FIXTURE).expect("fixture parses");
    let vel = floats(&root["velocity_limits"]);
    let cases = root["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| {
            let acceleration = match &c["acceleration"] {
                Value::Number(n) => AccelLimit::Uniform(n.as_f64().expect("number")),
                v => AccelLimit::PerJoint(floats(v)),
            };
            Case {
                name: c["name"].as_str().expect("name").to_owned(),
                waypoints: c["waypoints"]
                    .as_array()
                    .expect("waypoints")
                    .iter()
                    .map(floats)
                    .collect(),
                limits: Limits::new(vel.clone(), acceleration),
                opts: TimingOptions {
                    velocity_scale: c["velocity_scale"].as_f64().expect("scale"),
                    acceleration_scale: c["acceleration_scale"].as_f64().expect("scale"),
                    ..Default::default()
                },
                toppra: c["toppra_duration"].as_f64().expect("duration"),
                toppra_default_grid: c["toppra_default_grid_duration"]
                    .as_f64()
                    .expect("duration"),
            }
        })
        .collect();
    (root, cases)
}

/// The scaled per-joint limits of a case.
fn scaled(c: &Case) -> (Vec<f64>, Vec<f64>) {
    let dof = c.limits.velocity.len();
    let v = c
        .limits
        .velocity
        .iter()
        .map(|v| v * c.opts.velocity_scale)
        .collect();
    let a = match &c.limits.acceleration {
        AccelLimit::Uniform(a) => vec![*a; dof],
        AccelLimit::PerJoint(a) => a.clone(),
    };
    (v, a.iter().map(|a| a * c.opts.acceleration_scale).collect())
}

/// Every property the issue asks of a trajectory; returns a description of the first failure.
fn check(c: &Case, tr: &Trajectory) -> Result<(), String> {
    let (v, a) = scaled(c);
    let dof = tr.dof;
    let n = tr.len();
    if tr.q.len() != n * dof || tr.qd.len() != n * dof || tr.qdd.len() != n * dof {
        return Err("array lengths".into());
    }
    if tr.t[0] != 0.0 {
        return Err(format!("first sample at {}", tr.t[0]));
    }
    for w in tr.t.windows(2) {
        let dt = w[1] - w[0];
        if !(dt > 0.0 && dt <= 0.01 + 1e-12) {
            return Err(format!("samples {dt} s apart at t = {}", w[0]));
        }
    }
    for k in 0..n {
        for j in 0..dof {
            let (qd, qdd) = (tr.qd_row(k)[j], tr.qdd_row(k)[j]);
            if qd.abs() > LIMIT_SLACK * v[j] {
                return Err(format!(
                    "sample {k} (t = {:.3}): |qd[{j}]| = {} > 1.01 × {}",
                    tr.t[k], qd, v[j]
                ));
            }
            if qdd.abs() > LIMIT_SLACK * a[j] {
                return Err(format!(
                    "sample {k} (t = {:.3}): |qdd[{j}]| = {} > 1.01 × {}",
                    tr.t[k], qdd, a[j]
                ));
            }
        }
    }
    if tr
        .qd_row(0)
        .iter()
        .chain(tr.qd_row(n - 1))
        .any(|&x| x != 0.0)
    {
        return Err("not at rest at both ends".into());
    }
    let first = &c.waypoints[0];
    let last = &c.waypoints[c.waypoints.len() - 1];
    let d0 = max_abs_diff(tr.q_row(0), first);
    let d1 = max_abs_diff(tr.q_row(n - 1), last);
    if d0 > WAYPOINT_TOL || d1 > WAYPOINT_TOL {
        return Err(format!("ends off the waypoints by {d0}, {d1}"));
    }
    if tr.waypoint_times.len() != c.waypoints.len() {
        return Err("one waypoint time per waypoint".into());
    }
    for (i, (w, &t)) in c.waypoints.iter().zip(&tr.waypoint_times).enumerate() {
        if i > 0 && t < tr.waypoint_times[i - 1] {
            return Err(format!("waypoint {i} passed before waypoint {}", i - 1));
        }
        let d = max_abs_diff(&tr.state_at(t).q, w);
        if d > WAYPOINT_TOL {
            return Err(format!("q(t_{i} = {t}) is {d} rad from waypoint {i}"));
        }
    }
    if tr.waypoint_times[0] != 0.0 || *tr.waypoint_times.last().unwrap() != tr.duration() {
        return Err("first/last waypoint times".into());
    }
    Ok(())
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn quantiles(mut r: Vec<f64>) -> String {
    r.sort_by(|a, b| a.total_cmp(b));
    format!(
        "min {:.4}, median {:.4}, max {:.4}",
        r[0],
        r[r.len() / 2],
        r[r.len() - 1]
    )
}

#[test]
fn agrees_with_toppra() {
    let (root, cases) = cases();
    assert!(cases.len() >= 20, "{} cases", cases.len());
    let mut ratios = Vec::new();
    let mut ratios_default = Vec::new();
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    for c in &cases {
        match time_parameterize(&c.waypoints, &c.limits, &c.opts) {
            Ok(tr) => {
                if let Err(e) = check(c, &tr) {
                    failures.push(format!("{}: {e}", c.name));
                }
                let r = tr.duration() / c.toppra;
                let rd = tr.duration() / c.toppra_default_grid;
                lines.push(format!(
                    "{:>18}: {:.4} s, toppra {:.4} s ({r:.4}), default grid {:.4} s ({rd:.4})",
                    c.name,
                    tr.duration(),
                    c.toppra,
                    c.toppra_default_grid
                ));
                if r.max(rd) > MAX_RATIO {
                    failures.push(format!("{}: duration ratio {r:.4} / {rd:.4}", c.name));
                }
                ratios.push(r);
                ratios_default.push(rd);
            }
            Err(e) => failures.push(format!("{}: {e}", c.name)),
        }
    }
    let summary = format!(
        "toppra {}: ratio to toppra on the same grid: {}; on toppra's default grid: {}\n{}",
        root["toppra_version"],
        quantiles(ratios.clone()),
        quantiles(ratios_default.clone()),
        lines.join("\n")
    );
    eprintln!("{summary}");
    assert!(failures.is_empty(), "{}\n{summary}", failures.join("\n"));
}
