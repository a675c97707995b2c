//! Several objects in one plan: `goalgrasp plan` on a scene with `[[tasks]]`,
//! and `goalgrasp experiment sequence` (three objects on the demo robot's
//! table, orders that block each other among them).

use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};

use goalgrasp::pipeline::PlanOptions;
use goalgrasp::sequence::{arrangements, OrderOutcome, SequencePlan, StepFailure};
use goalgrasp::{Pipeline, Scene};

fn failure_json(f: &StepFailure) -> Value {
    json!({
        "task": f.task,
        "object": f.object,
        "step": f.step,
        "placed": f.placed,
        "blocked_by": f.blocked_by,
        "reason": f.reason,
    })
}

fn order_json(o: &OrderOutcome) -> Value {
    json!({
        "order": o.order,
        "planned": o.planned(),
        "failure": o.failure.as_ref().map(failure_json),
        "reused": o.reused,
    })
}

/// The JSON of a sequence: the order kept and why, every object of the cloud,
/// and per task (in the order kept) its object, arm, grasp rank, m_g and the
/// plan as `plan --json` prints a single object's (timed trajectory included).
pub fn summary(s: &SequencePlan) -> Value {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    json!({
        "order": s.order,
        "choice": s.choice.name(),
        "reason": s.reason(),
        "greedy_order": s.greedy,
        "written": order_json(&s.written),
        "rejected_orders": s.rejected.iter().map(order_json).collect::<Vec<_>>(),
        "task_objects": s.task_objects,
        "objects": s.objects.iter().map(|o| json!({
            "id": o.id,
            "task": o.task,
            "fitted": o.superquadric.is_some(),
            "scale": o.superquadric.map(|q| [q.scale.x, q.scale.y, q.scale.z]),
            "epsilon": o.superquadric.map(|q| q.epsilon),
            "pose": o.superquadric.map(|q| crate::cli::plan::rows(&q.pose)),
        })).collect::<Vec<_>>(),
        "duration_s": s.duration(),
        "steps": s.steps.iter().zip(s.step_starts()).map(|(st, start)| {
            let p = &st.plan;
            let (rank, g) = p.grasp().expect("a planned step has a grasp");
            json!({
                "task": st.task,
                "object": p.object.id,
                "arm": p.outcome().arm,
                "grasp_rank": rank,
                "mg_goal": g.m_g_goal,
                "mg_start": g.m_g_start,
                "feasible_after": st.feasible_after,
                "obstacles": p.object.clutter_ids,
                "start_s": start,
                "duration_s": p.paths().map(|x| x.trajectory.duration()),
                "timings_ms": {
                    "grasps": ms(p.timings.grasps),
                    "planning": ms(p.timings.planning),
                    "total": ms(p.timings.total),
                },
                "plan": crate::cli::plan::summary(p),
            })
        }).collect::<Vec<_>>(),
        "timings_ms": {
            "fit": ms(s.timings.fit),
            "ordering": ms(s.timings.ordering),
            "planning": ms(s.timings.planning),
            "total": ms(s.timings.total),
        },
    })
}

