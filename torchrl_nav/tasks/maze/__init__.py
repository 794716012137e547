"""maze: a student robot follows a right-hand-rule expert, then exits unseen mazes alone (task.py); the maze
generator, the expert, the tabular-Q baseline and the Rerun scene."""
