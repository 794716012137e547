"""Summarise a sweep: python launch/sweep_summary.py <multirun dir | run folders ...> [--metric eval/return].

One table (mean and 95% interval over seeds per config group) on stdout, and sweep_summary.json, .csv and
.png in the multirun folder (or --out)."""

import sys

from torchrl_nav.sweeps import main

if __name__ == "__main__":
    sys.exit(main())
