//! `goalgrasp.Scene`, `goalgrasp.Pipeline` and `goalgrasp.Plan`: the whole method.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use goalgrasp::assets;
use goalgrasp::pipeline::PlanOptions;
use goalgrasp::sq_fit::objects::ImageSize;
use goalgrasp::{Strategy, Validation};

use crate::arrays::{self, NonFinite};
use crate::errors::{guard, or_raise_pipeline, Kind};
use crate::grasps::{object_dict, rejected_detail_dict, rejected_dict, Grasps};
use crate::robot::Robot;
use crate::superquadric::Superquadric;

/// A loaded, checked scene: robot and arms, hand, table, obstacles, camera,
/// the object's goal and the planner's options (a TOML scene file).
#[pyclass(module = "goalgrasp", frozen)]
pub struct Scene {
    inner: goalgrasp::Scene,
}

#[pymethods]
impl Scene {
    /// Loads a scene file; relative paths in it resolve against its folder.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        guard(|| {
            let inner = or_raise_pipeline(py.detach(|| goalgrasp::Scene::from_file(&path)))?;
            Ok(Self { inner })
        })
    }

    /// Parses scene text; relative paths resolve against ``base_dir``.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml_string(py: Python<'_>, text: String, base_dir: Option<PathBuf>) -> PyResult<Self> {
        guard(|| {
            let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
            let inner =
                or_raise_pipeline(py.detach(|| goalgrasp::Scene::from_toml_str(&text, &base)))?;
            Ok(Self { inner })
        })
    }

    /// The embedded demo scene (two-armed robot at a table; see :func:`demo_cloud`).
    #[staticmethod]
    fn demo(py: Python<'_>) -> PyResult<Self> {
        guard(|| {
            let inner = or_raise_pipeline(py.detach(|| {
                goalgrasp::Scene::from_toml_str(assets::DEMO_SCENE_TOML, Path::new("."))
            }))?;
            Ok(Self { inner })
        })
    }

    /// Names of the arms.
    #[getter]
    fn arms(&self) -> Vec<String> {
        self.inner.arms.iter().map(|a| a.name.clone()).collect()
    }

    /// Frame of the clouds given to :meth:`Pipeline.plan`: ``"camera"`` or ``"world"``.
    #[getter]
    fn cloud_frame(&self) -> &'static str {
        self.inner.spec.camera.cloud_frame.name()
    }

    /// The camera's optical frame in the world frame, 4x4.
    #[getter]
    fn camera_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.camera_pose()))
    }

    /// The arm's home configuration, (dof,).
    fn home<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guard(|| {
            let a = self.arm(arm)?;
            Ok(numpy::PyArray1::from_slice(py, &a.home))
        })
    }

    /// The arm as a :class:`Robot` whose collision world holds the scene's
    /// table and obstacles (the other arms held at their homes): the same as
    /// :meth:`Robot.from_scene`.
    fn robot(&self, py: Python<'_>, arm: &str) -> PyResult<Robot> {
        guard(|| self.arm_robot(py, arm))
    }

    /// The robot's URDF text (an embedded robot's too): what a simulator builds
    /// the robot from (``goalgrasp.sim``).
    #[getter]
    fn urdf(&self) -> PyResult<String> {
        guard(|| {
            let spec = &self.inner.spec.robot.urdf;
            match assets::embedded(spec, assets::URDFS) {
                Some(Ok(text)) => Ok(text.to_string()),
                Some(Err(have)) => {
                    Err(Kind::Scene.err(format!("no embedded robot `{spec}` (have: {have})")))
                }
                None => {
                    let path = self.inner.base_dir.join(spec);
                    std::fs::read_to_string(&path)
                        .map_err(|e| Kind::Scene.err(format!("reading {}: {e}", path.display())))
                }
            }
        })
    }

    /// The folder a file URDF's relative mesh paths resolve against; None for an embedded robot.
    #[getter]
    fn urdf_dir(&self) -> Option<String> {
        let spec = &self.inner.spec.robot.urdf;
        if spec.starts_with("embedded:") {
            return None;
        }
        let path = self.inner.base_dir.join(spec);
        let dir = path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Some(dir.to_string_lossy().into_owned())
    }

    /// The table and the obstacles, table first: per box a dict ``name``,
    /// ``center`` (3,), ``size`` (3,, full sizes), ``yaw`` (rad about z).
    #[getter]
    fn boxes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(|| {
            let spec = &self.inner.spec;
            spec.table
                .iter()
                .chain(&spec.obstacles)
                .map(|b| {
                    let d = PyDict::new(py);
                    d.set_item("name", &b.name)?;
                    d.set_item("center", b.center.to_vec())?;
                    d.set_item("size", b.size.to_vec())?;
                    d.set_item("yaw", b.yaw)?;
                    Ok(d)
                })
                .collect()
        })
    }

    /// The hand: ``name``, ``tip_link``, ``fingers``, ``min_aperture`` and
    /// ``max_aperture`` (m), ``max_grip_force`` (N per finger, None if the file has none).
    #[getter]
    fn hand<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let h = &self.inner.hand;
            let d = PyDict::new(py);
            d.set_item("name", &h.name)?;
            d.set_item("tip_link", &h.tip_link)?;
            d.set_item("fingers", h.fingers)?;
            d.set_item("min_aperture", h.min_aperture)?;
            d.set_item("max_aperture", h.max_aperture)?;
            d.set_item("max_grip_force", h.max_grip_force)?;
            Ok(d)
        })
    }

    /// The holding check's options: ``mu``, ``torsional_friction`` (m), ``mass``
    /// (kg, None: the fit's volume × ``density``), ``density`` (kg/m³), ``min_holding_margin``.
    #[getter]
    fn holding<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let o = &self.inner.spec.options;
            let d = PyDict::new(py);
            d.set_item("mu", o.mu)?;
            d.set_item("torsional_friction", o.torsional_friction)?;
            d.set_item("mass", o.mass)?;
            d.set_item("density", o.density)?;
            d.set_item("min_holding_margin", o.min_holding_margin)?;
            Ok(d)
        })
    }

    /// The object's true start pose if the scene file gives one (``[object] start``), (4, 4).
    #[getter]
    fn object_start<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        guard(|| {
            self.inner
                .spec
                .object
                .start
                .as_ref()
                .map(|p| arrays::pose_array(py, &p.isometry()))
                .transpose()
        })
    }
}

