"""Momentum observer: platform pose, twist and external wrench from proprioception."""
