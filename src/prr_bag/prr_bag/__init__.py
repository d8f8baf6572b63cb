"""MCAP bags as rosbag2 writes them: the recorder, reading, repair, plots, replay and animation (the prr_bag tool)."""
