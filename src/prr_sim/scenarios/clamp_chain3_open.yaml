name: clamp_chain3_open
description: A hand rests on link 1 of chain 3 near the elbow, at a pose where structure
  opening acts (dq_p3/dx_r = 0.121); the task closes that elbow at 0.05 m/s and squeezes
  the hand between link 1 and link 2. The object's radius makes it
  touch at the middle of the task path.
start_pose:
- -0.0444
- 0.086
- -24.5
task:
  speed: 0.05
  waypoints:
  - - -0.0785
    - -0.0185
    - -24.5
contact:
  type: clamp
  chain: 3
  distance_from_elbow: 0.12
  radius: 0.0403
  stiffness: 75000.0
  damping: 20.0
  body_region: hand
reaction:
  strategy: structure_opening
duration: 3.0
