//! The batch commands' stdin: `fk`, `ik` and `motion` answer any text on the
//! embedded Panda arm without a panic. The first byte picks the command, the
//! rest is the text (`goalgrasp_app::batch`, what the CLI calls on stdin).
#![no_main]

use std::sync::{Arc, OnceLock};

use libfuzzer_sys::fuzz_target;

use goalgrasp::kinematics::{CollisionOptions, CollisionWorld, Model, PackageRoots, RobotDescription};
use goalgrasp::motion::timing::TimingSpec;
use goalgrasp_app::batch;

/// Searches of fuzzed `motion` requests stop early: the budget is the
/// command's option, not what is fuzzed here.
const ITERATIONS: usize = 200;
/// Requests planned per input, for the same reason.
const REQUESTS: usize = 4;

struct Fixture {
    model: Model,
    world: CollisionWorld,
    spec: TimingSpec,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let robot = RobotDescription::from_urdf_str(
            goalgrasp::assets::PANDA_ARM_URDF,
            &PackageRoots::default(),
        )
        .expect("embedded Panda");
        let model = robot.chain("panda_link0", "panda_link8").expect("chain");
        let world = CollisionWorld::new(
            Arc::new(model.clone()),
            &CollisionOptions {
                srdf: Some(goalgrasp::assets::PANDA_ARM_SRDF.to_string()),
                ..CollisionOptions::default()
            },
        )
        .expect("world");
        Fixture {
            model,
            world,
            spec: TimingSpec::default(),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let f = fixture();
    match which % 3 {
        0 => {
            let _ = batch::fk_answers(&f.model, text, &mut std::io::sink());
        }
        1 => {
            let _ = batch::ik_answers(&f.model, text, 0);
        }
        _ => {
            if let Ok(r) = batch::parse_requests(text) {
                let r = &r[..r.len().min(REQUESTS)];
                let _ = batch::motion_answers(&f.world, &f.spec, r, 0, ITERATIONS);
            }
        }
    }
});
