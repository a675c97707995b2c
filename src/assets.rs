//! The embedded default: files from `assets/` compiled into the library, so the
//! demo and the defaults work from any directory without the source tree.

/// One Franka Panda arm with hand and TCP (`panda_link0` → `panda_hand_tcp`),
/// written from Franka's published kinematic parameters, primitive collision shapes.
pub const PANDA_ARM_URDF: &str = include_str!("../assets/robots/panda_arm.urdf");
/// Disabled collision pairs of [`PANDA_ARM_URDF`].
pub const PANDA_ARM_SRDF: &str = include_str!("../assets/robots/panda_arm.srdf");
/// Two Panda arms on a fixed torso (`torso` → `left_panda_hand_tcp` / `right_panda_hand_tcp`).
pub const BIMANUAL_URDF: &str = include_str!("../assets/robots/bimanual.urdf");
/// Disabled collision pairs of [`BIMANUAL_URDF`].
pub const BIMANUAL_SRDF: &str = include_str!("../assets/robots/bimanual.srdf");
/// The Franka hand (parallel jaw), as a grasp-gen hand description.
pub const FRANKA_HAND_TOML: &str = include_str!("../assets/hands/franka_hand.toml");
/// A Schunk SDH-like three-finger hand, as a grasp-gen hand description.
pub const SCHUNK_SDH_TOML: &str = include_str!("../assets/hands/schunk_sdh.toml");
/// The demo scene (`assets/scenes/demo.toml`): the bimanual robot at a table.
pub const DEMO_SCENE_TOML: &str = include_str!("../assets/scenes/demo.toml");
/// The demo recording (`assets/scenes/demo.mcap`): the demo scene seen by the
/// virtual depth camera, one `foxglove.PointCloud` on `/camera/points`.
pub const DEMO_MCAP: &[u8] = include_bytes!("../assets/scenes/demo.mcap");
