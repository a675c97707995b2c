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

/// The embedded URDFs by the name `embedded:NAME` gives them (scene files and
/// every CLI flag that takes a URDF).
pub const URDFS: &[(&str, &str)] = &[("panda_arm", PANDA_ARM_URDF), ("bimanual", BIMANUAL_URDF)];
/// The embedded SRDFs, named as their URDFs.
pub const SRDFS: &[(&str, &str)] = &[("panda_arm", PANDA_ARM_SRDF), ("bimanual", BIMANUAL_SRDF)];
/// The embedded hand descriptions.
pub const HANDS: &[(&str, &str)] = &[
    ("franka_hand", FRANKA_HAND_TOML),
    ("schunk_sdh", SCHUNK_SDH_TOML),
];

/// The text `spec` names if it is `embedded:NAME`: `None` for a path,
/// `Some(Err(names))` for an unknown name (the names of `table`, comma-separated).
pub fn embedded(
    spec: &str,
    table: &[(&str, &'static str)],
) -> Option<Result<&'static str, String>> {
    let name = spec.strip_prefix("embedded:")?;
    Some(
        table
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")),
    )
}
