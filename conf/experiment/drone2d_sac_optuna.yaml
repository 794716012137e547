# @package _global_
# Optuna search over SAC's learning rates and batch size on drone2d (Hydra's Optuna sweeper, TPE).
# The objective is the final evaluation's mean return, which launch/train.py returns; maximised.
#   python launch/train.py -m experiment=drone2d_sac_optuna [hydra.sweeper.n_trials=20]
# The best trial lands in <multirun dir>/optimization_results.yaml; each trial's run folder beside it
# (python launch/sweep_summary.py <multirun dir> tables them all).
defaults:
  - override /env: drone2d
  - override /algo: sac
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

total_frames: 100_000        # per trial: about 1-2 min on 2 cores (a full run is 400k)
run_dir: ${hydra:sweep.dir}/${hydra:sweep.subdir}   # trials inside the multirun folder
progress: false

hydra:
  sweeper:
    direction: maximize
    study_name: drone2d_sac
    storage: null            # in memory; sqlite:///drone2d_sac.db keeps (and resumes) the study
    n_trials: 20
    n_jobs: 1                # trials one at a time: a run already uses both cores
    sampler:
      seed: 0
    params:
      algo.actor_lr: tag(log, interval(1e-4, 3e-3))
      algo.critic_lr: tag(log, interval(1e-4, 3e-3))
      algo.batch_size: choice(256, 512, 1024)
