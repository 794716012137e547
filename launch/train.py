"""Train a policy: python launch/train.py [env=...] [algo=...] [key=value ...] (see --help)."""
import sys

import hydra

from torchrl_nav.app import CONF_DIR, check_group_overrides, train_main

if __name__ == "__main__":
    check_group_overrides(sys.argv[1:])
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="config")(train_main)()
