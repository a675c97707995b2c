//! `goalgrasp.Handover`: one arm hands the object to another
//! (:meth:`Pipeline.plan_handover`).

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{guard, Kind};
use crate::superquadric::Superquadric;

/// The result of :meth:`Pipeline.plan_handover`.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Handover {
    pub(crate) inner: goalgrasp::HandoverPlanned,
    pub(crate) arms: Vec<String>,
}

impl Handover {
    fn name(&self, k: usize) -> String {
        self.arms.get(k).cloned().unwrap_or_default()
    }

    fn motion(&self, arm: &str) -> PyResult<&goalgrasp::motion::TimedMotion> {
        self.inner
            .handover
            .motions
            .iter()
            .find(|m| self.name(m.arm) == arm)
            .map(|m| &m.motion)
            .ok_or_else(|| {
                Kind::Scene.err(format!(
                    "no arm `{arm}` in the handover (have: {}, {})",
                    self.giver(),
                    self.taker()
                ))
            })
    }
}

#[pymethods]
impl Handover {
    /// The fitted superquadric (world frame).
    #[getter]
    fn superquadric(&self) -> Superquadric {
        Superquadric {
            inner: self.inner.object.superquadric,
        }
    }

    /// The arm that picks the object and hands it over.
    #[getter]
    fn giver(&self) -> String {
        self.name(self.inner.handover.giver)
    }

    /// The arm that takes it and places it at the goal.
    #[getter]
    fn taker(&self) -> String {
        self.name(self.inner.handover.taker)
    }

    /// ``T_world_object`` at the start, 4x4.
    #[getter(T_world_object_start)]
    fn t_world_object_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.start))
    }

    /// ``T_world_object`` at the handover: where both hands hold it, 4x4.
    #[getter(T_world_object_handover)]
    fn t_world_object_handover<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.handover.pose))
    }

    /// ``T_world_object`` at the goal, 4x4.
    #[getter(T_world_object_goal)]
    fn t_world_object_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.goal))
    }

    /// The giver's grasp, ``T_object_tcp``: its hand's TCP in the object frame, 4x4.
    #[getter(T_object_tcp_give)]
    fn t_object_tcp_give<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.handover.give.1.object_to_tcp))
    }

    /// The taker's grasp, ``T_object_tcp``, 4x4.
    #[getter(T_object_tcp_take)]
    fn t_object_tcp_take<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.handover.take.1.object_to_tcp))
    }

    /// ``T_object_tool`` of the giver: its tool frame (the tip link, what
    /// :meth:`Robot.fk` gives) in the object frame, 4x4.
    #[getter(T_object_tool_give)]
    fn t_object_tool_give<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let h = &self.inner.handover;
        guard(|| arrays::pose_array(py, &(h.pose.inverse() * h.give.1.tool_goal)))
    }

    /// ``T_object_tool`` of the taker, 4x4.
    #[getter(T_object_tool_take)]
    fn t_object_tool_take<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let h = &self.inner.handover;
        guard(|| arrays::pose_array(py, &(h.pose.inverse() * h.take.1.tool_start)))
    }

    /// Rank of the giver's grasp by its m_g at the handover (0 = first).
    #[getter]
    fn give_rank(&self) -> usize {
        self.inner.handover.give.0
    }

    /// Rank of the taker's grasp by its m_g at the goal.
    #[getter]
    fn take_rank(&self) -> usize {
        self.inner.handover.take.0
    }

    /// The giver's situated grasp manipulability at the handover.
    #[getter]
    fn m_g_give(&self) -> f64 {
        self.inner.handover.give.1.m_g_goal
    }

    /// The taker's situated grasp manipulability at the goal.
    #[getter]
    fn m_g_take(&self) -> f64 {
        self.inner.handover.take.1.m_g_goal
    }

    /// The handover pose's score: the smaller of the two grasps' m_g there.
    #[getter]
    fn score(&self) -> f64 {
        self.inner.handover.score
    }

    /// Whether the first pair of grasps tried planned.
    #[getter]
    fn first_success(&self) -> bool {
        self.inner.handover.first_success
    }

    /// Grasp pairs planned.
    #[getter]
    fn pairs_tried(&self) -> usize {
        self.inner.handover.pairs_tried
    }

    /// How long the whole handover takes (s); both arms' trajectories last as long.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.handover.duration()
    }

    /// Time of the search and the planning, the fit excluded (s).
    #[getter]
    fn planning_time(&self) -> f64 {
        self.inner.handover.time.as_secs_f64()
    }

    /// Arm ``arm``'s timed trajectory on the handover's one clock (both
    /// start at 0): ``(t (K,), q, qd, qdd (K, dof))``.
    fn trajectory<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<arrays::Timed<'py>> {
        guard(|| {
            let s = self.motion(arm)?.samples();
            arrays::timed(py, s.dof, s.t, s.q, s.qd, s.qdd)
        })
    }

    /// Arm ``arm``'s gripper opening (m) at the samples of :meth:`trajectory`.
    fn gripper<'py>(
        &self,
        py: Python<'py>,
        arm: &str,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guard(|| {
            Ok(numpy::PyArray1::from_vec(
                py,
                self.motion(arm)?.samples().gripper,
            ))
        })
    }

    /// Arm ``arm``'s joint names, base to tip: the columns of :meth:`trajectory`.
    fn joint_names(&self, arm: &str) -> PyResult<Vec<String>> {
        guard(|| Ok(self.motion(arm)?.joint_names.clone()))
    }

    /// Arm ``arm``'s phases in order (``wait`` while the other arm moves,
    /// ``return`` for the giver's way home), as :meth:`Plan.phases` gives them.
    fn phases<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(|| crate::pipeline::phase_dicts(py, self.motion(arm)?))
    }
}
