//! `goalgrasp motion`: collision-free, timed joint paths of any URDF chain among
//! boxes, with the pipeline's planner and timing.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use nalgebra::{Isometry3, Vector3};
use serde_json::Value;

use goalgrasp::kinematics::{CollisionOptions, CollisionWorld, Geometry, Obstacle};
use goalgrasp::limits::MAX_PLANNER_ITERATIONS;
use goalgrasp::motion::timing::{JointValues, TimingError, TimingSpec, DEFAULT_MAX_ACCELERATION};
use goalgrasp::trajectory::TimingOptions;

use super::kin::ChainArgs;

#[derive(Args, Debug)]
pub struct MotionArgs {
    #[command(flatten)]
    pub chain: ChainArgs,
    /// SRDF of the robot (disabled collision pairs; a file or `embedded:NAME`); without one, never/always
    /// colliding pairs are sampled.
    #[arg(long)]
    pub srdf: Option<PathBuf>,
    /// A box obstacle in the chain's base frame: NAME,CX,CY,CZ,HX,HY,HZ (centre
    /// and half sizes, m). Repeatable.
    #[arg(long = "box", value_parser = parse_box, allow_hyphen_values = true)]
    pub boxes: Vec<BoxArg>,
    /// Seed of the planner (request i uses seed + i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Iterations of each search.
    #[arg(long, default_value_t = 3000)]
    pub max_iterations: usize,
    /// Joint acceleration limit (rad/s²): one value, or one per joint separated by commas.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [DEFAULT_MAX_ACCELERATION])]
    pub max_acceleration: Vec<f64>,
    /// Factor in (0, 1] on the URDF's velocity limits.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub velocity_scale: f64,
    /// Factor in (0, 1] on the acceleration limits.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub acceleration_scale: f64,
    /// Print JSON (the only output form).
    #[arg(long)]
    pub json: bool,
}

/// A `--box`.
#[derive(Clone, Debug)]
pub struct BoxArg {
    name: String,
    center: [f64; 3],
    half: [f64; 3],
}

fn parse_box(s: &str) -> std::result::Result<BoxArg, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 7 {
        return Err(format!(
            "`{s}`: expected NAME,CX,CY,CZ,HX,HY,HZ (7 comma-separated fields), got {}",
            parts.len()
        ));
    }
    let mut v = [0.0; 6];
    for (k, p) in parts[1..].iter().enumerate() {
        v[k] = p
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{s}`: field {} `{p}` is not a finite number", k + 2))?;
    }
    let name = parts[0].trim();
    if name.is_empty() {
        return Err(format!("`{s}`: the box needs a name"));
    }
    if v[3..].iter().any(|h| *h <= 0.0) {
        return Err(format!(
            "box `{name}`: half sizes must be > 0, got [{}, {}, {}]",
            v[3], v[4], v[5]
        ));
    }
    Ok(BoxArg {
        name: name.to_string(),
        center: [v[0], v[1], v[2]],
        half: [v[3], v[4], v[5]],
    })
}

/// The error of a command that has printed its own per-request errors.
#[derive(Debug)]
pub(crate) struct Reported(pub String);

impl std::fmt::Display for Reported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Reported {}

pub fn motion(a: &MotionArgs) -> Result<()> {
    let c = &a.chain;
    let robot = crate::cli::read_robot(&c.urdf, &super::kin::roots(&c.package_root))?;
    let model = std::sync::Arc::new(robot.chain(&c.base, &c.tip)?);
    let srdf = a.srdf.as_deref().map(crate::cli::read_srdf).transpose()?;
    let mut world = CollisionWorld::new(
        model.clone(),
        &CollisionOptions {
            srdf,
            ..CollisionOptions::default()
        },
    )?;
    for b in &a.boxes {
        world
            .add_obstacle(Obstacle {
                name: b.name.clone(),
                pose: Isometry3::translation(b.center[0], b.center[1], b.center[2]),
                geometry: Geometry::Box {
                    half_extents: Vector3::from(b.half),
                },
            })
            .with_context(|| format!("--box {}", b.name))?;
    }
    if a.max_iterations == 0 || a.max_iterations > MAX_PLANNER_ITERATIONS {
        bail!(
            "--max-iterations must be in [1, {MAX_PLANNER_ITERATIONS}], got {}",
            a.max_iterations
        );
    }
    let spec = TimingSpec {
        max_acceleration: match a.max_acceleration.as_slice() {
            [v] => JointValues::All(*v),
            v => JointValues::Each(v.to_vec()),
        },
        options: TimingOptions {
            velocity_scale: a.velocity_scale,
            acceleration_scale: a.acceleration_scale,
            ..TimingOptions::default()
        },
        ..TimingSpec::default()
    };
    // Bad limits are the command's error, before any request is read, named by
    // the flag they came from.
    spec.limits(&model).map_err(|e| match &e {
        TimingError::Count { name, .. } => anyhow::anyhow!(
            "--{}: {e} (expected one value for all joints, or one per joint separated by commas)",
            name.replace('_', "-")
        ),
        TimingError::NotPositive { name, .. } | TimingError::Option { name, .. } => {
            anyhow::anyhow!("--{}: {e}", name.replace('_', "-"))
        }
        _ => e.into(),
    })?;
    let text = crate::cli::read_stdin_text()?;
    let requests = crate::batch::parse_requests(&text)?;
    let (out, failed) =
        crate::batch::motion_answers(&world, &spec, &requests, a.seed, a.max_iterations)?;
    println!("{}", Value::Array(out));
    if let Some(first) = failed.first() {
        return Err(Reported(format!(
            "{} of {} requests failed; {first}",
            failed.len(),
            requests.len()
        ))
        .into());
    }
    Ok(())
}
