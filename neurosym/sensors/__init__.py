"""Real sensor input: RGB-D frames and point-cloud files turned into scenes, and back.

A robot hands the planner a depth image, an instance mask from its
segmenter and its camera calibration, or a folder of per-segment clouds;
this package turns either into a scene file (docs/formats.md).  It never imports
pybullet, so it works on a robot without the simulator; the simulator's
noisy camera (``neurosym.sim.noise``) reuses its cleaning so that simulated
and real clouds are cleaned alike.
"""
