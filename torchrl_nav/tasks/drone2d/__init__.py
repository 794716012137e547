"""drone2d: a planar quadrotor pops balloons (task.py); its rules, Rerun scene, the paper's PID and the
keyboard pilot."""
