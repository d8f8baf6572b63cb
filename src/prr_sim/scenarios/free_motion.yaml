name: free_motion
description: Free motion through the workspace at 0.4 m/s, no contact partner.
start_pose: [-0.15, -0.10, 0.0]
task:
  speed: 0.4
  waypoints:
    - [0.15, 0.10, 10.0]
    - [-0.15, -0.10, 0.0]
contact: {type: none}
duration: 4.0
