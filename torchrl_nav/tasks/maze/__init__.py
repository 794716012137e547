"""maze: a student robot follows a right-hand-rule expert, then exits unseen mazes alone (task.py); generator, expert, tabular-Q baseline, Rerun scene."""
