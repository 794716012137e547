# PPO: TorchRL ClipPPOLoss + GAE.
name: ppo
total_frames: 4_000_000           # the default run's length (env steps); override with total_frames=
frames_per_batch: 16384      # env steps per iteration (num_envs x rollout length)
lr: 3.0e-4
gamma: 0.99
gae_lambda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.001
critic_coeff: 0.5
epochs: 4
minibatch_size: 4096
grad_clip: 1.0
reward_scale: 0.01           # rewards seen by the loss (logged returns stay raw)
hidden: [64, 64]
distribution: tanh_normal    # continuous actions: tanh_normal (network std, squashed) or normal (state-independent std, clipped by the env)
activation: tanh
bc_coeff: 0.0                # > 0: also pull the deterministic action towards the env's expert labels (expert_action), x this
