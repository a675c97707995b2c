//! The names the library knows, read from the Rust side so that Python's lists
//! cannot drift from it: the embedded robots and hands (`goalgrasp::assets`)
//! and the reasons a grasp candidate is rejected (`grasp_gen::Reason::ALL`).

use pyo3::prelude::*;

use goalgrasp::assets;
use goalgrasp::grasp_gen::Reason;

/// `embedded:NAME` for every entry of an assets table.
fn spelled(table: &[(&str, &str)]) -> Vec<String> {
    table.iter().map(|(n, _)| format!("embedded:{n}")).collect()
}

/// The robots compiled into the library as a scene's ``urdf`` / ``srdf`` (and
/// every CLI flag that takes a URDF) spells them: ``embedded:panda_arm``, ...
#[pyfunction]
pub(crate) fn embedded_robots() -> Vec<String> {
    spelled(assets::URDFS)
}

/// The hands compiled into the library as a scene's ``hand`` spells them:
/// ``embedded:franka_hand``, ...
#[pyfunction]
pub(crate) fn embedded_hands() -> Vec<String> {
    spelled(assets::HANDS)
}

/// Every reason a candidate is rejected for, by the key reports use, in the
/// order the checks run: the keys of ``Plan.rejected`` and
/// ``ArmGrasps.rejected`` after ``aperture``.
#[pyfunction]
pub(crate) fn rejection_reasons() -> Vec<&'static str> {
    Reason::ALL.iter().map(|r| r.key()).collect()
}

/// The reasons that the hand does not close on the object (no arm involved),
/// whose counts ``aperture`` sums.
#[pyfunction]
pub(crate) fn aperture_reasons() -> Vec<&'static str> {
    Reason::ALL
        .iter()
        .filter(|r| r.is_aperture())
        .map(|r| r.key())
        .collect()
}
