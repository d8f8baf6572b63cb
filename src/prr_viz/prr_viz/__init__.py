"""Watching a run: RViz/Foxglove markers of the robot, the partner, the line of action and the reaction (the visualizer node)."""
