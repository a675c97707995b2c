//! The answers of the batch commands (`fk`, `ik`, `motion`) to the text they
//! read from stdin, apart from reading it: the CLI calls these on stdin, the
//! fuzz target `stdin` on any bytes. Every vector, pose and request is
//! checked before work starts on it; a bad entry is that entry's error.

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{json, Value};

use goalgrasp::birrt::PlannerOptions;
use goalgrasp::kinematics::{frame::isometry_from_rows, CollisionWorld, Frame, IkOptions, Model};
use goalgrasp::motion::timing::{time_path, TimingSpec};
use goalgrasp::motion::{plan_path, MotionOptions};

/// Most requests one `motion` call may read (bounds time and memory).
pub const MAX_REQUESTS: usize = 10_000;

/// Parses `text` as JSON of type `T`, naming `what` was expected.
///
/// # Errors
/// The text is not JSON of that shape.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T> {
    serde_json::from_str(text)
        .map_err(|e| anyhow::anyhow!("stdin is not a JSON array of {what}: {e}"))
}

/// `fk`: for each joint vector of `text` (a JSON array of them), the pose,
/// the Jacobian and the manipulability, written to `out` as one JSON array,
/// each answer as it is computed.
///
/// # Errors
/// The text is not an array of joint vectors, or one of them does not fit the
/// chain (checked for all before the first answer is written, so an error
/// leaves no partial array), or `out` fails.
pub fn fk_answers(m: &Model, text: &str, out: &mut impl std::io::Write) -> Result<()> {
    let qs: Vec<Vec<f64>> = parse_json(text, "joint vectors")?;
    for (i, q) in qs.iter().enumerate() {
        m.check_q(q).with_context(|| format!("joint vector {i}"))?;
    }
    // Each answer is written as it is computed: held as one JSON value, 10⁶
    // answers took 3.2 GB, about 80 times their input.
    let mut d = m.data();
    out.write_all(b"[")?;
    for (i, q) in qs.iter().enumerate() {
        let pose = m
            .fk(&mut d, q)
            .with_context(|| format!("joint vector {i}"))?;
        let j = m.jacobian(&mut d, q)?.clone();
        let w = goalgrasp::kinematics::manipulability_of(&j);
        let rows = Frame::from_isometry(&pose).to_rows();
        let jac: Vec<Vec<f64>> = (0..6)
            .map(|r| (0..m.dof()).map(|c| j[(r, c)]).collect())
            .collect();
        if i > 0 {
            out.write_all(b",")?;
        }
        serde_json::to_writer(
            &mut *out,
            &json!({ "pose": rows, "jacobian": jac, "manipulability": w }),
        )?;
    }
    out.write_all(b"]\n")?;
    Ok(())
}

/// How far from orthonormal (largest entry of |RᵀR − I|) a pose's rotation
/// may be and still be taken, made orthonormal: a rotation printed with 4 to 6
/// decimals is off by up to about 1e-5 (kinematics itself wants 1e-6).
pub const POSE_ORTHONORMAL_TOLERANCE: f64 = 1e-4;

/// The pose with its rotation replaced by the nearest rotation if it is
/// orthonormal within [`POSE_ORTHONORMAL_TOLERANCE`] but not within 1e-6;
/// otherwise as given (kinematics then says what is wrong).
fn reorthonormalized(p: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let r = nalgebra::Matrix3::from_fn(|i, j| p[i][j]);
    if !r.iter().all(|v| v.is_finite()) || r.determinant() <= 0.0 {
        return *p;
    }
    let err = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err <= 1e-6 || err > POSE_ORTHONORMAL_TOLERANCE {
        return *p;
    }
    // The nearest rotation (polar decomposition): U Vᵀ of R's SVD; det R > 0
    // and R almost orthonormal, so no reflection to undo.
    let svd = r.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return *p;
    };
    let m = u * v_t;
    let mut out = *p;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = m[(i, j)];
        }
    }
    out
}

