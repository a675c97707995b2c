"""The Rust extension module of goalgrasp (import from ``goalgrasp`` instead).

Frames: a pose ``T_a_b`` is a 4x4 rigid transform that maps coordinates in
frame ``b`` to frame ``a`` (the pose of ``b`` in ``a``). ``world`` is the
scene's frame: the arms' base link (the robot's root), in which the table, the
obstacles, the camera pose and the object's goal are given. ``tool`` is an
arm's tip link (what IK solves for, what :meth:`Robot.fk` returns); ``tcp`` is
the hand's tool centre point; ``object`` is the fitted superquadric's frame.
"""

import os
from collections.abc import Sequence as _Seq
from typing import Literal, TypedDict, final, type_check_only

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

_Strategy = Literal["mg-goal", "mg-start", "mg-mean", "random", "generated"]
"""A ranking of the kept grasps, as scene files, the CLI and Python spell it."""

_CloudFrame = Literal["camera", "world"]
_Validation = Literal["full", "paper"]
"""The frame a scene's cloud is recorded in."""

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
    "aperture_reasons",
    "demo_cloud",
    "embedded_hands",
    "embedded_robots",
    "fit_superquadric",
    "read_cloud",
    "read_cloud_info",
    "rejection_reasons",
]

__version__: str

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_Path = str | os.PathLike[str]

class GoalgraspError(ValueError):
    """Base class of every goalgrasp error.

    Also raised for an internal error: a Rust panic caught at the boundary
    (its message starts with ``internal error``).
    """

class SceneError(GoalgraspError):
    """A scene file is unreadable or invalid: TOML syntax, unknown keys, bad
    values, a robot or arm that does not load, an arm's home in collision."""

class CloudError(GoalgraspError):
    """A point cloud could not be read: missing file, unknown or malformed format, MCAP topic."""

class FitError(GoalgraspError):
    """Superquadric recovery failed (empty, all-NaN or degenerate cloud, no object
    cluster...) or a shape argument (points, scale, epsilon, pose) is invalid."""

class KinematicsError(GoalgraspError):
    """Bad URDF or SRDF, unknown link or chain, wrong-length or non-finite joint
    vector, invalid pose (non-finite, not orthonormal), collision-model error."""

class PlanningError(GoalgraspError):
    """Grasp generation failed, or no grasp of any arm could be planned (the
    message has the rejection counts and the planner's reasons)."""

@final
class Superquadric:
    """A superquadric (superellipsoid) in a rigid pose.

    In its object frame the surface is
    ``((|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1)) = 1``;
    ``pose`` maps object-frame coordinates to the world frame.

    Args:
        scale: semi-axes ``[a, b, c]`` in metres, all > 0.
        epsilon: shape exponents ``[e1, e2]`` in ``[0.1, 2.0]`` (convex shapes).
        pose: 4x4 rigid transform, object → world; identity if None.

    Raises:
        FitError: for a non-finite or non-positive scale, exponents out of
            range, or a pose that is not a rigid transform.
    """

    def __new__(
        cls, scale: npt.ArrayLike, epsilon: npt.ArrayLike, pose: npt.ArrayLike | None = None
    ) -> Self: ...
    @property
    def scale(self) -> _F64:
        """Semi-axes ``[a, b, c]`` (m) along the object frame's x, y, z, shape (3,)."""
    @property
    def epsilon(self) -> _F64:
        """Shape exponents ``[e1, e2]``, shape (2,): e1 shapes the z profile, e2 the xy one."""
    @property
    def pose(self) -> _F64:
        """``T_world_object``: object frame → world frame, shape (4, 4)."""
    @property
    def volume(self) -> float:
        """Enclosed volume (m³)."""
    def inside_outside(self, points: npt.ArrayLike) -> _F64:
        """Inside–outside function F of world points (N, 3), shape (N,).

        ``F < 1`` inside, ``F = 1`` on the surface, ``F > 1`` outside.

        Raises:
            FitError: points not of shape (N, 3) or not finite.
        """
    def radial_distance(self, points: npt.ArrayLike) -> _F64:
        """Signed radial distance (m, > 0 outside) of world points (N, 3), shape (N,).

        The distance along the ray from the centre through the point to the
        surface: Euclidean on spheres, an approximation elsewhere.

        Raises:
            FitError: points not of shape (N, 3) or not finite.
        """
    def sample(self, spacing: float) -> tuple[_F64, _F64]:
        """Pilu–Fisher equal-distance surface samples about ``spacing`` metres apart.

        Returns:
            ``(points, normals)``, both (M, 3), world frame; normals are unit and outward.

        Raises:
            FitError: ``spacing`` not finite and > 0, or so small that more than
                2e7 samples could result.
        """
    def mesh(self, resolution: int = 16) -> tuple[_F64, _I64]:
        """Closed world-frame triangle mesh with ``resolution`` latitude bands
        (clamped to at least 3; at most 1024) and twice as many longitudes.

        Returns:
            ``(vertices (V, 3) float64, triangles (T, 3) int64)``, counter-clockwise
            seen from outside.
        """

@final
class Fit:
    """The result of :func:`fit_superquadric`."""

    @property
    def superquadric(self) -> Superquadric:
        """The fitted superquadric."""
    @property
    def residual(self) -> float:
        """RMS radial distance (m) of the points the fit used."""
    @property
    def points_used(self) -> int:
        """Number of points the fit used (a seeded subset of the fitted points)."""
    @property
    def inlier_share(self) -> float:
        """Share of the used points within 4 mm of the surface."""
    @property
    def table(self) -> tuple[_F64, float] | None:
        """The table plane ``(normal (3,), offset)`` with ``normal·x = offset``,
        normal pointing up (toward the camera); None if no table was used."""
    @property
    def time_ms(self) -> float:
        """Wall-clock time of the recovery in Rust (ms)."""
    @property
    def object_points(self) -> _F64:
        """The object's observed points after preprocessing, (N, 3)."""
    @property
    def fitted_points(self) -> _F64:
        """The points the fit saw (observed plus mirrored), (M, 3)."""
    @property
    def mirrored(self) -> bool:
        """Whether the view was mirrored about a symmetry plane."""
    @property
    def dropped_nonfinite(self) -> int:
        """Number of non-finite input points dropped."""
    @property
    def iterations(self) -> int:
        """Levenberg–Marquardt iterations summed over all starts."""
    @property
    def object_id(self) -> int:
        """The fitted object's id among the cloud's objects (largest first, as
        ``goalgrasp objects`` lists them)."""
    @property
    def objects_found(self) -> int:
        """Number of objects the cloud holds."""
    @property
    def near_distance(self) -> float | None:
        """With ``near``: the distance (m) of the object's centre from the point."""
    @property
    def warnings(self) -> list[tuple[str, str]]:
        """The quality gate's doubts about the fit, ``(measure, message)`` each
        (with ``allow_partial``, its refusals too)."""

