app_name: torchrl_nav
header: |
  torchrl_nav: robotics RL in batched MuJoCo on TorchRL.

  python launch/train.py                      # PPO on drone2d, a few minutes on a laptop CPU
  python launch/train.py algo=sac env.differential=0.0006
  python launch/train.py -m algo=ppo,sac seed=0,1,2
  python launch/train.py resume=<run dir>     # continue a run from its newest checkpoint
footer: |
  Override any key with key=value; see conf/ for every option and its comment.
template: |
  ${hydra.help.header}
  == Configuration groups ==
  Compose your configuration from those groups (group=option)

  $APP_CONFIG_GROUPS

  == Config ==
  Override anything in the config (foo.bar=value)

  $CONFIG

  ${hydra.help.footer}
