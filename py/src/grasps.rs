//! `goalgrasp.Grasps`, `goalgrasp.ArmGrasps` and `goalgrasp.Grasp`: the method
//! up to the ranked grasps, without motion planning (what `goalgrasp grasps`
//! prints), from [`goalgrasp::pipeline::Grasps`].
//!
//! Frames: `T_a_b` maps coordinates in frame `b` to frame `a` (the pose of `b`
//! in `a`). The world frame is the scene's: the arms' base link (the robot's
//! root), which the table, the obstacles, the camera pose and the goal are
//! given in. The tool frame is the arm's tip link (what IK solves for); the
//! TCP is the hand's tool centre point (the hand file's `tip_link` and offset).

use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use goalgrasp::grasp_gen::{GraspSet, RankedGrasp, Rejections};
use goalgrasp::pipeline::{rejection_counts, FittedObject};
use goalgrasp::sq_fit::objects::Concern;
use goalgrasp::{Strategy, Validation};

use crate::arrays;
use crate::errors::{guard, Kind};
use crate::superquadric::Superquadric;

/// Candidates rejected by reason, as `rejected` in `grasps --json` / `plan
/// --json`: `aperture` (the sum of the hand's closing reasons), then every
/// reason of `grasp_gen::Reason::ALL` by its key.
pub(crate) fn rejected_dict<'py>(py: Python<'py>, r: &Rejections) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in rejection_counts(r) {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// What the counts do not say, as `rejected_detail` in `grasps --json`: the
/// obstacles the closed hand hit and how often, and the narrowest too-wide closing (m).
pub(crate) fn rejected_detail_dict<'py>(
    py: Python<'py>,
    r: &Rejections,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let hit = PyDict::new(py);
    for (name, n) in &r.obstacles_hit {
        hit.set_item(name, n)?;
    }
    d.set_item("obstacles_hit", hit)?;
    d.set_item("narrowest_too_wide_m", r.narrowest_too_wide)?;
    Ok(d)
}

fn concerns<'py>(py: Python<'py>, cs: &[Concern]) -> PyResult<Vec<Bound<'py, PyDict>>> {
    cs.iter()
        .map(|c| {
            let d = PyDict::new(py);
            d.set_item("measure", c.name())?;
            d.set_item("message", c.to_string())?;
            Ok(d)
        })
        .collect()
}

/// The `object` block of `grasps --json` / `plan --json`: which object of the
/// cloud was taken and what else was seen (world frame).
pub(crate) fn object_dict<'py>(py: Python<'py>, o: &FittedObject) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", o.id)?;
    d.set_item("near_distance_m", o.near_distance)?;
    d.set_item("objects_found", o.objects.len())?;
    d.set_item("warnings", concerns(py, &o.quality.warnings)?)?;
    d.set_item("refusals", concerns(py, &o.quality.refusals)?)?;
    d.set_item("clutter_ids", o.clutter_ids.clone())?;
    let table = match &o.table {
        Some(t) => {
            let td = PyDict::new(py);
            td.set_item("name", &t.name)?;
            td.set_item("center", t.center.to_vec())?;
            td.set_item("size", t.size.to_vec())?;
            td.set_item("yaw", t.yaw)?;
            td.set_item("top", t.top())?;
            Some(td)
        }
        None => None,
    };
    d.set_item("table", table)?;
    let beyond: Vec<usize> = o
        .objects
        .iter()
        .filter(|x| x.flags.beyond_range)
        .map(|x| x.id)
        .collect();
    d.set_item("beyond_range", beyond)?;
    Ok(d)
}

/// The approach axis of the tool pose `t`: its z axis in the world (the
/// direction the hand closes in along), as `grasps --json`'s `approach_goal`.
fn approach<'py>(py: Python<'py>, t: &Isometry3<f64>) -> Bound<'py, PyArray1<f64>> {
    let z = t.rotation * Vector3::z();
    PyArray1::from_slice(py, &[z.x, z.y, z.z])
}

/// Solutions of one IK set as a (K, dof) array.
fn solutions<'py>(
    py: Python<'py>,
    s: &goalgrasp::kinematics::IkSet,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = s.solutions.first().map_or(0, Vec::len);
    arrays::matrix(
        py,
        s.solutions.len(),
        cols,
        s.solutions.iter().flatten().copied().collect(),
    )
}

/// The result of :meth:`Pipeline.grasps`: the fitted object and every arm's
/// ranked grasps and rejections.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Grasps {
    inner: Arc<goalgrasp::pipeline::Grasps>,
    strategy: Strategy,
    seed: u64,
    validation: Validation,
}

impl Grasps {
    pub(crate) fn new(
        inner: goalgrasp::pipeline::Grasps,
        strategy: Strategy,
        seed: u64,
        validation: Validation,
    ) -> Self {
        Self {
            inner: Arc::new(inner),
            strategy,
            seed,
            validation,
        }
    }

    fn arm_at(&self, k: usize) -> ArmGrasps {
        ArmGrasps {
            all: self.inner.clone(),
            arm: k,
        }
    }
}

