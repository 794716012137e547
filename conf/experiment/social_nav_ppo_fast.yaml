# @package _global_
# PPO in the final scene with more, smaller updates per collected frame: 10 epochs of minibatch 512
# (160 gradient steps per 8192-frame batch, against social_nav_ppo's 4 x 4 = 16). Frames are cheap
# here (64 batched envs), updates are what turns them into a policy: 0.95 test success after 205k
# frames against ~700k, 77 s against 160 s (docs/results.md, social_nav_vs_sb3_to95). The paper's settings
# stay in social_nav_ppo.
# python launch/train.py experiment=social_nav_ppo_fast
defaults:
  - social_nav_ppo
algo:
  minibatch_size: 512
  epochs: 10
