"""Cartesian impedance controller in operational space."""
