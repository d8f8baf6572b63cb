"""Reactive motion planner and collision/clamping classifiers."""
