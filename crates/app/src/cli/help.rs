//! The example at the end of each command's `--help`. Each is run by the
//! test `cli_help` (all but `sim`'s replay, which needs the Python package), so
//! none can go stale.

/// A checkout's bundled demo scene and cloud, which the examples read.
macro_rules! example {
    ($($line:literal),+ $(,)?) => {
        concat!("Example (in a checkout of goalgrasp, which has assets/):", $("\n  ", $line),+)
    };
}

/// `goalgrasp demo`.
pub const DEMO: &str = "Example:\n  goalgrasp demo --out out";
/// `goalgrasp plan`.
pub const PLAN: &str = example!(
    "goalgrasp plan --scene assets/scenes/demo.toml --cloud assets/scenes/demo.mcap --png plan.png --mcap plan.mcap --json"
);
/// `goalgrasp fit`.
pub const FIT: &str =
    example!("goalgrasp fit assets/scenes/demo.mcap --camera -0.0,0,0 --max-range 1.5 --json");
/// `goalgrasp objects`.
pub const OBJECTS: &str = example!(
    "goalgrasp objects assets/scenes/demo.mcap --scene assets/scenes/demo.toml --png objects.png --json"
);
/// `goalgrasp grasps`.
pub const GRASPS: &str = example!(
    "goalgrasp grasps --scene assets/scenes/demo.toml --cloud assets/scenes/demo.mcap --top 5"
);
/// `goalgrasp urdf`.
pub const URDF: &str = "Example:\n  goalgrasp urdf embedded:bimanual";
/// `goalgrasp fk`.
pub const FK: &str = "Example:\n  echo '[[0, -0.785, 0, -2.356, 0, 1.571, 0.785]]' | goalgrasp fk --urdf embedded:panda_arm --base panda_link0 --tip panda_hand_tcp --json";
/// `goalgrasp ik`.
pub const IK: &str = "Example (the tool pointing down, 0.45 m above the base):\n  echo '[[[1,0,0,0.4],[0,-1,0,0.1],[0,0,-1,0.45],[0,0,0,1]]]' | goalgrasp ik --urdf embedded:panda_arm --base panda_link0 --tip panda_hand_tcp --json";
/// `goalgrasp motion`.
pub const MOTION: &str = "Example (over a table-top box in the base frame):\n  echo '[{\"start\": [0, -0.785, 0, -2.356, 0, 1.571, 0.785], \"goal\": [0.8, -0.3, 0, -2.0, 0, 1.8, 0.785]}]' | goalgrasp motion --urdf embedded:panda_arm --base panda_link0 --tip panda_hand_tcp --box table,0.5,0,0.1,0.3,0.4,0.02 --json";
/// `goalgrasp experiment`.
pub const EXPERIMENT: &str = "Example (two scenarios of Table I, one run):\n  goalgrasp experiment paper --runs 1 --scenario 0,17 --no-files --json";
/// `goalgrasp experiment handover`.
pub const EXPERIMENT_HANDOVER: &str = "Example (the box, the nearest start and goal):\n  goalgrasp experiment handover --object box --grid 1 --json";
/// `goalgrasp sim`.
pub const SIM: &str = example!(
    "goalgrasp plan --scene assets/scenes/demo.toml --cloud assets/scenes/demo.mcap --json > plan.json",
    "goalgrasp sim plan.json --scene assets/scenes/demo.toml --json"
);
/// `goalgrasp experiment sequence`.
pub const SEQUENCE: &str = "Example (every arrangement of three objects, one noise seed):\n  goalgrasp experiment sequence --json";
