"""Export a run's policy for a robot: python launch/export.py <run> --format onnx --out <dir>.

Writes <dir>/policy.onnx (or policy.pt with --format torchscript) and <dir>/policy.json; run it anywhere with
``torchrl_nav.deploy`` (NumPy and onnxruntime: pip install .[deploy]).  See docs/deploy.md."""

import json
import sys

from torchrl_nav.errors import ConfigError, OneLineArgumentParser
from torchrl_nav.evaluation.export import FORMATS, export_policy

if __name__ == "__main__":
    parser = OneLineArgumentParser(description=__doc__)
    parser.add_argument("run", help="a training run or pretrained/ folder, or one checkpoint of a run")
    parser.add_argument("--out", required=True, help="the folder to write (new, empty, or an earlier export)")
    parser.add_argument("--format", default="onnx", help=f"one of {', '.join(FORMATS)}")
    parser.add_argument("--episodes", type=int, default=100, help="evaluation episodes of policy.json's score")
    parser.add_argument("--seed", type=int, default=1000, help="evaluation seed of policy.json's score")
    parser.add_argument("--checkpoint", help="a checkpoint path (default: the run's newest)")
    args = parser.parse_args()
    try:
        spec = export_policy(args.run, args.out, args.format, args.episodes, args.seed, args.checkpoint)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    print(json.dumps({"out": args.out, "model": spec["model"], "evaluation": spec["evaluation"]["metrics"]}, indent=2))
