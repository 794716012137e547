# CrossQ: TorchRL CrossQLoss (SAC without target networks, batch-renormalised critics).
name: crossq
total_frames: 400_000        # the default run's length (env steps); override with total_frames=
frames_per_batch: 2048       # 8 steps of 256 envs; also spaces evaluations (every 10 batches)
buffer_size: 400_000         # preallocated; holds the whole default run
batch_size: 512
utd_ratio: 0.0625            # gradient updates per collected frame (128 per batch)
warmup_frames: 4096
actor_lr: 1.0e-3
critic_lr: 1.0e-3
alpha_lr: 1.0e-3
alpha_init: 0.05             # rewards are scaled by 0.01 (as sac.yaml)
gamma: 0.99
n_step: 1
grad_clip: null
reward_scale: 0.01
hidden: [64, 64]             # the actor
critic_hidden: [256, 256]    # wider critics: batch renormalisation makes them trainable without targets
bn_momentum: 0.01            # of the running statistics: running += momentum * (batch - running)
bn_warmup_updates: 10000     # plain batch norm before renormalisation (BatchRenorm1d's warmup_steps)
activation: relu
compile: false               # torch.compile the loss and its backward (3-30 s of compiling at the start)
