name: link1_collision
start_pose:
- 0.0
- 0.0
- 0.0
task:
  speed: 0.25
  waypoints:
  - - -0.0777112542355312
    - -0.03701392279928729
    - 0.0
  angular_speed_deg: 59.99999999999999
  acceleration: 2.0
  jerk: 100.0
contact:
  type: obstacle
  center:
  - -0.6167059712588888
  - 0.3420980229003661
  radius: 0.04
  stiffness: 40000.0
  damping: 20.0
  bodies:
  - chain2_link1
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
