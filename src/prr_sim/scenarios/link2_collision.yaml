name: link2_collision
start_pose:
- 0.0
- 0.0
- 0.0
task:
  speed: 0.25
  waypoints:
  - - 0.09331738864785438
    - 0.009011527617829525
    - 0.0
  angular_speed_deg: 59.99999999999999
  acceleration: 2.0
  jerk: 100.0
contact:
  type: obstacle
  center:
  - 0.31316009023473634
  - 0.18856954440099774
  radius: 0.04
  stiffness: 40000.0
  damping: 20.0
  bodies:
  - chain1_link2
  body_region: lower_arm
realism:
  quantization: true
  torque_noise: 0.02
  friction_scale: 1.2
  cogging: 0.15
  cogging_periods: 32
  inertia_scale: 1.03
  seed: 0
reaction:
  strategy: retraction
duration: 2.0
