"""Long-run soak: a batched env stepped for many env steps with random actions and resets, memory watched.

    python -m benchmarks.soak [--env drone2d] [--steps 10000000] [--num-envs 256] [--out benchmarks/results]

Steps ``BatchedMujocoEnv`` through TorchRL's ``step_and_maybe_reset`` (so every finished
episode resets, as in training) until ``--steps`` env steps, sampling the process's resident
memory (RSS, from /proc/self/statm) every 1% of the run.  Growth is measured from the RSS after
the first 5% (imports, caches and allocator pools are warm by then) to the end.  Writes
``soak_<env>.json`` / ``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="drone2d")
    ap.add_argument("--steps", type=int, default=10_000_000)
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results"))
    args = ap.parse_args(argv)
    import torch

    from torchrl_nav.envs.batched import BatchedMujocoEnv
    from torchrl_nav.envs.builder import make_task

    torch.set_num_threads(1)
    torch.manual_seed(0)
    env = BatchedMujocoEnv(make_task({"name": args.env}, num_envs=args.num_envs, seed=0))
    calls = max(1, args.steps // args.num_envs)
    every = max(1, calls // 100)
    td = env.reset()
    samples, episodes, t0 = [], 0, time.perf_counter()
    for i in range(calls):
        td["action"] = env.action_spec.rand()
        out, td = env.step_and_maybe_reset(td)
        episodes += int(out["next", "done"].sum())
        if i % every == 0 or i == calls - 1:
            samples.append(
                {"env_steps": (i + 1) * args.num_envs, "rss_mb": rss_mb(), "seconds": time.perf_counter() - t0}
            )
    warm = samples[max(1, len(samples) // 20)]
    end = samples[-1]
    growth = (end["rss_mb"] - warm["rss_mb"]) / warm["rss_mb"]
    result = {
        "config": vars(args),
        "env_steps": calls * args.num_envs,
        "episodes": episodes,
        "seconds": end["seconds"],
        "rss_start_mb": samples[0]["rss_mb"],
        "rss_warm_mb": warm["rss_mb"],
        "rss_end_mb": end["rss_mb"],
        "growth_from_warm": growth,
        "target_growth": 0.05,
        "samples": samples,
    }
    lines = [
        f"# soak: {args.env}, {calls * args.num_envs:,} env steps ({args.num_envs} envs, random actions, "
        f"{episodes:,} episodes reset)",
        "",
        f"RSS after the first step {samples[0]['rss_mb']:.1f} MB, after 5% {warm['rss_mb']:.1f} MB, at the end "
        f"{end['rss_mb']:.1f} MB: growth {growth:+.2%} from the 5% mark (target < 5%); {end['seconds']:.0f} s.",
    ]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"soak_{args.env}.json").write_text(json.dumps(result, indent=2))
    (out / f"soak_{args.env}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
