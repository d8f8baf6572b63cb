"""Planar 3-RRR robot model: parameters, kinematics, operational-space dynamics (pure numpy/scipy)."""
