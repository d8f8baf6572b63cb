"""Bring-up of the prr graph: the graph description, the launch file, the bringup tool and the component container."""
