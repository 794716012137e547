# Imitation: behaviour cloning (TorchRL BCLoss) on the expert's labels, with DAgger relabelling.
# Runs on tasks whose expert labels every state (maze): python launch/train.py env=maze algo=imitation
name: imitation
total_frames: 606_208        # 37 batches; the default run's length (env steps)
frames_per_batch: 16384      # env steps per iteration (64 envs x 256 steps)
buffer_size: 2_000_000       # the aggregated dataset (DAgger keeps every iteration's labelled states)
batch_size: 512
utd_ratio: 0.015625          # gradient steps per collected frame (256 per batch)
lr: 1.0e-3
loss_function: l2            # BCLoss on (student action, expert action)
beta_start: 1.0              # P(the expert drives) at iteration 0: the first batch is pure demonstrations
beta_decay: 0.7              # x per iteration: collection moves onto the student's own states (DAgger)
beta_min: 0.0                # beta_decay 1, beta_start 1: plain behaviour cloning
noise_std: 0.1               # Gaussian noise on the executed action: the data covers recoveries from small errors
grad_clip: 1.0
hidden: [256, 256]
activation: relu
