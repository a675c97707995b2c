//! `goalgrasp plan` and `goalgrasp demo`: the whole pipeline on a cloud and a scene.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use serde_json::{json, Value};

use goalgrasp::io::{read_cloud, PointCloud, ReadOptions};
use goalgrasp::kinematics::Frame;
use goalgrasp::motion::TimedMotion;
use goalgrasp::pipeline::{rejection_counts, PlanOptions};
use goalgrasp::{Pipeline, Plan, Scene, Strategy, Validation};

/// The scene, the cloud and the per-call options that `plan` and `grasps` share.
#[derive(Args, Debug)]
pub struct Input {
    /// Scene file (TOML). Options out of range are refused on load, e.g.
    /// grasp_spacing >= 0.005 m, ik_solutions 1..=1000, max_grasps_tried
    /// 1..=100000, pregrasp >= the hand's contact band behind its TCP, lift 0..=2 m (all in
    /// docs/robustness.md, "Options").
    #[arg(long)]
    pub scene: PathBuf,
    /// The cloud: PLY, PCD, NPY or MCAP, in the scene's cloud frame.
    #[arg(long)]
    pub cloud: PathBuf,
    /// MCAP topic (default: the first point-cloud topic).
    #[arg(long)]
    pub topic: Option<String>,
    /// Ranking strategy (default: the scene's, mg-goal).
    #[arg(long, value_parser = strategy_parser())]
    pub strategy: Option<Strategy>,
    /// Seed of every random choice (default: the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Checks before ranking (default: the scene's, full): `full` adds the
    /// straight moves at both ends to the paper's Algorithms 1 and 2.
    #[arg(long, value_parser = validation_parser())]
    pub validation: Option<Validation>,
}

impl Input {
    /// The pipeline of the scene, the cloud's points and the per-call options.
    pub fn load(&self) -> Result<(Pipeline, PointCloud, PlanOptions)> {
        let scene = Scene::from_file(&self.scene)?;
        let cloud = read_input_cloud(&self.cloud, self.topic.clone())?;
        let pipeline = Pipeline::new(scene)?;
        let mut po: PlanOptions = pipeline.default_options();
        if let Some(s) = self.seed {
            po.seed = s;
        }
        if let Some(s) = self.strategy {
            po.strategy = s;
        }
        if let Some(v) = self.validation {
            po.validation = v;
        }
        po.image = crate::cli::fit::image_of(&cloud);
        Ok((pipeline, cloud, po))
    }
}

impl Input {
    /// Records the inputs no output may overwrite: the scene and the cloud and,
    /// once the scene is loaded, the URDF, SRDF and hand files it names.
    /// Outputs are checked against those recorded when they are staged.
    pub fn record_inputs(&self, outputs: &mut crate::output::Outputs, scene: Option<&Scene>) {
        outputs.input("--scene", &self.scene);
        outputs.input("--cloud", &self.cloud);
        if let Some(s) = scene {
            let spec = &s.spec;
            let named = [
                ("the scene's urdf", Some(&spec.robot.urdf)),
                ("the scene's srdf", spec.robot.srdf.as_ref()),
                ("the scene's hand", Some(&spec.hand)),
            ];
            for (what, p) in named {
                if let Some(p) = p.filter(|p| !p.starts_with("embedded:")) {
                    outputs.input(what, &s.base_dir.join(p));
                }
            }
        }
    }
}

/// `--validation`: the names [`Validation`] accepts, listed in `--help`.
pub fn validation_parser() -> impl clap::builder::TypedValueParser<Value = Validation> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(Validation::ALL.map(Validation::name))
        .try_map(|s| s.parse::<Validation>())
}

/// `--strategy`: the names [`Strategy`] accepts, listed in `--help`.
pub fn strategy_parser() -> impl clap::builder::TypedValueParser<Value = Strategy> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(Strategy::ALL.map(Strategy::name))
        .try_map(|s| s.parse::<Strategy>())
}

