"""Contact metrics from a force-torque sensor (ISO/TS 15066): the fts_evaluator node and its pure core."""