impl Scene {
    /// The chain the planner uses for arm `name` (the other arms held at their
    /// homes), in a collision world with the scene's SRDF, margin, table and
    /// obstacles: what every arm's world in `goalgrasp::Pipeline` holds
    /// before a cloud adds its clutter.
    pub(crate) fn arm_robot(&self, py: Python<'_>, name: &str) -> PyResult<Robot> {
        let a = self.arm(name)?;
        let model: Arc<_> = a.model.clone();
        let srdf = self.inner.srdf.clone();
        let margin = self.inner.spec.options.margin;
        let obstacles = self.inner.obstacles();
        py.detach(|| Robot::with_obstacles(model, srdf, margin, obstacles))
            .map_err(|e| Kind::Kinematics.err(crate::errors::message(&e)))
    }

    fn arm(&self, name: &str) -> PyResult<&goalgrasp::scene::Arm> {
        self.inner
            .arms
            .iter()
            .find(|a| a.name == name)
            .ok_or_else(|| {
                Kind::Scene.err(format!(
                    "no arm `{name}` in the scene (have: {})",
                    self.arms().join(", ")
                ))
            })
    }
}

/// A scene made ready to plan in (hand and collision worlds of every arm).
#[pyclass(module = "goalgrasp", frozen)]
pub struct Pipeline {
    inner: goalgrasp::Pipeline,
}

#[pymethods]
impl Pipeline {
    #[new]
    fn new(py: Python<'_>, scene: &Scene) -> PyResult<Self> {
        guard(|| {
            let s = scene.inner.clone();
            let inner = or_raise_pipeline(py.detach(|| goalgrasp::Pipeline::new(s)))?;
            Ok(Self { inner })
        })
    }

