"""Hardware interface of the robot: the UDP protocol to the real-time target and the hardware_bridge node in the plant's place."""
