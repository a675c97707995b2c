//! Subcommands of the `goalgrasp` CLI, one file each. `anyhow` lives only here.

use std::io::{Read, Write as _};
use std::process::ExitCode;

use clap::{CommandFactory as _, FromArgMatches as _, Parser, Subcommand};

mod demo;
mod experiment;
mod fit;
mod grasps;
mod handover;
pub(crate) mod help;
mod kin;
pub(crate) mod motion;
mod objects;
pub(crate) mod plan;
mod sequence;
mod sim;

/// goalgrasp: goal-driven grasp and pick-and-place planning for unknown objects.
#[derive(Parser, Debug)]
#[command(name = "goalgrasp", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the main job on the embedded default (robot + demo scene).
    #[command(after_help = help::DEMO)]
    Demo(demo::DemoArgs),
    /// Plan a pick-and-place: cloud + scene → grasp, reach and transport.
    #[command(after_help = help::PLAN)]
    Plan(plan::PlanArgs),
    /// Fit a superquadric to the object in a cloud (PLY, PCD, NPY, MCAP).
    #[command(after_help = help::FIT)]
    Fit(fit::FitArgs),
    /// The table and every object on it, with ids, measures, flags and fits.
    #[command(after_help = help::OBJECTS)]
    Objects(objects::ObjectsArgs),
    /// Ranked grasps of the object in a cloud, per arm, without motion planning.
    #[command(after_help = help::GRASPS)]
    Grasps(grasps::GraspsArgs),
    /// Print a URDF's link/joint tree and its movable chains (like check_urdf).
    #[command(after_help = help::URDF)]
    Urdf(kin::UrdfArgs),
    /// Forward kinematics: JSON array of joint vectors on stdin (at most 64 MiB) → poses, Jacobians, manipulability.
    #[command(after_help = help::FK)]
    Fk(kin::FkArgs),
    /// Inverse kinematics: JSON array of 4×4 poses on stdin (at most 64 MiB) → joint vectors.
    #[command(after_help = help::IK)]
    Ik(kin::IkArgs),
    /// Collision-free timed joint paths: JSON {"start", "goal"} objects on stdin (at most 64 MiB) → paths and trajectories.
    #[command(after_help = help::MOTION)]
    Motion(motion::MotionArgs),
    /// Studies: `experiment paper` reproduces the paper's simulation tables.
    #[command(after_help = help::EXPERIMENT)]
    Experiment(experiment::ExperimentArgs),
    /// Replay a plan in MuJoCo (needs the Python package `goalgrasp[sim]`).
    #[command(after_help = help::SIM)]
    Sim(sim::SimArgs),
}

/// Whether the failing command asked for JSON (then the error goes to stdout as JSON too).
fn wants_json(cmd: &Command) -> bool {
    match cmd {
        Command::Urdf(_) => false,
        Command::Demo(a) => a.json,
        Command::Plan(a) => a.json,
        Command::Fk(a) => a.json,
        Command::Fit(a) => a.json,
        Command::Objects(a) => a.json,
        Command::Grasps(a) => a.json,
        Command::Ik(a) => a.json,
        Command::Motion(a) => a.json,
        Command::Experiment(a) => a.json(),
        Command::Sim(a) => a.json,
    }
}

/// Runs the command line: parses the arguments, runs the command, and reports
/// an error as one `error:` line (and `{"error": ...}` with `--json`).
pub fn main() -> ExitCode {
    let cli = match negative_numbers(Cli::command())
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let json = wants_json(&cli.command);
    // println! panics when the reader has closed stdout (`goalgrasp fk ... | head`): that
    // is the reader's choice, not a failure; say nothing of it (see below).
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let p = info.payload();
        let msg = p
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| p.downcast_ref::<&str>().copied());
        if !msg.is_some_and(closed_stdout) {
            default_hook(info);
        }
    }));
    let result = std::panic::catch_unwind(|| match &cli.command {
        Command::Demo(a) => demo::demo(a),
        Command::Urdf(a) => kin::urdf(a),
        Command::Fit(a) => fit::fit(a),
        Command::Objects(a) => objects::objects(a),
        Command::Grasps(a) => grasps::grasps(a),
        Command::Plan(a) => plan::plan(a),
        Command::Fk(a) => kin::fk(a),
        Command::Ik(a) => kin::ik(a),
        Command::Motion(a) => motion::motion(a),
        Command::Experiment(a) => experiment::experiment(a),
        Command::Sim(a) => sim::sim(a),
    });
    // A command that printed its own per-item errors in its JSON gets no second JSON document.
    let reported = matches!(&result, Ok(Err(e)) if e.downcast_ref::<motion::Reported>().is_some());
    let err = match result {
        Ok(Ok(())) => return ExitCode::SUCCESS,
        Ok(Err(e))
            if e.chain().any(|c| {
                let kind = c
                    .downcast_ref::<std::io::Error>()
                    .map(std::io::Error::kind)
                    .or_else(|| c.downcast_ref::<serde_json::Error>()?.io_error_kind());
                kind == Some(std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            // A command that writes through its own buffer sees the closed stdout
            // as an error: the same quiet end as println!'s panic below.
            return ExitCode::from(CLOSED_STDOUT_EXIT);
        }
        Ok(Err(e)) => {
            // Each cause once: many errors already print their source in their own message.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let t = cause.to_string();
                if !msg.contains(&t) {
                    msg = format!("{msg}: {t}");
                }
            }
            msg
        }
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied())
                .unwrap_or("unknown panic");
            if closed_stdout(msg) {
                // As a Unix tool killed by SIGPIPE ends (128 + 13), with what the
                // reader took written and nothing on stderr.
                return ExitCode::from(CLOSED_STDOUT_EXIT);
            }
            format!("internal error (please report): {msg}")
        }
    };
    let one_line = one_line_message(&err);
    // Written, not printed: outside catch_unwind a closed stream must not panic.
    if json && !reported {
        let _ = writeln!(
            std::io::stdout(),
            "{}",
            serde_json::json!({ "error": one_line })
        );
    }
    let _ = writeln!(std::io::stderr(), "error: {one_line}");
    ExitCode::FAILURE
}

