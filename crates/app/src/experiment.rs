//! The study runner's outputs: trials as CSV, the Markdown report beside the
//! paper's tables, the plots, and where and how the study ran.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, Result};

use goalgrasp::study::{summarize, ScenarioOutcome, Study, Trial};
use goalgrasp::Strategy;

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The CSV header of [`trial_row`].
pub const CSV_HEADER: &str = "scenario,object,cell_i,cell_j,start_x,start_y,yaw_step,strategy,run,seed,kept,\
feasible,first_success,success_rank,tried,arm,grasp,m_g_goal,m_g_start,approach_x,approach_y,approach_z,\
plan_time_ms,path_steps,path_length,first_failure,first_straight,detours";

/// Columns of [`CSV_HEADER`] that are wall-clock measurements (they differ between
/// runs of the same study; every other column is reproducible from the seeds).
pub const CSV_TIMING_COLUMNS: [&str; 1] = ["plan_time_ms"];

/// One CSV row of a trial.
pub fn trial_row(t: &Trial, feasible: bool) -> String {
    let ap = t.approach_goal;
    [
        t.scenario.to_string(),
        csv_field(&t.object),
        t.cell[0].to_string(),
        t.cell[1].to_string(),
        format!("{:.3}", t.start_xy[0]),
        format!("{:.3}", t.start_xy[1]),
        t.yaw_step.to_string(),
        t.strategy.name().to_string(),
        t.run.to_string(),
        t.seed.to_string(),
        t.kept.to_string(),
        u8::from(feasible).to_string(),
        u8::from(t.first_success).to_string(),
        opt(t.success_rank),
        t.tried.to_string(),
        opt(t.arm.as_deref()),
        opt(t.grasp),
        opt(t.m_g_goal.map(|v| format!("{v:.6}"))),
        opt(t.m_g_start.map(|v| format!("{v:.6}"))),
        opt(ap.map(|a| format!("{:.4}", a[0]))),
        opt(ap.map(|a| format!("{:.4}", a[1]))),
        opt(ap.map(|a| format!("{:.4}", a[2]))),
        opt(t.plan_time_ms.map(|v| format!("{v:.3}"))),
        opt(t.path_steps),
        opt(t.path_length.map(|v| format!("{v:.4}"))),
        csv_field(t.first_failure.as_deref().unwrap_or("")),
        u8::from(t.first_straight).to_string(),
        t.detours.to_string(),
    ]
    .join(",")
}

/// Writes every trial as CSV (header + one row per trial).
///
/// # Errors
/// If the file cannot be written.
pub fn write_csv(path: &Path, outcomes: &[ScenarioOutcome]) -> Result<()> {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for o in outcomes {
        for t in &o.trials {
            s.push_str(&trial_row(t, o.feasible));
            s.push('\n');
        }
    }
    std::fs::write(path, s).with_context(|| format!("output: {}", path.display()))
}

/// The paper's Tables I (no rotation) and II (rotation): path steps, planning
/// time (s), first successes, out of (35, 278) scenarios; rows m_g at start,
/// at goal, mean.
pub const PAPER_TABLES: [[(Strategy, f64, f64, f64); 3]; 2] = [
    [
        (Strategy::MgStart, 82.92, 2.17, 21.8),
        (Strategy::MgGoal, 89.28, 2.218, 33.0),
        (Strategy::MgMean, 92.92, 2.29, 31.4),
    ],
    [
        (Strategy::MgStart, 100.7, 4.70, 255.0),
        (Strategy::MgGoal, 99.6, 4.49, 275.0),
        (Strategy::MgMean, 100.4, 3.83, 260.0),
    ],
];

/// The paper's scenario counts (feasible ones): 35 and 278.
pub const PAPER_FEASIBLE: [usize; 2] = [35, 278];

/// Where and how a study ran (for the report).
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    /// The command line.
    pub command: String,
    /// Logical CPUs available.
    pub nproc: usize,
    /// CPU model (from /proc/cpuinfo).
    pub cpu: String,
    /// Worker threads used.
    pub workers: usize,
    /// Wall-clock time of the study (s).
    pub wall_s: f64,
    /// When (UTC, as `date -u` prints it), if known.
    pub date: String,
    /// Load averages (1, 5, 15 min, /proc/loadavg) when the study started and ended:
    /// the planning times are wall-clock, so a loaded machine inflates them.
    pub load: [Option<[f64; 3]>; 2],
}

