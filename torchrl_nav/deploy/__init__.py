"""Run an exported policy (launch/export.py) without the training stack: NumPy and onnxruntime only.

    from torchrl_nav.deploy import Policy, SocialNavAdapter
    robot = SocialNavAdapter(Policy.load("exports/social_nav"))
    v, w = robot.act(scan.ranges, scan.angle_min, scan.angle_increment, (odom_v, odom_w), goal_xy, people, people_vel)

See docs/deploy.md.
"""

from torchrl_nav.deploy.lidar import ScanSectors
from torchrl_nav.deploy.maze import MazeAdapter
from torchrl_nav.deploy.policy import Policy
from torchrl_nav.deploy.social_nav import SocialNavAdapter
from torchrl_nav.deploy.target_follow import TargetFollowAdapter

ADAPTERS = {"social_nav": SocialNavAdapter, "maze": MazeAdapter, "target_follow": TargetFollowAdapter}

__all__ = ["ADAPTERS", "MazeAdapter", "Policy", "ScanSectors", "SocialNavAdapter", "TargetFollowAdapter"]