/// `goalgrasp plan` on a scene with `[[tasks]]`: plans the sequence, writes
/// its recording ([`crate::report::write_sequence_mcap`], with its layout)
/// and picture ([`crate::report::write_sequence_png`]) if asked, and prints it.
/// A sequence no order of which plans writes what it saw and fitted instead,
/// with the reason ([`crate::report::write_sequence_failure_mcap`],
/// [`crate::report::write_sequence_failure_png`]); one refused before
/// planning (its tasks or goals) writes nothing.
///
/// # Errors
/// [`Pipeline::plan_sequence`]'s errors, and the outputs' if they cannot be
/// written.
pub fn plan(
    pipeline: &Pipeline,
    cloud: &[nalgebra::Point3<f64>],
    po: &PlanOptions,
    json_out: bool,
    mut outputs: crate::output::Outputs,
    mcap: Option<&std::path::Path>,
    png: Option<&std::path::Path>,
) -> Result<Value> {
    let s = match pipeline.plan_sequence(cloud, po) {
        Ok(s) => s,
        Err(e) => {
            // what was seen and fitted, and why no order planned, so the user can look
            if let goalgrasp::Error::Sequence(goalgrasp::sequence::SequenceError::NoOrder {
                seen,
                ..
            }) = &e
            {
                let reason = e.to_string();
                if let Some(path) = mcap {
                    let staged = outputs.stage(path)?;
                    let rec = crate::report::write_sequence_failure_mcap(
                        &staged, pipeline, seen, &reason,
                    )
                    .with_context(|| format!("writing {}", path.display()))?;
                    crate::foxglove::stage_layout(&mut outputs, path, &rec)?;
                }
                if let Some(path) = png {
                    let staged = outputs.stage(path)?;
                    crate::report::write_sequence_failure_png(&staged, pipeline, seen, &reason)
                        .with_context(|| format!("writing {}", path.display()))?;
                }
                outputs.commit()?;
            }
            return Err(e.into());
        }
    };
    if let Some(path) = mcap {
        let staged = outputs.stage(path)?;
        let rec = crate::report::write_sequence_mcap(&staged, pipeline, &s)
            .with_context(|| format!("writing {}", path.display()))?;
        crate::foxglove::stage_layout(&mut outputs, path, &rec)?;
    }
    if let Some(path) = png {
        let staged = outputs.stage(path)?;
        crate::report::write_sequence_png(&staged, pipeline, &s)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    outputs.commit()?;
    let out = summary(&s);
    if json_out {
        println!("{out}");
    } else {
        println!("order: {:?} ({})", s.order, s.reason());
        for st in &s.steps {
            let p = &st.plan;
            let (rank, g) = p.grasp().expect("a planned step has a grasp");
            println!(
                "tasks[{}]: object {}, arm `{}`, grasp rank {rank}, m_g goal {:.4}, start {:.4}, {:.2} s timed back to home, obstacles {:?}, {:.1} ms",
                st.task,
                p.object.id,
                p.outcome().arm,
                g.m_g_goal,
                g.m_g_start,
                p.paths().map_or(0.0, |x| x.trajectory.duration()),
                p.object.clutter_ids,
                p.timings.total.as_secs_f64() * 1e3
            );
        }
        for o in &s.rejected {
            println!("rejected: {o}");
        }
        let t = s.timings;
        println!(
            "time: survey + fits {:.1} ms, first grasps + order {:.1} ms, planning {:.1} ms, total {:.1} ms",
            t.fit.as_secs_f64() * 1e3,
            t.ordering.as_secs_f64() * 1e3,
            t.planning.as_secs_f64() * 1e3,
            t.total.as_secs_f64() * 1e3
        );
    }
    Ok(out)
}

#[derive(Args, Debug)]
pub struct SequenceArgs {
    /// Sensor-noise seeds per arrangement (1 ..= 100): each renders the three
    /// objects with another draw of the virtual camera's noise.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `goalgrasp experiment sequence`: every arrangement of three objects on the
/// demo robot's table planned in the chosen order, against the written order.
pub fn experiment(a: &SequenceArgs) -> Result<()> {
    if !(1..=100).contains(&a.seeds) {
        bail!("--seeds {} is out of range: accepted 1 ..= 100", a.seeds);
    }
    let base = Scene::from_toml_str(
        goalgrasp::assets::DEMO_SCENE_TOML,
        std::path::Path::new("."),
    )?;
    let mut rows = Vec::new();
    let (mut chosen_ok, mut written_ok, mut trials) = (0, 0, 0);
    for arr in arrangements() {
        let scene = arr.scene(&base);
        let pipeline = Pipeline::new(scene.clone())?;
        let po = pipeline.default_options();
        for seed in 0..a.seeds {
            let cloud = arr.cloud(&scene, seed);
            let t = Instant::now();
            let r = pipeline.plan_sequence(&cloud, &po);
            let ms = t.elapsed().as_secs_f64() * 1e3;
            trials += 1;
            let row = match &r {
                Ok(s) => {
                    chosen_ok += 1;
                    written_ok += usize::from(s.written.planned());
                    json!({
                        "arrangement": arr.name, "what": arr.what, "seed": seed,
                        "chosen_planned": true, "written_planned": s.written.planned(),
                        "order": s.order, "choice": s.choice.name(), "reason": s.reason(),
                        "written_failure": s.written.failure.as_ref().map(ToString::to_string),
                        "orders_rejected": s.rejected.len(),
                        "arms": s.steps.iter().map(|st| st.plan.outcome().arm.clone()).collect::<Vec<_>>(),
                        "time_ms": ms,
                    })
                }
                // no order plans (or none can): the written one does not either
                Err(e) => json!({
                    "arrangement": arr.name, "what": arr.what, "seed": seed,
                    "chosen_planned": false, "written_planned": false,
                    "error": e.to_string(), "time_ms": ms,
                }),
            };
            if !a.json {
                let mark = |b: bool| if b { "plans" } else { "fails" };
                println!(
                    "{} (seed {seed}): chosen order {} {}, written order {}; {:.0} ms\n  {}",
                    arr.name,
                    mark(row["chosen_planned"].as_bool() == Some(true)),
                    r.as_ref()
                        .map_or_else(|_| "-".to_string(), |s| format!("{:?}", s.order)),
                    mark(row["written_planned"].as_bool() == Some(true)),
                    ms,
                    row.get("reason")
                        .or(row.get("error"))
                        .and_then(Value::as_str)
                        .unwrap_or_default()
                );
            }
            rows.push(row);
        }
    }
    let out = json!({
        "trials": trials,
        "chosen_order_planned": chosen_ok,
        "written_order_planned": written_ok,
        "rows": rows,
    });
    if a.json {
        println!("{out}");
    } else {
        println!(
            "plans found: chosen order {chosen_ok}/{trials}, written order {written_ok}/{trials}"
        );
    }
    Ok(())
}
