# DDPG: TorchRL DDPGLoss with Ornstein-Uhlenbeck exploration.
name: ddpg
frames_per_batch: 1024
buffer_size: 1_000_000
batch_size: 256
utd_ratio: 0.25
warmup_frames: 10_000
actor_lr: 1.0e-4
critic_lr: 1.0e-3
gamma: 0.99
tau: 0.005
ou_sigma: 0.2
ou_theta: 0.15
noise_annealing_frames: 1_000_000
noise_end: 0.1
grad_clip: null
reward_scale: 0.01
hidden: [256, 256]
activation: relu
