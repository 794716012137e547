# DQN: TorchRL DQNLoss (double DQN) with a soft-updated target network and epsilon-greedy.
name: dqn
frames_per_batch: 1024
buffer_size: 1_000_000
batch_size: 256
utd_ratio: 0.25
warmup_frames: 10_000
lr: 5.0e-4
gamma: 0.99
tau: 0.005
eps_start: 1.0
eps_end: 0.05
eps_annealing_frames: 300_000
grad_clip: 10.0
reward_scale: 0.01
hidden: [256, 256]
activation: relu
