//! `goalgrasp demo`: the main job on the embedded default — the bundled robot,
//! the demo scene and its bundled recording — writing JSON, MCAP and PNG.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use goalgrasp::io::{read_cloud_bytes, CloudFormat, ReadOptions};
use goalgrasp::{Pipeline, Scene};

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Directory for plan.json, plan.mcap and plan.png.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print the JSON summary instead of the report.
    #[arg(long)]
    pub json: bool,
}

pub fn demo(a: &DemoArgs) -> Result<()> {
    let names = [
        "plan.json",
        "plan.mcap",
        "plan.png",
        "plan.foxglove-layout.json",
    ];
    let mut outputs = crate::output::Outputs::new();
    // Up front where the directory exists; one that does not is created after planning.
    if a.out.is_dir() {
        for name in names {
            outputs.check(&a.out.join(name))?;
        }
    }
    let scene = Scene::from_toml_str(
        goalgrasp::assets::DEMO_SCENE_TOML,
        std::path::Path::new("."),
    )?;
    let cloud = read_cloud_bytes(
        goalgrasp::assets::DEMO_MCAP,
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )?;
    let pipeline = Pipeline::new(scene)?;
    let plan = pipeline.plan(&cloud.points)?;
    outputs.create_dir(&a.out)?;
    let summary = crate::cli::plan::summary(&plan);
    let mut recording = None;
    for (kind, name) in names.into_iter().enumerate() {
        let target = a.out.join(name);
        let tmp = outputs.stage(&target)?;
        let written = match kind {
            0 => std::fs::write(&tmp, serde_json::to_string_pretty(&summary)?).map_err(Into::into),
            1 => crate::report::write_mcap(&tmp, &pipeline, &plan).map(|r| recording = Some(r)),
            2 => crate::report::write_png(&tmp, &pipeline, &plan),
            // the layout shows what the recording (written before it) holds
            _ => recording
                .take()
                .context("the recording is written before its layout")
                .and_then(|r| crate::foxglove::write_layout(&tmp, &r)),
        };
        written.with_context(|| format!("writing {}", target.display()))?;
    }
    outputs.commit()?;
    if a.json {
        println!("{summary}");
        return Ok(());
    }
    let (rank, g) = plan.grasp().context("plan without grasp")?;
    let sq = &plan.object.superquadric;
    println!(
        "goalgrasp demo: bundled bimanual robot, demo scene, bundled recording ({} points, {})",
        cloud.len(),
        cloud.source
    );
    println!(
        "superquadric: scale [{:.3}, {:.3}, {:.3}] m, epsilon [{:.2}, {:.2}], residual {:.1} mm",
        sq.scale.x,
        sq.scale.y,
        sq.scale.z,
        sq.epsilon[0],
        sq.epsilon[1],
        plan.object.fit.residual * 1e3
    );
    for arm in &plan.arms {
        println!("arm `{}`: {}", arm.arm, arm.grasps.summary());
    }
    let p = plan.paths().context("plan without paths")?;
    println!(
        "chosen: arm `{}`, grasp rank {rank} (m_g goal {:.4} over {} IK solutions, start {:.4}); reach {} + transport {} configurations, {} path steps",
        plan.outcome().arm, g.m_g_goal, g.solutions_goal, g.m_g_start, p.reach.len(), p.transport.len(), p.steps
    );
    let t = plan.timings;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    println!(
        "time: fit {:.1} ms, grasps {:.1} ms, planning {:.1} ms, total {:.1} ms",
        ms(t.fit),
        ms(t.grasps),
        ms(t.planning),
        ms(t.total)
    );
    println!(
        "wrote {}/plan.json, plan.mcap, plan.png, plan.foxglove-layout.json",
        a.out.display()
    );
    Ok(())
}
