# DQN: TorchRL DQNLoss (double DQN) with a soft-updated target network and epsilon-greedy.
# Unstable on drone2d (as in the paper): 7-13 balloons/100 s at its best evaluations within 300k frames (~2 min).
name: dqn
total_frames: 400_000           # the default run's length (env steps); override with total_frames=
frames_per_batch: 2048       # 8 steps of 256 envs; also spaces evaluations (every 10 batches)
buffer_size: 400_000         # preallocated; holds the whole default run
batch_size: 512
utd_ratio: 0.0625            # gradient updates per collected frame (128 per batch)
warmup_frames: 4096
lr: 1.0e-3
gamma: 0.99
n_step: 1                    # n-step returns (TorchRL MultiStep on each collected batch); 1 = TD(0)
tau: 0.05                    # fast target net: few updates per frame
eps_start: 1.0
eps_end: 0.05
eps_annealing_frames: 60_000
grad_clip: 10.0
loss_function: l2            # TD-error loss: l2 or smooth_l1 (Huber: a crash's -1000 does not dominate the gradient)
reward_scale: 0.01
hidden: [64, 64]
dueling: false               # TorchRL's DuelingMlpDQNet: hidden[:-1] shared, then value and advantage heads of hidden[-1]
activation: relu
compile: false               # torch.compile the loss and its backward (3-30 s of compiling at the start)