/// Every option that takes a value, in every command, takes a negative number
/// as given (`--max-range -1`, `--near -0.2,0.1,0.8` with its own flag): the
/// value then meets its own check, which names the flag, instead of clap's
/// "unexpected argument '-1'".
fn negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers)
}

/// The exit code when the reader closed stdout before the answer was written:
/// 128 + SIGPIPE, what a shell reports for a tool the closed pipe ended.
pub const CLOSED_STDOUT_EXIT: u8 = 141;

/// Whether a panic message is println!'s on a stdout nobody reads any more.
fn closed_stdout(msg: &str) -> bool {
    msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe")
}

/// Longest error message printed, in characters: a message quoting a 300 kB
/// line of its input (a TOML error does) keeps its first 700 and last 200
/// characters around a note of how many were left out.
pub const MAX_ERROR_CHARS: usize = 1000;

/// The message as the one `error:` line: newlines become spaces, other
/// control characters (ESC, CR, tab) are escaped (`\u{1b}`, `\r`) so a name
/// in the input can neither break the line nor drive the terminal, and an
/// over-long message is cut in the middle to [`MAX_ERROR_CHARS`].
pub fn one_line_message(msg: &str) -> String {
    let mut s = String::with_capacity(msg.len());
    for c in msg.chars() {
        match c {
            '\n' => s.push(' '),
            c if c.is_control() => s.extend(c.escape_default()),
            c => s.push(c),
        }
    }
    let n = s.chars().count();
    if n <= MAX_ERROR_CHARS {
        return s;
    }
    let (head, tail) = (700, 200);
    let start: String = s.chars().take(head).collect();
    let end: String = s.chars().skip(n - tail).collect();
    format!(
        "{start} … [{} characters left out] … {end}",
        n - head - tail
    )
}

/// Most bytes `fk`, `ik` and `motion` read from stdin: 64 MiB is about 1.6
/// million 7-joint vectors. More (or `< /dev/zero`, which never ends) is an
/// error once the limit is passed, not a read until memory runs out.
pub const MAX_STDIN_BYTES: u64 = 64 << 20;

/// Reads stdin as text, at most [`MAX_STDIN_BYTES`].
pub(crate) fn read_stdin_text() -> anyhow::Result<String> {
    let mut bytes = Vec::new();
    std::io::stdin()
        .lock()
        .take(MAX_STDIN_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| anyhow::anyhow!("reading stdin: {e}"))?;
    if bytes.len() as u64 > MAX_STDIN_BYTES {
        anyhow::bail!(
            "stdin holds more than {MAX_STDIN_BYTES} bytes (64 MiB), the limit of what is read from it: split the input"
        );
    }
    String::from_utf8(bytes).map_err(|e| anyhow::anyhow!("stdin is not UTF-8 text: {e}"))
}

/// The robot a `--urdf` (or `urdf FILE`) names: a file, or `embedded:NAME`
/// as in scene files.
pub(crate) fn read_robot(
    path: &std::path::Path,
    roots: &goalgrasp::kinematics::PackageRoots,
) -> anyhow::Result<goalgrasp::kinematics::RobotDescription> {
    use anyhow::Context as _;
    let spec = path.to_string_lossy();
    match goalgrasp::assets::embedded(&spec, goalgrasp::assets::URDFS) {
        Some(Ok(text)) => goalgrasp::kinematics::RobotDescription::from_urdf_str(text, roots)
            .with_context(|| spec.to_string()),
        Some(Err(have)) => anyhow::bail!("{spec}: no embedded URDF of that name (have: {have})"),
        None => goalgrasp::kinematics::RobotDescription::from_urdf_file(path, roots)
            .with_context(|| path.display().to_string()),
    }
}

/// The text of an `--srdf`: a file (at most 64 MiB), or `embedded:NAME`.
pub(crate) fn read_srdf(path: &std::path::Path) -> anyhow::Result<String> {
    use anyhow::Context as _;
    let spec = path.to_string_lossy();
    match goalgrasp::assets::embedded(&spec, goalgrasp::assets::SRDFS) {
        Some(Ok(text)) => Ok(text.to_string()),
        Some(Err(have)) => anyhow::bail!("{spec}: no embedded SRDF of that name (have: {have})"),
        None => goalgrasp::io::read_regular_text(path, goalgrasp::io::MAX_TEXT_FILE_BYTES)
            .with_context(|| path.display().to_string()),
    }
}
