"""Contact partners of the simulated plant: springs with a stiffness in N/m.

MuJoCo's soft contacts are impedances scaled by the effective mass, not a spring of a
given stiffness, so the partners are modelled here as linear spring-dampers on the
planar geometry (platform disc, link capsules) and applied to MuJoCo as external forces.
That gives the ISO/TS 15066 body-model stiffness exactly and a force-torque sensor reading
that is the contact force itself. Force never pulls (clipped at 0). World frame, SI.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from prr_fts.iso import ISO_BODY_REGIONS
from prr_model.kinematics import cross2, perp, unit

LINK_BODIES = tuple(f"chain{i + 1}_link{j}" for i in range(3) for j in (1, 2))
ROBOT_BODIES = ("platform", *LINK_BODIES)


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A fixed vertical cylinder (e.g. a person's arm) on a force-torque sensor.

    ``center`` (m, world) is also the sensor origin; ``bodies`` lists the robot bodies it
    can touch (``platform``, ``chainI_linkJ``).
    """

    center: tuple[float, float]
    radius: float = 0.04
    stiffness: float = ISO_BODY_REGIONS["lower_arm"]["stiffness"]
    damping: float = 20.0
    bodies: tuple[str, ...] = ROBOT_BODIES
    body_region: str = "lower_arm"

    def __post_init__(self):
        _check_partner(self.radius, self.stiffness, self.damping, self.body_region)
        for b in self.bodies:
            if b not in ROBOT_BODIES:
                raise ValueError(f"obstacle: unknown body {b!r}, expected one of {ROBOT_BODIES}")


@dataclasses.dataclass(frozen=True)
class ClampObject:
    """An object resting on link 1 of ``chain`` (0-based), squeezed when link 2 closes.

    Its centre sits ``distance_from_elbow`` (m) from the elbow along link 1, on the inner
    side of the elbow angle, touching link 1's surface. The sensor reads the force link 2
    exerts on it.
    """

    chain: int
    distance_from_elbow: float = 0.12
    radius: float = 0.03
    stiffness: float = ISO_BODY_REGIONS["hand"]["stiffness"]
    damping: float = 20.0
    body_region: str = "hand"

    def __post_init__(self):
        if self.chain not in (0, 1, 2):
            raise ValueError(f"clamp: chain must be 0, 1 or 2, got {self.chain}")
        if self.distance_from_elbow <= 0:
            raise ValueError("clamp: distance_from_elbow must be positive")
        _check_partner(self.radius, self.stiffness, self.damping, self.body_region)


def _check_partner(radius, stiffness, damping, region):
    if not radius > 0:
        raise ValueError(f"contact partner radius must be positive, got {radius}")
    if not stiffness > 0:
        raise ValueError(f"contact stiffness must be positive (N/m), got {stiffness}")
    if not damping >= 0:
        raise ValueError(f"contact damping must be >= 0 (N s/m), got {damping}")
    if region not in ISO_BODY_REGIONS:
        raise ValueError(f"unknown ISO/TS 15066 body region {region!r}")


@dataclasses.dataclass
class ContactForce:
    """One contact: force on the robot body ``body`` at world point ``point``."""

    body: str
    point: np.ndarray  # (2,) m
    force: np.ndarray  # (2,) N, on the robot body
    penetration: float  # m


@dataclasses.dataclass
class SensorReading:
    """Wrench on the contact partner's force-torque sensor (world axes, sensor origin)."""

    force: np.ndarray  # (2,) N
    torque: float  # N m about z at the sensor origin
    contacts: list[ContactForce]

    @property
    def magnitude(self) -> float:
        """Contact force f_C (N): the largest single contact force."""
        return max((float(np.linalg.norm(c.force)) for c in self.contacts), default=0.0)


class RobotGeometry:
    """Planar positions of the robot bodies, from the plant's world positions."""

    def __init__(self, link_radius: float, platform_radius: float):
        self.link_radius = link_radius
        self.platform_radius = platform_radius


def _closest_on_segment(p, a, b):
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return a + t * ab


def spring_force(k: float, c: float, depth: float, depth_rate: float) -> float:
    """Normal force (N) of a spring-damper, never pulling."""
    return max(0.0, k * depth + c * depth_rate)


BROAD_PHASE_MARGIN = 1e-6
"""m: a body farther than contact distance plus this from a partner is certainly not touching
it (rounding differs from the exact test by ~1e-15 m)."""


def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    abx, aby = bx - ax, by - ay
    t = ((px - ax) * abx + (py - ay) * aby) / (abx * abx + aby * aby)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(ax + t * abx - px, ay + t * aby - py)


