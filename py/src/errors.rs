//! The exception hierarchy and the conversion of Rust errors into it.
//!
//! ```text
//! ValueError
//!  └─ GoalgraspError          also: a Rust panic caught at the boundary
//!      ├─ SceneError          scene files (goalgrasp::Scene)
//!      ├─ CloudError          reading point clouds (goalgrasp::io)
//!      ├─ FitError            superquadric recovery and shapes (sq_fit)
//!      ├─ KinematicsError     URDF, FK/IK, collision (kinematics)
//!      └─ PlanningError       grasp generation, selection and motion planning
//! ```
//!
//! The message is the Rust error's `Display`, followed by its `source()` chain
//! when the message does not already contain it.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    goalgrasp,
    GoalgraspError,
    PyValueError,
    "Base class of every goalgrasp error; also raised for an internal error (a Rust panic)."
);
create_exception!(
    goalgrasp,
    SceneError,
    GoalgraspError,
    "A scene file is unreadable or invalid (TOML syntax, unknown keys, bad values, robot or arms)."
);
create_exception!(
    goalgrasp,
    CloudError,
    GoalgraspError,
    "A point cloud could not be read (missing file, unknown or malformed format, topic)."
);
create_exception!(
    goalgrasp,
    FitError,
    GoalgraspError,
    "Superquadric recovery failed or a shape argument is invalid."
);
create_exception!(
    goalgrasp,
    KinematicsError,
    GoalgraspError,
    "Bad URDF, chain, joint vector or pose, or a collision-model error."
);
create_exception!(
    goalgrasp,
    PlanningError,
    GoalgraspError,
    "Grasp generation failed, or no grasp could be planned."
);

/// Which exception class a Rust error becomes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Kind {
    Base,
    Scene,
    Cloud,
    Fit,
    Kinematics,
    Planning,
}

impl Kind {
    /// An exception of this class with `msg`.
    pub(crate) fn err(self, msg: impl Into<String>) -> PyErr {
        let msg = msg.into();
        match self {
            Kind::Base => GoalgraspError::new_err(msg),
            Kind::Scene => SceneError::new_err(msg),
            Kind::Cloud => CloudError::new_err(msg),
            Kind::Fit => FitError::new_err(msg),
            Kind::Kinematics => KinematicsError::new_err(msg),
            Kind::Planning => PlanningError::new_err(msg),
        }
    }
}

/// `Display` of `e`, then each `source()` whose text is not already in the message.
pub(crate) fn message(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        let t = s.to_string();
        if !msg.contains(&t) {
            msg.push_str(": ");
            msg.push_str(&t);
        }
        src = s.source();
    }
    msg
}

/// Converts a Rust `Result` into a `PyResult` with the right exception class.
pub(crate) trait OrRaise<T> {
    /// The error as an exception of class `kind`.
    fn or_raise(self, kind: Kind) -> PyResult<T>;
}

impl<T, E: std::error::Error> OrRaise<T> for Result<T, E> {
    fn or_raise(self, kind: Kind) -> PyResult<T> {
        self.map_err(|e| kind.err(message(&e)))
    }
}

/// The exception class of a pipeline error (by the stage that failed).
pub(crate) fn pipeline_kind(e: &goalgrasp::Error) -> Kind {
    use goalgrasp::Error as E;
    match e {
        E::Scene(_) => Kind::Scene,
        E::Cloud(_) => Kind::Cloud,
        E::Fit(_) => Kind::Fit,
        E::Kinematics(_) => Kind::Kinematics,
        E::Grasp(_) | E::Planning(_) => Kind::Planning,
        // a task's object fit fails as a fit; no order that plans, as planning;
        // the rest are the scene's tasks, refused before any planning
        E::Sequence(goalgrasp::sequence::SequenceError::Fit { .. }) => Kind::Fit,
        E::Sequence(goalgrasp::sequence::SequenceError::NoOrder { .. }) => Kind::Planning,
        E::Sequence(_) => Kind::Scene,
        _ => Kind::Base,
    }
}

/// Converts a pipeline `Result`, choosing the class by the failed stage.
pub(crate) fn or_raise_pipeline<T>(r: Result<T, goalgrasp::Error>) -> PyResult<T> {
    r.map_err(|e| pipeline_kind(&e).err(message(&e)))
}

/// The text of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s
    } else {
        "(no message)"
    }
}

/// Runs `f`, turning a Rust panic into a `GoalgraspError`: the last line of
/// defence, around the body of every Python entry point, so that no panic
/// reaches the interpreter as pyo3's `PanicException` (a `BaseException`).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => Err(GoalgraspError::new_err(format!(
            "internal error (a Rust panic; please report it): {}",
            panic_text(payload.as_ref())
        ))),
    }
}

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GoalgraspError", py.get_type::<GoalgraspError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("CloudError", py.get_type::<CloudError>())?;
    m.add("FitError", py.get_type::<FitError>())?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    Ok(())
}
