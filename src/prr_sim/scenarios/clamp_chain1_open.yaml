name: clamp_chain1_open
description: A hand rests on link 1 of chain 1 near the elbow, at a pose where structure
  opening acts (dq_p1/dx_r = -0.120); the task closes that elbow at 0.05 m/s and squeezes
  the hand between link 1 and link 2. The object's radius makes it
  touch at the middle of the task path.
start_pose:
- -0.0328
- 0.0787
- 25.0
task:
  speed: 0.05
  waypoints:
  - - 0.075
    - 0.0573
    - 25.0
contact:
  type: clamp
  chain: 1
  distance_from_elbow: 0.12
  radius: 0.0404
  stiffness: 75000.0
  damping: 20.0
  body_region: hand
reaction:
  strategy: structure_opening
duration: 3.0
