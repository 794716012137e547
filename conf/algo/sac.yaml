# SAC: TorchRL SACLoss (twin Q, learned temperature).
name: sac
frames_per_batch: 1024
buffer_size: 1_000_000
batch_size: 256
utd_ratio: 0.25              # gradient updates per collected frame
warmup_frames: 10_000
actor_lr: 3.0e-4
critic_lr: 3.0e-4
alpha_lr: 3.0e-4
alpha_init: 1.0
gamma: 0.99
tau: 0.005
grad_clip: null
reward_scale: 0.01
hidden: [256, 256]
activation: relu
