"""Train a policy: python launch/train.py [env=...] [algo=...] [key=value ...] (see --help)."""

from torchrl_nav.app import train_cli

if __name__ == "__main__":
    train_cli()
