//! `goalgrasp urdf`, `fk` and `ik`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::Value;

use goalgrasp::kinematics::{Model, PackageRoots};

#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// The URDF file, or `embedded:panda_arm` / `embedded:bimanual`.
    pub file: PathBuf,
    /// Where `package://NAME/...` resolves: DIR (its last component or DIR/NAME) or NAME=DIR. Repeatable.
    #[arg(long = "package-root")]
    pub package_root: Vec<String>,
}

#[derive(Args, Debug)]
pub struct ChainArgs {
    /// The URDF file, or `embedded:panda_arm` / `embedded:bimanual`.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Base link of the chain.
    #[arg(long)]
    pub base: String,
    /// Tip link of the chain.
    #[arg(long)]
    pub tip: String,
    /// Where `package://NAME/...` resolves: DIR or NAME=DIR. Repeatable.
    #[arg(long = "package-root")]
    pub package_root: Vec<String>,
}

#[derive(Args, Debug)]
pub struct FkArgs {
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Print JSON (the only output form).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct IkArgs {
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Seed of the random restarts (pose i uses seed + i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print JSON (the only output form).
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn roots(args: &[String]) -> PackageRoots {
    let mut r = PackageRoots::default();
    for a in args {
        r.push_arg(a);
    }
    r
}

fn load(c: &ChainArgs) -> Result<Model> {
    let d = crate::cli::read_robot(&c.urdf, &roots(&c.package_root))?;
    Ok(d.chain(&c.base, &c.tip)?)
}

pub fn urdf(a: &UrdfArgs) -> Result<()> {
    let d = crate::cli::read_robot(&a.file, &roots(&a.package_root))?;
    print!("{}", d.tree_string());
    let chains = d.movable_chains();
    println!("movable chains ({}):", chains.len());
    for (base, tip, n) in chains {
        println!("    {base} -> {tip}: {n} movable joints");
    }
    for l in &d.links {
        for c in &l.collisions {
            if let goalgrasp::kinematics::Shape::Mesh {
                filename,
                load_error: Some(e),
                ..
            } = &c.shape
            {
                println!("warning: link `{}` collision mesh {filename}: {e}", l.name);
            }
        }
    }
    Ok(())
}

pub fn fk(a: &FkArgs) -> Result<()> {
    let m = load(&a.chain)?;
    let text = crate::cli::read_stdin_text()?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    crate::batch::fk_answers(&m, &text, &mut out)?;
    use std::io::Write as _;
    out.flush()?;
    Ok(())
}

pub fn ik(a: &IkArgs) -> Result<()> {
    let m = load(&a.chain)?;
    let text = crate::cli::read_stdin_text()?;
    let (results, bad) = crate::batch::ik_answers(&m, &text, a.seed)?;
    let n = results.len();
    println!("{}", Value::Array(results));
    // Every pose is answered above; invalid ones still fail the command (as
    // `motion`'s failed requests do), with the first named on stderr.
    if let Some(first) = bad.first() {
        return Err(crate::cli::motion::Reported(format!(
            "{} of {n} poses invalid; {first}",
            bad.len(),
        ))
        .into());
    }
    Ok(())
}
