//! `goalgrasp.Sequence`: several objects moved in one plan, their order chosen
//! (:meth:`Pipeline.plan_sequence`).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::pipeline::Plan;
use crate::superquadric::Superquadric;

/// The result of :meth:`Pipeline.plan_sequence`.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Sequence {
    pub(crate) inner: goalgrasp::sequence::SequencePlan,
}

fn outcome<'py>(
    py: Python<'py>,
    o: &goalgrasp::sequence::OrderOutcome,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("order", o.order.clone())?;
    d.set_item("planned", o.planned())?;
    d.set_item("failure", o.failure.as_ref().map(ToString::to_string))?;
    d.set_item("failed_task", o.failure.as_ref().map(|f| f.task))?;
    d.set_item(
        "blocked_by",
        o.failure.as_ref().map(|f| f.blocked_by.clone()),
    )?;
    d.set_item("reused", o.reused.clone())?;
    Ok(d)
}

#[pymethods]
impl Sequence {
    /// The order kept: indices into the scene's ``[[tasks]]``.
    #[getter]
    fn order(&self) -> Vec<usize> {
        self.inner.order.clone()
    }

    /// How the order was found: ``"written"``, ``"greedy"`` or ``"alternative"``.
    #[getter]
    fn choice(&self) -> &'static str {
        self.inner.choice.name()
    }

    /// Why this order, in one sentence.
    #[getter]
    fn reason(&self) -> String {
        self.inner.reason()
    }

    /// The greedy order (by grasps left feasible for the later tasks).
    #[getter]
    fn greedy(&self) -> Vec<usize> {
        self.inner.greedy.clone()
    }

    /// The object id each task moves, by task.
    #[getter]
    fn task_objects(&self) -> Vec<usize> {
        self.inner.task_objects.clone()
    }

    /// The steps in order: ``task``, ``start_s`` (when it starts on the
    /// sequence's one clock: the steps one after the other), ``object`` (its id), ``feasible_after``
    /// (of the later tasks' first grasps, those left feasible once it is
    /// placed) and ``plan`` (a :class:`Plan` in the world as it was then,
    /// ending back at home).
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .steps
            .iter()
            .zip(self.inner.step_starts())
            .map(|(s, start)| {
                let d = PyDict::new(py);
                d.set_item("task", s.task)?;
                d.set_item("start_s", start)?;
                d.set_item("object", s.plan.object.id)?;
                d.set_item("feasible_after", s.feasible_after)?;
                d.set_item(
                    "plan",
                    Plan {
                        inner: s.plan.clone(),
                    },
                )?;
                Ok(d)
            })
            .collect()
    }

    /// The written order's outcome: ``order``, ``planned``, ``failure`` (in
    /// words, or None), ``failed_task`` and ``blocked_by`` (object ids).
    #[getter]
    fn written<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        outcome(py, &self.inner.written)
    }

    /// The orders tried before the one kept, each as :attr:`written`.
    #[getter]
    fn rejected_orders<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner.rejected.iter().map(|o| outcome(py, o)).collect()
    }

    /// Every object of the cloud by id: ``id``, ``task`` (the task that moves
    /// it, or None) and ``superquadric`` (its fit at the start, or None where
    /// the fit was refused and it stands as the hull of its points).
    #[getter]
    fn objects<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .objects
            .iter()
            .map(|o| {
                let d = PyDict::new(py);
                d.set_item("id", o.id)?;
                d.set_item("task", o.task)?;
                d.set_item(
                    "superquadric",
                    o.superquadric.map(|inner| Superquadric { inner }),
                )?;
                Ok(d)
            })
            .collect()
    }

    /// Wall-clock times (ms): ``fit`` (survey and every fit), ``ordering``
    /// (the first grasps and the greedy order), ``planning``, ``total``.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.inner.timings;
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        let d = PyDict::new(py);
        d.set_item("fit", ms(t.fit))?;
        d.set_item("ordering", ms(t.ordering))?;
        d.set_item("planning", ms(t.planning))?;
        d.set_item("total", ms(t.total))?;
        Ok(d)
    }

    /// The total motion time of the steps, one after the other (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    fn __repr__(&self) -> String {
        format!(
            "Sequence(order={:?}, choice={:?}, steps={})",
            self.inner.order,
            self.inner.choice.name(),
            self.inner.steps.len()
        )
    }
}
