//! URDF text → checked tree → the first movable chain (FK and Jacobian at the
//! middle configuration). Never a panic, whatever the text.
#![no_main]

use goalgrasp::kinematics::{PackageRoots, RobotDescription};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(robot) = RobotDescription::from_urdf_str(text, &PackageRoots::default()) else {
        return;
    };
    let _ = robot.tree_string();
    if let Some((base, tip, _)) = robot.movable_chains().first() {
        if let Ok(model) = robot.chain(base, tip) {
            let mut data = model.data();
            let q = model.mid_configuration();
            let _ = model.fk(&mut data, &q);
            let _ = model.jacobian(&mut data, &q);
            let _ = model.manipulability(&mut data, &q);
        }
    }
});
