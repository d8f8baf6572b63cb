name: platform_collision
description: >
  The platform moves at 0.25 m/s toward a person's lower arm (a fixed cylinder on a
  force-torque sensor) and collides with it; the paper's strategy-comparison setting.
start_pose: [0.0, -0.05, 0.0]
task:
  speed: 0.25
  waypoints:
    - [0.0, 0.25, 0.0]
contact:
  type: obstacle
  center: [0.0, 0.30]
  radius: 0.04
  stiffness: 40000.0
  damping: 20.0
  body_region: lower_arm
reaction:
  strategy: retraction
duration: 2.0