#[pymethods]
impl Grasps {
    /// The fitted superquadric (world frame).
    #[getter]
    fn superquadric(&self) -> Superquadric {
        Superquadric {
            inner: self.inner.object.superquadric,
        }
    }

    /// RMS radial distance (m) of the fit.
    #[getter]
    fn residual(&self) -> f64 {
        self.inner.object.fit.residual
    }

    /// Number of points the fit used.
    #[getter]
    fn points_used(&self) -> usize {
        self.inner.object.fit.points_used
    }

    /// ``T_world_object`` at the start (the superquadric's pose), 4x4.
    #[getter]
    fn object_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.start))
    }

    /// ``T_world_object`` at the goal, 4x4.
    #[getter]
    fn object_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.goal))
    }

    /// The object frame in the world at the start: :attr:`object_start`.
    #[getter(T_world_object_start)]
    fn t_world_object_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.object_start(py)
    }

    /// The object frame in the world at the goal: :attr:`object_goal`.
    #[getter(T_world_object_goal)]
    fn t_world_object_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.object_goal(py)
    }

    /// Grasp candidates generated on the object (the same for every arm).
    #[getter]
    fn candidates(&self) -> usize {
        self.inner.arms.first().map_or(0, |(_, s)| s.candidates)
    }

    /// The object block: ``id``, ``near_distance_m``, ``objects_found``,
    /// ``warnings`` and ``refusals`` (``measure``, ``message`` each),
    /// ``clutter_ids``, ``table`` (or None), ``beyond_range``.
    #[getter]
    fn object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| object_dict(py, &self.inner.object))
    }

    /// Every arm's grasps, in the scene's order of the arms.
    #[getter]
    fn arms(&self) -> Vec<ArmGrasps> {
        (0..self.inner.arms.len()).map(|k| self.arm_at(k)).collect()
    }

    /// The grasps of the arm named ``name``.
    fn arm(&self, name: &str) -> PyResult<ArmGrasps> {
        guard(|| {
            let k = self
                .inner
                .arms
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| {
                    let have: Vec<&str> = self.inner.arms.iter().map(|(n, _)| n.as_str()).collect();
                    Kind::Scene.err(format!(
                        "no arm `{name}` in the scene (have: {})",
                        have.join(", ")
                    ))
                })?;
            Ok(self.arm_at(k))
        })
    }

    /// The ranking the grasps are in.
    #[getter]
    fn strategy(&self) -> &'static str {
        self.strategy.name()
    }

    /// The seed of the sampler and of the random ranking.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The checks the grasps passed: ``"full"`` or ``"paper"``.
    #[getter]
    fn validation(&self) -> &'static str {
        self.validation.name()
    }

    /// Wall-clock times (ms): ``fit``, ``grasps``, ``total``.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
            let d = PyDict::new(py);
            d.set_item("fit", ms(self.inner.fit_time))?;
            d.set_item("grasps", ms(self.inner.grasp_time))?;
            d.set_item("total", ms(self.inner.fit_time + self.inner.grasp_time))?;
            Ok(d)
        })
    }

    /// The cloud's finite points in the world frame, (N, 3).
    #[getter]
    fn cloud<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::points_array(py, &self.inner.object.cloud))
    }

    fn __repr__(&self) -> String {
        let arms: Vec<String> = self
            .inner
            .arms
            .iter()
            .map(|(n, s)| format!("{n}: {}", s.len()))
            .collect();
        format!(
            "Grasps({}, candidates={}, kept={{{}}}, strategy={:?}, validation={:?})",
            self.superquadric().describe(),
            self.candidates(),
            arms.join(", "),
            self.strategy.name(),
            self.validation.name()
        )
    }
}

/// One arm's ranked grasps and its rejections (:attr:`Grasps.arms`).
#[pyclass(module = "goalgrasp", frozen)]
pub struct ArmGrasps {
    all: Arc<goalgrasp::pipeline::Grasps>,
    arm: usize,
}

impl ArmGrasps {
    fn set(&self) -> &GraspSet {
        &self.all.arms[self.arm].1
    }
}

#[pymethods]
impl ArmGrasps {
    /// The arm's name.
    #[getter]
    fn arm(&self) -> String {
        self.all.arms[self.arm].0.clone()
    }

    /// Grasp candidates generated on the object.
    #[getter]
    fn candidates(&self) -> usize {
        self.set().candidates
    }

    /// Grasps kept (executable at the start and at the goal), ranked.
    #[getter]
    fn kept(&self) -> usize {
        self.set().len()
    }

    /// The kept grasps in rank order (rank 0 first).
    #[getter]
    fn grasps(&self) -> Vec<Grasp> {
        (0..self.set().len())
            .map(|rank| Grasp {
                all: self.all.clone(),
                arm: self.arm,
                rank,
            })
            .collect()
    }