/// `ik`'s answers to `text` (a JSON array of 4×4 poses), request `i` seeded
/// with `seed + i`: one JSON object per pose (`q`, `iterations`, and `error`
/// for a pose that is not one), and the errors of the invalid poses.
///
/// # Errors
/// The text is not an array of 4×4 matrices.
pub fn ik_answers(m: &Model, text: &str, seed: u64) -> Result<(Vec<Value>, Vec<String>)> {
    let poses: Vec<[[f64; 4]; 4]> = parse_json(text, "4x4 poses")?;
    // A bad pose is that entry's error; the others are still answered.
    let targets: Vec<Result<nalgebra::Isometry3<f64>, String>> = poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            isometry_from_rows(&reorthonormalized(p)).map_err(|e| format!("pose {i}: {e}"))
        })
        .collect();
    let results: Vec<Value> = targets
        .par_iter()
        .enumerate()
        .map_init(
            || m.data(),
            |d, (i, t)| {
                let t = match t {
                    Ok(t) => t,
                    Err(e) => return json!({ "q": null, "iterations": 0, "error": e }),
                };
                let opts = IkOptions {
                    seed: seed.wrapping_add(i as u64),
                    ..IkOptions::default()
                };
                match m.ik(d, t, None, &opts) {
                    Ok(s) => json!({ "q": s.q, "iterations": s.iterations }),
                    Err(goalgrasp::kinematics::Error::IkNotReached { iterations, .. }) => {
                        json!({ "q": null, "iterations": iterations })
                    }
                    Err(e) => json!({ "q": null, "iterations": 0, "error": e.to_string() }),
                }
            },
        )
        .collect();
    let bad = targets.into_iter().filter_map(Result::err).collect();
    Ok((results, bad))
}

/// One `motion` request.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Request {
    /// Start joint vector (rad or m).
    pub start: Vec<f64>,
    /// Goal joint vector.
    pub goal: Vec<f64>,
}

/// `motion`'s requests in `text`: one JSON object per line, or one JSON list
/// of them, at most [`MAX_REQUESTS`].
///
/// # Errors
/// Not JSON, not `{"start", "goal"}` objects, none, or too many.
pub fn parse_requests(text: &str) -> Result<Vec<Request>> {
    let mut values = Vec::new();
    for v in serde_json::Deserializer::from_str(text).into_iter::<Value>() {
        match v.context("stdin is not JSON: {\"start\": [...], \"goal\": [...]} objects, one per line or in a list")? {
            Value::Array(items) => values.extend(items),
            other => values.push(other),
        }
        if values.len() > MAX_REQUESTS {
            bail!("more than {MAX_REQUESTS} requests on stdin");
        }
    }
    if values.is_empty() {
        bail!("no request on stdin: give {{\"start\": [...], \"goal\": [...]}} objects");
    }
    values
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::from_value(v).with_context(|| {
                format!("request {i}: expected {{\"start\": [...], \"goal\": [...]}}")
            })
        })
        .collect()
}

/// `motion`'s answers: for each request (seeded `seed + i`, at most
/// `max_iterations` per search), the path and its trajectory timed by
/// `spec`, or `{"path": null, "error": …}`; and the errors, `request i: …`.
///
/// # Errors
/// The world's chain has no joint space (no movable joint).
pub fn motion_answers(
    world: &CollisionWorld,
    spec: &TimingSpec,
    requests: &[Request],
    seed: u64,
    max_iterations: usize,
) -> Result<(Vec<Value>, Vec<String>)> {
    let model = world.model();
    let base = MotionOptions::default().planner;
    let space = goalgrasp::birrt::Space::from_model(model)?;
    let res = space.extent() * base.resolution / f64::from(base.verify_subdivision.max(1));
    let mut failed = Vec::new();
    let out: Vec<Value> = requests
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let o = PlannerOptions {
                seed: seed.wrapping_add(i as u64),
                max_iterations,
                ..base.clone()
            };
            let result = plan_path(world, &r.start, &r.goal, &o)
                .map_err(|e| e.to_string())
                .and_then(|p| {
                    time_path(world, &p.path, spec, res)
                        .map(|t| (p, t))
                        .map_err(|e| e.to_string())
                });
            match result {
                Ok((p, t)) => {
                    let rows = |flat: &[f64]| -> Vec<Vec<f64>> {
                        flat.chunks(t.dof).map(<[f64]>::to_vec).collect()
                    };
                    json!({
                        "path": p.path,
                        "joint_path_rad": p.length,
                        "joint_straight_rad": space.distance(&r.start, &r.goal),
                        "search_ms": p.search_time.as_secs_f64() * 1e3,
                        "smooth_ms": p.smooth_time.as_secs_f64() * 1e3,
                        "duration_s": t.duration(),
                        "trajectory": {
                            "joint_names": model.joint_names(),
                            "t": t.t,
                            "q": rows(&t.q),
                            "qd": rows(&t.qd),
                            "qdd": rows(&t.qdd),
                            "waypoint_times": t.waypoint_times,
                        },
                    })
                }
                Err(e) => {
                    failed.push(format!("request {i}: {e}"));
                    json!({ "path": null, "error": e })
                }
            }
        })
        .collect();
    Ok((out, failed))
}
