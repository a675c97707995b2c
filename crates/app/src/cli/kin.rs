//! `goalgrasp urdf`, `fk` and `ik`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use rayon::prelude::*;
use serde_json::{json, Value};

use goalgrasp::kinematics::{
    frame::isometry_from_rows, Frame, IkOptions, Model, PackageRoots, RobotDescription,
};

#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// The URDF file.
    pub file: PathBuf,
    /// Where `package://NAME/...` resolves: DIR (its last component or DIR/NAME) or NAME=DIR. Repeatable.
    #[arg(long = "package-root")]
    pub package_root: Vec<String>,
}

#[derive(Args, Debug)]
pub struct ChainArgs {
    /// The URDF file.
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
    let d = RobotDescription::from_urdf_file(&c.urdf, &roots(&c.package_root))
        .with_context(|| c.urdf.display().to_string())?;
    Ok(d.chain(&c.base, &c.tip)?)
}

pub fn urdf(a: &UrdfArgs) -> Result<()> {
    let d = RobotDescription::from_urdf_file(&a.file, &roots(&a.package_root))
        .with_context(|| a.file.display().to_string())?;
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
    use std::io::Write as _;
    let qs: Vec<Vec<f64>> = crate::cli::read_stdin_json("joint vectors")?;
    // Every vector checked before the first answer is printed, so an error
    // leaves no partial array on stdout.
    for (i, q) in qs.iter().enumerate() {
        m.check_q(q).with_context(|| format!("joint vector {i}"))?;
    }
    // Each answer is written as it is computed: held as one JSON value, 10⁶
    // answers took 3.2 GB, about 80 times their input.
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut d = m.data();
    out.write_all(b"[")?;
    for (i, q) in qs.iter().enumerate() {
        let pose = m
            .fk(&mut d, q)
            .with_context(|| format!("joint vector {i}"))?;
        let j = m.jacobian(&mut d, q)?.clone();
        let w = goalgrasp::kinematics::manipulability_of(&j);
        let rows = Frame::from_isometry(&pose).to_rows();
        let jac: Vec<Vec<f64>> = (0..6)
            .map(|r| (0..m.dof()).map(|c| j[(r, c)]).collect())
            .collect();
        if i > 0 {
            out.write_all(b",")?;
        }
        serde_json::to_writer(
            &mut out,
            &json!({ "pose": rows, "jacobian": jac, "manipulability": w }),
        )?;
    }
    out.write_all(b"]\n")?;
    out.flush()?;
    Ok(())
}

/// How far from orthonormal (largest entry of |RᵀR − I|) a pose's rotation
/// may be and still be taken, made orthonormal: a rotation printed with 4 to 6
/// decimals is off by up to about 1e-5 (kinematics itself wants 1e-6).
pub const POSE_ORTHONORMAL_TOLERANCE: f64 = 1e-4;

/// The pose with its rotation replaced by the nearest rotation if it is
/// orthonormal within [`POSE_ORTHONORMAL_TOLERANCE`] but not within 1e-6;
/// otherwise as given (kinematics then says what is wrong).
fn reorthonormalized(p: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let r = nalgebra::Matrix3::from_fn(|i, j| p[i][j]);
    if !r.iter().all(|v| v.is_finite()) || r.determinant() <= 0.0 {
        return *p;
    }
    let err = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err <= 1e-6 || err > POSE_ORTHONORMAL_TOLERANCE {
        return *p;
    }
    // The nearest rotation (polar decomposition): U Vᵀ of R's SVD; det R > 0
    // and R almost orthonormal, so no reflection to undo.
    let svd = r.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return *p;
    };
    let m = u * v_t;
    let mut out = *p;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = m[(i, j)];
        }
    }
    out
}

pub fn ik(a: &IkArgs) -> Result<()> {
    let m = load(&a.chain)?;
    let poses: Vec<[[f64; 4]; 4]> = crate::cli::read_stdin_json("4x4 poses")?;
    // A bad pose is that entry's error; the others are still answered.
    let targets: Vec<Result<nalgebra::Isometry3<f64>, String>> = poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            isometry_from_rows(&reorthonormalized(p)).map_err(|e| format!("pose {i}: {e}"))
        })
        .collect();
    let results: Vec<Value> = targets
        .par_iter()
        .enumerate()
        .map_init(
            || m.data(),
            |d, (i, t)| {
                let t = match t {
                    Ok(t) => t,
                    Err(e) => return json!({ "q": null, "iterations": 0, "error": e }),
                };
                let opts = IkOptions {
                    seed: a.seed.wrapping_add(i as u64),
                    ..IkOptions::default()
                };
                match m.ik(d, t, None, &opts) {
                    Ok(s) => json!({ "q": s.q, "iterations": s.iterations }),
                    Err(goalgrasp::kinematics::Error::IkNotReached { iterations, .. }) => {
                        json!({ "q": null, "iterations": iterations })
                    }
                    Err(e) => json!({ "q": null, "iterations": 0, "error": e.to_string() }),
                }
            },
        )
        .collect();
    if results.len() != targets.len() {
        bail!("internal error: lost results");
    }
    println!("{}", Value::Array(results));
    // Every pose is answered above; invalid ones still fail the command (as
    // `motion`'s failed requests do), with the first named on stderr.
    let bad: Vec<&String> = targets.iter().filter_map(|t| t.as_ref().err()).collect();
    if let Some(first) = bad.first() {
        return Err(crate::cli::motion::Reported(format!(
            "{} of {} poses invalid; {first}",
            bad.len(),
            targets.len()
        ))
        .into());
    }
    Ok(())
}
