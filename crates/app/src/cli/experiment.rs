//! `goalgrasp experiment paper`: the paper's simulation study (Tables I and II).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde_json::{json, Map, Value};

use goalgrasp::study::{household_objects, summarize, Audit, StrategySummary, Study, StudyOptions};
use goalgrasp::{Strategy, Validation};

use crate::cli::plan::validation_parser;

use crate::experiment::{load_average, report_markdown, utc_now, write_csv, write_plots, RunInfo};

#[derive(Args, Debug)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(Subcommand, Debug)]
pub enum Which {
    /// Three objects on the demo robot's table, three goals: plans found by the chosen order of the tasks vs the written order.
    #[command(after_help = crate::cli::help::SEQUENCE)]
    Sequence(crate::cli::sequence::SequenceArgs),
    /// The paper's study: goal at the table's middle, 5×7 grid of starts (×8 yaws with --rotations).
    #[command(after_help = crate::cli::help::EXPERIMENT)]
    Paper(PaperArgs),
    /// Handing the object over between the two arms: starts at the far right
    /// (the right arm's only), goals at the far left (the left arm's only).
    #[command(after_help = crate::cli::help::EXPERIMENT_HANDOVER)]
    Handover(crate::cli::handover::HandoverArgs),
}

impl ExperimentArgs {
    pub fn json(&self) -> bool {
        match &self.which {
            Which::Sequence(a) => a.json,
            Which::Paper(a) => a.json,
            Which::Handover(a) => a.json,
        }
    }
}