def fit_superquadric(
    points: npt.ArrayLike,
    camera: npt.ArrayLike | None = None,
    *,
    mirror: bool = True,
    table: bool = True,
    object: int | None = None,
    near: npt.ArrayLike | None = None,
    max_range: float | None = None,
    allow_partial: bool = False,
) -> Fit:
    """Recovers the superquadric of the object in one depth view.

    Non-finite points are dropped (and counted); outliers are removed; with
    ``table`` the supporting plane is found (RANSAC) and removed and the
    largest cluster on it is the object, which then rests on the plane; with
    ``mirror`` (needs the table) the view is mirrored about its best symmetry
    plane to fill in the hidden side; then a multistart Levenberg–Marquardt fit.

    Args:
        points: (N, 3) cloud in any frame (metres).
        camera: the sensor's optical centre (3,) in that frame; the origin if
            None, right for clouds in the camera frame.
        mirror: mirror the view about a symmetry plane.
        table: look for a table and use it.
        object: fit the object with this id (largest first, as ``goalgrasp
            objects`` lists them) instead of the largest.
        near: fit the object whose centre is nearest this point (3,), which
            must lie within 5 cm of the object's bounding sphere.
        max_range: objects whose centre is farther from the camera (m) are not
            chosen by default; the table is looked for within it.
        allow_partial: go on with a fit the quality gate refuses (a residual,
            inlier share or border cut that says it is not one whole object).

    Raises:
        FitError: points not (N, 3); empty, all-NaN or degenerate cloud; no
            table or no object cluster found; no object with that id or near
            that point; a fit that is not one whole object (without
            ``allow_partial``).
    """

