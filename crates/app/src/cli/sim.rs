//! `goalgrasp sim`: replays a plan in MuJoCo through the Python package
//! (`goalgrasp.sim`, the wheel's `sim` extra). The physics lives in Python
//! because MuJoCo's supported bindings are Python's; this command finds the
//! interpreter, says how to install what is missing, and reports the replay's
//! errors as every other command does.

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::Command;

use anyhow::{bail, Context, Result};
use clap::Args;

/// The interpreter to run when `GOALGRASP_PYTHON` is not set.
const DEFAULT_PYTHON: &str = "python3";

/// What to install when the package or MuJoCo is missing.
const INSTALL_HINT: &str =
    "install it with `pip install 'goalgrasp[sim]'` (the goalgrasp wheel with \
MuJoCo), or set GOALGRASP_PYTHON to an interpreter that has it";

#[derive(Args, Debug)]
pub struct SimArgs {
    /// The plan JSON (`goalgrasp plan --json`, or demo's plan.json).
    pub plan: PathBuf,
    /// The scene TOML the plan was made in.
    #[arg(long)]
    pub scene: PathBuf,
    /// The object's watertight STL mesh (default: the fitted superquadric's mesh).
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// The object's mass in kg (default: the holding check's).
    #[arg(long)]
    pub mass: Option<f64>,
    /// Force limit per finger in N (default: the hand's max_grip_force).
    #[arg(long)]
    pub grip_force: Option<f64>,
    /// Print the replay's result as JSON.
    #[arg(long)]
    pub json: bool,
}

fn python() -> OsString {
    std::env::var_os("GOALGRASP_PYTHON")
        .filter(|p| !p.is_empty())
        .unwrap_or_else(|| DEFAULT_PYTHON.into())
}

/// The last `error: ...` line a failed run printed, else its last line.
fn child_error(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    lines
        .iter()
        .rev()
        .find_map(|l| l.strip_prefix("error: "))
        .or(lines.last().copied())
        .unwrap_or("no message")
        .to_string()
}

pub fn sim(a: &SimArgs) -> Result<()> {
    // Checked here, so that a bad value is named as its flag even without Python.
    for (flag, v) in [("--mass", a.mass), ("--grip-force", a.grip_force)] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                bail!("{flag} {v}: must be finite and > 0");
            }
        }
    }
    let py = python();
    let shown = PathBuf::from(&py).display().to_string();
    // Probe first, so that a missing package is named as such and not as a
    // traceback of the replay.
    let probe = Command::new(&py)
        .args(["-c", "import goalgrasp.sim as s; s._mujoco()"])
        .output()
        .with_context(|| {
            format!("cannot run the Python interpreter `{shown}` for the replay; {INSTALL_HINT}")
        })?;
    if !probe.status.success() {
        bail!(
            "the physics replay needs the Python package goalgrasp with MuJoCo, which `{shown}` \
             cannot import ({}); {INSTALL_HINT}",
            child_error(&probe.stderr)
        );
    }
    let mut cmd = Command::new(&py);
    cmd.args(["-m", "goalgrasp.sim"])
        .arg(&a.plan)
        .arg("--scene")
        .arg(&a.scene);
    if let Some(m) = &a.mesh {
        cmd.arg("--mesh").arg(m);
    }
    if let Some(m) = a.mass {
        cmd.arg("--mass").arg(m.to_string());
    }
    if let Some(f) = a.grip_force {
        cmd.arg("--grip-force").arg(f.to_string());
    }
    if a.json {
        cmd.arg("--json");
    }
    let out = cmd
        .output()
        .with_context(|| format!("running `{shown} -m goalgrasp.sim`"))?;
    if !out.status.success() {
        bail!("{}", child_error(&out.stderr));
    }
    use std::io::Write as _;
    std::io::stdout().write_all(&out.stdout)?;
    Ok(())
}
