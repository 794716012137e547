"""social_nav: a Turtlebot-like robot reaches goals among obstacles and walking people (task.py); rules, crowd, rooms, Rerun scene."""
