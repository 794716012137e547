# SAC: TorchRL SACLoss (twin Q, learned temperature); `make train` runs it.
# Fewer, larger updates: an update costs 8.5 ms at batch 512 and 15.7 ms at 2048 here while 2048 frames cost
# 30 ms to collect, so 32 updates of 2048 per batch with 3-step returns and a higher learning rate
# (benchmarks/results/learner_cost.md; docs/results.md#drone2d) beat the old 128 of 512 in wall-clock.
name: sac
total_frames: 471_040        # 230 batches: the default run (under 5 min on 2 cores); override with total_frames=
frames_per_batch: 2048       # 8 steps of 256 envs; also spaces evaluations (every 10 batches)
buffer_size: 500_000         # preallocated; holds the whole default run
batch_size: 2048
utd_ratio: 0.015625          # gradient updates per collected frame (32 per batch); updates dominate wall time
warmup_frames: 4096
actor_lr: 2.0e-3
critic_lr: 2.0e-3
alpha_lr: 1.0e-3
alpha_init: 0.05             # rewards are scaled by 0.01: alpha = 1 drowns them in the entropy bonus
gamma: 0.99
n_step: 3                    # n-step returns (TorchRL MultiStep on each collected batch); 1 = TD(0)
tau: 0.05                    # fast target nets: few updates per frame
grad_clip: null
reward_scale: 0.01
hidden: [64, 64]             # larger nets cost more time per update than they gain here
activation: relu
compile: false               # torch.compile the loss and its backward (3-30 s of compiling at the start)
