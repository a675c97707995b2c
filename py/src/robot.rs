//! `goalgrasp.Robot`: a kinematic chain with its collision world.

use std::path::PathBuf;
use std::sync::{Arc, RwLock};

use nalgebra::{Isometry3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use goalgrasp::assets;
use goalgrasp::kinematics::{
    self, CollisionOptions, CollisionWorld, Geometry, IkOptions, Model, Obstacle, PackageRoots,
    RobotDescription, SamplerOptions,
};

use goalgrasp::birrt::PlannerOptions;
use goalgrasp::limits::MAX_PLANNER_ITERATIONS;
use goalgrasp::motion::timing::{time_path, JointValues, TimingSpec};
use goalgrasp::motion::MotionOptions;
use goalgrasp::trajectory::TimingOptions;

use crate::arrays;
use crate::errors::{guard, Kind, OrRaise};

/// Most IK solutions one call may ask for (bounds memory).
const MAX_SOLUTIONS: usize = 100_000;

/// The planner's options of :meth:`Robot.plan` and :meth:`Robot.plan_to_pose`,
/// checked: the pipeline's, with this seed, budget and resolution.
fn planner_options(seed: u64, max_iterations: usize, resolution: f64) -> PyResult<PlannerOptions> {
    if max_iterations == 0 || max_iterations > MAX_PLANNER_ITERATIONS {
        return Err(Kind::Planning.err(format!(
            "`max_iterations` must be in [1, {MAX_PLANNER_ITERATIONS}], got {max_iterations}"
        )));
    }
    if !(resolution > 0.0 && resolution <= 1.0) {
        return Err(Kind::Planning.err(format!(
            "`resolution` (a fraction of the joint space's extent) must be in (0, 1], got {resolution}"
        )));
    }
    Ok(PlannerOptions {
        seed,
        max_iterations,
        resolution,
        ..MotionOptions::default().planner
    })
}

/// A kinematic chain ``base → tip`` of a URDF robot, with a collision world
/// (robot links and box obstacles in the base frame) built on first use.
///
/// Poses are 4x4 homogeneous transforms of the tool (tip) frame in the base frame.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Robot {
    model: Arc<Model>,
    collision: CollisionOptions,
    world: RwLock<Option<CollisionWorld>>,
}

impl Robot {
    fn new(model: Model, srdf: Option<String>) -> Self {
        Self {
            model: Arc::new(model),
            collision: CollisionOptions {
                srdf,
                ..CollisionOptions::default()
            },
            world: RwLock::new(None),
        }
    }

    /// A robot whose collision world is built now, with `obstacles` in it.
    pub(crate) fn with_obstacles(
        model: Arc<Model>,
        srdf: Option<String>,
        margin: f64,
        obstacles: Vec<Obstacle>,
    ) -> kinematics::Result<Self> {
        let collision = CollisionOptions {
            margin,
            srdf,
            ..CollisionOptions::default()
        };
        let mut world = CollisionWorld::new(model.clone(), &collision)?;
        world.add_obstacles(obstacles)?;
        Ok(Self {
            model,
            collision,
            world: RwLock::new(Some(world)),
        })
    }

    /// Runs `f` on the collision world, building it first if needed.
    fn with_world<R>(
        &self,
        f: impl FnOnce(&CollisionWorld) -> kinematics::Result<R>,
    ) -> kinematics::Result<R> {
        {
            let w = self.world.read().unwrap_or_else(|e| e.into_inner());
            if let Some(w) = w.as_ref() {
                return f(w);
            }
        }
        let mut w = self.world.write().unwrap_or_else(|e| e.into_inner());
        match w.as_ref() {
            Some(world) => f(world),
            None => {
                let built = CollisionWorld::new(self.model.clone(), &self.collision)?;
                f(w.insert(built))
            }
        }
    }

