"""MuJoCo plant of the planar 3-RRR robot: MJCF generated from prr_model, lockstep and real-time ROS node."""
