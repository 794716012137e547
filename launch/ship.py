"""Ship a run's policy: python launch/ship.py <run dir> <name> -> pretrained/<name>/ with a manifest."""

import json
import sys

from torchrl_nav.errors import ConfigError, OneLineArgumentParser
from torchrl_nav.evaluation.ship import ship_run

if __name__ == "__main__":
    parser = OneLineArgumentParser(description=__doc__)
    parser.add_argument("run")
    parser.add_argument("name")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000, help="evaluation seed of the manifest's score")
    parser.add_argument(
        "--checkpoint", help="a checkpoint path, or best (the run's best periodic evaluation); default: the newest"
    )
    parser.add_argument(
        "--replace", action="store_true", help="replace a policy already shipped under this name (same task and algo)"
    )
    args = parser.parse_args()
    try:
        manifest = ship_run(args.run, args.name, args.episodes, args.seed, args.checkpoint, replace=args.replace)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    print(json.dumps(manifest["evaluation"], indent=2))