    /// Runs `f` on the collision world mutably, building it first if needed.
    fn with_world_mut<R>(
        &self,
        f: impl FnOnce(&mut CollisionWorld) -> kinematics::Result<R>,
    ) -> kinematics::Result<R> {
        let mut w = self.world.write().unwrap_or_else(|e| e.into_inner());
        match w.as_mut() {
            Some(world) => f(world),
            None => {
                let built = CollisionWorld::new(self.model.clone(), &self.collision)?;
                f(w.insert(built))
            }
        }
    }

    /// Runs a planner on the collision world without the GIL and returns its
    /// path, (K, dof), or its error as a `PlanningError`.
    fn search<'py>(
        &self,
        py: Python<'py>,
        plan: impl FnOnce(&CollisionWorld) -> Result<goalgrasp::birrt::Plan, goalgrasp::birrt::Error>
            + Send,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let plan = py
            .detach(|| self.with_world(|w| Ok(plan(w))))
            .or_raise(Kind::Kinematics)?
            .or_raise(Kind::Planning)?;
        path_matrix(py, &plan.path)
    }

    fn checked_q(&self, q: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        let q = arrays::joints(q, name)?;
        self.model.check_q(&q).or_raise(Kind::Kinematics)?;
        Ok(q)
    }

    fn sampler(n: usize) -> PyResult<SamplerOptions> {
        if n > MAX_SOLUTIONS {
            return Err(
                Kind::Kinematics.err(format!("`n` must be at most {MAX_SOLUTIONS}, got {n}"))
            );
        }
        Ok(SamplerOptions {
            solutions: n,
            ..SamplerOptions::default()
        })
    }
}

fn path_matrix<'py>(py: Python<'py>, path: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = path.first().map_or(0, Vec::len);
    arrays::matrix(
        py,
        path.len(),
        cols,
        path.iter().flatten().copied().collect(),
    )
}