@final
class Robot:
    """A kinematic chain ``base → tip`` of a URDF robot.

    Joint vectors are (dof,) arrays in radians (metres for prismatic joints);
    poses are ``T_base_tool``, 4x4 rigid transforms of the tool (tip) frame in
    the base frame. For a robot from :meth:`from_scene` the base frame is the
    scene's world frame, so poses are ``T_world_tool`` as :class:`Grasp` and
    :class:`Plan` give them.
    A collision world (the chain's link shapes, self-collision pairs from the
    SRDF or sampled without one, and box obstacles) is built on first use.
    """

    @staticmethod
    def from_urdf(
        path: _Path,
        base: str,
        tip: str,
        package_roots: _Seq[_Path] | None = None,
        srdf: _Path | None = None,
    ) -> Robot:
        """Loads a URDF file and cuts the chain ``base → tip``.

        Args:
            path: the URDF file; relative mesh paths resolve against its folder.
            base, tip: link names.
            package_roots: where ``package://NAME/...`` meshes are found: ``DIR``
                (a directory named NAME, or one holding NAME) or ``NAME=DIR``.
            srdf: an SRDF file whose ``disable_collisions`` pairs are skipped.

        Raises:
            KinematicsError: unreadable file, malformed URDF, unknown link,
                tip not below base, no movable joint.
        """
    @staticmethod
    def from_urdf_string(
        urdf: str,
        base: str,
        tip: str,
        package_roots: _Seq[_Path] | None = None,
        srdf: str | None = None,
    ) -> Robot:
        """As :meth:`from_urdf` from URDF text; ``srdf`` is SRDF text.

        Raises:
            KinematicsError: malformed URDF, unknown link, tip not below base.
        """
    @staticmethod
    def from_scene(scene: Scene, arm: str) -> Robot:
        """The chain the planner uses for the arm named ``arm`` of ``scene``.

        The other arms are held at their homes, the tip is the arm's tool frame
        and the base the scene's world frame; the collision world holds the
        scene's SRDF pairs, margin, table and obstacles (not the clutter a
        cloud adds), and the hand as the scene's hand file gives its body (the
        palm box or its ``[[body]]`` parts, on every arm); the fingers move, so
        they are not in it: the planner places them at each opening, and a
        query here does not see them. So :meth:`fk` of a joint vector of :attr:`Grasp.ik_goal`
        is :attr:`Grasp.T_world_tool_goal`, and the mean :meth:`manipulability`
        over those solutions is :attr:`Grasp.m_g_goal`. The same as
        :meth:`Scene.robot`.

        Raises:
            SceneError: no arm of that name (the message lists the arms).
            KinematicsError: robot collision geometry that does not load.
        """
    @staticmethod
    def embedded(arm: str = "panda") -> Robot:
        """An embedded robot: ``"panda"`` (a Franka Panda, ``panda_link0 →
        panda_hand_tcp``), ``"bimanual_left"`` or ``"bimanual_right"`` (one arm
        of the two-arm torso, ``torso → left_/right_panda_hand_tcp``). The
        robots a scene file may name are :func:`embedded_robots`; for a
        scene's arm as the planner has it use :meth:`from_scene`.

        Raises:
            KinematicsError: an unknown name.
        """
    @property
    def name(self) -> str:
        """The robot's name in the URDF."""
    @property
    def base(self) -> str:
        """The chain's base link."""
    @property
    def tip(self) -> str:
        """The chain's tip link (the tool frame)."""
    @property
    def dof(self) -> int:
        """Number of movable joints."""
    @property
    def joint_names(self) -> list[str]:
        """Names of the movable joints, base to tip."""
    @property
    def lower(self) -> _F64:
        """Lower joint limits, (dof,)."""
    @property
    def upper(self) -> _F64:
        """Upper joint limits, (dof,)."""
    @property
    def obstacle_names(self) -> list[str]:
        """Names of the obstacles added with :meth:`add_box`."""
    def fk(self, q: npt.ArrayLike) -> _F64:
        """Tool pose at ``q``, ``T_base_tool``, (4, 4).

        Raises:
            KinematicsError: ``q`` of the wrong length or not finite.
        """
    def jacobian(self, q: npt.ArrayLike) -> _F64:
        """Geometric Jacobian of the tool at ``q``, (6, dof): linear velocity rows
        first, then angular, in the base frame.

        Raises:
            KinematicsError: ``q`` of the wrong length or not finite.
        """
    def manipulability(self, q: npt.ArrayLike) -> float:
        """Yoshikawa manipulability ``sqrt(det(J Jᵀ))`` at ``q``.

        Raises:
            KinematicsError: ``q`` of the wrong length or not finite.
        """
    def ik(self, pose: npt.ArrayLike, q0: npt.ArrayLike | None = None, seed: int = 0) -> _F64 | None:
        """IK of the tool at ``pose`` (``T_base_tool``; joint limits respected, collisions not checked).

        Starts from ``q0`` (the middle of the joint ranges if None), then from
        seeded random configurations until the pose is reached within 1e-5 m and
        1e-4 rad or the budget is spent.

        Returns:
            The joint vector (dof,), or None if the pose was not reached.

        Raises:
            KinematicsError: ``pose`` not a 4x4 rigid transform (non-finite, last
                row not ``0 0 0 1``, rotation not orthonormal); bad ``q0``.
        """
    def plan(
        self,
        start: npt.ArrayLike,
        goal: npt.ArrayLike,
        *,
        seed: int = 0,
        max_iterations: int = 3000,
        resolution: float = 0.01,
    ) -> _F64:
        """A collision-free joint path from ``start`` to ``goal`` among the robot's obstacles, (K, dof).

        The pipeline's IK-BiRRT: search, shortcuts and smoothing, verified at 4x
        ``resolution`` (the edge-check step as a fraction of the joint space's
        extent, OMPL's convention). The same seed gives the same path.

        Raises:
            PlanningError: start or goal outside the limits or in collision (naming
                the bodies), no path within ``max_iterations``, bad options.
            KinematicsError: ``start`` or ``goal`` of the wrong length or not finite.
        """
    def plan_to_pose(
        self,
        start: npt.ArrayLike,
        pose: npt.ArrayLike,
        *,
        seed: int = 0,
        max_iterations: int = 3000,
        resolution: float = 0.01,
    ) -> _F64:
        """A collision-free joint path from ``start`` to a configuration with the tool at ``pose`` (4x4), (K, dof).

        The IK-BiRRT: its goal tree grows from IK solutions of the pose drawn during the search.

        Raises:
            PlanningError: as :meth:`plan`, or no collision-free IK solution found.
        """
    def time_parameterize(
        self,
        path: npt.ArrayLike,
        *,
        max_acceleration: float | npt.ArrayLike,
        velocity_scale: float = 1.0,
        acceleration_scale: float = 1.0,
    ) -> tuple[_F64, _F64, _F64, _F64]:
        """Times a joint path (K, dof), K >= 2: ``(t, q, qd, qdd)``.

        TOPP-RA on a smooth spline through every waypoint under the URDF's velocity
        limits and ``max_acceleration`` (rad/s², one value or one per joint), both
        scaled by ``velocity_scale`` / ``acceleration_scale`` in (0, 1] as MoveIt
        scales them; at rest at both ends; re-checked within the joint limits and
        collision-free. ``t`` (N,) s, samples at most 10 ms apart; the others (N, dof).

        Raises:
            PlanningError: a waypoint outside the joint limits or in collision, a
                non-finite or non-positive limit, a scale outside (0, 1], a path
                that cannot be timed.
        """
    def add_box(self, name: str, center: npt.ArrayLike, half_extents: npt.ArrayLike) -> None:
        """Adds an axis-aligned box obstacle (base frame).

        Raises:
            KinematicsError: non-finite centre, non-positive half extents.
        """
    def remove_obstacle(self, name: str) -> int:
        """Removes the obstacles named ``name``; returns how many were removed."""
    def in_collision(self, q: npt.ArrayLike) -> str | None:
        """The first contact at ``q`` as ``"body_a vs body_b"``, or None if collision-free.

        Raises:
            KinematicsError: ``q`` of the wrong length or not finite.
        """
    def ik_solutions(self, pose: npt.ArrayLike, n: int = 100, seed: int = 0) -> _F64:
        """Up to ``n`` distinct collision-free IK solutions of ``pose``, spread
        uniformly over the self-motion manifold (the last joint is swept for
        7-DOF arms); deterministic for a seed.

        Returns:
            (K, dof) with K ≤ n; 0 rows if the pose is unreachable.

        Raises:
            KinematicsError: invalid pose, ``n`` = 0 or ``n`` > 100000.
        """
    def situated_manipulability(
        self, pose: npt.ArrayLike, n: int = 100, seed: int = 0
    ) -> tuple[float, int]:
        """Situated grasp manipulability of ``pose``: ``(m_g, count)``, the mean
        manipulability over the collision-free IK solutions of
        :meth:`ik_solutions` and their number (``(0.0, 0)`` if unreachable).

        Raises:
            KinematicsError: invalid pose, ``n`` = 0 or ``n`` > 100000.
        """

