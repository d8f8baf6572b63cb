"""What a run looks like: the geometry of the robot's markers, shared by RViz and animations.

Pure numpy (no rclpy, no plotting). :func:`scene` turns one sample of the graph (joint angles
or platform pose, estimated wrench, classification, planner phase, desired pose, reaction
target, contact partner) into a fixed list of :class:`Shape` s. The visualizer node makes
``visualization_msgs/Marker`` s of them (:mod:`prr_viz.visualizer_node`), ``prr_bag animate``
draws them with matplotlib (:mod:`prr_bag.animate`), so both show the same picture.

Geometry comes from ``prr_model`` (kinematics built from ``robot.yaml``) and the scenario's
partner (``prr_sim.contact``). Every point is in ``FRAME_WORLD`` (REP 103: x, y in the robot
plane, z up), in m; the robot lies in z = 0. The estimated wrench ``F^_ext = (f_x [N],
f_y [N], m_z [N m])`` is in ``FRAME_PLATFORM_ALIGNED`` (world axes, moment about the platform
centre), so its line of action is placed at the platform centre of the same sample.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from prr_model import line_of_action as loa
from prr_model.kinematics import Configuration, Kinematics, WorkspaceError
from prr_msgs_py.names import (
    FRAME_WORLD,
    JOINT_NAMES,
    MODE_NORMAL,
    MODE_REDUCED,
    MODE_ZERO_G,
)
from prr_sim.contact import ClampObject, Obstacle, clamp_center

FRAME = FRAME_WORLD
"""The frame of every shape."""

IDLE_PHASES = ("", "released", "resumed")
"""Planner phases (its latest event kind, ``""`` before any) in which no reaction runs."""

RETARGETS = ("opening_added", "escalation", "hold_moved", "line_refined")
"""Planner events that give the running reaction a new target (when they carry one)."""

MODE_NAMES = {MODE_NORMAL: "normal", MODE_REDUCED: "reduced stiffness", MODE_ZERO_G: "zero-g"}

Color = tuple[float, float, float, float]

LINK1_COLOR: Color = (0.12, 0.31, 0.61, 1.0)
LINK2_COLOR: Color = (0.90, 0.60, 0.10, 1.0)
JOINT_COLOR: Color = (0.1, 0.1, 0.1, 1.0)
PLATFORM_COLOR: Color = (0.47, 0.47, 0.47, 0.9)
DISC_COLOR: Color = (0.73, 0.73, 0.73, 0.5)
CLAMPED_COLOR: Color = (0.85, 0.05, 0.05, 1.0)
PARTNER_COLOR: Color = (0.84, 0.40, 0.40, 0.8)
LOA_COLOR: Color = (0.55, 0.0, 0.75, 1.0)
FORCE_COLOR: Color = (0.85, 0.0, 0.55, 1.0)
GHOST_COLOR: Color = (0.3, 0.3, 0.3, 0.35)
TARGET_COLOR: Color = (0.0, 0.6, 0.2, 0.8)
TEXT_COLOR: Color = (0.0, 0.0, 0.0, 1.0)

KINDS = ("lines", "points", "triangles", "arrow", "strip", "cylinder", "text")
"""``lines``: segment pairs (2n points); ``points``: spheres; ``triangles``: vertex triples;
``arrow``: tail then head; ``strip``: a polyline; ``cylinder``: centres of its bottom and top,
``size`` its diameter; ``text``: one anchor point."""


@dataclasses.dataclass(frozen=True)
class Style:
    """Display sizes (m, and m/N for the force arrow) that are no property of the robot."""

    force_scale: float = 0.005  # m of arrow per N
    min_force: float = 3.0  # N: below, no line of action, arrow or clamp highlight
    loa_half_length: float = 0.6  # m of line of action drawn on each side of r_mP,LoA
    joint_diameter: float = 0.03  # m
    partner_height: float = 0.08  # m, cylinders are drawn from z = 0 up
    disc_height: float = 0.01  # m, the platform's contact disc
    text_height: float = 0.04  # m
    text_offset: float = 0.25  # m above the platform centre, along world +z


@dataclasses.dataclass(frozen=True)
class Shape:
    """One marker: ``points`` (n, 3) in ``FRAME`` (m), a colour (RGBA in [0, 1]) and a size.

    ``size`` is the line width or sphere diameter (m); for an arrow its shaft diameter, for
    a cylinder its diameter, for text its height. ``visible`` False: nothing to show now
    (the marker is deleted), the namespace stays so that ids never change.
    """

    ns: str
    kind: str
    points: np.ndarray
    color: Color
    size: float
    text: str = ""
    visible: bool = True


NAMESPACES = (
    "link1",
    "link2",
    "base_joints",
    "elbows",
    "coupling_joints",
    "platform_disc",
    "platform",
    "clamped_chain",
    "partner",
    "line_of_action",
    "force",
    "desired_pose",
    "reaction_target",
    "status",
)
"""Every scene has one shape per namespace, in this order (the marker id is the index)."""


@dataclasses.dataclass(frozen=True)
class Classification:
    """The classifier's output: ``chain`` 0-based, probabilities in [0, 1]."""

    clamping: bool
    p_clamping: float
    chain: int
    p_chain: tuple[float, float, float]


