"""APO execution: a simulated planar gantry (pybullet) that validates and runs a modeled path."""