@final
class Scene:
    """A loaded, checked scene: robot and arms, hand, table, obstacles, camera,
    the object's goal and the planner's options (a TOML scene file)."""

    @staticmethod
    def from_toml(path: _Path) -> Scene:
        """Loads a scene file; relative paths in it resolve against its folder.

        Raises:
            SceneError: unreadable file, TOML syntax, unknown keys, bad values
                (an unknown strategy or cloud frame among them), a robot, arm
                or hand that does not load.
        """
    @staticmethod
    def from_toml_string(text: str, base_dir: _Path | None = None) -> Scene:
        """Parses scene text; relative paths resolve against ``base_dir`` (default ``.``).

        Raises:
            SceneError: as :meth:`from_toml`.
        """
    @staticmethod
    def demo() -> Scene:
        """The embedded demo scene: the two-armed robot at a table, a box-like
        object on it, a goal in the middle (see :func:`demo_cloud`)."""
    @property
    def arms(self) -> list[str]:
        """Names of the arms."""
    @property
    def cloud_frame(self) -> _CloudFrame:
        """Frame of the clouds given to :meth:`Pipeline.plan`: ``"camera"`` or ``"world"``."""
    @property
    def camera_pose(self) -> _F64:
        """``T_world_camera``: the camera's optical frame (z forward, y down) in the world frame, (4, 4)."""
    def home(self, arm: str) -> _F64:
        """The arm's home configuration, (dof,).

        Raises:
            SceneError: no such arm.
        """
    def robot(self, arm: str) -> Robot:
        """The arm as a :class:`Robot` whose collision world holds the scene's
        table and obstacles (the other arms held at their homes): the same as
        :meth:`Robot.from_scene`.

        Raises:
            SceneError: no such arm (the message lists the arms).
        """
    @property
    def urdf(self) -> str:
        """The robot's URDF text (an embedded robot's too), for a simulator (``goalgrasp.sim``).

        Raises:
            SceneError: the URDF file is no longer readable.
        """
    @property
    def urdf_dir(self) -> str | None:
        """The folder a file URDF's relative mesh paths resolve against; None for an embedded robot."""
    @property
    def boxes(self) -> list[BoxInfo]:
        """The table and the obstacles, table first: ``name``, ``center`` (3,),
        ``size`` (3, full sizes, m), ``yaw`` (rad about z)."""
    @property
    def hand(self) -> HandInfo:
        """The hand: ``name``, ``tip_link``, ``fingers``, ``min_aperture`` and
        ``max_aperture`` (m), ``max_grip_force`` (N per finger, None if the file has none)."""
    @property
    def holding(self) -> HoldingInfo:
        """The holding check's options: ``mu``, ``torsional_friction`` (m), ``mass``
        (kg; None: the fit's volume × ``density``), ``density`` (kg/m³), ``min_holding_margin``."""
    @property
    def object_start(self) -> _F64 | None:
        """The object's true start pose ``T_world_object`` if the scene file gives one (``[object] start``), (4, 4)."""

@final
class Pipeline:
    """A scene made ready to plan in: the hand and the collision world of every arm.

    Raises:
        SceneError: an arm's home configuration is in collision.
        PlanningError: a hand whose tool frame an arm lacks.
        KinematicsError: robot collision geometry that does not load.
    """

    def __new__(cls, scene: Scene) -> Self: ...
    def plan(
        self,
        points: npt.ArrayLike,
        *,
        strategy: _Strategy | None = None,
        seed: int | None = None,
        validation: _Validation | None = None,
        object: int | None = None,
        near: npt.ArrayLike | None = None,
        image: tuple[int, int] | None = None,
    ) -> Plan:
        """Runs the whole method on a cloud (N, 3) in the scene's cloud frame:
        fit the object's superquadric, generate grasps, keep those executable at
        the start and at the goal, rank them, plan reach, transport and retreat
        trying grasps in rank order. Of the arms that succeed, those whose grasp's
        m_g at the goal is within 30 % of the best are kept in the running and the
        one whose shoulder is nearest the start and the goal executes.

        Args:
            points: the cloud; NaN points are dropped.
            strategy: ``"mg-goal"``, ``"mg-start"``, ``"mg-mean"``, ``"random"``
                or ``"generated"``; the scene's (default mg-goal) if None.
            seed: seed of every random choice; the scene's if None.
            validation: ``"full"`` (the scene's default: the straight approach,
                lift, lowering and retreat are checked before ranking) or
                ``"paper"`` (the paper's Algorithms 1 and 2 only).
            object: take the object with this id (largest first, as
                ``goalgrasp objects`` lists them) instead of the scene's choice
                (``[object] id`` / ``near``, else the largest).
            near: take the object whose centre is nearest this world point (3,)
                instead of the scene's choice; not with ``object``.
            image: ``(width, height)`` of an organized cloud (its points row by
                row; :func:`read_cloud_info` gives both), so that the quality
                gate knows which objects the image border cuts, as the CLI
                does for organized files.

        Raises:
            FitError: no object could be recovered (or points not (N, 3), or an
                ``image`` whose width × height is not the number of points).
            PlanningError: no grasp of any arm could be planned.
            SceneError: an unknown strategy or validation, both ``object`` and
                ``near``, a ``near`` not of 3 finite numbers.
        """
    def plan_sequence(
        self,
        points: npt.ArrayLike,
        *,
        strategy: _Strategy | None = None,
        seed: int | None = None,
        validation: _Validation | None = None,
        image: tuple[int, int] | None = None,
    ) -> Sequence:
        """Moves the objects of the scene's ``[[tasks]]``, each to its goal, in
        an order chosen so that no placement blocks a later pick or place (as
        ``goalgrasp plan`` on such a scene). Every cluster is fitted; the
        objects not moved are obstacles, an object placed is an obstacle at
        its goal; each task is planned as :meth:`plan` plans one object, from
        home, and ends back at home (a ``return`` phase).

        Raises:
            SceneError: the scene names no tasks, two tasks move one object, a
                task names no object or one the cloud does not hold, a goal
                inside another task's goal or an obstacle, goals on each
                other's objects in a cycle; an unknown strategy or validation.
            FitError: a task's object could not be fitted (or points not
                (N, 3), or a wrong ``image``).
            PlanningError: no order of the tasks plans (each order tried, the
                task that failed and the objects that blocked it).
        """
    def plan_handover(
        self,
        points: npt.ArrayLike,
        *,
        strategy: _Strategy | None = None,
        seed: int | None = None,
        validation: _Validation | None = None,
        object: int | None = None,
        near: npt.ArrayLike | None = None,
        image: tuple[int, int] | None = None,
    ) -> Handover:
        """Hands the object over from one arm to another, whether or not one
        arm could do it alone (``goalgrasp plan`` hands over only where none
        can; scene option ``handover``): the giver picks the object and
        carries it to a handover pose in front of the arms, searched and
        scored by both arms' m_g there; the taker grasps it (its grasp ranked
        by m_g at the goal), the giver opens, backs off and goes home, the
        taker places it. The options are those of :meth:`plan`.

        Raises:
            FitError: as :meth:`plan`.
            PlanningError: no handover found; the message says which arm
                reaches which end and where the search ended.
            SceneError: as :meth:`plan`.
        """
    def grasps(
        self,
        points: npt.ArrayLike,
        *,
        strategy: _Strategy | None = None,
        seed: int | None = None,
        validation: _Validation | None = None,
        object: int | None = None,
        near: npt.ArrayLike | None = None,
        image: tuple[int, int] | None = None,
    ) -> Grasps:
        """The method up to the ranked grasps, without motion planning (what
        ``goalgrasp grasps`` prints; :class:`Grasps` holds what its ``--json``
        holds): fit the object, generate grasps, keep every arm's grasps that
        are executable at the start and at the goal and hold the object, and
        rank them. The options are those of :meth:`plan`; the same options
        give the same object and the grasps in the order the plan tries them.

        Unlike :meth:`plan`, which checks holding only on the grasps it tries
        (a grasp that cannot hold is one of its failures, and keeps its rank),
        every kept grasp here has passed the holding check and ``cannot_hold``
        counts the rest: the ranks agree with :attr:`Plan.grasp_rank` when no
        grasp fails to hold.

        Raises:
            FitError: no object could be recovered (or points not (N, 3)).
            PlanningError: the object at its goal would be inside an obstacle
                or the table; grasp generation failed.
            SceneError: as :meth:`plan`.
        """

