"""The simulated plant: MuJoCo model of the robot, sensors with realism, contact partners.

Pure Python (mujoco + numpy, no rclpy): the ROS node and the fast in-process loop both
drive this class. One :meth:`Plant.step` is one sample (1 ms by default).
Joint order of measurements: ``(qa1, qa2, qa3, qp1, qp2, qp3)`` (rad, rad/s, N m).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from prr_model.kinematics import BodyPoint, Kinematics, cross2
from prr_model.params import RobotParams
from prr_sim.contact import (
    ClampObject,
    ContactForce,
    Obstacle,
    RobotGeometry,
    SensorReading,
    clamp_center,
    clamp_contacts,
    obstacle_contacts,
    obstacle_near,
    sensor_reading,
)
from prr_sim.mjcf import PlantModelOptions, build_mjcf, tree_indices
from prr_sim.realism import Realism


@dataclasses.dataclass
class BodyForce:
    """A force held on a point of a robot body until removed (tests, pushes).

    ``body`` is ``platform`` or ``chainI_linkJ``; ``offset`` (2,) is the point in the body
    frame (links: along the link from its proximal joint, then to its left), m;
    ``force`` (2,) is in world axes, N.
    """

    body: str
    offset: tuple[float, float]
    force: tuple[float, float]


@dataclasses.dataclass
class Measurement:
    """What the drives report for one sample (joint order qa1..3, qp1..3)."""

    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray


@dataclasses.dataclass
class GroundTruth:
    """What only the simulation knows: true platform state and the contact."""

    pose: np.ndarray  # (3,) x, y, yaw
    twist: np.ndarray  # (3,)
    sensor: SensorReading | None
    loop_error: float  # max loop-closure distance (m)


class Plant:
    """MuJoCo plant built from the parameter file; steps one sample per call."""

    def __init__(
        self,
        params: RobotParams,
        realism: Realism | None = None,
        partner: Obstacle | ClampObject | None = None,
        model_options: PlantModelOptions | None = None,
    ):
        self.params = params
        self.realism = realism if realism is not None else Realism()
        self.partner = partner
        opts = model_options or PlantModelOptions()
        opts = dataclasses.replace(
            opts,
            friction_scale=opts.friction_scale * self.realism.friction_scale,
            inertia_scale=opts.inertia_scale * self.realism.inertia_scale,
        )
        self.xml = build_mjcf(params, opts)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self.kin = Kinematics(params)
        self.geom = RobotGeometry(params.link_radius, params.platform_contact_radius)
        idx = tree_indices(self.model)
        self._qa = np.array([idx[f"chain{i + 1}_active"] for i in range(3)])
        self._qp = np.array([idx[f"chain{i + 1}_elbow"] for i in range(3)])
        self._x = np.array([idx["platform_x"], idx["platform_y"], idx["platform_yaw"]])
        name = mujoco.mjtObj
        self._body = {
            b: mujoco.mj_name2id(self.model, name.mjOBJ_BODY, b)
            for b in ("platform", *[f"chain{i + 1}_link{j}" for i in range(3) for j in (1, 2)])
        }
        self._tip = [
            mujoco.mj_name2id(self.model, name.mjOBJ_SITE, f"chain{i + 1}_tip") for i in range(3)
        ]
        self._cpl = [
            mujoco.mj_name2id(self.model, name.mjOBJ_SITE, f"platform_coupling{i + 1}")
            for i in range(3)
        ]
        self._res = np.array(
            [2 * np.pi / 2**params.motor_encoder_bits] * 3
            + [2 * np.pi / params.elbow_encoder_counts] * 3
        )
        self._jacp = np.zeros((3, self.model.nv))
        self.rng = np.random.default_rng(self.realism.seed)
        self._cog_phase = self.rng.uniform(0, 2 * np.pi, 3)
        self.tau_applied = np.zeros(3)
        self.contacts: list[ContactForce] = []
        self.body_forces: list[BodyForce] = []
        self.sample = 0
        self._q_prev: np.ndarray | None = None
        self.reset(params.home_pose)

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulated time of the current sample (s)."""
        return self.sample * self.dt

    def reset(self, x, xd=None) -> None:
        """Put the robot at platform pose ``x`` (twist ``xd``) in the working mode."""
        cfg = self.kin.inverse(np.asarray(x, dtype=float), check=True)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qa] = cfg.qa
        self.data.qpos[self._qp] = cfg.qp
        self.data.qpos[self._x] = cfg.x
        if xd is not None:
            J = self.kin.chain_jacobians(cfg)
            qd = J @ np.asarray(xd, dtype=float)
            self.data.qvel[self._qa] = qd[:, 0]
            self.data.qvel[self._qp] = qd[:, 1]
            self.data.qvel[self._x] = xd
        mujoco.mj_forward(self.model, self.data)
        self.sample = 0
        self._q_prev = None
        self.tau_applied[:] = 0.0
        self.contacts = self._compute_contacts()

    def step(self, tau_cmd) -> None:
        """Apply active torques (N m) for one sample and advance. Clipped to the limit."""
        tau = np.asarray(tau_cmd, dtype=float)
        if tau.shape != (3,) or not np.isfinite(tau).all():
            raise ValueError(f"torque command must be 3 finite numbers, got {tau!r}")
        lim = self.params.torque_limit
        self.tau_applied = np.clip(tau, -lim, lim)
        d = self.data
        d.ctrl[:] = self.tau_applied
        d.qfrc_applied[:] = 0.0
        r = self.realism
        if r.cogging > 0:
            qa = d.qpos[self._qa]
            d.qfrc_applied[self._qa] += r.cogging * np.sin(r.cogging_periods * qa + self._cog_phase)
        for c in self.contacts + self._held_forces():
            mujoco.mj_applyFT(
                self.model,
                d,
                np.array([c.force[0], c.force[1], 0.0]),
                np.zeros(3),
                np.array([c.point[0], c.point[1], 0.0]),
                self._body[c.body],
                d.qfrc_applied,
            )
        mujoco.mj_step(self.model, d)
        # mj_step leaves positions of the pre-step state: refresh them for the sensors
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        self.sample += 1
        self.contacts = self._compute_contacts()

    # ------------------------------------------------------------------ sensors
    def measure(self) -> Measurement:
        """Encoder angles, velocities and motor torques as the drives report them."""
        d = self.data
        q_true = np.concatenate([d.qpos[self._qa], d.qpos[self._qp]])
        qd_true = np.concatenate([d.qvel[self._qa], d.qvel[self._qp]])
        if self.realism.quantization:
            q = np.round(q_true / self._res) * self._res
            qd = np.zeros(6) if self._q_prev is None else (q - self._q_prev) / self.dt
            self._q_prev = q
        else:
            q, qd = q_true, qd_true
        tau = np.zeros(6)
        tau[:3] = self.tau_applied
        if self.realism.torque_noise > 0:
            tau[:3] += self.rng.normal(0.0, self.realism.torque_noise, 3)
        return Measurement(q=q, qd=qd, tau=tau)

    def ground_truth(self, loop_error: bool = True) -> GroundTruth:
        """True platform pose and twist, the contact sensor and the loop-closure error (m;
        NaN with ``loop_error`` False, for a reader that has no use for it)."""
        d = self.data
        sensor = None
        if self.partner is not None:
            sensor = sensor_reading(self.partner, self.contacts, self.sensor_origin())
        return GroundTruth(
            pose=d.qpos[self._x].copy(),
            twist=d.qvel[self._x].copy(),
            sensor=sensor,
            loop_error=self.loop_error() if loop_error else math.nan,
        )

    def loop_error(self) -> float:
        """Largest distance between a link-2 tip and its platform coupling site (m)."""
        sx = self.data.site_xpos
        return float(
            max(np.linalg.norm(sx[t] - sx[c]) for t, c in zip(self._tip, self._cpl, strict=True))
        )

    def sensor_origin(self) -> np.ndarray:
        """World position of the contact partner's force-torque sensor (2,)."""
        if isinstance(self.partner, Obstacle):
            return np.asarray(self.partner.center, dtype=float)
        if isinstance(self.partner, ClampObject):
            segs, phis = self._segments()
            i = self.partner.chain
            a1, b1 = segs[f"chain{i + 1}_link1"]
            return clamp_center(
                self.partner, a1, b1, phis[i], self.geom.link_radius, self.params.elbow_sign
            )[0]
        return np.zeros(2)

    # ------------------------------------------------------------------ contacts
    def _held_forces(self) -> list[ContactForce]:
        out = []
        for bf in self.body_forces:
            bid = self._body[bf.body]
            R = self.data.xmat[bid].reshape(3, 3)
            p = self.data.xpos[bid] + R @ np.array([bf.offset[0], bf.offset[1], 0.0])
            out.append(ContactForce(bf.body, p[:2].copy(), np.asarray(bf.force, dtype=float), 0.0))
        return out

    def _segments(self):
        d = self.data
        qa, qp = d.qpos[self._qa], d.qpos[self._qp]
        phi1 = self.kin.psi + qa
        A = self.kin.A
        B = A + self.kin.l1[:, None] * np.stack([np.cos(phi1), np.sin(phi1)], axis=1)
        phi2 = phi1 + qp
        C = B + self.kin.l2[:, None] * np.stack([np.cos(phi2), np.sin(phi2)], axis=1)
        segs = {}
        for i in range(3):
            segs[f"chain{i + 1}_link1"] = (A[i], B[i])
            segs[f"chain{i + 1}_link2"] = (B[i], C[i])
        return segs, phi1

    def point_velocity(self, body: str, point) -> np.ndarray:
        """Planar world velocity (2,) of a point fixed to ``body`` (m/s)."""
        mujoco.mj_jac(
            self.model,
            self.data,
            self._jacp,
            None,
            np.array([point[0], point[1], 0.0]),
            self._body[body],
        )
        return (self._jacp @ self.data.qvel)[:2]

    def _float_segments(self) -> dict[str, tuple[float, float, float, float]]:
        """Link end points as Python floats (m) for the broad phase (see ``_segments``)."""
        q = self.data.qpos
        segs = {}
        for i in range(3):
            ax, ay = float(self.kin.A[i, 0]), float(self.kin.A[i, 1])
            phi1 = float(self.kin.psi[i]) + float(q[self._qa[i]])
            phi2 = phi1 + float(q[self._qp[i]])
            l1, l2 = float(self.kin.l1[i]), float(self.kin.l2[i])
            bx, by = ax + l1 * math.cos(phi1), ay + l1 * math.sin(phi1)
            segs[f"chain{i + 1}_link1"] = (ax, ay, bx, by)
            segs[f"chain{i + 1}_link2"] = (
                bx,
                by,
                bx + l2 * math.cos(phi2),
                by + l2 * math.sin(phi2),
            )
        return segs

    def _compute_contacts(self) -> list[ContactForce]:
        if self.partner is None:
            return []
        if isinstance(self.partner, Obstacle) and not obstacle_near(
            self.partner, self._float_segments(), self.data.qpos[self._x[:2]], self.geom
        ):
            return []  # far from the partner: skip the exact (numpy) test
        segs, phis = self._segments()
        if isinstance(self.partner, Obstacle):
            return obstacle_contacts(
                self.partner, segs, self.data.qpos[self._x[:2]], self.geom, self.point_velocity
            )
        return clamp_contacts(
            self.partner, segs, phis, self.geom, self.point_velocity, self.params.elbow_sign
        )

    def contact_jacobian(self, c: ContactForce, cfg) -> np.ndarray:
        """J_xC,x (2, 3) of the world point where contact ``c`` acts, at configuration cfg."""
        if c.body == "platform":
            r = c.point - cfg.x[:2]
            return np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]]])
        chain, link = int(c.body[5]) - 1, c.body[-5:]
        base = cfg.A[chain] if link == "link1" else cfg.B[chain]
        phi = self.kin.psi[chain] + cfg.qa[chain] + (cfg.qp[chain] if link == "link2" else 0.0)
        rel = c.point - base
        e = np.array([np.cos(phi), np.sin(phi)])
        offset = (float(rel @ e), float(cross2(e, rel)))
        return self.kin.point_jacobian_x(cfg, BodyPoint(link, chain, offset))

    def contact_wrench_on_platform_coordinates(self) -> np.ndarray:
        """Ground-truth F_ext in platform coordinates: sum of J_xC,x^T f over the contacts."""
        cfg = self.kin.inverse(self.data.qpos[self._x], check=False)
        F = np.zeros(3)
        for c in self.contacts + self._held_forces():
            F += self.contact_jacobian(c, cfg).T @ c.force
        return F
