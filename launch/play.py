"""Fly one 100-s drone2d balloon game from the keyboard: python launch/play.py [seed=1000] [hold_seconds=0.25]."""
import sys

import hydra

from torchrl_nav.app import CONF_DIR, check_group_overrides
from torchrl_nav.play import play_main

if __name__ == "__main__":
    check_group_overrides(sys.argv[1:])
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="play")(play_main)()
