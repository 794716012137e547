"""Score a run, a checkpoint or a scripted policy: python launch/evaluate.py run=<dir> [episodes=N]."""
import sys

import hydra

from torchrl_nav.app import CONF_DIR, check_composes, check_group_overrides, evaluate_main

if __name__ == "__main__":
    check_group_overrides(sys.argv[1:])
    if not any(a in sys.argv for a in ("--help", "-h", "--cfg", "-c", "--info")):
        check_composes("evaluate", sys.argv[1:])
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="evaluate")(evaluate_main)()
