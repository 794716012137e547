"""Score a run, a checkpoint or a scripted policy: python launch/evaluate.py run=<dir> [episodes=N]."""

from torchrl_nav.app import evaluate_cli

if __name__ == "__main__":
    evaluate_cli()
