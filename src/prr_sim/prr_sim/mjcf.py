"""MJCF of the planar 3-RRR robot, generated from the robot parameter file.

Kinematic tree: three serial arms (hinges ``chainI_active``, ``chainI_elbow`` about z)
and the platform on planar joints (``platform_x``, ``platform_y`` slides, ``platform_yaw``
hinge). The loops are closed with equality ``connect`` constraints between the site at
the tip of each link 2 and the platform's coupling site. Motors drive the active joints.
MuJoCo's own contacts are off: contact partners are modelled in :mod:`prr_sim.contact`
as springs with a stiffness in N/m and applied as external forces.
"""

from __future__ import annotations

import dataclasses
from xml.sax.saxutils import quoteattr

import numpy as np

from prr_model.params import RobotParams

# Soft-constraint parameters of the loop closures (see the plant tests for the error).
LOOP_SOLREF = (0.002, 1.0)
LOOP_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

TREE_DOF_NAMES = tuple(
    [f"chain{i + 1}_{j}" for i in range(3) for j in ("active", "elbow")]
    + ["platform_x", "platform_y", "platform_yaw"]
)


@dataclasses.dataclass(frozen=True)
class PlantModelOptions:
    """What the plant's physics differs in from the nominal model.

    ``friction_scale`` multiplies every friction value of the parameter file (0 turns
    joint friction off), ``inertia_scale`` every mass and inertia (model parameter error).
    """

    friction_scale: float = 1.0
    inertia_scale: float = 1.0
    timestep: float | None = None  # default: the parameter file's sample time
    loop_solref: tuple[float, ...] = LOOP_SOLREF
    loop_solimp: tuple[float, ...] = LOOP_SOLIMP


def _v(*vals: float) -> str:
    return " ".join(f"{float(v):.10g}" for v in vals)


def build_mjcf(params: RobotParams, options: PlantModelOptions | None = None) -> str:
    """The MJCF text for ``params`` (no numbers that are not from ``params``/``options``)."""
    o = options or PlantModelOptions()
    p = params
    s_in, s_fr = o.inertia_scale, o.friction_scale
    dt = p.sample_time if o.timestep is None else o.timestep
    rl = p.link_radius
    m1, m2, mp = p.m1 * s_in, p.m2 * s_in, p.platform_mass * s_in
    I1, I2, Ip = p.I1 * s_in, p.I2 * s_in, p.Ip * s_in
    tiny = 1e-6 * min(I1, I2, Ip)
    chains, eqs, motors, sensors = [], [], [], []
    for i, c in enumerate(p.chains):
        n = i + 1
        chains.append(
            f"""
    <body name="chain{n}_link1" pos="{_v(*c.base, 0)}" euler="0 0 {c.psi:.12g}">
      <joint name="chain{n}_active" type="hinge" axis="0 0 1"
             damping="{c.active_viscous * s_fr:.10g}" frictionloss="{c.active_coulomb * s_fr:.10g}"/>
      <inertial pos="{_v(p.lc1, 0, 0)}" mass="{m1:.10g}" diaginertia="{_v(tiny, I1, I1)}"/>
      <geom type="capsule" fromto="{_v(0, 0, 0, c.l1, 0, 0)}" size="{rl:.6g}" rgba="0.2 0.4 0.8 1"/>
      <body name="chain{n}_link2" pos="{_v(c.l1, 0, 0)}">
        <joint name="chain{n}_elbow" type="hinge" axis="0 0 1"
               damping="{c.elbow_viscous * s_fr:.10g}" frictionloss="{c.elbow_coulomb * s_fr:.10g}"/>
        <inertial pos="{_v(p.lc2, 0, 0)}" mass="{m2:.10g}" diaginertia="{_v(tiny, I2, I2)}"/>
        <geom type="capsule" fromto="{_v(0, 0, 0, c.l2, 0, 0)}" size="{rl:.6g}" rgba="0.9 0.6 0.1 1"/>
        <site name="chain{n}_tip" pos="{_v(c.l2, 0, 0)}"/>
      </body>
    </body>"""
        )
        eqs.append(
            f'    <connect name="loop{n}" site1="chain{n}_tip" site2="platform_coupling{n}" '
            f'solref="{_v(*o.loop_solref)}" solimp="{_v(*o.loop_solimp)}"/>'
        )
        motors.append(
            f'    <motor name="chain{n}_motor" joint="chain{n}_active" gear="1" '
            f'ctrlrange="{_v(-p.torque_limit, p.torque_limit)}"/>'
        )
        sensors.append(f'    <jointpos name="chain{n}_active_pos" joint="chain{n}_active"/>')
        sensors.append(f'    <jointpos name="chain{n}_elbow_pos" joint="chain{n}_elbow"/>')
    sites = "\n".join(
        f'      <site name="platform_coupling{i + 1}" '
        f'pos="{_v(p.platform_radius * np.cos(c.beta), p.platform_radius * np.sin(c.beta), 0)}"/>'
        for i, c in enumerate(p.chains)
    )
    return f"""<mujoco model={quoteattr(p.name)}>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt:.10g}" gravity="{_v(*p.gravity)}" integrator="implicitfast">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
{"".join(chains)}
    <body name="platform">
      <joint name="platform_x" type="slide" axis="1 0 0"/>
      <joint name="platform_y" type="slide" axis="0 1 0"/>
      <joint name="platform_yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{mp:.10g}" diaginertia="{_v(Ip / 2, Ip / 2, Ip)}"/>
      <geom type="cylinder" size="{_v(p.platform_contact_radius, 0.01)}" rgba="0.3 0.3 0.3 1"/>
{sites}
    </body>
  </worldbody>
  <equality>
{chr(10).join(eqs)}
  </equality>
  <actuator>
{chr(10).join(motors)}
  </actuator>
  <sensor>
{chr(10).join(sensors)}
  </sensor>
</mujoco>
"""


def tree_indices(model) -> dict[str, int]:
    """qpos/qvel address of each tree joint by name (all joints are 1-DOF here)."""
    import mujoco

    out = {}
    for name in TREE_DOF_NAMES:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise KeyError(f"joint {name} missing from the generated model")
        out[name] = int(model.jnt_dofadr[jid])
    return out