def split_joints(q) -> tuple[np.ndarray, np.ndarray]:
    """Active and elbow angles (3,) each (rad) from joint positions in ``JOINT_NAMES`` order."""
    q = np.asarray(q, dtype=float)
    if q.shape != (len(JOINT_NAMES),):
        raise ValueError(f"joint positions must be {len(JOINT_NAMES)} numbers, got {q.shape}")
    return q[:3], q[3:]


def robot_from_joints(kin: Kinematics, q) -> Configuration:
    """The configuration of measured joint positions ``q`` (6,), rad, ``JOINT_NAMES`` order.

    The platform pose is the direct kinematics of the active angles started from the
    elbows; where it fails (a joint state far off the working mode) the chains' serial
    fit is drawn instead, so a bad sample still shows what the encoders say.
    """
    qa, qp = split_joints(q)
    try:
        x = kin.forward(qa, qp)
    except WorkspaceError:
        x = kin.pose_from_chains(qa, qp)
    return kin.configuration(x, qa, qp)


def robot_from_pose(kin: Kinematics, x) -> Configuration:
    """The configuration of platform pose ``x`` = (x [m], y [m], x_r [rad]), world frame."""
    return kin.inverse(np.asarray(x, dtype=float), check=False)


def line_of_action(F) -> tuple[np.ndarray, np.ndarray] | None:
    """``(r_mP,LoA, n_f)`` (2,) each of ``F^_ext`` (paper eq. 13-14), or None without force.

    ``r_mP,LoA = m_z (f_y, -f_x) / |f|^2`` is the point of the line nearest the platform
    centre, relative to it (m); ``n_f = f / |f|``.
    """
    n = loa.direction(F)
    if not n.any():
        return None
    return loa.lever(F), n


def _xyz(p2: np.ndarray, z: float = 0.0) -> np.ndarray:
    p2 = np.atleast_2d(np.asarray(p2, dtype=float))
    return np.column_stack([p2, np.full(len(p2), z)])


