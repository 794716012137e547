# DDPG: TorchRL DDPGLoss with Ornstein-Uhlenbeck exploration.
# Learns to stay up (return ~0 instead of ~-15000) but rarely chases balloons within 300k frames (~2.5 min).
name: ddpg
total_frames: 400_000           # the default run's length (env steps); override with total_frames=
frames_per_batch: 2048       # 8 steps of 256 envs; also spaces evaluations (every 10 batches)
buffer_size: 400_000         # preallocated; holds the whole default run
batch_size: 512
utd_ratio: 0.0625            # gradient updates per collected frame (128 per batch)
warmup_frames: 4096
actor_lr: 1.0e-3
critic_lr: 1.0e-3
gamma: 0.99
n_step: 1                    # n-step returns (TorchRL MultiStep on each collected batch); 1 = TD(0)
tau: 0.05                    # fast target nets: few updates per frame
ou_sigma: 0.2
ou_theta: 0.15
noise_annealing_frames: 100_000
noise_end: 0.1
grad_clip: null
reward_scale: 0.01
model: default               # default: MLPs of `hidden`; paper: the target-following paper's actor and critic
hidden: [64, 64]
activation: relu
compile: false               # torch.compile the loss and its backward (3-30 s of compiling at the start)