    /// Runs the whole method on a cloud (N, 3) in the scene's cloud frame.
    /// ``validation`` is ``"full"`` (the scene's default) or ``"paper"``.
    #[allow(clippy::too_many_arguments)] // the keyword arguments Python sees
    #[pyo3(signature = (points, *, strategy=None, seed=None, validation=None, object=None, near=None, image=None))]
    fn plan(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        strategy: Option<String>,
        seed: Option<u64>,
        validation: Option<String>,
        object: Option<usize>,
        near: Option<&Bound<'_, PyAny>>,
        image: Option<(usize, usize)>,
    ) -> PyResult<Plan> {
        guard(|| {
            let call = self.call(points, strategy, seed, validation, object, near, image)?;
            let pipeline = call.pipeline.as_ref().unwrap_or(&self.inner);
            let inner =
                or_raise_pipeline(py.detach(|| pipeline.plan_with(&call.points, &call.options)))?;
            Ok(Plan { inner })
        })
    }

    /// Moves the objects of the scene's ``[[tasks]]``, each to its goal, in an
    /// order chosen so that no placement blocks a later pick or place (as
    /// ``goalgrasp plan`` on such a scene). The options are those of
    /// :meth:`plan` without ``object`` and ``near`` (each task names its own).
    #[pyo3(signature = (points, *, strategy=None, seed=None, validation=None, image=None))]
    fn plan_sequence(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        strategy: Option<String>,
        seed: Option<u64>,
        validation: Option<String>,
        image: Option<(usize, usize)>,
    ) -> PyResult<crate::sequence::Sequence> {
        guard(|| {
            let call = self.call(points, strategy, seed, validation, None, None, image)?;
            let inner = or_raise_pipeline(
                py.detach(|| self.inner.plan_sequence(&call.points, &call.options)),
            )?;
            Ok(crate::sequence::Sequence { inner })
        })
    }

    /// Hands the object over from one arm to another (whether or not one arm
    /// could do it alone): the options are those of :meth:`plan`.
    #[allow(clippy::too_many_arguments)] // the keyword arguments Python sees
    #[pyo3(signature = (points, *, strategy=None, seed=None, validation=None, object=None, near=None, image=None))]
    fn plan_handover(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        strategy: Option<String>,
        seed: Option<u64>,
        validation: Option<String>,
        object: Option<usize>,
        near: Option<&Bound<'_, PyAny>>,
        image: Option<(usize, usize)>,
    ) -> PyResult<crate::handover::Handover> {
        guard(|| {
            let call = self.call(points, strategy, seed, validation, object, near, image)?;
            let pipeline = call.pipeline.as_ref().unwrap_or(&self.inner);
            let inner = or_raise_pipeline(py.detach(|| {
                pipeline
                    .plan_handover(&call.points, &call.options)
                    .map_err(|f| f.error)
            }))?;
            let arms = pipeline
                .scene()
                .arms
                .iter()
                .map(|a| a.name.clone())
                .collect();
            Ok(crate::handover::Handover { inner, arms })
        })
    }

    /// The method up to the ranked grasps, without motion planning (what
    /// ``goalgrasp grasps`` prints): the same options as :meth:`plan`.
    #[allow(clippy::too_many_arguments)] // the keyword arguments Python sees
    #[pyo3(signature = (points, *, strategy=None, seed=None, validation=None, object=None, near=None, image=None))]
    fn grasps(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        strategy: Option<String>,
        seed: Option<u64>,
        validation: Option<String>,
        object: Option<usize>,
        near: Option<&Bound<'_, PyAny>>,
        image: Option<(usize, usize)>,
    ) -> PyResult<Grasps> {
        guard(|| {
            let call = self.call(points, strategy, seed, validation, object, near, image)?;
            let pipeline = call.pipeline.as_ref().unwrap_or(&self.inner);
            let po = call.options;
            let inner = or_raise_pipeline(py.detach(|| pipeline.grasps_with(&call.points, &po)))?;
            Ok(Grasps::new(inner, po.strategy, po.seed, po.validation))
        })
    }
}

/// The arguments of one :meth:`Pipeline.plan` or :meth:`Pipeline.grasps`
/// call, checked.
struct Call {
    /// The cloud.
    points: Vec<nalgebra::Point3<f64>>,
    /// Strategy, seed, validation and image size, the scene's where not given.
    options: PlanOptions,
    /// The pipeline choosing another object than the scene's, if `object`
    /// or `near` was given.
    pipeline: Option<goalgrasp::Pipeline>,
}

