name: clamp_chain2_open
description: A hand rests on link 1 of chain 2 near the elbow, at a pose where structure
  opening acts (dq_p2/dx_r = 0.121); the task closes that elbow at 0.05 m/s and squeezes
  the hand between link 1 and link 2. The object's radius makes it
  touch at the middle of the task path.
start_pose:
- 0.1013
- -0.0015
- -23.7
task:
  speed: 0.05
  waypoints:
  - - 0.0274
    - 0.0801
    - -23.7
contact:
  type: clamp
  chain: 2
  distance_from_elbow: 0.12
  radius: 0.0442
  stiffness: 75000.0
  damping: 20.0
  body_region: hand
reaction:
  strategy: structure_opening
duration: 3.0
