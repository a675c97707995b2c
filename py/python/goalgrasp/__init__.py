"""goalgrasp: goal-driven pick-and-place planning for objects a robot has never seen.

From one depth view it fits a superquadric to the object, generates grasps on
it, keeps those a 7-DOF arm can execute at the start and at the goal, ranks
them by situated grasp manipulability at the goal and plans reach and
transport with an IK-BiRRT. The work is done in Rust (``goalgrasp._goalgrasp``);
this package re-exports it.

Entry points:

- :func:`fit_superquadric` (points → :class:`Fit`), :class:`Superquadric`
- :class:`Robot`: URDF chains, FK, Jacobian, manipulability, IK, IK sampling,
  situated manipulability, box obstacles, collision checks
- :class:`Scene`, :class:`Pipeline`, :class:`Plan`: the whole method, cloud → plan
- :func:`read_cloud`, :func:`read_cloud_info`: PLY, PCD, NPY and MCAP clouds;
  :func:`demo_cloud`: the embedded demo recording
- :class:`GoalgraspError` (a ``ValueError``) and its subclasses
  :class:`SceneError`, :class:`CloudError`, :class:`FitError`,
  :class:`KinematicsError`, :class:`PlanningError`

Example::

    import goalgrasp
    plan = goalgrasp.Pipeline(goalgrasp.Scene.demo()).plan(goalgrasp.demo_cloud())
    print(plan.arm, plan.grasp_rank, plan.m_g_goal, plan.reach.shape, plan.transport.shape)
"""

from ._goalgrasp import (
    CloudError,
    Fit,
    FitError,
    GoalgraspError,
    KinematicsError,
    Pipeline,
    Plan,
    PlanningError,
    Robot,
    Scene,
    SceneError,
    Superquadric,
    __version__,
    demo_cloud,
    fit_superquadric,
    read_cloud,
    read_cloud_info,
)

__all__ = [
    "CloudError",
    "Fit",
    "FitError",
    "GoalgraspError",
    "KinematicsError",
    "Pipeline",
    "Plan",
    "PlanningError",
    "Robot",
    "Scene",
    "SceneError",
    "Superquadric",
    "__version__",
    "demo_cloud",
    "fit_superquadric",
    "read_cloud",
    "read_cloud_info",
]
