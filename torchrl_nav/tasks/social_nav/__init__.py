"""social_nav: a Turtlebot-like robot reaches goals among obstacles and walking people (task.py); its rules,
crowd, rooms and Rerun scene."""
