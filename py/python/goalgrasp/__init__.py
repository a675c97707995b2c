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
- :func:`read_cloud`, :func:`read_cloud_info`: PLY, PCD, NPY and MCAP clouds
- :class:`GoalgraspError` (a ``ValueError``) and its subclasses
  :class:`CloudError`, :class:`FitError`, :class:`KinematicsError`,
  :class:`PlanningError`
"""

from ._goalgrasp import (
    CloudError,
    Fit,
    FitError,
    GoalgraspError,
    KinematicsError,
    PlanningError,
    Robot,
    Superquadric,
    __version__,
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
    "PlanningError",
    "Robot",
    "Superquadric",
    "__version__",
    "fit_superquadric",
    "read_cloud",
    "read_cloud_info",
]