fn package_roots(items: &[Bound<'_, PyAny>]) -> PyResult<PackageRoots> {
    let mut roots = PackageRoots::default();
    for it in items {
        let p: PathBuf = it.extract().map_err(|_| {
            Kind::Kinematics
                .err("`package_roots` items must be str or os.PathLike (DIR or NAME=DIR)")
        })?;
        roots.push_arg(&p.to_string_lossy());
    }
    Ok(roots)
}

#[pymethods]
impl Robot {
    /// Loads a URDF file and cuts the chain ``base → tip``.
    #[staticmethod]
    #[pyo3(signature = (path, base, tip, package_roots=None, srdf=None))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        base: String,
        tip: String,
        package_roots: Option<Vec<Bound<'_, PyAny>>>,
        srdf: Option<PathBuf>,
    ) -> PyResult<Self> {
        guard(|| {
            let roots = self::package_roots(package_roots.as_deref().unwrap_or_default())?;
            let (model, srdf_text) = py
                .detach(|| -> kinematics::Result<_> {
                    let model =
                        RobotDescription::from_urdf_file(&path, &roots)?.chain(&base, &tip)?;
                    let srdf_text = match &srdf {
                        Some(p) => Some(std::fs::read_to_string(p).map_err(|source| {
                            kinematics::Error::Io {
                                path: p.clone(),
                                source,
                            }
                        })?),
                        None => None,
                    };
                    Ok((model, srdf_text))
                })
                .or_raise(Kind::Kinematics)?;
            Ok(Self::new(model, srdf_text))
        })
    }

    /// Parses URDF text and cuts the chain ``base → tip``; ``srdf`` is SRDF text.
    #[staticmethod]
    #[pyo3(signature = (urdf, base, tip, package_roots=None, srdf=None))]
    fn from_urdf_string(
        py: Python<'_>,
        urdf: String,
        base: String,
        tip: String,
        package_roots: Option<Vec<Bound<'_, PyAny>>>,
        srdf: Option<String>,
    ) -> PyResult<Self> {
        guard(|| {
            let roots = self::package_roots(package_roots.as_deref().unwrap_or_default())?;
            let model = py
                .detach(|| RobotDescription::from_urdf_str(&urdf, &roots)?.chain(&base, &tip))
                .or_raise(Kind::Kinematics)?;
            Ok(Self::new(model, srdf))
        })
    }

    /// The chain the planner uses for arm ``arm`` of ``scene`` (the other
    /// arms held at their homes; tool = the arm's tip link, base = the world
    /// frame of the scene), its collision world holding the scene's SRDF,
    /// margin, table and obstacles: FK, IK and m_g on exactly the planner's arm.
    #[staticmethod]
    fn from_scene(py: Python<'_>, scene: &crate::pipeline::Scene, arm: &str) -> PyResult<Self> {
        guard(|| scene.arm_robot(py, arm))
    }

    /// An embedded robot: ``"panda"`` (one Franka Panda, ``panda_link0 →
    /// panda_hand_tcp``), ``"bimanual_left"`` / ``"bimanual_right"`` (one arm of
    /// the two-arm torso, ``torso → left_/right_panda_hand_tcp``).
    #[staticmethod]
    #[pyo3(signature = (arm="panda"))]
    fn embedded(py: Python<'_>, arm: &str) -> PyResult<Self> {
        guard(|| {
            let (urdf, srdf, base, tip) = match arm {
                "panda" => (
                    assets::PANDA_ARM_URDF,
                    assets::PANDA_ARM_SRDF,
                    "panda_link0",
                    "panda_hand_tcp",
                ),
                "bimanual_left" => (
                    assets::BIMANUAL_URDF,
                    assets::BIMANUAL_SRDF,
                    "torso",
                    "left_panda_hand_tcp",
                ),
                "bimanual_right" => (
                    assets::BIMANUAL_URDF,
                    assets::BIMANUAL_SRDF,
                    "torso",
                    "right_panda_hand_tcp",
                ),
                other => {
                    return Err(Kind::Kinematics.err(format!(
                        "unknown embedded robot {other:?} (expected \"panda\", \"bimanual_left\" or \"bimanual_right\")"
                    )))
                }
            };
            let model = py
                .detach(|| Model::from_urdf_str(urdf, base, tip))
                .or_raise(Kind::Kinematics)?;
            Ok(Self::new(model, Some(srdf.to_string())))
        })
    }

    /// The robot's name in the URDF.
    #[getter]
    fn name(&self) -> &str {
        &self.model.robot_name
    }

    /// The chain's base link.
    #[getter]
    fn base(&self) -> &str {
        &self.model.base
    }

    /// The chain's tip link.
    #[getter]
    fn tip(&self) -> &str {
        &self.model.tip
    }

    /// Number of movable joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Names of the movable joints, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// Lower joint limits, (dof,).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model.lower())
    }

    /// Upper joint limits, (dof,).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model.upper())
    }

    /// Tool pose at ``q``, 4x4.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = arrays::joints(q, "q")?;
            let mut d = self.model.data();
            let pose = self.model.fk(&mut d, &q).or_raise(Kind::Kinematics)?;
            arrays::pose_array(py, &pose)
        })
    }

    /// Geometric Jacobian of the tool at ``q`` in the base frame, (6, dof), linear rows first.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = arrays::joints(q, "q")?;
            let mut d = self.model.data();
            let j = self.model.jacobian(&mut d, &q).or_raise(Kind::Kinematics)?;
            let n = j.ncols();
            let mut flat = Vec::with_capacity(6 * n);
            for r in 0..6 {
                for c in 0..n {
                    flat.push(j[(r, c)]);
                }
            }
            arrays::matrix(py, 6, n, flat)
        })
    }

    /// Yoshikawa manipulability ``sqrt(det(J Jᵀ))`` at ``q``.
    fn manipulability(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            let q = arrays::joints(q, "q")?;
            let mut d = self.model.data();
            self.model
                .manipulability(&mut d, &q)
                .or_raise(Kind::Kinematics)
        })
    }

    /// IK of the tool at ``pose``: a joint vector, or None if it was not reached.
    #[pyo3(signature = (pose, q0=None, seed=0))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        seed: u64,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        guard(|| {
            let target = arrays::pose(pose, "pose", Kind::Kinematics)?;
            let init = q0.map(|q| self.checked_q(q, "q0")).transpose()?;
            let opts = IkOptions {
                seed,
                ..IkOptions::default()
            };
            let model = &self.model;
            let r = py.detach(|| {
                let mut d = model.data();
                model.ik(&mut d, &target, init.as_deref(), &opts)
            });
            match r {
                Ok(sol) => Ok(Some(PyArray1::from_vec(py, sol.q))),
                Err(kinematics::Error::IkNotReached { .. }) => Ok(None),
                Err(e) => Err(e).or_raise(Kind::Kinematics),
            }
        })
    }

    /// A collision-free joint path from ``start`` to ``goal`` among the robot's
    /// obstacles, (K, dof), from the pipeline's IK-BiRRT (search, shortcuts,
    /// verification at 4x the resolution). ``resolution`` is the edge-check
    /// step as a fraction of the joint space's extent (OMPL's convention).
    #[pyo3(signature = (start, goal, *, seed=0, max_iterations=3000, resolution=0.01))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        seed: u64,
        max_iterations: usize,
        resolution: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let s = self.checked_q(start, "start")?;
            let g = self.checked_q(goal, "goal")?;
            let o = planner_options(seed, max_iterations, resolution)?;
            self.search(py, |w| goalgrasp::motion::plan_path(w, &s, &g, &o))
        })
    }

    /// A collision-free joint path from ``start`` to a configuration that puts
    /// the tool at ``pose`` (4x4, base frame), (K, dof): the IK-BiRRT whose goal
    /// tree grows from IK solutions of the pose drawn during the search.
    #[pyo3(signature = (start, pose, *, seed=0, max_iterations=3000, resolution=0.01))]
    fn plan_to_pose<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        pose: &Bound<'py, PyAny>,
        seed: u64,
        max_iterations: usize,
        resolution: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let s = self.checked_q(start, "start")?;
            let target = arrays::pose(pose, "pose", Kind::Planning)?;
            let o = planner_options(seed, max_iterations, resolution)?;
            self.search(py, |w| goalgrasp::motion::plan_to_pose(w, &s, &target, &o))
        })
    }

    /// Times a joint path (K, dof) under the URDF's velocity limits and
    /// ``max_acceleration`` (rad/s², one value or one per joint), scaled by
    /// ``velocity_scale`` and ``acceleration_scale`` in (0, 1] as MoveIt scales
    /// them: TOPP-RA on a smooth spline through every waypoint, at rest at
    /// both ends, re-checked within the joint limits and collision-free.
    /// Returns ``(t, q, qd, qdd)``: ``t`` (N,) s, at most 10 ms apart; the others
    /// (N, dof) in rad, rad/s, rad/s².
    #[pyo3(signature = (path, *, max_acceleration, velocity_scale=1.0, acceleration_scale=1.0))]
    fn time_parameterize<'py>(
        &self,
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        max_acceleration: &Bound<'py, PyAny>,
        velocity_scale: f64,
        acceleration_scale: f64,
    ) -> PyResult<arrays::Timed<'py>> {
        guard(|| {
            let rows = arrays::joint_rows(path, "path", self.model.dof())?;
            let acc = match max_acceleration.extract::<f64>() {
                Ok(v) => JointValues::All(v),
                Err(_) => JointValues::Each(arrays::joints(max_acceleration, "max_acceleration")?),
            };
            let spec = TimingSpec {
                max_acceleration: acc,
                options: TimingOptions {
                    velocity_scale,
                    acceleration_scale,
                    ..TimingOptions::default()
                },
                ..TimingSpec::default()
            };
            let o = MotionOptions::default().planner;
            let space =
                goalgrasp::birrt::Space::from_model(&self.model).or_raise(Kind::Planning)?;
            let res = space.extent() * o.resolution / f64::from(o.verify_subdivision.max(1));
            let tr = py
                .detach(|| self.with_world(|w| Ok(time_path(w, &rows, &spec, res))))
                .or_raise(Kind::Kinematics)?
                .or_raise(Kind::Planning)?;
            arrays::timed(py, tr.dof, tr.t, tr.q, tr.qd, tr.qdd)
        })
    }

    /// Adds an axis-aligned box obstacle (base frame) named ``name``.
    fn add_box(
        &self,
        py: Python<'_>,
        name: String,
        center: &Bound<'_, PyAny>,
        half_extents: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let c = arrays::vec3(center, "center", Kind::Kinematics)?;
            let h = arrays::vec3(half_extents, "half_extents", Kind::Kinematics)?;
            if !h.iter().all(|v| *v > 0.0) {
                return Err(Kind::Kinematics.err(format!("`half_extents` must be > 0, got {h:?}")));
            }
            let obstacle = Obstacle {
                name,
                pose: Isometry3::translation(c[0], c[1], c[2]),
                geometry: Geometry::Box {
                    half_extents: Vector3::from(h),
                },
            };
            py.detach(|| self.with_world_mut(|w| w.add_obstacle(obstacle)))
                .or_raise(Kind::Kinematics)
        })
    }

    /// Removes the obstacles named ``name``; returns how many were removed.
    fn remove_obstacle(&self, py: Python<'_>, name: &str) -> PyResult<usize> {
        guard(|| {
            py.detach(|| self.with_world_mut(|w| Ok(w.remove_obstacle(name))))
                .or_raise(Kind::Kinematics)
        })
    }

    /// Names of the obstacles.
    #[getter]
    fn obstacle_names(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guard(|| {
            py.detach(|| {
                self.with_world(|w| Ok(w.obstacle_names().into_iter().map(String::from).collect()))
            })
            .or_raise(Kind::Kinematics)
        })
    }

    /// The first contact at ``q`` as ``"body_a vs body_b"``, or None if collision-free.
    fn in_collision(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
        guard(|| {
            let q = self.checked_q(q, "q")?;
            py.detach(|| {
                self.with_world(|w| {
                    let mut d = w.data();
                    w.check_checked(&mut d, &q)
                })
            })
            .map(|c| c.map(|c| c.to_string()))
            .or_raise(Kind::Kinematics)
        })
    }

    /// Up to ``n`` distinct collision-free IK solutions of ``pose`` spread over
    /// the self-motion manifold, (K, dof) with K ≤ n (0 rows if unreachable).
    #[pyo3(signature = (pose, n=100, seed=0))]
    fn ik_solutions<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        n: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let target = arrays::pose(pose, "pose", Kind::Kinematics)?;
            let opts = Self::sampler(n)?;
            let set = py
                .detach(|| self.with_world(|w| w.ik_solutions(&target, &opts, seed)))
                .or_raise(Kind::Kinematics)?;
            let dof = self.model.dof();
            let flat: Vec<f64> = set.solutions.iter().flatten().copied().collect();
            arrays::matrix(py, set.len(), dof, flat)
        })
    }

    /// Situated manipulability ``(m_g, count)`` of ``pose``: the mean
    /// manipulability over up to ``n`` collision-free IK solutions, and their number.
    #[pyo3(signature = (pose, n=100, seed=0))]
    fn situated_manipulability(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        n: usize,
        seed: u64,
    ) -> PyResult<(f64, usize)> {
        guard(|| {
            let target = arrays::pose(pose, "pose", Kind::Kinematics)?;
            let opts = Self::sampler(n)?;
            let s = py
                .detach(|| self.with_world(|w| w.situated_manipulability(&target, &opts, seed)))
                .or_raise(Kind::Kinematics)?;
            Ok((s.m_g, s.count))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, base={:?}, tip={:?}, dof={})",
            self.model.robot_name,
            self.model.base,
            self.model.tip,
            self.model.dof()
        )
    }
}
