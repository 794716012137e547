"""target_follow: a differential-drive robot chases a moving target (task.py); target paths and the Rerun scene."""
