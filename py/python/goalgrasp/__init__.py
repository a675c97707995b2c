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
- :class:`Scene`, :class:`Pipeline`, :class:`Plan`: the whole method, cloud → plan;
  :class:`Handover` (:meth:`Pipeline.plan_handover`): one arm hands the object to another;
  :class:`Sequence` (:meth:`Pipeline.plan_sequence`): several objects, their order chosen;
  :meth:`Pipeline.grasps` (→ :class:`Grasps`, :class:`ArmGrasps`, :class:`Grasp`):
  up to the ranked grasps, without motion planning; :meth:`Robot.from_scene`:
  the planner's arm for FK, IK and m_g
- :func:`embedded_robots`, :func:`embedded_hands`: the ``embedded:NAME`` robots
  and hands scene files may name; :func:`rejection_reasons`,
  :func:`aperture_reasons`: the keys of the rejection counts
- :func:`read_cloud`, :func:`read_cloud_info`: PLY, PCD, NPY and MCAP clouds;
  :func:`demo_cloud`: the embedded demo recording
- :class:`GoalgraspError` (a ``ValueError``) and its subclasses
  :class:`SceneError`, :class:`CloudError`, :class:`FitError`,
  :class:`KinematicsError`, :class:`PlanningError`

Frames: a pose ``T_a_b`` is a 4x4 rigid transform mapping coordinates in
frame ``b`` to frame ``a`` (the pose of ``b`` in ``a``). ``world`` is the
scene's frame, the arms' base link (the robot's root): the table, obstacles,
camera pose and goal are given in it, and :meth:`Robot.fk` of a
:meth:`Robot.from_scene` robot is ``T_world_tool``. ``tool`` is the arm's tip
link (what IK solves for), ``tcp`` the hand's tool centre point, ``object`` the
fitted superquadric's frame.

Example::

    import goalgrasp
    plan = goalgrasp.Pipeline(goalgrasp.Scene.demo()).plan(goalgrasp.demo_cloud())
    print(plan.arm, plan.grasp_rank, plan.m_g_goal, plan.reach.shape, plan.transport.shape)
"""

from ._goalgrasp import (
    ArmGrasps,
    CloudError,
    Fit,
    FitError,
    GoalgraspError,
    Grasp,
    Grasps,
    Handover,
    Sequence,
    KinematicsError,
    Pipeline,
    Plan,
    PlanningError,
    Robot,
    Scene,
    SceneError,
    Superquadric,
    __version__,
    aperture_reasons,
    demo_cloud,
    embedded_hands,
    embedded_robots,
    fit_superquadric,
    read_cloud,
    read_cloud_info,
    rejection_reasons,
)

__all__ = [
    "ArmGrasps",
    "CloudError",
    "Fit",
    "FitError",
    "GoalgraspError",
    "Grasp",
    "Grasps",
    "Handover",
    "Sequence",
    "KinematicsError",
    "Pipeline",
    "Plan",
    "PlanningError",
    "Robot",
    "Scene",
    "SceneError",
    "Superquadric",
    "__version__",
    "aperture_reasons",
    "demo_cloud",
    "embedded_hands",
    "embedded_robots",
    "fit_superquadric",
    "read_cloud",
    "read_cloud_info",
    "rejection_reasons",
]
