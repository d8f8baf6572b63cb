"""Joint names and frame ids of the planar 3-RRR robot.

The robot has three kinematic chains, each with an active (motor-driven) joint and a passive
elbow joint. Joint arrays in this contract are always ordered as ``JOINT_NAMES``: the three
active joints, then the three elbow joints.

Frames (REP 103, right-handed, the robot plane is the world x-y plane, z up):

- ``FRAME_WORLD``: fixed world frame. Platform pose, twist and the desired trajectory are
  expressed in it.
- ``FRAME_PLATFORM``: body-fixed frame at the platform centre, rotating with the platform
  (yaw ``x_r`` about world z).
- ``FRAME_PLATFORM_ALIGNED``: origin at the platform centre, axes parallel to world. The
  estimated external wrench ``F^_ext = (f_x, f_y, m_z)`` is expressed in it: force along world
  axes [N], moment about the platform centre [N m].
- ``FRAME_FTS``: the force-torque sensor of the contact partner, axes parallel to world, origin
  at the sensor.

``MODE_*`` are the controller modes as sent on the wire (the ``MODE_*`` constants of
``prr_msgs/ImpedanceSetpoint``); ``CONTROLLER_MODES`` lists all of them.
"""

from prr_msgs_py.commands import Mode

ACTIVE_JOINT_NAMES: tuple[str, str, str] = ("chain1_active", "chain2_active", "chain3_active")
ELBOW_JOINT_NAMES: tuple[str, str, str] = ("chain1_elbow", "chain2_elbow", "chain3_elbow")
JOINT_NAMES: tuple[str, ...] = ACTIVE_JOINT_NAMES + ELBOW_JOINT_NAMES

MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G = (int(m) for m in Mode)
"""The controller modes (:class:`prr_msgs_py.commands.Mode`) as sent on the wire."""
CONTROLLER_MODES: tuple[int, int, int] = (MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G)
"""All controller modes, in wire-value order."""

FRAME_WORLD: str = "world"
FRAME_PLATFORM: str = "platform"
FRAME_PLATFORM_ALIGNED: str = "platform_aligned"
FRAME_FTS: str = "fts"