    /// Candidates rejected, by the first check they failed, as ``grasps
    /// --json`` gives them: ``aperture`` (the sum of the hand's closing
    /// reasons), then every one of :func:`rejection_reasons` (holding checked
    /// on every kept grasp, so ``cannot_hold`` counts them all).
    #[getter]
    fn rejected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| rejected_dict(py, &self.set().rejected))
    }

    /// What the counts do not say: ``obstacles_hit`` (obstacle name → how
    /// many candidates the closed hand hit it with, goal and start together;
    /// clutter as ``object3``), ``narrowest_too_wide_m`` (the narrowest
    /// closing that was too wide for the hand, m, or None).
    #[getter]
    fn rejected_detail<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| rejected_detail_dict(py, &self.set().rejected))
    }

    fn __len__(&self) -> usize {
        self.set().len()
    }

    fn __repr__(&self) -> String {
        format!("ArmGrasps({:?}, {})", self.arm(), self.set().summary())
    }
}

/// One ranked grasp of one arm (:attr:`ArmGrasps.grasps`).
///
/// Poses are 4x4 ``T_a_b`` (frame ``b`` in frame ``a``); world is the scene's
/// frame (the arms' base), tool the arm's tip link (what IK solves for), TCP
/// the hand's tool centre point.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Grasp {
    all: Arc<goalgrasp::pipeline::Grasps>,
    arm: usize,
    rank: usize,
}

impl Grasp {
    fn g(&self) -> &RankedGrasp {
        &self.all.arms[self.arm].1.grasps[self.rank]
    }
}

#[pymethods]
impl Grasp {
    /// The arm's name.
    #[getter]
    fn arm(&self) -> String {
        self.all.arms[self.arm].0.clone()
    }

    /// The rank among the arm's kept grasps (0 = first).
    #[getter]
    fn rank(&self) -> usize {
        self.rank
    }

    /// The candidate's index among the generated candidates.
    #[getter]
    fn index(&self) -> usize {
        self.g().index
    }

    /// The candidate's tilt about the approach (rad).
    #[getter]
    fn tilt(&self) -> f64 {
        self.g().tilt
    }

    /// ``T_object_tcp``: the hand's TCP in the object frame, (4, 4) (``pose`` in ``grasps --json``).
    #[getter(T_object_tcp)]
    fn t_object_tcp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.g().object_to_tcp))
    }

    /// ``T_object_tool``: the arm's tool frame in the object frame, (4, 4)
    /// (the same at the start and the goal: the grasp is rigid).
    #[getter(T_object_tool)]
    fn t_object_tool<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let t = self.all.object.start.inverse() * self.g().tool_start;
            arrays::pose_array(py, &t)
        })
    }

    /// ``T_world_tool`` with the object at the start: the pose IK solves for, (4, 4).
    #[getter(T_world_tool_start)]
    fn t_world_tool_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.g().tool_start))
    }

    /// ``T_world_tool`` with the object at the goal, (4, 4).
    #[getter(T_world_tool_goal)]
    fn t_world_tool_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.g().tool_goal))
    }

    /// Situated grasp manipulability at the start.
    #[getter]
    fn m_g_start(&self) -> f64 {
        self.g().m_g_start
    }

    /// Situated grasp manipulability at the goal.
    #[getter]
    fn m_g_goal(&self) -> f64 {
        self.g().m_g_goal
    }

    /// Collision-free IK solutions found at the start.
    #[getter]
    fn solutions_start(&self) -> usize {
        self.g().solutions_start
    }

    /// Collision-free IK solutions found at the goal.
    #[getter]
    fn solutions_goal(&self) -> usize {
        self.g().solutions_goal
    }

    /// The IK solutions at the start, (solutions_start, dof): ``m_g_start`` is
    /// the mean manipulability over them.
    #[getter]
    fn ik_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| solutions(py, &self.g().ik_start))
    }

    /// The IK solutions at the goal, (solutions_goal, dof): the planner's
    /// goal-tree roots; ``m_g_goal`` is the mean manipulability over them.
    #[getter]
    fn ik_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| solutions(py, &self.g().ik_goal))
    }

    /// The fingers' opening at contact (m).
    #[getter]
    fn width(&self) -> f64 {
        self.g().width
    }

    /// The approach axis at the start: the tool's z axis in the world, (3,).
    #[getter]
    fn approach_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        approach(py, &self.g().tool_start)
    }

    /// The approach axis at the goal: the tool's z axis in the world, (3,)
    /// (``approach_goal`` in ``grasps --json``).
    #[getter]
    fn approach_goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        approach(py, &self.g().tool_goal)
    }

    /// How far the load (weight and the acceleration envelope) may grow in its
    /// worst direction before the object slips; None if the holding check did not run.
    #[getter]
    fn holding_margin(&self) -> Option<f64> {
        self.g().holding.map(|h| h.margin)
    }

    /// Normal force per finger (N) needed to hold the object's weight; None if
    /// the check did not run or no force holds it.
    #[getter]
    fn grip_force(&self) -> Option<f64> {
        self.g().holding.and_then(|h| h.grip_force)
    }

    fn __repr__(&self) -> String {
        let g = self.g();
        format!(
            "Grasp(arm={:?}, rank={}, m_g_goal={:.4}, m_g_start={:.4}, width={:.3})",
            self.arm(),
            self.rank,
            g.m_g_goal,
            g.m_g_start,
            g.width
        )
    }
}
