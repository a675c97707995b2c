//! FK, Jacobian and manipulability agree with Pinocchio (fixtures written by
//! `scripts/make_pinocchio_fixtures.py`) on 1,000 random configurations per robot.
mod common;
use common::*;
use kinematics::RobotDescription;
use serde_json::Value;

fn check(fixture: &str) {
    let text = std::fs::read_to_string(repo(&format!("tests/fixtures/{fixture}"))).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let urdf = repo(v["urdf"].as_str().unwrap());
    let desc = RobotDescription::from_urdf_file(&urdf, &erd_roots()).unwrap();
    let m = desc
        .chain(v["base"].as_str().unwrap(), v["tip"].as_str().unwrap())
        .unwrap();
    let names: Vec<&str> = v["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(m.joint_names(), names);
    let mut d = m.data();
    let samples = v["samples"].as_array().unwrap();
    assert!(samples.len() >= 1000);
    let (mut worst_p, mut worst_j, mut worst_m) = (0.0f64, 0.0f64, 0.0f64);
    for s in samples {
        let q: Vec<f64> = s["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let pose = m.fk(&mut d, &q).unwrap().to_homogeneous();
        for r in 0..4 {
            for c in 0..4 {
                let e = s["pose"][r][c].as_f64().unwrap();
                worst_p = worst_p.max((pose[(r, c)] - e).abs());
            }
        }
        let j = m.jacobian(&mut d, &q).unwrap();
        for r in 0..6 {
            for c in 0..m.dof() {
                worst_j = worst_j.max((j[(r, c)] - s["jacobian"][r][c].as_f64().unwrap()).abs());
            }
        }
        let w = m.manipulability(&mut d, &q).unwrap();
        worst_m = worst_m.max((w - s["manipulability"].as_f64().unwrap()).abs());
    }
    assert!(worst_p < 1e-9, "{fixture}: pose error {worst_p:e}");
    assert!(worst_j < 1e-9, "{fixture}: Jacobian error {worst_j:e}");
    assert!(
        worst_m < 1e-9,
        "{fixture}: manipulability error {worst_m:e}"
    );
}

#[test]
fn example_robot_data_panda_agrees_with_pinocchio() {
    check("pinocchio_panda.json");
}

#[test]
fn example_robot_data_ur5_agrees_with_pinocchio() {
    check("pinocchio_ur5.json");
}

#[test]
fn embedded_panda_agrees_with_pinocchio() {
    check("pinocchio_embedded.json");
}

#[test]
fn embedded_bimanual_left_arm_agrees_with_pinocchio() {
    check("pinocchio_bimanual_left.json");
}