/// The current UTC time as `YYYY-MM-DD HH:MM UTC`.
pub fn utc_now() -> String {
    // RFC 3339 is `YYYY-MM-DDTHH:MM:SSZ`: keep the date and the minutes.
    let t = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    format!("{} {} UTC", &t[..10], &t[11..16])
}

/// The 1, 5 and 15 minute load averages of this machine (/proc/loadavg), if readable.
pub fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

impl RunInfo {
    /// Reads `nproc` and the CPU model of this machine.
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|m| m.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            nproc: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu,
            ..Self::default()
        }
    }
}

fn load_txt(l: Option<[f64; 3]>) -> String {
    l.map_or("unknown".into(), |l| {
        format!("{:.1}/{:.1}/{:.1}", l[0], l[1], l[2])
    })
}

fn fmt_num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

/// The Markdown report: per object, the paper's table and ours side by side,
/// then the setup, the machine and the notes.
pub fn report_markdown(study: &Study, outcomes: &[ScenarioOutcome], info: &RunInfo) -> String {
    let o = study.options();
    let table = if o.rotations { 1 } else { 0 };
    let mut s = String::new();
    let title = if o.rotations {
        "Table II (start also yawed by k·π/4)"
    } else {
        "Table I (no rotation change)"
    };
    let _ = writeln!(s, "# The paper's simulation study, reproduced: {title}\n");
    let _ = writeln!(
        s,
        "Command: `{}`  \nMachine: {} logical CPUs (`nproc`), {}; {} worker threads; \
         wall-clock {:.1} s{}; load average (1/5/15 min) {} at the start, {} at the end.\n",
        info.command,
        info.nproc,
        info.cpu,
        info.workers,
        info.wall_s,
        if info.date.is_empty() {
            String::new()
        } else {
            format!(", {}", info.date)
        },
        load_txt(info.load[0]),
        load_txt(info.load[1]),
    );
    let objects: Vec<usize> = {
        let mut v: Vec<usize> = outcomes.iter().map(|x| x.scenario.object).collect();
        v.dedup();
        v
    };
    for &ob in &objects {
        let obj = &o.objects[ob];
        let mine: Vec<ScenarioOutcome> = outcomes
            .iter()
            .filter(|x| x.scenario.object == ob)
            .cloned()
            .collect();
        let sum = summarize(&mine);
        let n = mine.len();
        let feas = mine.iter().filter(|x| x.feasible).count();
        let _ = writeln!(
            s,
            "## {}: {}\n\n{} scenarios, {} feasible (some grasp planned), {} runs each.\n",
            obj.name,
            obj.description,
            n,
            feas,
            sum.values().next().map_or(0, |v| v.runs)
        );
        let _ = writeln!(
            s,
            "| Metric Type | Path Steps (paper) | Path Steps (ours) | Planning Time (paper, s) | \
             Planning Time (ours, ms) | Success (paper) | Success (ours) | Success (ours, of feasible) |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|");
        for st in Strategy::ALL {
            let m = &sum[&st];
            let paper = PAPER_TABLES[table].iter().find(|r| r.0 == st);
            let (ps, pt, pf) = paper.map_or(("—".into(), "—".into(), "—".into()), |r| {
                (
                    format!("{}", r.1),
                    format!("{}", r.2),
                    format!("{}/{}", r.3, PAPER_FEASIBLE[table]),
                )
            });
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {}/{} | {}/{} |",
                st.paper_name(),
                ps,
                fmt_num(m.path_steps, 1),
                pt,
                fmt_num(m.plan_time_ms, 2),
                pf,
                fmt_num(m.first_success, 1),
                n,
                fmt_num(m.first_success, 1),
                feas
            );
        }
        let _ = writeln!(
            s,
            "\nMore of ours: success within the first {} grasps tried, mean rank of the first grasp \
             that planned (0 = the top one), median planning time.\n",
            o.max_grasps_tried
        );
        let _ = writeln!(
            s,
            "| Metric Type | Any success | Mean success rank | Median planning time (ms) |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|");
        for st in Strategy::ALL {
            let m = &sum[&st];
            let _ = writeln!(
                s,
                "| {} | {}/{} | {} | {} |",
                st.paper_name(),
                fmt_num(m.any_success, 1),
                n,
                fmt_num(m.success_rank, 2),
                fmt_num(m.plan_time_median_ms, 2)
            );
        }
        let failures: BTreeMap<String, usize> = mine
            .iter()
            .flat_map(|x| x.trials.iter())
            .filter(|t| t.strategy == Strategy::MgGoal && !t.first_success)
            .fold(BTreeMap::new(), |mut m, t| {
                let why = t.first_failure.clone().unwrap_or_default();
                let key = why.split(':').next().unwrap_or("").to_string();
                *m.entry(key).or_default() += 1;
                m
            });
        if !failures.is_empty() {
            let list: Vec<String> = failures.iter().map(|(k, v)| format!("{k} ({v})")).collect();
            let _ = writeln!(
                s,
                "\nWhy m_g-at-goal's top grasp failed (trials): {}.",
                list.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "\n![first success per strategy](success_{0}.png) ![first success over the grid](grid_{0}.png)\n",
            obj.name
        );
    }
    let g = &o.grid;
    let (lo, hi) = (g.xy(0, 0), g.xy(g.nx - 1, g.ny - 1));
    let table_txt = study
        .scene()
        .spec
        .table
        .as_ref()
        .map_or(String::new(), |t| {
            format!(
                "x {:.2}…{:.2}, y {:.2}…{:.2}, top at z {:.3}",
                t.center[0] - t.size[0] / 2.0,
                t.center[0] + t.size[0] / 2.0,
                t.center[1] - t.size[1] / 2.0,
                t.center[1] + t.size[1] / 2.0,
                t.top()
            )
        });
    let _ = writeln!(
        s,
        "## Setup\n\n\
         - Robot: the embedded two-armed Panda torso (`assets/robots/bimanual.urdf`), Franka hand; arm(s) used: {arms}. \
           With one arm, its grasps are ranked; with several, each strategy ranks the union of the arms' grasps by its own score.\n\
         - Table: {table_txt}. Goal: the object resting on the table at ({gx:.2}, {gy:.2}), unrotated. \
           Starts: a {nx} × {ny} grid, {sp} m apart, x {lx:.2}…{hx:.2}, y {ly:.2}…{hy:.2} (all on the table, \
           ≥ 0.2 m from its edges){rot}.\n\
         - Objects are known superquadrics (no cloud, no fit), as the paper's simulation used known models. \
           Grasps: generated once per object, evaluated once per scenario and arm (hand collision, IK at goal and start, \
           m_g over {ik} IK solutions); every strategy re-orders the same grasps.\n\
         - Trial: a strategy and a planner seed ({runs} runs); grasps tried in rank order (at most {tried}) with the IK-BiRRT \
           (pre-grasp {pre} m, lift {lift} m, {iters} iterations per phase); *first success* = the top-ranked grasp gives \
           a full reach + transport plan. The random control's order is reseeded per run. A planner call is memoised per \
           (grasp, run) inside a scenario, so strategies that try the same grasp with the same seed share it.\n\
         - Feasible: some grasp planned in a trial, or, if none did, one of the first {fg} grasps in m_g-at-goal \
           order with the first run's seed. Scenarios with no kept grasp are infeasible.\n\
         - Planning time: the time of `plan_pick_place` for the grasp that planned (reach + transport, ms; the paper's is in s). \
           Path steps: both phases resampled at the planner's normalized step (0.2 of the joint-space extent).\n\
         - Plots (no text: no fonts on the machine): `success_OBJECT.png`, one group of bars per strategy in table order \
           (m_g start, m_g goal, m_g mean, random, generation order): grey = feasible scenarios, blue = first success, \
           light blue = success within the tried grasps, all as fractions of the scenarios (bar height 1 = all). \
           `grid_OBJECT.png`: one panel per strategy in the same order, left to right; each panel is the start grid seen \
           from above, robot at the bottom (world x up, world y to the left); a cell's colour is its first-success \
           fraction over runs{yawtxt} (green 1, red 0, black: infeasible); the goal cell has a blue dot.\n",
        arms = study.arm_names().join(", "),
        gx = o.goal_xy[0],
        gy = o.goal_xy[1],
        nx = g.nx,
        ny = g.ny,
        sp = g.spacing,
        lx = lo[0],
        hx = hi[0],
        ly = lo[1],
        hy = hi[1],
        rot = if o.rotations {
            ", each also yawed by k·π/4, k = 0…7"
        } else {
            ""
        },
        ik = study.scene().spec.options.ik_solutions,
        runs = o.runs,
        tried = o.max_grasps_tried,
        pre = study.scene().spec.options.pregrasp,
        lift = study.scene().spec.options.lift,
        iters = o.planner_iterations,
        fg = o.feasibility_grasps,
        yawtxt = if o.rotations { " and yaws" } else { "" },
    );
    s
}