#[derive(Args, Debug)]
pub struct PaperArgs {
    /// Also yaw the start by 0, π/4, …, 7π/4 (Table II: 280 scenarios per object).
    #[arg(long)]
    pub rotations: bool,
    /// Planner seeds per scenario and strategy (1 ..= 1000).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Object: box, can, ovoid or all.
    #[arg(long, default_value = "box")]
    pub object: String,
    /// Arm(s): left, right or both (both: each strategy ranks the union of their grasps).
    #[arg(long, default_value = "right")]
    pub arm: String,
    /// Worker threads (rayon pool), 1 ..= 4 × the logical CPUs; default: all logical CPUs.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Run only these scenarios (indices of the full list, repeatable or comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub scenario: Vec<usize>,
    /// Base seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Grasps tried per trial before it counts as failed (1 ..= 100000).
    #[arg(long, default_value_t = 20)]
    pub max_grasps: usize,
    /// Checks before ranking: full (the default) or paper (Algorithms 1 and 2 only).
    #[arg(long, value_parser = validation_parser(), default_value = "full")]
    pub validation: Validation,
    /// With full validation: plan every grasp the paper's validation keeps (first
    /// run's seed) and count the full validation's false positives and negatives.
    #[arg(long)]
    pub audit: bool,
    /// Write report.md, trials.csv, summary.json and the PNG plots here.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Write no files.
    #[arg(long)]
    pub no_files: bool,
    /// Print the scenarios (index, object, cell, yaw step, start x, y) as JSON and stop.
    #[arg(long)]
    pub list: bool,
    /// Print the per-strategy summary as JSON (and no progress bar unless --progress).
    #[arg(long)]
    pub json: bool,
    /// Show a progress bar on stderr (scenarios done, elapsed, eta), also with
    /// --json; it is shown by default without --json. Never drawn when stderr
    /// is not a terminal (a log or a pipe gets no bar).
    #[arg(long, conflicts_with = "no_progress")]
    pub progress: bool,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

impl PaperArgs {
    /// Whether the progress bar is drawn: asked for (or not refused, without
    /// --json) and stderr a terminal.
    fn progress_bar(&self, stderr_is_terminal: bool) -> bool {
        stderr_is_terminal && !self.no_progress && (self.progress || !self.json)
    }
}

pub fn experiment(a: &ExperimentArgs) -> Result<()> {
    match &a.which {
        Which::Sequence(s) => crate::cli::sequence::experiment(s),
        Which::Paper(p) => paper(p),
        Which::Handover(h) => crate::cli::handover::handover(h),
    }
}

fn strategy_json(s: &StrategySummary) -> Value {
    let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    json!({
        "scenarios": s.scenarios,
        "feasible": s.feasible,
        "first_success": num(s.first_success),
        "first_straight": num(s.first_straight),
        "detours": num(s.detours),
        "plan_time_ms": num(s.plan_time_ms),
        "path_steps": num(s.path_steps),
        "any_success": num(s.any_success),
        "success_rank": num(s.success_rank),
        "plan_time_median_ms": num(s.plan_time_median_ms),
        "runs": s.runs,
    })
}

/// Most planner seeds per scenario: 1000 × 280 scenarios × 5 strategies is
/// already days of planning; 2⁶⁴ − 1 never ended.
pub const MAX_RUNS: usize = 1000;

/// Most worker threads per logical CPU: more only adds switching (3000
/// workers took 45 s for one scenario).
pub const WORKERS_PER_CPU: usize = 4;

/// The options that size the study's work, checked before anything runs.
fn check_sizes(a: &PaperArgs) -> Result<()> {
    if !(1..=MAX_RUNS).contains(&a.runs) {
        bail!(
            "--runs {} is out of range: accepted 1 ..= {MAX_RUNS}",
            a.runs
        );
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(w) = a.workers {
        let max = WORKERS_PER_CPU * cpus;
        if !(1..=max).contains(&w) {
            bail!("--workers {w} is out of range: accepted 1 ..= {max} ({WORKERS_PER_CPU} × the {cpus} logical CPUs)");
        }
    }
    let max = goalgrasp::limits::MAX_GRASPS_TRIED;
    if !(1..=max).contains(&a.max_grasps) {
        bail!(
            "--max-grasps {} is out of range: accepted 1 ..= {max}",
            a.max_grasps
        );
    }
    Ok(())
}

fn paper(a: &PaperArgs) -> Result<()> {
    check_sizes(a)?;
    let t0 = Instant::now();
    let load_start = load_average();
    let all = household_objects();
    let objects = if a.object == "all" {
        all
    } else {
        let o: Vec<_> = all.into_iter().filter(|o| o.name == a.object).collect();
        if o.is_empty() {
            bail!("unknown object `{}` (box, can, ovoid, all)", a.object);
        }
        o
    };
    let arms = match a.arm.as_str() {
        "both" => vec!["left".to_string(), "right".to_string()],
        other => vec![other.to_string()],
    };
    let opts = StudyOptions {
        rotations: a.rotations,
        runs: a.runs,
        seed: a.seed,
        objects,
        arms,
        max_grasps_tried: a.max_grasps,
        validation: a.validation,
        audit: a.audit,
        ..StudyOptions::default()
    };
    let mut outputs = crate::output::Outputs::new();
    if !a.no_files && a.out.is_dir() {
        // Refused before the study runs, not after (the plots' names depend on the objects).
        for name in ["trials.csv", "report.md", "summary.json"] {
            outputs.check(&a.out.join(name))?;
        }
    }
    let study = Study::demo(opts)?;
    let all_scenarios = study.scenarios();
    if a.list {
        let list: Vec<Value> = all_scenarios
            .iter()
            .map(|s| {
                json!({
                    "index": s.index,
                    "object": study.options().objects[s.object].name,
                    "cell": s.cell,
                    "yaw_step": s.yaw_step,
                    "start_xy": [s.object_start.translation.x, s.object_start.translation.y],
                })
            })
            .collect();
        println!("{}", Value::Array(list));
        return Ok(());
    }
    let scenarios: Vec<_> = if a.scenario.is_empty() {
        all_scenarios
    } else {
        a.scenario
            .iter()
            .map(|&k| {
                all_scenarios
                    .get(k)
                    .cloned()
                    .with_context(|| format!("no scenario {k} (0…{})", all_scenarios.len() - 1))
            })
            .collect::<Result<_>>()?
    };
    let workers = a
        .workers
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .context("building the worker pool")?;
    let bar = if !a.progress_bar(std::io::stderr().is_terminal()) {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(scenarios.len() as u64),
            indicatif::ProgressDrawTarget::stderr(),
        );
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} scenarios, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let outcomes = pool.install(|| study.run(&scenarios, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();

    let by_object = |name: &str| {
        let mine: Vec<_> = outcomes
            .iter()
            .filter(|o| study.options().objects[o.scenario.object].name == name)
            .cloned()
            .collect();
        summarize(&mine)
    };
    let total = summarize(&outcomes);
    let per_object: Vec<(String, _)> = study
        .options()
        .objects
        .iter()
        .map(|o| (o.name.clone(), by_object(&o.name)))
        .collect();
    let mut top = Map::new();
    for st in Strategy::ALL {
        let mut v = strategy_json(&total[&st]);
        let mut bo = Map::new();
        for (on, s) in &per_object {
            bo.insert(on.clone(), strategy_json(&s[&st]));
        }
        v["by_object"] = Value::Object(bo);
        top.insert(st.name().to_string(), v);
    }
    let audit = outcomes
        .iter()
        .filter_map(|o| o.audit)
        .fold(None, |acc: Option<Audit>, a| {
            let mut t = acc.unwrap_or_default();
            t += a;
            Some(t)
        });
    if let Some(au) = audit {
        top.insert("audit".to_string(), json!(au));
    }
    let summary = Value::Object(top);

    if !a.no_files {
        outputs.create_dir(&a.out)?;
        let mut info = RunInfo::detect();
        info.command = std::iter::once("goalgrasp".to_string())
            .chain(std::env::args().skip(1))
            .collect::<Vec<_>>()
            .join(" ");
        info.workers = workers;
        info.wall_s = wall;
        info.load = [load_start, load_average()];
        info.date = utc_now();
        write_csv(&outputs.stage(&a.out.join("trials.csv"))?, &outcomes)?;
        write_plots(&a.out, &mut outputs, &study, &outcomes)?;
        std::fs::write(
            outputs.stage(&a.out.join("report.md"))?,
            report_markdown(&study, &outcomes, &info),
        )
        .context("writing report.md")?;
        std::fs::write(
            outputs.stage(&a.out.join("summary.json"))?,
            serde_json::to_string_pretty(&json!({
                "command": info.command, "nproc": info.nproc, "cpu": info.cpu,
                "workers": workers, "wall_s": wall, "load_average": info.load, "strategies": summary,
            }))?,
        )
        .context("writing summary.json")?;
        outputs.commit()?;
    }
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "{} scenarios, {} runs, {} workers, {:.1} s",
            outcomes.len(),
            a.runs,
            workers,
            wall
        );
        println!(
            "{:<10} {:>9} {:>9} {:>14} {:>12} {:>11}",
            "strategy", "feasible", "first", "any", "plan ms", "path steps"
        );
        for st in Strategy::ALL {
            let s = &total[&st];
            println!(
                "{:<10} {:>9} {:>9.1} {:>14.1} {:>12.2} {:>11.1}",
                st.name(),
                s.feasible,
                s.first_success,
                s.any_success,
                s.plan_time_ms,
                s.path_steps
            );
        }
        if let Some(au) = audit {
            println!(
                "audit: paper keeps {} grasps, full {}; kept by full but not planned {}, rejected by full but planned {}",
                au.paper_kept, au.full_kept, au.kept_failed, au.rejected_planned
            );
        }
        if !a.no_files {
            println!("wrote {}", a.out.display());
        }
    }
    Ok(())
}