@final
class Sequence:
    """The result of :meth:`Pipeline.plan_sequence`: several objects moved, one
    task after the other, each step's plan starting and ending at home."""

    @property
    def order(self) -> list[int]:
        """The order kept: indices into the scene's ``[[tasks]]``."""
    @property
    def choice(self) -> Literal["written", "greedy", "alternative"]:
        """How the order was found."""
    @property
    def reason(self) -> str:
        """Why this order, in one sentence."""
    @property
    def greedy(self) -> list[int]:
        """The greedy order (by grasps left feasible for the later tasks)."""
    @property
    def task_objects(self) -> list[int]:
        """The object id each task moves, by task."""
    @property
    def steps(self) -> list[SequenceStep]:
        """The steps in order, each with its :class:`Plan` (in the world as it
        was then, ending back at home)."""
    @property
    def written(self) -> OrderOutcome:
        """The written order's outcome."""
    @property
    def rejected_orders(self) -> list[OrderOutcome]:
        """The orders tried before the one kept."""
    @property
    def objects(self) -> list[SequenceObject]:
        """Every object of the cloud by id, with the task that moves it and its fit."""
    @property
    def timings(self) -> dict[str, float]:
        """Wall-clock times (ms): ``fit``, ``ordering``, ``planning``, ``total``."""
    @property
    def duration(self) -> float:
        """The steps' motion time, one after the other (s)."""

@type_check_only
class SequenceStep(TypedDict):
    task: int
    start_s: float
    object: int
    feasible_after: int
    plan: Plan

@type_check_only
class OrderOutcome(TypedDict):
    order: list[int]
    planned: bool
    failure: str | None
    failed_task: int | None
    blocked_by: list[int] | None
    reused: list[int]

@type_check_only
class SequenceObject(TypedDict):
    id: int
    task: int | None
    superquadric: Superquadric | None

@final
class Handover:
    """The result of :meth:`Pipeline.plan_handover`: one arm hands the object to another.

    Both arms' trajectories run on one clock from 0 and last :attr:`duration`;
    the arms take turns (a ``wait`` phase while the other moves).
    """

    @property
    def superquadric(self) -> Superquadric:
        """The fitted superquadric (world frame)."""
    @property
    def giver(self) -> str:
        """The arm that picks the object and hands it over."""
    @property
    def taker(self) -> str:
        """The arm that takes it and places it at the goal."""
    @property
    def T_world_object_start(self) -> _F64:
        """The object's frame in the world at the start, (4, 4)."""
    @property
    def T_world_object_handover(self) -> _F64:
        """The object's frame in the world at the handover, where both hands hold it, (4, 4)."""
    @property
    def T_world_object_goal(self) -> _F64:
        """The object's frame in the world at the goal, (4, 4)."""
    @property
    def T_object_tcp_give(self) -> _F64:
        """The giver's grasp: its hand's TCP in the object frame, (4, 4)."""
    @property
    def T_object_tcp_take(self) -> _F64:
        """The taker's grasp: its hand's TCP in the object frame, (4, 4)."""
    @property
    def T_object_tool_give(self) -> _F64:
        """The giver's tool frame (its tip link, what :meth:`Robot.fk` gives) in the object frame, (4, 4)."""
    @property
    def T_object_tool_take(self) -> _F64:
        """The taker's tool frame in the object frame, (4, 4)."""
    @property
    def give_rank(self) -> int:
        """Rank of the giver's grasp by its m_g at the handover (0 = first)."""
    @property
    def take_rank(self) -> int:
        """Rank of the taker's grasp by its m_g at the goal."""
    @property
    def m_g_give(self) -> float:
        """The giver's situated grasp manipulability at the handover."""
    @property
    def m_g_take(self) -> float:
        """The taker's situated grasp manipulability at the goal."""
    @property
    def score(self) -> float:
        """The handover pose's score: the smaller of the two grasps' m_g there."""
    @property
    def first_success(self) -> bool:
        """Whether the first pair of grasps tried planned."""
    @property
    def pairs_tried(self) -> int:
        """Grasp pairs planned."""
    @property
    def duration(self) -> float:
        """How long the whole handover takes (s)."""
    @property
    def planning_time(self) -> float:
        """Time of the search and the planning, the fit excluded (s)."""
    def trajectory(self, arm: str) -> tuple[_F64, _F64, _F64, _F64]:
        """Arm ``arm``'s timed trajectory on the handover's clock: ``(t, q, qd, qdd)``.

        Raises:
            SceneError: ``arm`` is neither the giver nor the taker.
        """
    def gripper(self, arm: str) -> _F64:
        """Arm ``arm``'s gripper opening (m) at the samples of :meth:`trajectory`, (K,)."""
    def joint_names(self, arm: str) -> list[str]:
        """Arm ``arm``'s joint names, base to tip: the columns of :meth:`trajectory`."""
    def phases(self, arm: str) -> list[PhaseInfo]:
        """Arm ``arm``'s phases in order, as :attr:`Plan.phases` gives them, with
        ``wait`` while the other arm moves and ``return`` for the giver's way home."""