fn out_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("output: {e}")
}

/// Draws `success_OBJECT.png` and `grid_OBJECT.png` for every object in `outcomes`
/// into `dir` (see the report's notes for how to read them).
///
/// # Errors
/// If a file cannot be drawn or written.
pub fn write_plots(
    dir: &Path,
    outputs: &mut crate::output::Outputs,
    study: &Study,
    outcomes: &[ScenarioOutcome],
) -> Result<()> {
    use plotters::prelude::*;
    let o = study.options();
    let mut objects: Vec<usize> = outcomes.iter().map(|x| x.scenario.object).collect();
    objects.dedup();
    for ob in objects {
        let name = &o.objects[ob].name;
        let mine: Vec<&ScenarioOutcome> = outcomes
            .iter()
            .filter(|x| x.scenario.object == ob)
            .collect();
        let owned: Vec<ScenarioOutcome> = mine.iter().map(|x| (*x).clone()).collect();
        let sum = summarize(&owned);
        let n = mine.len().max(1) as f64;
        // success bars
        let path = outputs.stage(&dir.join(format!("success_{name}.png")))?;
        crate::report::draw_png(&path, (600, 300), |root| {
            root.fill(&WHITE).map_err(out_err)?;
            let grey = RGBColor(170, 170, 170);
            let blue = RGBColor(30, 90, 200);
            let light = RGBColor(150, 190, 240);
            let (w, h) = (600i32, 300i32);
            let base = h - 20;
            let scale = (h - 40) as f64;
            let y = |f: f64| base - (f.clamp(0.0, 1.0) * scale) as i32;
            root.draw(&PathElement::new(vec![(10, base), (w - 10, base)], BLACK))
                .map_err(out_err)?;
            root.draw(&PathElement::new(
                vec![(10, y(1.0)), (w - 10, y(1.0))],
                grey,
            ))
            .map_err(out_err)?;
            for (k, st) in Strategy::ALL.into_iter().enumerate() {
                let m = &sum[&st];
                let x0 = 30 + k as i32 * 112;
                let bars = [
                    (m.feasible as f64 / n, grey),
                    (m.first_success / n, blue),
                    (m.any_success / n, light),
                ];
                for (b, (f, c)) in bars.iter().enumerate() {
                    let xb = x0 + b as i32 * 28;
                    root.draw(&Rectangle::new([(xb, y(*f)), (xb + 24, base)], c.filled()))
                        .map_err(out_err)?;
                }
            }
            Ok(())
        })?;

        // grid panels
        let g = &o.grid;
        let cellpx = 24i32;
        let pw = g.ny as i32 * cellpx + 20;
        let ph = g.nx as i32 * cellpx + 20;
        let path = outputs.stage(&dir.join(format!("grid_{name}.png")))?;
        crate::report::draw_png(&path, ((pw * 5) as u32, ph as u32), |root| {
            root.fill(&WHITE).map_err(out_err)?;
            for (k, st) in Strategy::ALL.into_iter().enumerate() {
                for i in 0..g.nx {
                    for j in 0..g.ny {
                        let cell: Vec<&&ScenarioOutcome> =
                            mine.iter().filter(|x| x.scenario.cell == [i, j]).collect();
                        let feasible = cell.iter().filter(|x| x.feasible).count();
                        let trials: Vec<&Trial> = cell
                            .iter()
                            .flat_map(|x| x.trials.iter())
                            .filter(|t| t.strategy == st)
                            .collect();
                        let color = if feasible == 0 {
                            RGBColor(0, 0, 0)
                        } else {
                            let f = trials.iter().filter(|t| t.first_success).count() as f64
                                / trials.len().max(1) as f64;
                            RGBColor((255.0 * (1.0 - f)) as u8, (200.0 * f) as u8, 40)
                        };
                        // robot at the bottom: x up, y to the left
                        let px = k as i32 * pw + 10 + (g.ny - 1 - j) as i32 * cellpx;
                        let py = 10 + (g.nx - 1 - i) as i32 * cellpx;
                        root.draw(&Rectangle::new(
                            [(px + 1, py + 1), (px + cellpx - 1, py + cellpx - 1)],
                            color.filled(),
                        ))
                        .map_err(out_err)?;
                        let c = g.xy(i, j);
                        if (c[0] - o.goal_xy[0]).abs() < 1e-9 && (c[1] - o.goal_xy[1]).abs() < 1e-9
                        {
                            root.draw(&Circle::new(
                                (px + cellpx / 2, py + cellpx / 2),
                                4,
                                BLUE.filled(),
                            ))
                            .map_err(out_err)?;
                        }
                    }
                }
            }
            Ok(())
        })?;
    }
    Ok(())
}
