"""Fly one 100-s drone2d balloon game from the keyboard: python launch/play.py [seed=1000] [hold_seconds=0.25]."""

from torchrl_nav.play import play_cli

if __name__ == "__main__":
    play_cli()
