//! `goalgrasp grasps`: the method up to the ranked grasps, without motion planning.

use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};

use goalgrasp::pipeline::Grasps;

use crate::cli::plan::{rejected_detail_json, rejected_json, rows, superquadric_json, Input};

#[derive(Args, Debug)]
pub struct GraspsArgs {
    #[command(flatten)]
    pub input: Input,
    /// How many of the best grasps of each arm to list (0: all).
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// How many of `len` grasps `--top` lists (0: all).
fn shown(top: usize, len: usize) -> usize {
    if top == 0 {
        len
    } else {
        top.min(len)
    }
}

/// The JSON form of the ranked grasps.
fn summary(g: &Grasps, top: usize) -> Value {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let arms: Vec<Value> = g
        .arms
        .iter()
        .map(|(name, set)| {
            let rejected = rejected_json(&set.rejected);
            let n = shown(top, set.len());
            let grasps: Vec<Value> = set.grasps[..n]
                .iter()
                .enumerate()
                .map(|(rank, r)| {
                    // the approach axis (TCP z) at the goal, in the world
                    let z = r.tool_goal.rotation * nalgebra::Vector3::z();
                    json!({
                        "rank": rank,
                        "pose": rows(&r.object_to_tcp),
                        "mg_goal": r.m_g_goal,
                        "mg_start": r.m_g_start,
                        "solutions_goal": r.solutions_goal,
                        "solutions_start": r.solutions_start,
                        "width": r.width,
                        "approach_goal": [z.x, z.y, z.z],
                        "holding_margin": r.holding.map(|h| h.margin),
                        "grip_force_n": r.holding.and_then(|h| h.grip_force),
                    })
                })
                .collect();
            json!({ "arm": name, "candidates": set.candidates, "kept": set.len(),
                    "rejected": rejected, "rejected_detail": rejected_detail_json(&set.rejected),
                    "grasps": grasps })
        })
        .collect();
    json!({
        "superquadric": superquadric_json(&g.object.superquadric, &g.object.fit, g.fit_time),
        "object_goal": rows(&g.object.goal),
        "candidates": g.arms.first().map_or(0, |(_, s)| s.candidates),
        "clutter": g.object.clutter.len(),
        "object": crate::cli::plan::object_json(&g.object),
        "arms": arms,
        "timings_ms": {
            "fit": ms(g.fit_time),
            "grasps": ms(g.grasp_time),
            "total": ms(g.fit_time + g.grasp_time),
        },
    })
}

pub fn grasps(a: &GraspsArgs) -> Result<()> {
    let (pipeline, cloud, po) = a.input.load()?;
    let g = pipeline.grasps_with(&cloud.points, &po)?;
    if a.json {
        println!("{}", summary(&g, a.top));
        return Ok(());
    }
    let sq = &g.object.superquadric;
    println!(
        "superquadric: scale [{:.3}, {:.3}, {:.3}] m, epsilon [{:.2}, {:.2}] ({} points); {} clutter obstacle(s)",
        sq.scale.x, sq.scale.y, sq.scale.z, sq.epsilon[0], sq.epsilon[1], g.object.fit.points_used, g.object.clutter.len()
    );
    for (name, set) in &g.arms {
        println!("arm `{name}`: {}", set.summary());
        let n = shown(a.top, set.len());
        if n > 0 {
            println!("  rank   m_g goal  m_g start  IK goal/start  width (m)  approach at goal");
        }
        for (rank, r) in set.grasps[..n].iter().enumerate() {
            let z = r.tool_goal.rotation * nalgebra::Vector3::z();
            println!(
                "  {rank:>4}  {:>9.4}  {:>9.4}  {:>6}/{:<6}  {:>9.3}  [{:+.2}, {:+.2}, {:+.2}]",
                r.m_g_goal,
                r.m_g_start,
                r.solutions_goal,
                r.solutions_start,
                r.width,
                z.x,
                z.y,
                z.z
            );
        }
    }
    println!(
        "time: fit {:.1} ms, grasps {:.1} ms",
        g.fit_time.as_secs_f64() * 1e3,
        g.grasp_time.as_secs_f64() * 1e3
    );
    Ok(())
}