@final
class Plan:
    """The result of :meth:`Pipeline.plan`: the object, the grasp and the paths."""

    @property
    def superquadric(self) -> Superquadric:
        """The fitted superquadric (world frame)."""
    @property
    def residual(self) -> float:
        """RMS radial distance (m) of the fit."""
    @property
    def object_start(self) -> _F64:
        """``T_world_object`` at the start: the object's frame (the superquadric's pose) in the world, (4, 4)."""
    @property
    def object_goal(self) -> _F64:
        """``T_world_object`` at the goal, (4, 4)."""
    @property
    def T_world_object_start(self) -> _F64:
        """:attr:`object_start` by its frames, (4, 4)."""
    @property
    def T_world_object_goal(self) -> _F64:
        """:attr:`object_goal` by its frames, (4, 4)."""
    @property
    def object(self) -> ObjectInfo:
        """Which object of the cloud was planned for and what else was seen
        (the ``object`` block of ``plan --json``)."""
    @property
    def arm(self) -> str:
        """The arm that executes the plan."""
    @property
    def grasp_rank(self) -> int:
        """Rank of the planned grasp among the arm's ranked grasps (0 = first)."""
    @property
    def grasp_pose(self) -> _F64:
        """The grasp, ``T_object_tcp``: the hand's TCP in the object frame, (4, 4)."""
    @property
    def T_object_tcp(self) -> _F64:
        """:attr:`grasp_pose` by its frames, (4, 4)."""
    @property
    def T_object_tool(self) -> _F64:
        """The arm's tool frame (tip link) in the object frame, (4, 4); the same
        at the start and the goal (the grasp is rigid):
        ``tool_start = object_start @ T_object_tool``."""
    @property
    def tool_start(self) -> _F64:
        """``T_world_tool`` grasping the object at the start: the arm's tool
        frame (its tip link, what IK solves for) in the world frame, which is
        the arm's base frame, so ``scene.robot(arm).fk(reach[-1])`` is it, (4, 4)."""
    @property
    def tool_goal(self) -> _F64:
        """``T_world_tool`` with the object at the goal, (4, 4)."""
    @property
    def T_world_tool_start(self) -> _F64:
        """:attr:`tool_start` by its frames, (4, 4)."""
    @property
    def T_world_tool_goal(self) -> _F64:
        """:attr:`tool_goal` by its frames, (4, 4)."""
    @property
    def m_g_goal(self) -> float:
        """Situated grasp manipulability of the grasp at the goal."""
    @property
    def m_g_start(self) -> float:
        """Situated grasp manipulability of the grasp at the start."""
    @property
    def width(self) -> float:
        """Gripper opening at contact (m)."""
    @property
    def holding_margin(self) -> float | None:
        """The grasp's holding margin: how far the load (weight and the acceleration
        envelope) may grow in its worst direction before the object slips; None
        if the holding check did not run."""
    @property
    def grip_force(self) -> float | None:
        """Normal force per finger (N) the grasp needs to hold the object's weight;
        None if the check did not run or no force holds it."""
    @property
    def reach(self) -> _F64:
        """Home → pre-grasp → grasp, (K, dof)."""
    @property
    def transport(self) -> _F64:
        """Grasp → lift → above the goal → goal, (L, dof)."""
    @property
    def retreat(self) -> _F64:
        """Goal → back along the tool's −z with the hand open, (R, dof)."""
    @property
    def opening(self) -> float:
        """The fingers' opening on the reach and the retreat (m); they close
        to :attr:`width` on the object for the transport."""
    @property
    def validation(self) -> _Validation:
        """The checks the grasps passed."""
    def trajectory(self) -> tuple[_F64, _F64, _F64, _F64]:
        """The whole pick-and-place timed: ``(t, q, qd, qdd)``.

        ``t`` (K,) in seconds from the start, at most 10 ms apart; ``q``,
        ``qd``, ``qdd`` (K, dof) in rad, rad/s, rad/s², at rest at both ends and
        at every phase boundary (see :attr:`phases`).
        """
    def gripper(self) -> _F64:
        """The gripper's commanded opening (m) at the samples of :meth:`trajectory`, (K,)."""
    @property
    def joint_names(self) -> list[str]:
        """The arm's joint names, base to tip: the columns of :meth:`trajectory`."""
    @property
    def duration(self) -> float:
        """How long the timed motion takes (s)."""
    @property
    def phases(self) -> list[PhaseInfo]:
        """The timed phases in order (reach, approach, close, lift, transport, lower, open, retreat; a step of a sequence then return).

        Each a dict: ``phase``, ``start_s``, ``duration_s``, ``joint_path_rad``,
        ``joint_straight_rad``, ``tcp_path_m``, ``tcp_straight_m``,
        ``line_error_m`` (straight moves only, else None), ``gripper_m``.
        """
    @property
    def carry_clearance(self) -> float:
        """The clearance (m) the carried object kept on the transport (0 where it could not be kept)."""
    @property
    def carried_holding(self) -> CarriedHolding | None:
        """The grasp's holding along the timed motion: its margin against every carried sample's load,
        the grip force the most demanding needs, the object's peak acceleration, and how many times the
        lift, transport and lowering were slowed so that it holds (1.0: not slowed). None where the
        holding check did not run."""
    @property
    def steps(self) -> int:
        """Path steps of both phases (the paper's measure)."""
    @property
    def length(self) -> float:
        """Joint-space length of both phases (rad)."""
    @property
    def candidates(self) -> int:
        """Grasp candidates generated for the arm."""
    @property
    def kept(self) -> int:
        """Grasps kept (executable at the start and the goal) for the arm."""
    @property
    def rejected(self) -> dict[str, int]:
        """Candidates rejected, by the first check they failed: ``aperture``
        (the hand does not close on the object: the sum of ``too_wide``,
        ``too_narrow``, ``no_contact``, ``slip``, ``palm`` and ``seen_surface`` (the
        open fingers would pass through points the camera saw on the object),
        which follow), then
        ``hand_collision_goal``, ``hand_collision_start``, ``no_ik_goal``,
        ``no_ik_start``, and the straight moves of the full validation:
        ``no_approach_start``, ``no_lift_start``, ``no_lowering_goal``,
        ``no_retreat_goal``, and last the holding check, ``cannot_hold`` (the contact
        forces do not hold the object with the scene's ``min_holding_margin``). A plan
        checks holding on the grasps it tries, in rank order, so here ``cannot_hold``
        is 0 and those grasps are among the arm's failures (``cannot hold: …``);
        the CLI's ``goalgrasp grasps`` listing and :meth:`Pipeline.grasps` count
        every one. The keys after ``aperture`` are :func:`rejection_reasons`,
        those ``aperture`` sums :func:`aperture_reasons`, both read from the
        Rust side."""
    @property
    def rejected_detail(self) -> RejectedDetail:
        """What the counts do not say, for the kept arm: ``obstacles_hit``
        (obstacle name → candidates whose closed hand hit it, goal and start
        together; clutter as ``object3``) and ``narrowest_too_wide_m`` (the
        narrowest closing too wide for the hand, m, or None)."""
    @property
    def timings(self) -> dict[str, float]:
        """Wall-clock times (ms): ``fit``, ``grasps``, ``planning``, ``total``."""
    @property
    def cloud(self) -> _F64:
        """The cloud's finite points in the world frame, (N, 3)."""
    @property
    def arms(self) -> list[ArmOutcome]:
        """Every arm's outcome: ``arm``, ``kept``, ``success_rank`` (or None),
        ``m_g_goal``, ``m_g_start``, ``shoulder_distance``, ``outranked_by``
        (the arm whose plan no plan of this one could beat, so this one's grasps
        were not planned, or None), ``detour``, ``detours``, ``failures``, and the arm's ``rejected`` and
        ``rejected_detail`` (as :attr:`rejected`, :attr:`rejected_detail`)."""

