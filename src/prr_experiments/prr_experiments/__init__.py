"""The paper's experiments offline: the in-process loop, the classifier data set and training, the campaigns, calibration, and the demos."""
