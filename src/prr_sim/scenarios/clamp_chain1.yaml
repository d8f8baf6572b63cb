name: clamp_chain1
description: >
  A hand rests on link 1 of chain 1 near the elbow; the task closes that elbow angle
  at 0.05 m/s and squeezes the hand between link 1 and link 2.
start_pose: [0.04, 0.0, 0.0]
task:
  speed: 0.05
  waypoints:
    - [0.14, 0.0, 0.0]
contact:
  type: clamp
  chain: 1
  distance_from_elbow: 0.12
  radius: 0.03
  stiffness: 75000.0
  damping: 20.0
  body_region: hand
reaction:
  strategy: structure_opening
duration: 3.0