@final
class Grasps:
    """The result of :meth:`Pipeline.grasps`: the fitted object and every arm's
    ranked grasps and rejections (what ``goalgrasp grasps --json`` prints)."""

    @property
    def superquadric(self) -> Superquadric:
        """The fitted superquadric (world frame)."""
    @property
    def residual(self) -> float:
        """RMS radial distance (m) of the fit."""
    @property
    def points_used(self) -> int:
        """Number of points the fit used."""
    @property
    def object_start(self) -> _F64:
        """``T_world_object`` at the start (the superquadric's pose), (4, 4)."""
    @property
    def object_goal(self) -> _F64:
        """``T_world_object`` at the goal, (4, 4)."""
    @property
    def T_world_object_start(self) -> _F64:
        """:attr:`object_start` by its frames, (4, 4)."""
    @property
    def T_world_object_goal(self) -> _F64:
        """:attr:`object_goal` by its frames, (4, 4)."""
    @property
    def candidates(self) -> int:
        """Grasp candidates generated on the object (the same for every arm)."""
    @property
    def object(self) -> ObjectInfo:
        """Which object of the cloud was taken and what else was seen."""
    @property
    def arms(self) -> list[ArmGrasps]:
        """Every arm's grasps, in the scene's order of the arms."""
    def arm(self, name: str) -> ArmGrasps:
        """The grasps of the arm named ``name``.

        Raises:
            SceneError: no arm of that name (the message lists the arms).
        """
    @property
    def strategy(self) -> _Strategy:
        """The ranking the grasps are in."""
    @property
    def seed(self) -> int:
        """The seed of the IK sampler and of the random ranking."""
    @property
    def validation(self) -> _Validation:
        """The checks the grasps passed."""
    @property
    def timings(self) -> dict[str, float]:
        """Wall-clock times (ms): ``fit``, ``grasps``, ``total``."""
    @property
    def cloud(self) -> _F64:
        """The cloud's finite points in the world frame, (N, 3)."""

@final
class ArmGrasps:
    """One arm's ranked grasps and rejections (:attr:`Grasps.arms`)."""

    @property
    def arm(self) -> str:
        """The arm's name."""
    @property
    def candidates(self) -> int:
        """Grasp candidates generated on the object."""
    @property
    def kept(self) -> int:
        """Grasps kept (executable at the start and at the goal, holding the object)."""
    @property
    def grasps(self) -> list[Grasp]:
        """The kept grasps in rank order (rank 0 first)."""
    @property
    def rejected(self) -> dict[str, int]:
        """Candidates rejected, by the first check they failed, as ``grasps
        --json`` gives them: ``aperture`` (the hand does not close on the
        object: the sum of :func:`aperture_reasons`), then every one of
        :func:`rejection_reasons` (``cannot_hold`` among them: every grasp
        that passed the other checks was checked)."""
    @property
    def rejected_detail(self) -> RejectedDetail:
        """What the counts do not say: ``obstacles_hit`` (obstacle name →
        candidates whose closed hand hit it, goal and start together; clutter
        as ``object3``) and ``narrowest_too_wide_m`` (the narrowest closing
        too wide for the hand, m, or None)."""
    def __len__(self) -> int:
        """:attr:`kept`."""

@final
class Grasp:
    """One ranked grasp of one arm (:attr:`ArmGrasps.grasps`).

    Poses are ``T_a_b``, 4x4 (see the module's frames): ``world`` the scene's
    frame, ``tool`` the arm's tip link (what IK solves for), ``tcp`` the hand's
    tool centre point, ``object`` the superquadric's frame. The grasp is rigid:
    ``T_world_tool_start = object_start @ T_object_tool`` and
    ``T_world_tool_goal = object_goal @ T_object_tool``.
    """

    @property
    def arm(self) -> str:
        """The arm's name."""
    @property
    def rank(self) -> int:
        """The rank among the arm's kept grasps (0 = first, tried first)."""
    @property
    def index(self) -> int:
        """The candidate's index among the generated candidates."""
    @property
    def tilt(self) -> float:
        """The candidate's tilt about its approach (rad)."""
    @property
    def T_object_tcp(self) -> _F64:
        """The hand's TCP in the object frame, (4, 4) (``pose`` in ``grasps --json``)."""
    @property
    def T_object_tool(self) -> _F64:
        """The arm's tool frame in the object frame, (4, 4)."""
    @property
    def T_world_tool_start(self) -> _F64:
        """The tool in the world with the object at the start: the pose IK solves for, (4, 4)."""
    @property
    def T_world_tool_goal(self) -> _F64:
        """The tool in the world with the object at the goal, (4, 4)."""
    @property
    def m_g_start(self) -> float:
        """Situated grasp manipulability at the start (``mg_start``)."""
    @property
    def m_g_goal(self) -> float:
        """Situated grasp manipulability at the goal (``mg_goal``)."""
    @property
    def solutions_start(self) -> int:
        """Collision-free IK solutions found at the start."""
    @property
    def solutions_goal(self) -> int:
        """Collision-free IK solutions found at the goal."""
    @property
    def ik_start(self) -> _F64:
        """The IK solutions at the start, (solutions_start, dof); ``m_g_start``
        is the mean manipulability over them."""
    @property
    def ik_goal(self) -> _F64:
        """The IK solutions at the goal, (solutions_goal, dof): the planner's
        goal-tree roots; ``m_g_goal`` is the mean manipulability over them."""
    @property
    def width(self) -> float:
        """The fingers' opening at contact (m)."""
    @property
    def approach_start(self) -> _F64:
        """The approach axis at the start: the tool's z axis in the world, (3,)."""
    @property
    def approach_goal(self) -> _F64:
        """The approach axis at the goal: the tool's z axis in the world, (3,)."""
    @property
    def holding_margin(self) -> float | None:
        """How far the load (weight and acceleration envelope) may grow in its
        worst direction before the object slips; None if the check did not run."""
    @property
    def grip_force(self) -> float | None:
        """Normal force per finger (N) needed to hold the object's weight
        (``grip_force_n``); None if the check did not run or no force holds it."""

