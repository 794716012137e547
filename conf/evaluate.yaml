# python launch/evaluate.py run=<run dir> [episodes=500]      score a trained run
# python launch/evaluate.py env=drone2d policy=pid            score a scripted policy
# python launch/evaluate.py tournament=drone2d                 several policies, the same games
# python launch/evaluate.py suite=social_nav run=<run dir>     every scenario of scenarios/social_nav/
# python launch/evaluate.py env=social_nav suite=social_nav tournament=social_nav   the suite's table
defaults:
  - env: drone2d
  - _self_
  - tournament: null
  - override hydra/job_logging: stdout

run: null             # a training run folder: its config and its newest checkpoint are used
checkpoint: null      # a specific checkpoint folder (default: the run's newest)
policy: trained       # trained (needs run=) | random | an expert of the task (drone2d: pid)
episodes: 20          # one episode per env; env i is the same case for every policy
seed: 1000            # evaluation seed (the training runs' eval.seed)
env_overrides: null   # env keys changed for this evaluation of a trained run, e.g. '{num_people: 8, max_people: 8}'
record_envs: 3        # episodes drawn in the Rerun recording
suite: null           # a scenario suite (scenarios/<suite>/*.yaml, seeded families): score every scenario
out: null             # the .rrd to write (default: <run>/rollouts/eval_<policy>_<time>.rrd, or outputs/eval/)

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
