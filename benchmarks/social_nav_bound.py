"""How many of the suite's cases a robot can pass at all: a privileged search over plans, per scenario.

The field's targets ask for >= 0.95 success and <= 1% person collisions in every scenario of scenarios/social_nav/.
A standing robot is hit in 41-65% of the corridor and fast-people cases (the crowd's people turn away
from a robot late), so this measures what the robot itself can do there, knowing the future: each suite
case (evaluation seed, episode index: the same draws as the suite's) is copied into K simulations, the
same env id in each, and each copy drives one plan with the true pose: to a via-point (a grid over the
room, plus the start itself) at top speed, wait there W seconds (several W), then to the goal. The crowd
reacts to each copy's robot as it does in the suite. A case is *passable* when some plan reaches the goal
without touching anything, *safe* when some plan ends without touching a person (reached or not), and
*passable within the intrusion target* when some plan reaches the goal untouched with its robot-attributable
intrusion (steps inside someone's intimate zone while the robot drives towards them) on at most 2% of its
steps; the mean over passable cases of each one's least intrusion among its passing plans is what a
clairvoyant that always passes, as quietly as these plans allow, would average.

These are lower bounds on what a planner that knew the people's future could do with this robot (0.26
m/s, 1.82 rad/s, no reverse): a case no plan passes may still have a cleverer way through. The search
is no policy (it sees the future and tries K times); it bounds the targets.

    python -m benchmarks.social_nav_bound --cases 100 --scenarios frontal_corridor fast_people
"""

from __future__ import annotations

import multiprocessing
import os
import time

import numpy as np

from benchmarks.harness import composed_config, machine_info, markdown_table, scenario_study
from torchrl_nav.envs.builder import make_task
from torchrl_nav.evaluation.suite import scenario_env, suite_scenarios
from torchrl_nav.tasks.social_nav.expert import REACHED, drive_to

WAITS_S = (0.0, 3.0, 6.0)
GRID = (9, 5)  # via-points across the room's width and depth
MARGIN = 0.35  # m from the room's walls
WORKERS = min(2, os.cpu_count() or 1)  # processes searching cases side by side
INTRUSION_TARGET = 0.02  # the field's target: robot-attributable intrusion on at most 2% of steps


