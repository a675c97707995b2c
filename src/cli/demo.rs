//! `goalgrasp demo`: the main job on the embedded default.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use nalgebra::Isometry3;

use goalgrasp::kinematics::{Frame, IkOptions, Model};

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Directory for the demo's output files.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

pub fn demo(_a: &DemoArgs) -> Result<()> {
    let m = Model::from_urdf_str(goalgrasp::assets::PANDA_ARM_URDF, "panda_link0", "panda_hand_tcp")?;
    println!("embedded robot `{}`: chain {} -> {}, {} joints", m.robot_name, m.base, m.tip, m.dof());
    let mut d = m.data();
    let q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let pose = m.fk(&mut d, &q)?;
    println!("q_ready = {q:?}");
    println!("FK (tool in base, 4x4):");
    for row in Frame::from_isometry(&pose).to_rows() {
        println!("  [{:9.5} {:9.5} {:9.5} {:9.5}]", row[0], row[1], row[2], row[3]);
    }
    let j = m.jacobian(&mut d, &q)?.clone();
    println!("Jacobian (6x7, linear rows first):");
    for r in 0..6 {
        let row: Vec<String> = (0..7).map(|c| format!("{:8.4}", j[(r, c)])).collect();
        println!("  [{}]", row.join(" "));
    }
    println!("manipulability sqrt(det(J J^T)) = {:.6}", m.manipulability(&mut d, &q)?);
    let target: Isometry3<f64> = pose * Isometry3::translation(0.05, -0.05, 0.02);
    let t0 = Instant::now();
    let sol = m.ik(&mut d, &target, None, &IkOptions::default())?;
    let dt = t0.elapsed();
    let reached = m.fk(&mut d, &sol.q)?;
    println!(
        "IK round trip: q = {:?}\n  {} iterations in {:.1} us, position error {:.2e} m, rotation error {:.2e} rad",
        sol.q.iter().map(|v| (v * 1e4).round() / 1e4).collect::<Vec<_>>(),
        sol.iterations,
        dt.as_secs_f64() * 1e6,
        (reached.translation.vector - target.translation.vector).norm(),
        reached.rotation.angle_to(&target.rotation)
    );
    Ok(())
}
