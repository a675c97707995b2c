//! Python bindings of goalgrasp: the `goalgrasp._goalgrasp` extension module of
//! the `goalgrasp` wheel (built with maturin; see `py/pyproject.toml`).
//!
//! Entry points (Python names):
//! - `fit_superquadric(points, camera=None, *, mirror=True, table=True) -> Fit`
//!   ([`fit`]), `Superquadric` ([`superquadric`]).
//! - `Robot` ([`robot`]): URDF chains, FK, Jacobian, manipulability, IK, the IK
//!   sampler and situated manipulability, box obstacles and collision checks.
//! - `Scene`, `Pipeline`, `Plan` ([`pipeline`]): the whole method, cloud → plan;
//!   `Grasps`, `ArmGrasps`, `Grasp` ([`grasps`]): up to the ranked grasps.
//! - `embedded_robots`, `embedded_hands`, `rejection_reasons`,
//!   `aperture_reasons` ([`catalog`]): the names the library knows.
//! - `read_cloud`, `read_cloud_info`, `demo_cloud` ([`cloud`]).
//! - `GoalgraspError` and its subclasses ([`errors`]).
//!
//! Every entry point runs inside [`errors::guard`], which turns a Rust panic into
//! a `GoalgraspError`, and releases the interpreter (`py.detach`) around Rust
//! work that may take long. Arguments are validated in [`arrays`].

#![warn(missing_docs)]

mod arrays;
mod catalog;
mod cloud;
mod errors;
mod fit;
mod grasps;
mod handover;
mod pipeline;
mod robot;
mod sequence;
mod superquadric;

use pyo3::prelude::*;

/// Panics on purpose, inside the panic guard: the test that no Rust panic
/// reaches Python as anything but a `GoalgraspError`. `detached` panics while
/// the interpreter is released.
#[pyfunction]
#[pyo3(signature = (detached=false))]
fn _force_panic(py: Python<'_>, detached: bool) -> PyResult<()> {
    errors::guard(|| {
        if detached {
            py.detach(|| panic!("forced panic while detached (test of the panic guard)"))
        } else {
            panic!("forced panic (test of the panic guard)")
        }
    })
}

/// Goal-driven grasp and pick-and-place planning for unknown objects from one depth view.
#[pymodule]
fn _goalgrasp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<superquadric::Superquadric>()?;
    m.add_class::<fit::Fit>()?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<pipeline::Scene>()?;
    m.add_class::<pipeline::Pipeline>()?;
    m.add_class::<pipeline::Plan>()?;
    m.add_class::<handover::Handover>()?;
    m.add_class::<sequence::Sequence>()?;
    m.add_class::<grasps::Grasps>()?;
    m.add_class::<grasps::ArmGrasps>()?;
    m.add_class::<grasps::Grasp>()?;
    m.add_function(wrap_pyfunction!(catalog::embedded_robots, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::embedded_hands, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::rejection_reasons, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::aperture_reasons, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit_superquadric, m)?)?;
    m.add_function(wrap_pyfunction!(cloud::read_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(cloud::read_cloud_info, m)?)?;
    m.add_function(wrap_pyfunction!(cloud::demo_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(_force_panic, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // `__all__`: the public names only (not `_force_panic`, `__version__`).
    let public: Vec<String> = m
        .index()?
        .iter()
        .map(|n| n.extract::<String>())
        .collect::<PyResult<Vec<String>>>()?
        .into_iter()
        .filter(|n| !n.starts_with('_'))
        .collect();
    m.setattr("__all__", public)?;
    Ok(())
}
