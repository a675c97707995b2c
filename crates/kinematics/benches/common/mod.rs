//! Shared setup of the kinematics benches: the example-robot-data Panda, chain
//! `panda_link0 → panda_hand_tcp` (the chain the peer scripts in
//! `shared/peers` use), and seeded random configurations.
#![allow(dead_code)] // each bench uses a part

use kinematics::{Model, PackageRoots, RobotDescription};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// example-robot-data root (for `package://` mesh paths).
pub const ERD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data"
);

/// The Panda URDF the peers load.
pub const PANDA_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
);

/// Batch size of the peers' Python benchmark.
pub const BATCH: usize = 2000;

/// The 7-DOF Panda arm, base `panda_link0`, tool `panda_hand_tcp`.
pub fn panda() -> Model {
    let mut roots = PackageRoots::default();
    roots.dirs.push(ERD.into());
    RobotDescription::from_urdf_file(PANDA_URDF, &roots)
        .and_then(|d| d.chain("panda_link0", "panda_hand_tcp"))
        .unwrap_or_else(|e| panic!("cannot load {PANDA_URDF}: {e}"))
}

/// `n` configurations drawn uniformly within the limits, from `seed`.
pub fn random_qs(model: &Model, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut q = vec![0.0; model.dof()];
            model.random_configuration(&mut rng, &mut q);
            q
        })
        .collect()
}