/// Reads a cloud file (any supported format), naming the file in the error.
pub fn read_input_cloud(path: &Path, topic: Option<String>) -> Result<PointCloud> {
    read_cloud(
        path,
        &ReadOptions {
            topic,
            ..ReadOptions::default()
        },
    )
    .with_context(|| path.display().to_string())
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub input: Input,
    /// Write a Foxglove MCAP of the scene and the plan here (atomically: renamed
    /// into place only if the whole command succeeds; never an input, a FIFO or a device).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Write a PNG picture of the scene and the plan here (PNG whatever the
    /// name; atomically, as --mcap).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// A pose as the 4×4 row-major nested list the JSON forms print.
pub fn rows(iso: &nalgebra::Isometry3<f64>) -> [[f64; 4]; 4] {
    Frame::from_isometry(iso).to_rows()
}

/// The `superquadric` object of `plan --json` and `grasps --json` (as `fit` prints it).
pub fn superquadric_json(
    sq: &goalgrasp::sq_fit::Superquadric,
    fit: &goalgrasp::sq_fit::fit::FitStats,
    fit_time: std::time::Duration,
) -> Value {
    json!({
        "scale": [sq.scale.x, sq.scale.y, sq.scale.z],
        "epsilon": sq.epsilon,
        "pose": rows(&sq.pose),
        "residual": fit.residual,
        "points_used": fit.points_used,
        "time_ms": fit_time.as_secs_f64() * 1e3,
    })
}

/// The `object` block of `plan --json` and `grasps --json`: which object of
/// the cloud was taken (its id, as `goalgrasp objects` lists them), how near
/// the scene's `near` it is, the quality gate's warnings, and the ids of the
/// clutter (obstacles `object3`, …).
pub fn object_json(o: &goalgrasp::pipeline::FittedObject) -> Value {
    use crate::cli::fit::concerns_json;
    json!({
        "id": o.id,
        "near_distance_m": o.near_distance,
        "objects_found": o.objects.len(),
        "warnings": concerns_json(&o.quality.warnings),
        "refusals": concerns_json(&o.quality.refusals),
        "clutter_ids": o.clutter_ids,
        "table": o.table.as_ref().map(|t| json!({"name": t.name, "center": t.center, "size": t.size, "yaw": t.yaw, "top": t.top()})),
        "beyond_range": o.objects.iter().filter(|x| x.flags.beyond_range).map(|x| x.id).collect::<Vec<_>>(),
    })
}

/// What the rejection counts do not say, as the text form says it: the
/// obstacles the closed hand hit and how often (clutter by its object name,
/// `object3`), and the narrowest closing that was too wide (m).
pub fn rejected_detail_json(r: &goalgrasp::grasp_gen::Rejections) -> Value {
    json!({
        "obstacles_hit": r.obstacles_hit,
        "narrowest_too_wide_m": r.narrowest_too_wide,
    })
}

/// Rejection counts by reason, as a JSON object.
pub fn rejected_json(r: &goalgrasp::grasp_gen::Rejections) -> Value {
    Value::Object(
        rejection_counts(r)
            .into_iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect(),
    )
}

/// The JSON summary of a plan (the kept-stable form of `plan --json`).
pub fn summary(plan: &Plan) -> Value {
    let sq = &plan.object.superquadric;
    let o = plan.outcome();
    let grasp = plan.grasp().map(|(rank, g)| {
        json!({ "rank": rank, "pose": rows(&g.object_to_tcp), "mg_goal": g.m_g_goal, "mg_start": g.m_g_start,
                "solutions_goal": g.solutions_goal, "solutions_start": g.solutions_start, "width": g.width,
                "holding_margin": g.holding.map(|h| h.margin),
                "grip_force_n": g.holding.and_then(|h| h.grip_force) })
    });
    let paths = plan.paths();
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let rejected = rejected_json(&o.grasps.rejected);
    json!({
        "superquadric": superquadric_json(sq, &plan.object.fit, plan.timings.fit),
        "object_goal": rows(&plan.object.goal),
        "candidates": o.grasps.candidates,
        "kept": o.grasps.len(),
        "rejected": rejected,
        "grasp": grasp,
        "arm": o.arm,
        "arm_rule": goalgrasp::pipeline::arm_rule(plan.max_detour),
        "arms": plan.arms.iter().enumerate().map(|(i, a)| json!({
            "arm": a.arm, "kept": a.grasps.len(),
            "chosen": i == plan.chosen,
            "success_rank": a.success.as_ref().map(|(r, _)| *r),
            "mg_goal": a.grasp().map(|g| g.m_g_goal),
            "mg_start": a.grasp().map(|g| g.m_g_start),
            "shoulder_distance_m": a.shoulder_distance,
            "outranked_by": a.outranked_by.map(|b| plan.arms[b].arm.as_str()),
            "joint_path_rad": a.success.as_ref().map(|(_, p)| p.length),
            "detour": a.success.as_ref().map(|(_, p)| p.detour()),
            "detours": a.detours.iter().map(|(r, d)| json!({"rank": r, "detour": d})).collect::<Vec<_>>(),
            "candidates": a.grasps.grasps.iter().take(5).enumerate().map(|(r, g)| json!({
                "rank": r, "mg_goal": g.m_g_goal, "mg_start": g.m_g_start, "width": g.width,
                "holding_margin": g.holding.map(|h| h.margin),
            })).collect::<Vec<_>>(),
            "rejected": rejected_json(&a.grasps.rejected),
            "rejected_detail": rejected_detail_json(&a.grasps.rejected),
            "failures": a.failures.iter().map(ToString::to_string).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "validation": plan.validation.name(),
        "clearance_m": plan.object.clearance,
        "reach": paths.map(|p| p.reach.clone()),
        "transport": paths.map(|p| p.transport.clone()),
        "retreat": paths.map(|p| p.retreat.clone()),
        "return_path": paths.map(|p| p.return_path.clone()),
        "gripper": paths.map(|p| json!({"open_m": p.opening, "closed_m": p.width})),
        "carry_clearance_m": paths.map(|p| p.carry_clearance),
        "carried_holding": paths.and_then(|p| p.holding).map(|h| json!({
            "margin": h.margin, "grip_force_n": h.grip_force,
            "peak_acceleration_mps2": h.peak_acceleration, "slowed_by": h.slowed_by,
            "loads_solved": h.loads,
        })),
        "phases": paths.map(|p| phases_json(&p.trajectory)),
        "duration_s": paths.map(|p| p.trajectory.duration()),
        "trajectory": paths.map(|p| trajectory_json(&p.trajectory)),
        "motion_ms": paths.map(|p| json!({
            "smoothing": ms(p.smoothing), "timing": ms(p.timing), "total": ms(p.time),
        })),
        "path_steps": paths.map(|p| p.steps),
        "clutter": plan.object.clutter.len(),
        "object": object_json(&plan.object),
        "timings_ms": {
            "fit": ms(plan.timings.fit),
            "grasps": ms(plan.timings.grasps),
            "planning": ms(plan.timings.planning),
            "total": ms(plan.timings.total),
        },
    })
}

/// Per phase, what the timed motion does: `joint_path_rad`, `tcp_path_m` and
/// their straight-line values, the straight moves' largest line error.
pub fn phases_json(m: &TimedMotion) -> Value {
    Value::Array(
        m.phases
            .iter()
            .map(|p| {
                json!({
                    "phase": p.phase.name(),
                    "start_s": p.start,
                    "duration_s": p.trajectory.duration(),
                    "joint_path_rad": p.stats.joint_path,
                    "joint_straight_rad": p.stats.joint_straight,
                    "tcp_path_m": p.stats.tcp_path,
                    "tcp_straight_m": p.stats.tcp_straight,
                    "line_error_m": p.stats.line_error,
                    "gripper_m": p.gripper,
                })
            })
            .collect(),
    )
}

/// The timed motion as a controller reads it: the joint names and, per phase,
/// `t` (s from the motion's start), `q` (rad), `qd`, `qdd` (one row per sample)
/// and `gripper_m` (the gripper's commanded opening per sample).
pub fn trajectory_json(m: &TimedMotion) -> Value {
    fn rows(flat: &[f64], dof: usize) -> Vec<&[f64]> {
        flat.chunks(dof.max(1)).collect()
    }
    json!({
        "joint_names": m.joint_names,
        "duration_s": m.duration(),
        "phases": m.phases.iter().map(|p| {
            let tr = &p.trajectory;
            json!({
                "phase": p.phase.name(),
                "t": tr.t.iter().map(|t| p.start + t).collect::<Vec<_>>(),
                "q": rows(&tr.q, tr.dof),
                "qd": rows(&tr.qd, tr.dof),
                "qdd": rows(&tr.qdd, tr.dof),
                "gripper_m": (0..tr.len()).map(|k| p.gripper_at(k)).collect::<Vec<_>>(),
            })
        }).collect::<Vec<_>>(),
    })
}

/// Reads the cloud, plans, prints, writes the outputs.
pub fn run(
    input: &Input,
    mcap: Option<&Path>,
    png: Option<&Path>,
    json_out: bool,
) -> Result<Value> {
    let mut outputs = crate::output::Outputs::new();
    input.record_inputs(&mut outputs, None);
    let layout = mcap.map(crate::foxglove::layout_path);
    for path in mcap.into_iter().chain(png).chain(layout.as_deref()) {
        outputs.check(path)?;
    }
    let (pipeline, cloud, po) = input.load()?;
    input.record_inputs(&mut outputs, Some(pipeline.scene()));
    if !pipeline.scene().spec.tasks.is_empty() {
        return crate::cli::sequence::plan(
            &pipeline,
            &cloud.points,
            &po,
            json_out,
            outputs,
            mcap,
            png,
        );
    }
    let plan = match pipeline.plan_any(&cloud.points, &po) {
        Ok(goalgrasp::Planned::Arm(p)) => *p,
        Ok(goalgrasp::Planned::Handover(h)) => {
            let out = crate::cli::handover::handover_json(&h, pipeline.scene());
            if let Some(path) = mcap {
                let staged = outputs.stage(path)?;
                let rec = crate::report::write_handover_mcap(&staged, &pipeline, &h)
                    .with_context(|| format!("writing {}", path.display()))?;
                crate::foxglove::stage_layout(&mut outputs, path, &rec)?;
            }
            if let Some(path) = png {
                let staged = outputs.stage(path)?;
                crate::report::write_handover_png(&staged, &pipeline, &h)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            outputs.commit()?;
            if json_out {
                println!("{out}");
            } else {
                println!(
                    "{}",
                    crate::cli::handover::handover_text(&h, pipeline.scene())
                );
            }
            return Ok(out);
        }
        Err(f) if f.survey.is_none() => return Err(f.error.into()),
        Err(f) => {
            // what was seen and tried, so the user can look at why (a cloud
            // with nothing in it to segment has nothing to show)
            let mut world = pipeline.world_points(&cloud.points);
            world.retain(|p| p.coords.iter().all(|c| c.is_finite()));
            if let Some(path) = mcap {
                let staged = outputs.stage(path)?;
                let rec = crate::report::write_failure_mcap(&staged, &pipeline, &world, &f)
                    .with_context(|| format!("writing {}", path.display()))?;
                crate::foxglove::stage_layout(&mut outputs, path, &rec)?;
            }
            if let Some(path) = png {
                let staged = outputs.stage(path)?;
                crate::report::write_failure_png(&staged, &pipeline, &world, &f)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            outputs.commit()?;
            return Err(f.error.into());
        }
    };
    let out = summary(&plan);
    if let Some(path) = mcap {
        let staged = outputs.stage(path)?;
        let rec = crate::report::write_mcap(&staged, &pipeline, &plan)
            .with_context(|| format!("writing {}", path.display()))?;
        crate::foxglove::stage_layout(&mut outputs, path, &rec)?;
    }
    if let Some(path) = png {
        let staged = outputs.stage(path)?;
        crate::report::write_png(&staged, &pipeline, &plan)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    outputs.commit()?;
    if json_out {
        println!("{out}");
    } else {
        let (rank, g) = plan.grasp().expect("a returned plan has a grasp");
        let p = plan.paths().expect("a returned plan has paths");
        println!(
            "superquadric: scale [{:.3}, {:.3}, {:.3}] m, epsilon [{:.2}, {:.2}] ({} points, residual {:.1} mm)",
            plan.object.superquadric.scale.x, plan.object.superquadric.scale.y, plan.object.superquadric.scale.z, plan.object.superquadric.epsilon[0], plan.object.superquadric.epsilon[1], plan.object.fit.points_used, plan.object.fit.residual * 1e3
        );
        for a in &plan.arms {
            println!("arm `{}`: {}", a.arm, a.grasps.summary());
            if let Some(b) = a.outranked_by {
                println!(
                    "  not planned: arm `{}` planned nearer and straight, within {:.0} % of the best m_g at the goal this arm keeps",
                    plan.arms[b].arm,
                    goalgrasp::pipeline::ARM_MG_MARGIN * 100.0
                );
            }
        }
        println!(
            "grasp: arm `{}`, rank {rank}, m_g goal {:.4} ({} IK solutions), start {:.4}",
            plan.outcome().arm,
            g.m_g_goal,
            g.solutions_goal,
            g.m_g_start
        );
        if let Some(h) = g.holding {
            let grip = h.grip_force.map_or("-".into(), |f| format!("{f:.1} N"));
            println!(
                "holding: margin {:.2}, grip force {grip} per finger",
                h.margin
            );
        }
        if let Some(h) = p.holding {
            let slowed = if h.slowed_by > 1.0 {
                format!(", carrying phases slowed {:.2}× to hold it", h.slowed_by)
            } else {
                String::new()
            };
            println!(
                "holding along the motion: margin {:.2} at peak acceleration {:.2} m/s²{slowed}",
                h.margin, h.peak_acceleration
            );
        }
        println!(
            "paths: reach {} + transport {} configurations, {} path steps, {:.2} rad",
            p.reach.len(),
            p.transport.len(),
            p.steps,
            p.length
        );
        println!(
            "motion: {:.2} s timed ({}), carried-object clearance {:.0} mm",
            p.trajectory.duration(),
            p.trajectory
                .phases
                .iter()
                .map(|ph| format!("{} {:.2} s", ph.phase, ph.trajectory.duration()))
                .collect::<Vec<_>>()
                .join(", "),
            p.carry_clearance * 1e3
        );
        let t = plan.timings;
        println!(
            "time: fit {:.1} ms, grasps {:.1} ms, planning {:.1} ms, total {:.1} ms",
            t.fit.as_secs_f64() * 1e3,
            t.grasps.as_secs_f64() * 1e3,
            t.planning.as_secs_f64() * 1e3,
            t.total.as_secs_f64() * 1e3
        );
    }
    Ok(out)
}

pub fn plan(a: &PlanArgs) -> Result<()> {
    run(&a.input, a.mcap.as_deref(), a.png.as_deref(), a.json).map(|_| ())
}
