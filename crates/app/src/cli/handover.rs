//! `goalgrasp experiment handover`: the handover study (issue 22) on the
//! embedded two-armed robot, starts at the far right, goals at the far left.

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Map, Value};

use goalgrasp::handover::study::{
    summarize, HandoverStudy, HandoverStudyOptions, HandoverSummary, PairOutcome, DEPTHS,
};
use goalgrasp::study::household_objects;
use goalgrasp::Validation;

use crate::cli::plan::validation_parser;

#[derive(Args, Debug)]
pub struct HandoverArgs {
    /// Object: box, can, ovoid or all.
    #[arg(long, default_value = "all")]
    pub object: String,
    /// Starts and goals per side (1 ..= 5): the first N of the 5 along the
    /// table's depth, N × N pairs per object.
    #[arg(long, default_value_t = DEPTHS.len())]
    pub grid: usize,
    /// Seed of the samplers and the planner.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Checks before ranking: full (the default) or paper.
    #[arg(long, value_parser = validation_parser(), default_value = "full")]
    pub validation: Validation,
    /// Worker threads (rayon pool), 1 ..= 4 × the logical CPUs; default: all logical CPUs.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Print the summary per object and "all" as JSON (kept stable).
    #[arg(long)]
    pub json: bool,
}

fn summary_json(s: &HandoverSummary) -> Value {
    json!({
        "pairs": s.pairs,
        "one_arm_feasible": s.one_arm_feasible,
        "handover_planned": s.handover_planned,
        "first_success": s.first_success,
        "plan_time_ms": if s.plan_time_ms.is_finite() { json!(s.plan_time_ms) } else { Value::Null },
    })
}

fn line(o: &PairOutcome, study: &HandoverStudy) -> String {
    let name = &study.options().objects[o.object].name;
    let arms = &study.scene().arms;
    let what = match (&o.handover, &o.error) {
        (Some(h), None) => format!(
            "{} → {} at ({:.2}, {:.2}, {:.2}), {} pair(s) tried, {:.1} s motion",
            arms[h.giver].name,
            arms[h.taker].name,
            h.pose.translation.x,
            h.pose.translation.y,
            h.pose.translation.z,
            h.pairs_tried,
            h.duration()
        ),
        (_, Some(e)) => format!("FAILED: {e}"),
        (None, None) => "no handover".into(),
    };
    format!(
        "{name} ({:.3}, {:.2}) → ({:.3}, {:.2}): one arm {} (kept {:?}); {what}; {:.0} ms",
        o.start[0],
        o.start[1],
        o.goal[0],
        o.goal[1],
        if o.one_arm_feasible {
            "plans"
        } else {
            "cannot"
        },
        o.one_arm_kept,
        o.time.as_secs_f64() * 1e3
    )
}

