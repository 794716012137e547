# @package _global_
# The imitation learner: behaviour cloning on the right-hand expert's labels, then DAgger (the expert
# relabels the states the student drives itself into). The student trains alone (mode=solo): its
# labels come from the expert's walk, not from a leader it could see.
# python launch/train.py experiment=maze_bc_dagger
defaults:
  - override /env: maze
  - override /algo: imitation
env:
  mode: solo
total_frames: 606_208      # 37 batches of 16384
eval:
  episodes: 100              # unseen test-set mazes
  interval: 10