def _segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(2n, 3) points a_0, b_0, a_1, b_1, ... for LINE_LIST."""
    return _xyz(np.stack([a, b], axis=1).reshape(-1, 2))


def _outline(cfg: Configuration) -> np.ndarray:
    """All links and the platform triangle of ``cfg`` as segments (for ghosts)."""
    tri_a, tri_b = cfg.C, np.roll(cfg.C, -1, axis=0)
    return _segments(np.concatenate([cfg.A, cfg.B, tri_a]), np.concatenate([cfg.B, cfg.C, tri_b]))


def _hidden(ns: str, kind: str) -> Shape:
    return Shape(ns, kind, np.zeros((0, 3)), (0.0, 0.0, 0.0, 0.0), 0.0, visible=False)


def partner_shape(kin: Kinematics, cfg: Configuration, partner, style: Style) -> Shape:
    """The contact partner as a cylinder: an obstacle where it stands, a clamped object on
    link 1 of its chain (it moves with the link, as in the plant)."""
    if isinstance(partner, Obstacle):
        centre, radius = np.asarray(partner.center, dtype=float), partner.radius
    elif isinstance(partner, ClampObject):
        i = partner.chain
        phi1 = float(kin.psi[i] + cfg.qa[i])
        centre, _ = clamp_center(
            partner, cfg.A[i], cfg.B[i], phi1, kin.params.link_radius, kin.sign
        )
        radius = partner.radius
    else:
        return _hidden("partner", "cylinder")
    ends = np.vstack([_xyz(centre), _xyz(centre, style.partner_height)])
    return Shape("partner", "cylinder", ends, PARTNER_COLOR, 2.0 * radius)


def status_text(phase: str, mode: int | None, classification: Classification | None, F=None) -> str:
    """One line for people: planner phase, controller mode, classification, |f^| (N)."""
    parts = [f"planner: {phase or 'task'}"]
    if mode is not None:
        parts.append(f"mode: {MODE_NAMES.get(int(mode), str(mode))}")
    if classification is not None:
        c = classification
        parts.append(
            f"clamping chain {c.chain + 1} (p {c.p_clamping:.2f}, chain p {c.p_chain[c.chain]:.2f})"
            if c.clamping
            else f"collision (p {1.0 - c.p_clamping:.2f})"
        )
    if F is not None:
        parts.append(f"|f^| {math.hypot(float(F[0]), float(F[1])):.1f} N")
    return " | ".join(parts)


def scene(
    kin: Kinematics,
    cfg: Configuration,
    F=None,
    classification: Classification | None = None,
    phase: str = "",
    mode: int | None = None,
    desired=None,
    target=None,
    partner: Obstacle | ClampObject | None = None,
    style: Style = Style(),
) -> list[Shape]:
    """The shapes of one sample, one per :data:`NAMESPACES` entry, in that order.

    ``cfg``: the robot (:func:`robot_from_joints` or :func:`robot_from_pose`). ``F``:
    ``F^_ext`` (3,) in ``FRAME_PLATFORM_ALIGNED``. ``classification``: a clamping chain is
    highlighted while ``|f^| >= style.min_force`` or a reaction runs (``phase`` not in
    :data:`IDLE_PHASES`). ``phase``: the planner's latest event (``""``: the task).
    ``mode``: one of ``CONTROLLER_MODES``. ``desired``, ``target``: platform poses (world, m,
    m, rad) drawn as ghosts of the whole robot and of the platform.
    """
    p = kin.params
    width = 2.0 * p.link_radius
    shapes = {
        "link1": Shape("link1", "lines", _segments(cfg.A, cfg.B), LINK1_COLOR, width),
        "link2": Shape("link2", "lines", _segments(cfg.B, cfg.C), LINK2_COLOR, 0.8 * width),
        "base_joints": Shape(
            "base_joints", "points", _xyz(cfg.A), JOINT_COLOR, 2.0 * style.joint_diameter
        ),
        "elbows": Shape("elbows", "points", _xyz(cfg.B), JOINT_COLOR, style.joint_diameter),
        "coupling_joints": Shape(
            "coupling_joints", "points", _xyz(cfg.C), JOINT_COLOR, style.joint_diameter
        ),
        "platform_disc": Shape(
            "platform_disc",
            "cylinder",
            np.vstack([_xyz(cfg.x[:2]), _xyz(cfg.x[:2], style.disc_height)]),
            DISC_COLOR,
            2.0 * p.platform_contact_radius,
        ),
        "platform": Shape("platform", "triangles", _xyz(cfg.C), PLATFORM_COLOR, 0.0),
        "partner": partner_shape(kin, cfg, partner, style),
    }
    loa = None if F is None else line_of_action(F)
    strong = loa is not None and math.hypot(float(F[0]), float(F[1])) >= style.min_force
    if strong:
        r, n = loa
        origin = cfg.x[:2] + r
        ends = np.stack([origin - style.loa_half_length * n, origin + style.loa_half_length * n])
        shapes["line_of_action"] = Shape("line_of_action", "strip", _xyz(ends), LOA_COLOR, 0.006)
        head = origin + style.force_scale * np.asarray(F[:2], dtype=float)
        shapes["force"] = Shape(
            "force", "arrow", _xyz(np.stack([origin, head])), FORCE_COLOR, 0.012
        )
    reacting = phase not in IDLE_PHASES
    if (strong or reacting) and classification is not None and classification.clamping:
        i = classification.chain
        shapes["clamped_chain"] = Shape(
            "clamped_chain",
            "strip",
            _xyz(np.stack([cfg.A[i], cfg.B[i], cfg.C[i]]), 0.001),
            CLAMPED_COLOR,
            1.2 * width,
        )
    if desired is not None:
        ghost = robot_from_pose(kin, desired)
        shapes["desired_pose"] = Shape(
            "desired_pose", "lines", _outline(ghost), GHOST_COLOR, 0.5 * width
        )
    if target is not None:
        t = np.asarray(target, dtype=float)
        c = kin.coupling_points(t)
        shapes["reaction_target"] = Shape(
            "reaction_target", "lines", _segments(c, np.roll(c, -1, axis=0)), TARGET_COLOR, 0.006
        )
    anchor = _xyz(cfg.x[:2], style.text_offset)
    shapes["status"] = Shape(
        "status",
        "text",
        anchor,
        TEXT_COLOR,
        style.text_height,
        text=status_text(phase, mode, classification, F),
    )
    kinds = {
        "clamped_chain": "strip",
        "line_of_action": "strip",
        "force": "arrow",
        "desired_pose": "lines",
        "reaction_target": "lines",
    }
    return [shapes.get(ns) or _hidden(ns, kinds[ns]) for ns in NAMESPACES]


def shapes_by_ns(shapes: list[Shape]) -> dict[str, Shape]:
    """``{ns: shape}`` of a scene."""
    return {s.ns: s for s in shapes}
