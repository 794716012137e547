"""Train a policy: python launch/train.py [env=...] [algo=...] [key=value ...] (see --help)."""
import sys

import hydra

from torchrl_nav.app import CONF_DIR, check_composes, check_group_overrides, check_sweep_jobs, train_main

if __name__ == "__main__":
    check_group_overrides(sys.argv[1:])
    if "-m" in sys.argv or "--multirun" in sys.argv:
        check_sweep_jobs(sys.argv[1:])
    elif not any(a in sys.argv for a in ("--help", "-h", "--cfg", "-c", "--info")):
        check_composes("config", sys.argv[1:])
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="config")(train_main)()