impl Pipeline {
    /// Checks a call's arguments against the scene's defaults.
    #[allow(clippy::too_many_arguments)]
    fn call(
        &self,
        points: &Bound<'_, PyAny>,
        strategy: Option<String>,
        seed: Option<u64>,
        validation: Option<String>,
        object: Option<usize>,
        near: Option<&Bound<'_, PyAny>>,
        image: Option<(usize, usize)>,
    ) -> PyResult<Call> {
        let pts = arrays::points(points, "points", Kind::Fit, NonFinite::Keep)?;
        let mut options = self.inner.default_options();
        if let Some(s) = seed {
            options.seed = s;
        }
        if let Some(name) = strategy {
            options.strategy = or_raise_pipeline(name.parse::<Strategy>().map_err(Into::into))?;
        }
        if let Some(name) = validation {
            options.validation = or_raise_pipeline(name.parse::<Validation>().map_err(Into::into))?;
        }
        if let Some((width, height)) = image {
            // the quality gate reads the points as the image's rows: a wrong
            // size would blame the border for the wrong objects
            if width.checked_mul(height) != Some(pts.len()) {
                return Err(Kind::Fit.err(format!(
                    "`image` (width, height) = ({width}, {height}) does not fit the {} points (width × height must equal the number of points)",
                    pts.len()
                )));
            }
            // one row is an unorganized cloud, as the CLI reads a file's size
            options.image = (height > 1).then_some(ImageSize { width, height });
        }
        let near = near
            .map(|p| arrays::vec3(p, "near", Kind::Scene))
            .transpose()?;
        let pipeline = if object.is_some() || near.is_some() {
            if object.is_some() && near.is_some() {
                return Err(Kind::Scene.err("give `object` or `near`, not both"));
            }
            Some(or_raise_pipeline(self.inner.choosing(object, near))?)
        } else {
            None
        };
        Ok(Call {
            points: pts,
            options,
            pipeline,
        })
    }
}

/// The result of :meth:`Pipeline.plan`: the object, the grasp and the paths.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Plan {
    pub(crate) inner: goalgrasp::Plan,
}

impl Plan {
    fn grasp(&self) -> PyResult<(usize, &goalgrasp::grasp_gen::RankedGrasp)> {
        self.inner
            .grasp()
            .ok_or_else(|| Kind::Planning.err("the plan has no grasp"))
    }

    fn paths(&self) -> PyResult<&goalgrasp::motion::PickPlace> {
        self.inner
            .paths()
            .ok_or_else(|| Kind::Planning.err("the plan has no paths"))
    }
}

fn path_array<'py>(py: Python<'py>, path: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = path.first().map_or(0, Vec::len);
    let flat: Vec<f64> = path.iter().flatten().copied().collect();
    arrays::matrix(py, path.len(), cols, flat)
}

#[pymethods]
impl Plan {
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

