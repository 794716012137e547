"""The privileged teacher DAgger learns from (tasks/social_nav/expert.py), driving the suite's cases itself.

It replans every step against the sim's own map and a copy of its crowd, so it bounds what the student
(which senses only LiDAR and three tracked people) can learn from it; beside the bound
(benchmarks/social_nav_bound.py: the future known, every plan tried) it says how much of each scenario a
robot passes that only predicts. Each scenario's first ``--cases`` cases (evaluation seed 1000, the
suite's own), one simulation per case, every case to its first ending. ``--expert KEY=VALUE`` sets the
teacher's keys: ``predict=observed`` makes it a planner that knows what a robot can know (the tracked
people's positions and velocities, the map, the crowd's dynamics; not where people are going),
``intrusion_cost=5`` charges the robot-attributable intrusion.

    python -m benchmarks.social_nav_teacher --cases 100
    python -m benchmarks.social_nav_teacher --cases 50 --expert predict=observed --stem social_nav_teacher_observed
"""

from __future__ import annotations

import time

import numpy as np
from omegaconf import OmegaConf

from benchmarks.harness import composed_config, machine_info, markdown_table, scenario_study
from torchrl_nav.envs.builder import make_task
from torchrl_nav.evaluation.suite import scenario_env, suite_scenarios

ENDINGS = ("success", "collision_person", "collision_obstacle", "collision_wall", "timeout")


def drive_cases(env_cfg, cases: int, seed: int, expert: dict | None = None) -> dict:
    """The teacher on cases 0..cases-1: each case's ending shares and its robot-attributable intrusion."""
    teacher = {"expert": {**(expert or {}), "enabled": True}}
    task = make_task(OmegaConf.merge(env_cfg, teacher), cases, seed, nthread=1)
    task.reset()
    ending = np.full(cases, "", dtype=object)
    steps = np.zeros(cases)
    intrusion = np.zeros(cases)
    for _ in range(task.max_steps):
        info = task.step(task.expert_action()).info
        open_ = ending == ""
        steps[open_] += 1
        intrusion[open_] = info["robot_intrusion_steps"][open_]
        for kind in ENDINGS:
            ending[(ending == "") & np.asarray(info[kind], bool)] = kind
        if (ending != "").all():
            break
    ending[ending == ""] = "timeout"
    shares = {kind: float(np.mean(ending == kind)) for kind in ENDINGS}
    return {**shares, "robot_intrusion": float(np.sum(intrusion) / np.sum(steps))}


def run(scenarios: list[str], cases: int, seed: int, expert: dict | None = None) -> dict:
    base = composed_config(["env=social_nav"]).env
    paths = {p.stem: p for p in suite_scenarios("social_nav")}
    out: dict = {"cases": cases, "seed": seed, "expert": expert or {}, "scenarios": {}}
    for name in scenarios:
        began = time.perf_counter()
        out["scenarios"][name] = drive_cases(scenario_env(base, paths[name]), cases, seed, expert)
        out["scenarios"][name]["seconds"] = round(time.perf_counter() - began, 1)
        print(name, out["scenarios"][name], flush=True)
    out["machine"] = machine_info()
    return out


def table(d: dict) -> str:
    header = ["scenario", "success", "hit person", "hit obstacle", "hit wall", "timeout", "robot intrusion"]
    rows = [[name] + [f"{s[k]:.2f}" for k in (*ENDINGS, "robot_intrusion")] for name, s in d["scenarios"].items()]
    return "\n".join(markdown_table(header, rows)) + "\n"


def main(argv=None) -> dict:
    return scenario_study(__doc__, "social_nav_teacher", run, table, argv, teacher=True)


if __name__ == "__main__":
    main()