def obstacle_near(obs: Obstacle, segments: dict, platform_center, geom: RobotGeometry) -> bool:
    """False only if no body of ``obs.bodies`` can touch ``obs`` (a cheap broad phase).

    Python floats instead of numpy; conservative by :data:`BROAD_PHASE_MARGIN`, so that
    :func:`obstacle_contacts` finds nothing whenever this is False. ``segments`` maps link
    body names to ``(ax, ay, bx, by)`` world end points (m).
    """
    cx, cy = float(obs.center[0]), float(obs.center[1])
    for body in obs.bodies:
        if body == "platform":
            dist = math.hypot(float(platform_center[0]) - cx, float(platform_center[1]) - cy)
            reach = obs.radius + geom.platform_radius
        else:
            dist = _segment_distance(cx, cy, *segments[body])
            reach = obs.radius + geom.link_radius
        if dist < reach + BROAD_PHASE_MARGIN:
            return True
    return False


def obstacle_contacts(obs: Obstacle, segments: dict, platform_center, geom: RobotGeometry, vel):
    """Contacts of ``obs`` with the robot.

    ``segments`` maps link body names to (start, end) world points, ``vel(body, point)``
    returns the planar velocity of a body point.
    """
    c = np.asarray(obs.center, dtype=float)
    out = []
    for body in obs.bodies:
        if body == "platform":
            closest, r_body = np.asarray(platform_center, dtype=float), geom.platform_radius
        else:
            a, b = segments[body]
            closest, r_body = _closest_on_segment(c, a, b), geom.link_radius
        d = closest - c
        dist = float(np.linalg.norm(d))
        depth = obs.radius + r_body - dist
        if depth <= 0.0 or dist < 1e-12:
            continue
        n = d / dist
        point = closest - r_body * n
        rate = -float(np.dot(vel(body, point), n))
        f = spring_force(obs.stiffness, obs.damping, depth, rate)
        if f > 0.0:
            out.append(ContactForce(body, point, f * n, depth))
    return out


def clamp_center(clamp: ClampObject, A, B, phi1: float, link_radius: float, elbow_sign: int):
    """World centre of the clamped object (2,) and the point where it rests on link 1."""
    e1 = unit(phi1)
    n_in = elbow_sign * perp(e1)
    rest = np.asarray(B) - clamp.distance_from_elbow * e1
    return rest + (clamp.radius + link_radius) * n_in, rest + link_radius * n_in


def clamp_contacts(clamp: ClampObject, segments: dict, phis, geom: RobotGeometry, vel, sign=1):
    """Contacts of a clamped object: +F on link 2, -F on link 1, equal and opposite.

    The squeezed object carries only the two contact forces, so (massless, held by
    friction) they act along the line through its two contact points; the penetration
    is the overlap of the object with link 2's capsule.
    """
    i = clamp.chain
    a1, b1 = segments[f"chain{i + 1}_link1"]
    a2, b2 = segments[f"chain{i + 1}_link2"]
    centre, rest = clamp_center(clamp, a1, b1, phis[i], geom.link_radius, sign)
    closest = _closest_on_segment(centre, a2, b2)
    d = closest - centre
    dist = float(np.linalg.norm(d))
    depth = clamp.radius + geom.link_radius - dist
    if depth <= 0.0 or dist < 1e-12:
        return []
    point2 = closest - geom.link_radius * (d / dist)
    u = point2 - rest
    u /= np.linalg.norm(u)
    rate = -float(np.dot(vel(f"chain{i + 1}_link2", point2) - vel(f"chain{i + 1}_link1", rest), u))
    f = spring_force(clamp.stiffness, clamp.damping, depth, rate)
    if f <= 0.0:
        return []
    return [
        ContactForce(f"chain{i + 1}_link2", point2, f * u, depth),
        ContactForce(f"chain{i + 1}_link1", rest, -f * u, depth),
    ]


def sensor_reading(partner, contacts: list[ContactForce], origin) -> SensorReading:
    """The partner's sensor wrench: the force the robot exerts on it."""
    origin = np.asarray(origin, dtype=float)
    if isinstance(partner, ClampObject):
        on_sensor = [c for c in contacts if c.body.endswith("link2")]
    else:
        on_sensor = contacts
    force = -sum((c.force for c in on_sensor), np.zeros(2))
    torque = -sum((float(cross2(c.point - origin, c.force)) for c in on_sensor), 0.0)
    return SensorReading(force=force, torque=torque, contacts=contacts)
