#![allow(dead_code, missing_docs)]
use kinematics::{Model, PackageRoots, RobotDescription};
use std::path::PathBuf;

pub fn shared(rel: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/"
    ))
    .join(rel)
}

pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../")).join(rel)
}

pub fn erd_roots() -> PackageRoots {
    let mut r = PackageRoots::default();
    r.dirs.push(shared("robots/example-robot-data"));
    r
}

pub fn panda_description() -> RobotDescription {
    RobotDescription::from_urdf_file(
        shared("robots/example-robot-data/robots/panda_description/urdf/panda.urdf"),
        &erd_roots(),
    )
    .unwrap()
}

pub fn panda() -> Model {
    panda_description()
        .chain("panda_link0", "panda_hand_tcp")
        .unwrap()
}