def plans(task) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) via-points (row 0 and the start's own row: waiting in place) and (K,) waits."""
    half = np.asarray(task.layout.size, np.float64) / 2 - MARGIN
    xs, ys = np.linspace(-half[0], half[0], GRID[0]), np.linspace(-half[1], half[1], GRID[1])
    grid = np.array([(x, y) for x in xs for y in ys])
    start, _ = task.robot_pose()
    points = np.concatenate([start[:1], grid])
    via = np.repeat(points, len(WAITS_S), axis=0)
    wait = np.tile(np.asarray(WAITS_S), len(points))
    return via, wait


def drive_action(task, target: np.ndarray, go: np.ndarray) -> np.ndarray:
    """The env action that turns towards ``target`` and drives at top speed once facing it (``go`` false:
    stand); the teacher's controller (tasks/social_nav/expert.py)."""
    pos, yaw = task.robot_pose()
    v, w = drive_to(target, pos, yaw, task.p.max_linear, task.p.max_angular)
    v, w = np.where(go, v, 0.0), np.where(go, w, 0.0)
    return task.actions(v, w)


def search_case(env_cfg, case: int, seed: int) -> dict:
    """Every plan on copies of case ``case``: the first outcome of each copy."""
    probe = make_task(env_cfg, 1, seed, env_ids=np.array([case]), nthread=1)
    probe.reset()
    via, wait = plans(probe)
    k = len(via)
    task = make_task(env_cfg, k, seed, env_ids=np.full(k, case), nthread=1)
    task.reset()
    start, _ = task.robot_pose()
    if not np.allclose(start, probe.robot_pose()[0][0]):  # every copy must be the suite's case
        raise RuntimeError(f"case {case}: the copies do not start where the suite's case does")
    phase = np.zeros(k, int)  # 0: to the via-point, 1: waiting, 2: to the goal
    waited = np.zeros(k)
    outcome = np.full(k, "", dtype=object)
    steps, intrusion = np.zeros(k), np.zeros(k)  # each copy's steps and robot-attributable intrusion steps
    goal = task.goal.copy()
    for _ in range(task.max_steps):
        pos, _ = task.robot_pose()
        arrived = (phase == 0) & (np.linalg.norm(via - pos, axis=1) < REACHED)
        phase[arrived] = 1
        waited[phase == 1] += task.p.ctrl_dt
        phase[(phase == 1) & (waited > wait)] = 2
        target = np.where((phase == 2)[:, None], goal, via)
        result = task.step(drive_action(task, target, phase != 1))
        info = result.info
        open_ = outcome == ""
        steps[open_] += 1
        intrusion[open_] = info["robot_intrusion_steps"][open_]
        for kind in ("success", "collision_person", "collision_obstacle", "collision_wall", "timeout"):
            first = (outcome == "") & np.asarray(info[kind], bool)
            outcome[first] = kind
        if (outcome != "").all():
            break
    outcome[outcome == ""] = "timeout"
    passing = outcome == "success"
    share = intrusion / np.maximum(steps, 1)
    return {
        "least_intrusion": float(share[passing].min()) if passing.any() else None,
        "plans": k,
        "passable": bool(passing.any()),
        "safe": bool((outcome != "collision_person").any()),
        "plans_succeeding": int(passing.sum()),
        "plans_hitting_a_person": int((outcome == "collision_person").sum()),
    }


def run(scenarios: list[str], cases: int, seed: int) -> dict:
    base = composed_config(["env=social_nav"]).env
    paths = {p.stem: p for p in suite_scenarios("social_nav")}
    out: dict = {"cases": cases, "seed": seed, "waits_s": list(WAITS_S), "grid": list(GRID), "scenarios": {}}
    for name in scenarios:
        env_cfg = scenario_env(base, paths[name])
        began = time.perf_counter()
        with multiprocessing.get_context("spawn").Pool(WORKERS) as pool:  # cases are independent
            found = pool.starmap(search_case, [(env_cfg, c, seed) for c in range(cases)])
        least = np.array([np.inf if f["least_intrusion"] is None else f["least_intrusion"] for f in found])
        out["scenarios"][name] = {
            "passable_within_intrusion": float(np.mean(least <= INTRUSION_TARGET)),
            # a clairvoyant that takes, in each passable case, its passing plan of least robot intrusion
            "mean_least_intrusion": float(np.mean(least[np.isfinite(least)])) if np.isfinite(least).any() else None,
            "least_intrusion_per_case": [None if not np.isfinite(x) else round(float(x), 4) for x in least],
            "passable": float(np.mean([f["passable"] for f in found])),
            "safe": float(np.mean([f["safe"] for f in found])),
            "plans": found[0]["plans"],
            "mean_plans_succeeding": float(np.mean([f["plans_succeeding"] for f in found])),
            "seconds": round(time.perf_counter() - began, 1),
        }
        print(name, out["scenarios"][name], flush=True)
    out["machine"] = machine_info()
    return out


def table(d: dict) -> str:
    rows = [
        [
            name,
            f"{s['passable']:.2f}",
            f"{s['safe']:.2f}",
            f"{s['passable_within_intrusion']:.2f}",
            "-" if s["mean_least_intrusion"] is None else f"{s['mean_least_intrusion']:.3f}",
            f"{s['mean_plans_succeeding']:.1f} of {s['plans']}",
        ]
        for name, s in d["scenarios"].items()
    ]
    header = ["scenario", "passable (some plan reaches the goal untouched)", "safe (some plan hits no person)"]
    header += ["passable with robot intrusion <= 2%", "least robot intrusion of a passing plan (mean)"]
    return "\n".join(markdown_table(header + ["plans succeeding per case"], rows)) + "\n"


def main(argv=None) -> dict:
    return scenario_study(__doc__, "social_nav_bound", run, table, argv)


if __name__ == "__main__":
    main()
