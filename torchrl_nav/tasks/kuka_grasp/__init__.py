"""kuka_grasp: a 7-DoF arm grasps diverse objects from camera images (task.py); the MJCF builder, IK,
objects, grasp oracle and Rerun scene."""