pub fn handover(a: &HandoverArgs) -> Result<()> {
    if !(1..=DEPTHS.len()).contains(&a.grid) {
        bail!(
            "--grid {} is out of range: accepted 1 ..= {}",
            a.grid,
            DEPTHS.len()
        );
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = a.workers.unwrap_or(cpus);
    let most = crate::cli::experiment::WORKERS_PER_CPU * cpus;
    if !(1..=most).contains(&workers) {
        bail!("--workers {workers} is out of range: accepted 1 ..= {most}");
    }
    let all = household_objects();
    let objects: Vec<_> = if a.object == "all" {
        all
    } else {
        all.into_iter().filter(|o| o.name == a.object).collect()
    };
    if objects.is_empty() {
        bail!("unknown object `{}` (box, can, ovoid, all)", a.object);
    }
    let defaults = HandoverStudyOptions::default();
    let opts = HandoverStudyOptions {
        objects,
        starts: defaults.starts[..a.grid].to_vec(),
        goals: defaults.goals[..a.grid].to_vec(),
        seed: a.seed,
        validation: a.validation,
        ..defaults
    };
    let study = HandoverStudy::demo(opts)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .context("building the worker pool")?;
    let json_out = a.json;
    let outcomes = pool.install(|| {
        study.run(|o| {
            if !json_out {
                println!("{}", line(o, &study));
            }
        })
    })?;
    let mut by = Map::new();
    for (k, o) in study.options().objects.iter().enumerate() {
        let s = summarize(outcomes.iter().filter(|x| x.object == k));
        by.insert(o.name.clone(), summary_json(&s));
    }
    let total = summarize(&outcomes);
    by.insert("all".into(), summary_json(&total));
    if json_out {
        println!("{}", Value::Object(by));
    } else {
        println!(
            "all: {} pairs, {} feasible with one arm, {} planned with a handover (re-checked), first success {}, median plan time {:.1} ms",
            total.pairs,
            total.one_arm_feasible,
            total.handover_planned,
            total.first_success,
            total.plan_time_ms
        );
    }
    Ok(())
}

/// The JSON of a handover plan (`plan --json` where one arm hands the object
/// to another): the object, the handover pose, both grasps, both arms' timed
/// trajectories on one clock, and the single-arm attempts before it.
pub fn handover_json(h: &goalgrasp::HandoverPlanned, scene: &goalgrasp::Scene) -> Value {
    use crate::cli::plan::{object_json, phases_json, rows, superquadric_json, trajectory_json};
    let ho = &h.handover;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let grasp = |(rank, g): &(usize, goalgrasp::grasp_gen::RankedGrasp)| {
        json!({
            "rank": rank,
            "pose": rows(&g.object_to_tcp),
            "width": g.width,
            "holding_margin": g.holding.map(|x| x.margin),
            "grip_force_n": g.holding.and_then(|x| x.grip_force),
        })
    };
    let mut give = grasp(&ho.give);
    give["mg_start"] = json!(ho.give.1.m_g_start);
    give["mg_handover"] = json!(ho.give.1.m_g_goal);
    let mut take = grasp(&ho.take);
    take["mg_handover"] = json!(ho.take.1.m_g_start);
    take["mg_goal"] = json!(ho.take.1.m_g_goal);
    let name = |k: usize| scene.arms.get(k).map_or("?", |a| a.name.as_str());
    json!({
        "handover": true,
        "superquadric": superquadric_json(&h.object.superquadric, &h.object.fit, h.timings.fit),
        "object_goal": rows(&h.object.goal),
        "object": object_json(&h.object),
        "validation": h.validation.name(),
        "clearance_m": h.object.clearance,
        "giver": name(ho.giver),
        "taker": name(ho.taker),
        "handover_pose": rows(&ho.pose),
        "score": ho.score,
        "give": give,
        "take": take,
        "first_success": ho.first_success,
        "pairs_tried": ho.pairs_tried,
        "poses": {"candidates": ho.poses[0], "reached": ho.poses[1], "evaluated": ho.poses[2]},
        "duration_s": ho.duration(),
        "arms": ho.motions.iter().map(|m| json!({
            "arm": name(m.arm),
            "role": if m.arm == ho.giver { "giver" } else { "taker" },
            "duration_s": m.motion.duration(),
            "phases": phases_json(&m.motion),
            "trajectory": trajectory_json(&m.motion),
        })).collect::<Vec<_>>(),
        "single_arm": h.arms.iter().map(|a| json!({
            "arm": a.arm,
            "kept": a.grasps.len(),
            "rejected": crate::cli::plan::rejected_json(&a.grasps.rejected),
            "failures": a.failures.iter().map(ToString::to_string).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "timings_ms": {
            "fit": ms(h.timings.fit),
            "grasps": ms(h.timings.grasps),
            "planning": ms(h.timings.planning),
            "handover": ms(ho.time),
            "total": ms(h.timings.total),
        },
    })
}

/// The text form of a handover plan.
pub fn handover_text(h: &goalgrasp::HandoverPlanned, scene: &goalgrasp::Scene) -> String {
    let ho = &h.handover;
    let name = |k: usize| scene.arms.get(k).map_or("?", |a| a.name.as_str());
    let t = ho.pose.translation;
    let mut out = format!(
        "handover: no single arm plans; `{}` picks (grasp rank {}, m_g {:.4} at the handover), hands over at ({:.3}, {:.3}, {:.3}), `{}` places (grasp rank {}, m_g {:.4} at the goal)\n",
        name(ho.giver),
        ho.give.0,
        ho.give.1.m_g_goal,
        t.x,
        t.y,
        t.z,
        name(ho.taker),
        ho.take.0,
        ho.take.1.m_g_goal
    );
    for m in &ho.motions {
        out.push_str(&format!(
            "arm `{}`: {}\n",
            name(m.arm),
            m.motion
                .phases
                .iter()
                .map(|p| format!("{} {:.2} s", p.phase, p.trajectory.duration()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    out.push_str(&format!(
        "motion: {:.2} s; {} grasp pair(s) planned; time: fit {:.1} ms, planning {:.1} ms (handover {:.1} ms), total {:.1} ms",
        ho.duration(),
        ho.pairs_tried,
        h.timings.fit.as_secs_f64() * 1e3,
        h.timings.planning.as_secs_f64() * 1e3,
        ho.time.as_secs_f64() * 1e3,
        h.timings.total.as_secs_f64() * 1e3
    ));
    out
}