    /// ``T_world_object`` at the start: the object's frame (the
    /// superquadric's pose) in the world frame, 4x4.
    #[getter]
    fn object_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.start))
    }

    /// ``T_world_object`` at the goal, 4x4.
    #[getter]
    fn object_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.object.goal))
    }

    /// :attr:`object_start` by its frames.
    #[getter(T_world_object_start)]
    fn t_world_object_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.object_start(py)
    }

    /// :attr:`object_goal` by its frames.
    #[getter(T_world_object_goal)]
    fn t_world_object_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.object_goal(py)
    }

    /// :attr:`grasp_pose` by its frames: the hand's TCP in the object frame, 4x4.
    #[getter(T_object_tcp)]
    fn t_object_tcp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.grasp_pose(py)
    }

    /// ``T_object_tool``: the arm's tool frame (its tip link) in the object
    /// frame, 4x4; the same at the start and the goal (the grasp is rigid).
    #[getter(T_object_tool)]
    fn t_object_tool<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let t = self.inner.object.start.inverse() * self.grasp()?.1.tool_start;
            arrays::pose_array(py, &t)
        })
    }

    /// :attr:`tool_start` by its frames.
    #[getter(T_world_tool_start)]
    fn t_world_tool_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.tool_start(py)
    }

    /// :attr:`tool_goal` by its frames.
    #[getter(T_world_tool_goal)]
    fn t_world_tool_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.tool_goal(py)
    }

    /// The arm that executes the plan.
    #[getter]
    fn arm(&self) -> PyResult<String> {
        guard(|| Ok(self.inner.outcome().arm.clone()))
    }

    /// Rank of the planned grasp among the arm's ranked grasps (0 = first).
    #[getter]
    fn grasp_rank(&self) -> PyResult<usize> {
        guard(|| Ok(self.grasp()?.0))
    }

    /// The grasp, ``T_object_tcp``: the hand's TCP in the object frame, 4x4.
    #[getter]
    fn grasp_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.grasp()?.1.object_to_tcp))
    }

    /// ``T_world_tool`` grasping the object at the start: the arm's tool frame
    /// (its tip link, what IK solves for) in the world frame, which is the
    /// arm's base frame (the robot's root, as :meth:`Robot.fk` gives it), 4x4.
    #[getter]
    fn tool_start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.grasp()?.1.tool_start))
    }

    /// ``T_world_tool`` with the object at the goal, 4x4.
    #[getter]
    fn tool_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.grasp()?.1.tool_goal))
    }

    /// Situated grasp manipulability of the grasp at the goal.
    #[getter]
    fn m_g_goal(&self) -> PyResult<f64> {
        guard(|| Ok(self.grasp()?.1.m_g_goal))
    }

    /// Situated grasp manipulability of the grasp at the start.
    #[getter]
    fn m_g_start(&self) -> PyResult<f64> {
        guard(|| Ok(self.grasp()?.1.m_g_start))
    }

    /// Gripper opening at contact (m).
    #[getter]
    fn width(&self) -> PyResult<f64> {
        guard(|| Ok(self.grasp()?.1.width))
    }

    /// The grasp's holding margin: how far the load (weight and the acceleration
    /// envelope) may grow in its worst direction before the object slips; None
    /// if the holding check did not run.
    #[getter]
    fn holding_margin(&self) -> PyResult<Option<f64>> {
        guard(|| Ok(self.grasp()?.1.holding.map(|h| h.margin)))
    }

    /// Normal force per finger (N) the grasp needs to hold the object's weight;
    /// None if the check did not run or no force holds it.
    #[getter]
    fn grip_force(&self) -> PyResult<Option<f64>> {
        guard(|| Ok(self.grasp()?.1.holding.and_then(|h| h.grip_force)))
    }

    /// Home → pre-grasp → grasp, (K, dof).
    #[getter]
    fn reach<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| path_array(py, &self.paths()?.reach))
    }

    /// Grasp → lift → above the goal → goal, (L, dof).
    #[getter]
    fn transport<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| path_array(py, &self.paths()?.transport))
    }

    /// Goal → back along the tool's −z with the hand open, (R, dof).
    #[getter]
    fn retreat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| path_array(py, &self.paths()?.retreat))
    }

    /// The fingers' opening on the reach and the retreat (m); they close to
    /// :attr:`width` on the object for the transport.
    #[getter]
    fn opening(&self) -> PyResult<f64> {
        guard(|| Ok(self.paths()?.opening))
    }

    /// The checks the grasps passed: ``"full"`` or ``"paper"``.
    #[getter]
    fn validation(&self) -> &'static str {
        self.inner.validation.name()
    }

    /// The whole pick-and-place timed, as a controller follows it:
    /// ``(t, q, qd, qdd)``, ``t`` of shape (K,) in seconds from the start of the
    /// motion, uniform within each phase and at most 10 ms apart, and ``q``,
    /// ``qd``, ``qdd`` of shape (K, dof) in rad, rad/s, rad/s², at rest at both
    /// ends and at every phase boundary (see :attr:`phases`).
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<arrays::Timed<'py>> {
        guard(|| {
            let s = self.paths()?.trajectory.samples();
            arrays::timed(py, s.dof, s.t, s.q, s.qd, s.qdd)
        })
    }

    /// The gripper's commanded opening (m) at the samples of
    /// :meth:`trajectory`, shape (K,).
    fn gripper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guard(|| {
            Ok(numpy::PyArray1::from_vec(
                py,
                self.paths()?.trajectory.samples().gripper,
            ))
        })
    }

    /// The arm's joint names, base to tip: the columns of :meth:`trajectory`.
    #[getter]
    fn joint_names(&self) -> PyResult<Vec<String>> {
        guard(|| Ok(self.paths()?.trajectory.joint_names.clone()))
    }

    /// How long the timed motion takes (s).
    #[getter]
    fn duration(&self) -> PyResult<f64> {
        guard(|| Ok(self.paths()?.trajectory.duration()))
    }

    /// The timed phases in order (``reach``, ``approach``, ``close``, ``lift``,
    /// ``transport``, ``lower``, ``open``, ``retreat``; a step of a sequence then
    /// ``return``), each a dict: ``phase``,
    /// ``start_s``, ``duration_s``, ``joint_path_rad``, ``joint_straight_rad``,
    /// ``tcp_path_m``, ``tcp_straight_m``, ``line_error_m`` (the straight
    /// moves' largest distance from their line, else None) and ``gripper_m``
    /// (the opening at the phase's start and end).
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(|| phase_dicts(py, &self.paths()?.trajectory))
    }

    /// The clearance the carried object kept to everything on the transport
    /// (m): the scene's ``carry_clearance``, or 0 where it could not be kept.
    #[getter]
    fn carry_clearance(&self) -> PyResult<f64> {
        guard(|| Ok(self.paths()?.carry_clearance))
    }

    /// The grasp's holding along the timed motion (issue 19): a dict of
    /// ``margin`` (against the load of every carried sample, the weight turned
    /// with the object plus its acceleration), ``grip_force_n`` (per finger, for
    /// the most demanding sample; None if none holds), ``peak_acceleration_mps2``
    /// (of the object's centre while carried), ``slowed_by`` (how many times
    /// slower than the timing limits allow the lift, transport and lowering
    /// run so that the grasp holds; 1.0: not slowed) and ``loads_solved``; None
    /// where the holding check did not run (the hand has no grip-force limit).
    #[getter]
    fn carried_holding<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        guard(|| {
            let Some(h) = self.paths()?.holding else {
                return Ok(None);
            };
            let d = PyDict::new(py);
            d.set_item("margin", h.margin)?;
            d.set_item("grip_force_n", h.grip_force)?;
            d.set_item("peak_acceleration_mps2", h.peak_acceleration)?;
            d.set_item("slowed_by", h.slowed_by)?;
            d.set_item("loads_solved", h.loads)?;
            Ok(Some(d))
        })
    }

    /// Path steps of both phases (the paper's measure).
    #[getter]
    fn steps(&self) -> PyResult<usize> {
        guard(|| Ok(self.paths()?.steps))
    }

    /// Joint-space length of both phases (rad).
    #[getter]
    fn length(&self) -> PyResult<f64> {
        guard(|| Ok(self.paths()?.length))
    }

    /// Grasp candidates generated for the arm.
    #[getter]
    fn candidates(&self) -> PyResult<usize> {
        guard(|| Ok(self.inner.outcome().grasps.candidates))
    }

    /// Grasps kept (executable at start and goal) for the arm.
    #[getter]
    fn kept(&self) -> PyResult<usize> {
        guard(|| Ok(self.inner.outcome().grasps.len()))
    }

    /// Candidates rejected, by the first check they failed: ``aperture`` (the
    /// sum of the hand's closing reasons ``too_wide``, ``too_narrow``,
    /// ``no_contact``, ``slip``, ``palm``, ``seen_surface``, which follow), then the arm's, then
    /// the straight moves' of the full validation, and last `cannot_hold` (the holding check;
    /// a plan checks the grasps it tries, so those are among the failures here).
    #[getter]
    fn rejected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| rejected_dict(py, &self.inner.outcome().grasps.rejected))
    }

    /// What the counts do not say (as :attr:`ArmGrasps.rejected_detail`):
    /// ``obstacles_hit`` (obstacle name → candidates whose closed hand hit
    /// it) and ``narrowest_too_wide_m`` (m, or None), for the kept arm.
    #[getter]
    fn rejected_detail<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| rejected_detail_dict(py, &self.inner.outcome().grasps.rejected))
    }

    /// The object block of ``plan --json`` (as :attr:`Grasps.object`).
    #[getter]
    fn object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| object_dict(py, &self.inner.object))
    }

    /// Wall-clock times (ms): ``fit``, ``grasps``, ``planning``, ``total``.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let t = &self.inner.timings;
            let d = PyDict::new(py);
            d.set_item("fit", t.fit.as_secs_f64() * 1e3)?;
            d.set_item("grasps", t.grasps.as_secs_f64() * 1e3)?;
            d.set_item("planning", t.planning.as_secs_f64() * 1e3)?;
            d.set_item("total", t.total.as_secs_f64() * 1e3)?;
            Ok(d)
        })
    }

    /// The cloud's finite points in the world frame, (N, 3).
    #[getter]
    fn cloud<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::points_array(py, &self.inner.object.cloud))
    }

    /// Every arm's outcome: ``arm``, ``kept``, ``success_rank`` (or None),
    /// ``m_g_goal``, ``m_g_start``, ``shoulder_distance``, ``outranked_by`` (the
    /// arm whose plan no plan of this one could beat, so its grasps were not
    /// planned, or None), ``detour`` (the kept
    /// plan's tool path over the straight distance, or None), ``detours`` (the
    /// ``(rank, detour)`` of the plans passed over for going round), ``failures``,
    /// ``rejected`` and ``rejected_detail`` (as :attr:`rejected` and
    /// :attr:`rejected_detail`, for this arm).
    #[getter]
    fn arms<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(|| {
            self.inner
                .arms
                .iter()
                .map(|a| {
                    let d = PyDict::new(py);
                    d.set_item("arm", &a.arm)?;
                    d.set_item("kept", a.grasps.len())?;
                    d.set_item("success_rank", a.success.as_ref().map(|(r, _)| *r))?;
                    d.set_item("m_g_goal", a.grasp().map(|g| g.m_g_goal))?;
                    d.set_item("m_g_start", a.grasp().map(|g| g.m_g_start))?;
                    d.set_item("shoulder_distance", a.shoulder_distance)?;
                    d.set_item(
                        "outranked_by",
                        a.outranked_by.map(|b| self.inner.arms[b].arm.as_str()),
                    )?;
                    d.set_item("detour", a.success.as_ref().map(|(_, p)| p.detour()))?;
                    let detours: Vec<(usize, f64)> = a.detours.clone();
                    d.set_item("detours", detours)?;
                    let failures: Vec<String> =
                        a.failures.iter().map(ToString::to_string).collect();
                    d.set_item("failures", failures)?;
                    d.set_item("rejected", rejected_dict(py, &a.grasps.rejected)?)?;
                    d.set_item(
                        "rejected_detail",
                        rejected_detail_dict(py, &a.grasps.rejected)?,
                    )?;
                    Ok(d)
                })
                .collect()
        })
    }

    fn __repr__(&self) -> PyResult<String> {
        guard(|| {
            let rank = self.inner.grasp().map(|(r, _)| r);
            Ok(format!(
                "Plan(arm={:?}, grasp_rank={rank:?}, {}, total_ms={:.1})",
                self.inner.outcome().arm,
                self.superquadric().describe(),
                self.inner.timings.total.as_secs_f64() * 1e3
            ))
        })
    }
}

/// Each timed phase as the dict :meth:`Plan.phases` and :meth:`Handover.phases` give.
pub(crate) fn phase_dicts<'py>(
    py: Python<'py>,
    m: &goalgrasp::motion::TimedMotion,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    m.phases
        .iter()
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("phase", p.phase.name())?;
            d.set_item("start_s", p.start)?;
            d.set_item("duration_s", p.trajectory.duration())?;
            d.set_item("joint_path_rad", p.stats.joint_path)?;
            d.set_item("joint_straight_rad", p.stats.joint_straight)?;
            d.set_item("tcp_path_m", p.stats.tcp_path)?;
            d.set_item("tcp_straight_m", p.stats.tcp_straight)?;
            d.set_item("line_error_m", p.stats.line_error)?;
            d.set_item("gripper_m", p.gripper.to_vec())?;
            Ok(d)
        })
        .collect()
}
