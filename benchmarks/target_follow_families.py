"""target_follow past the paper: every target family x policy on identical cases, chasing on after the first
reach (``env.end_on_reach=false``) so the time to target and the tracking share are both measured.

    python -m benchmarks.target_follow_families [--episodes 1000] [--policies pretrained/target_follow_wheeled
        pure_pursuit proportional_navigation] [--families mixed spline varying_speed evasive]

Per family: one tournament (``torchrl_nav.evaluation.tournament.run_tournament``) of every policy on the
same ``--episodes`` cases of the wheeled robot (evaluation seed 2000, never a training seed), then per
policy: success (reached the target region at least once within the 120 s), time to the first reach,
the share of the time after it spent within the region (tracking), the mean and final distance and the
path length. Which families are catchable follows from the target's speed profile
(``torchrl_nav.tasks.target_follow.task.CATCHABLE``). Writes target_follow_families.{json,md}.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.harness import REPO, machine_info, markdown_table, write_results

FAMILIES = ["mixed", "spline", "varying_speed", "evasive", "obstacles"]
# a family that is not a pattern of its own: the env settings it adds
FAMILY_ENV = {"obstacles": {"pattern": "spline", "obstacles": 4}}  # spline targets walking behind 4 obstacles
POLICIES = ["pretrained/target_follow_wheeled", "pure_pursuit", "proportional_navigation"]
METRICS = (
    ("success", "success", 3),
    ("time_to_target_s", "time to target s", 1),
    ("tracking_share", "tracking", 3),
    ("mean_distance_m", "mean distance m", 2),
    ("final_distance_m", "final distance m", 2),
    ("path_length_m", "path m", 1),
    ("collision", "collisions", 3),  # the obstacle family's
)


def family_env(family: str):
    from omegaconf import OmegaConf

    env = OmegaConf.load(REPO / "conf/env/target_follow.yaml")
    family_settings = FAMILY_ENV.get(family, {"pattern": family})
    return OmegaConf.merge(env, {"robot": "wheeled", "end_on_reach": False, **family_settings})


def observation_of(policy: str) -> dict:
    """The observation settings a trained entrant needs (its run's), {} for a classical pursuer (any of
    the egocentric observations: it reads their first 9 values)."""
    from omegaconf import OmegaConf

    config = Path(policy) / "config.yaml"
    if not config.is_file():
        return {}
    env = OmegaConf.load(config).env
    return {"observation": env.get("observation", "egocentric"), "lidar": dict(env.get("lidar", {}))}


def family_tournament(family: str, policies, episodes: int, seed: int) -> dict:
    """Every policy on the same cases: one tournament per observation the entrants need (the cases do not
    depend on it: the targets and obstacles draw from their own streams), the classical pursuers with the
    first group."""
    from omegaconf import OmegaConf

    from torchrl_nav.evaluation.tournament import run_tournament

    groups: dict[str, tuple[dict, list]] = {}
    for policy in policies:
        needs = observation_of(policy)
        key = repr(sorted(needs.items())) if needs else ""
        groups.setdefault(key, (needs, []))[1].append(policy)
    if "" in groups and len(groups) > 1:  # the pursuers play beside the first trained group
        first = next(k for k in groups if k)
        groups[first][1].extend(groups.pop("")[1])
    results = {}
    for needs, members in groups.values():
        results.update(run_tournament(members, OmegaConf.merge(family_env(family), needs), episodes, seed))
    return results


def interception_bound(family: str, episodes: int, seed: int) -> list[float] | None:
    """Per case, a lower bound on any robot's time to target: the first t at which the target lies within
    max_linear * t + success_radius of the start (a robot that needs no time to turn or to accelerate and
    knows the target's whole future). None for the evasive family, whose path depends on the robot."""
    import numpy as np

    from torchrl_nav.evaluation.evaluate import make_eval_env

    if family == "evasive":
        return None
    cfg = family_env(family)
    env = make_eval_env(cfg, episodes, seed, "continuous")
    env.set_seed(env.task.streams.seed)
    env.reset()
    task = env.task
    times = np.arange(0, task.max_steps + 1) * task.dt
    first = np.full(task.num_envs, np.nan)
    for t in times:  # the target's clean path (noisy_circle's +-0.1 m jitter left out)
        gap = np.linalg.norm(task.clean_target(task._all, np.full(task.num_envs, t)), axis=1)
        hit = np.isnan(first) & (gap <= float(cfg.max_linear) * t + float(cfg.success_radius))
        first[hit] = t
    return [float(v) for v in first]


def run(families, policies, episodes: int, seed: int) -> dict:
    import torch

    from torchrl_nav.logging.metrics import mean_ci95
    from torchrl_nav.tasks.target_follow.task import CATCHABLE

    torch.set_num_threads(1)
    out = {"episodes": episodes, "seed": seed, "machine": machine_info(), "families": {}}
    for family in families:
        results = family_tournament(family, policies, episodes, seed)
        parts = {"mixed": ("noisy_circle", "circle", "segment"), "obstacles": ("spline",)}.get(family, (family,))
        bound = interception_bound(family, episodes, seed)
        out["families"][family] = {
            "catchable": "; ".join(f"{p}: {CATCHABLE[p]}" for p in parts),
            "interception_bound_s": None if bound is None else [float(v) for v in mean_ci95(bound)],
            "policies": {
                name: {m: [float(v) for v in mean_ci95(r.per_episode[m])] for m, _, _ in METRICS if m in r.per_episode}
                for name, r in results.items()
            },
        }
        print(family, {n: round(p["success"][0], 3) for n, p in out["families"][family]["policies"].items()})
    return out


def table(d: dict) -> str:
    header = ["family", "policy", *(label for _, label, _ in METRICS)]
    rows = []
    for family, f in d["families"].items():
        for name, m in f["policies"].items():
            cells = [family, name.removeprefix("pretrained/")]
            for key, _, digits in METRICS:
                mean, half = m.get(key, (float("nan"), float("nan")))
                cells.append("-" if mean != mean else f"{mean:.{digits}f} +- {half:.{digits}f}")
            rows.append(cells)
    lines = markdown_table(header, rows)
    lines += [
        "",
        "Lower bound on the time to target (a robot that turns and accelerates instantly and knows the",
        "target's future: the first t with |target(t)| <= max_linear t + success_radius), mean over the same cases:",
    ]
    for family, f in d["families"].items():
        b = f.get("interception_bound_s")
        lines.append(
            f"- {family}: " + ("depends on the robot (no bound)" if b is None else f"{b[0]:.1f} +- {b[1]:.1f} s")
        )
    lines += ["", "Catchable (from the target's speed profile):"]
    lines += [f"- {family}: {f['catchable']}" for family, f in d["families"].items()]
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2000)
    ap.add_argument("--families", nargs="+", default=FAMILIES)
    ap.add_argument("--policies", nargs="+", default=POLICIES)
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--stem", default="target_follow_families", help="the output files' name (<stem>.json, .md)")
    args = ap.parse_args(argv)
    d = run(args.families, args.policies, args.episodes, args.seed)
    d["command"] = "python -m benchmarks.target_follow_families " + " ".join(
        ["--episodes", str(args.episodes), "--families", *args.families, "--policies", *args.policies]
        + ([] if args.stem == "target_follow_families" else ["--stem", args.stem])
    )
    write_results(args.out, args.stem, d, table(d))
    return d


if __name__ == "__main__":
    main()
