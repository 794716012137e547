"""A scenario suite: every layout family in scenarios/<suite>/ scored for one policy or several side by side.

``python launch/evaluate.py suite=social_nav run=<run>`` plays the run's policy on each scenario (its own env
config with the scenario's layout), ``... suite=social_nav tournament=social_nav env=social_nav`` plays
every entrant of the tournament on identical cases of each scenario. Each scenario is a seeded family (a
layout file with ranges, rooms.py), so its ``episodes`` cases differ; the cases depend only on the
evaluation seed and the episode index, never on the policy. Results: a table (scenario x policy), a JSON
file and one Rerun recording beside it, with each scenario's first case of every policy.
"""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.evaluate import EvalResult
from torchrl_nav.evaluation.tournament import Entrant, run_tournament
from torchrl_nav.logging.metrics import mean_ci95
from torchrl_nav.paths import REPO_ROOT

SCENARIOS = REPO_ROOT / "scenarios"
SUITE_TASKS = {"social_nav": "social_nav"}  # suite -> the task its scenarios are layouts of
# the columns of the suite's table (social_nav's episode metrics), in order
TABLE_METRICS = (
    ("success", "success", 2),
    ("collision_person", "hit person", 3),
    ("collision_obstacle", "hit obstacle", 3),
    ("collision_wall", "hit wall", 3),
    ("timeout", "timeout", 2),
    ("spl", "SPL", 2),
    ("robot_intrusion_ratio", "robot intrusion", 3),
    ("crowdnav_intrusion_ratio", "CrowdNav++ intrusion", 3),
    ("min_person_gap_m", "min gap m", 2),
    ("time_to_goal_s", "time to goal s", 1),
)


def suite_scenarios(suite: str) -> list[Path]:
    """The scenario files of ``suite``, by name."""
    if suite not in SUITE_TASKS:
        raise ConfigError("suite", suite, f"choose one of {', '.join(SUITE_TASKS)}")
    return sorted((SCENARIOS / suite).glob("*.yaml"))


def check_suite_env(suite: str, env_cfg) -> None:
    """A known suite, scored on its own task."""
    suite_scenarios(suite)
    task = SUITE_TASKS[suite]
    if env_cfg.name != task:
        raise ConfigError("suite", suite, f"its scenarios are {task} layouts; score them with env={task}")


def scenario_env(env_cfg, scenario: Path) -> DictConfig:
    """``env_cfg`` on the scenario's layout, with person slots for as many people as it can hold."""
    from torchrl_nav.tasks.social_nav.rooms import load_layout

    slots = load_layout(scenario).people_slots
    return OmegaConf.merge(env_cfg, {"layout_file": str(scenario), "max_people": max(int(env_cfg.max_people), slots)})


def run_suite(
    entrants: list[Entrant], env_cfg, suite: str, episodes: int, seed: int, recorder=None
) -> dict[str, dict[str, EvalResult]]:
    """scenario name -> entrant name -> result, every entrant on the same ``episodes`` cases of each."""
    check_suite_env(suite, env_cfg)
    return {
        path.stem: run_tournament(entrants, scenario_env(env_cfg, path), episodes, seed, recorder, path.stem + "/")
        for path in suite_scenarios(suite)
    }


def suite_record(results: dict[str, dict[str, EvalResult]], episodes: int, seed: int) -> dict:
    """Per scenario and policy, every episode metric's mean and 95% CI (what the JSON holds)."""
    return {
        "episodes": episodes,
        "seed": seed,
        "scenarios": {
            scenario: {
                name: {m: [float(v) for v in mean_ci95(vals)] for m, vals in r.per_episode.items()}
                for name, r in by_policy.items()
            }
            for scenario, by_policy in results.items()
        },
    }


def format_suite(record: dict) -> str:
    """The markdown table: one row per scenario and policy."""
    header = ["scenario", "policy", *(label for _, label, _ in TABLE_METRICS)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * 2 + "---:|" * len(TABLE_METRICS)]
    for scenario, by_policy in record["scenarios"].items():
        for name, metrics in by_policy.items():
            cells = [scenario, name]
            for key, _, digits in TABLE_METRICS:
                mean, half = metrics.get(key, (float("nan"), float("nan")))
                cells.append(f"{mean:.{digits}f} ± {half:.{digits}f}")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_suite(record: dict, out: Path) -> str:
    """``out``'s .json and .md beside the .rrd; returns the table."""
    table = format_suite(record)
    out.with_suffix(".json").write_text(json.dumps(record, indent=1))
    n, seed = record["episodes"], record["seed"]
    out.with_suffix(".md").write_text(f"{n} episodes per scenario and policy, evaluation seed {seed}\n\n{table}\n")
    return table