@type_check_only
class ConcernInfo(TypedDict):
    measure: str
    message: str

@type_check_only
class TableInfo(TypedDict):
    name: str
    center: list[float]
    size: list[float]
    yaw: float
    top: float

@type_check_only
class ObjectInfo(TypedDict):
    id: int
    near_distance_m: float | None
    objects_found: int
    warnings: list[ConcernInfo]
    refusals: list[ConcernInfo]
    clutter_ids: list[int]
    table: TableInfo | None
    beyond_range: list[int]

@type_check_only
class RejectedDetail(TypedDict):
    obstacles_hit: dict[str, int]
    narrowest_too_wide_m: float | None

@type_check_only
class BoxInfo(TypedDict):
    name: str
    center: list[float]
    size: list[float]
    yaw: float

@type_check_only
class HandInfo(TypedDict):
    name: str
    tip_link: str
    fingers: int
    min_aperture: float
    max_aperture: float
    max_grip_force: float | None

@type_check_only
class HoldingInfo(TypedDict):
    mu: float
    torsional_friction: float
    mass: float | None
    density: float
    min_holding_margin: float

@type_check_only
class ArmOutcome(TypedDict):
    arm: str
    kept: int
    success_rank: int | None
    m_g_goal: float | None
    m_g_start: float | None
    shoulder_distance: float
    outranked_by: str | None
    detour: float | None
    detours: list[tuple[int, float]]
    failures: list[str]
    rejected: dict[str, int]
    rejected_detail: RejectedDetail

@type_check_only
class PhaseInfo(TypedDict):
    phase: Literal["reach", "approach", "close", "lift", "transport", "lower", "open", "retreat", "wait", "return"]
    start_s: float
    duration_s: float
    joint_path_rad: float
    joint_straight_rad: float
    tcp_path_m: float
    tcp_straight_m: float
    line_error_m: float | None
    gripper_m: list[float]

@type_check_only
class CarriedHolding(TypedDict):
    margin: float
    grip_force_n: float | None
    peak_acceleration_mps2: float
    slowed_by: float
    loads_solved: int

@type_check_only
class CloudInfo(TypedDict):
    points: int
    finite: int
    width: int
    height: int
    frame_id: str | None
    stamp_ns: int | None
    source: str
    viewpoint: _F64 | None

def read_cloud(path: _Path, topic: str | None = None) -> _F64:
    """Reads a point cloud as an (N, 3) float64 array.

    PLY (ascii, binary LE/BE), PCD (ascii, binary, binary_compressed), NPY
    ((N, 3) or (H, W, 3) f4/f8) and MCAP (ROS 2 ``sensor_msgs/msg/PointCloud2``,
    ``foxglove.PointCloud``). The format is chosen by extension, else by the
    first bytes. Organized clouds come row by row; NaN points are kept as in
    the file.

    Args:
        path: the file.
        topic: MCAP topic; the first point-cloud topic if None.

    Raises:
        CloudError: missing or unreadable file, unknown or malformed format,
            MCAP without that topic.
    """

def read_cloud_info(path: _Path, topic: str | None = None) -> CloudInfo:
    """Reads a point cloud's metadata: ``points`` (count, NaN included),
    ``finite``, ``width``, ``height`` (1 if unorganized), ``frame_id``,
    ``stamp_ns``, ``source`` (e.g. ``"pcd binary_compressed"``) and
    ``viewpoint`` (sensor pose (4, 4) if the file gives one, else None).

    Raises:
        CloudError: as :func:`read_cloud`.
    """

def embedded_robots() -> list[str]:
    """The robots compiled into the library, as a scene's ``urdf`` and
    ``srdf`` (and every CLI flag that takes a URDF) name them:
    ``embedded:panda_arm``, ``embedded:bimanual``, ... (``goalgrasp::assets::URDFS``)."""

def embedded_hands() -> list[str]:
    """The hands compiled into the library, as a scene's ``hand`` names them:
    ``embedded:franka_hand``, ``embedded:schunk_sdh``, ... (``goalgrasp::assets::HANDS``)."""

def rejection_reasons() -> list[str]:
    """Every reason a grasp candidate is rejected for, by the key the reports
    use, in the order the checks run (``grasp_gen::Reason::ALL``): the keys of
    :attr:`Plan.rejected` and :attr:`ArmGrasps.rejected` after ``aperture``."""

def aperture_reasons() -> list[str]:
    """The reasons that the hand does not close on the object (no arm
    involved), whose counts ``aperture`` sums; the first of :func:`rejection_reasons`."""

def demo_cloud() -> _F64:
    """The embedded demo recording (camera frame), (N, 3): the demo scene
    (:meth:`Scene.demo`) seen by a virtual depth camera."""

def _force_panic(detached: bool = False) -> None:
    """Panics in Rust on purpose (tests of the panic guard); raises GoalgraspError."""
