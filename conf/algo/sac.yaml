# SAC: TorchRL SACLoss (twin Q, learned temperature).
# ~53 balloons/100 s after 300k frames (~4 min on 2 cores): python launch/train.py algo=sac total_frames=300000
name: sac
total_frames: 400_000           # the default run's length (env steps); override with total_frames=
frames_per_batch: 2048       # 8 steps of 256 envs; also spaces evaluations (every 10 batches)
buffer_size: 400_000         # preallocated; holds the whole default run
batch_size: 512
utd_ratio: 0.0625            # gradient updates per collected frame (128 per batch); updates dominate wall time
warmup_frames: 4096
actor_lr: 1.0e-3
critic_lr: 1.0e-3
alpha_lr: 1.0e-3
alpha_init: 0.05             # rewards are scaled by 0.01: alpha = 1 drowns them in the entropy bonus
gamma: 0.99
n_step: 1                    # n-step returns (TorchRL MultiStep on each collected batch); 1 = TD(0)
tau: 0.05                    # fast target nets: few updates per frame
grad_clip: null
reward_scale: 0.01
hidden: [64, 64]             # larger nets cost more time per update than they gain here
activation: relu
compile: false               # torch.compile the loss and its backward (about 15 s of compiling at the start)
