"""The generated results tables of README.md and docs/results.md, from the benchmarks' JSON in benchmarks/results/.

    python -m benchmarks.readme_results           # rewrite the generated blocks of both files in place
    python -m benchmarks.readme_results --check   # exit 1, naming each file's stale blocks, if either is out of date
        [--readme README.md] [--page docs/results.md] [--results benchmarks/results]

Each generated block sits between ``<!-- results:NAME -->`` and ``<!-- /results:NAME -->``. docs/results.md
holds the full results (NAME: a key of ``BLOCKS``): a block holds one table built from one JSON file (ours
beside the paper's number where the paper reports one), or the benchmark script's own tables rendered by
the script's own function; then one line on how it was measured with the command that reruns it, then the
figures the benchmark saved. README.md holds two blocks (``README_BLOCKS``): the headline table, one row per
task, the paper's headline number beside our best, each row linking to the task's section of
docs/results.md (the check fails if that section is missing); and social_nav's encounter summary, the
shipped policy per scenario against the best learned and classical entrants and the issue's targets.
Everything outside the markers is hand-written and left alone: the analysis prose. The papers' numbers
that no JSON carries are in the small dicts below, taken from docs/papers/*.md. tests/test_readme_results.py
runs ``--check``, so neither committed file can drift from the committed JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from benchmarks import learner_cost as learner
from benchmarks import task_peers as peers
from benchmarks.harness import KUKA_PAPER, fmt
from benchmarks.learning_cost import how as learning_cost_how
from benchmarks.learning_cost import table as learning_cost_table
from benchmarks.maze_tabular_q import markdown as tabular_q_markdown
from benchmarks.social_nav_throughput import render as social_nav_throughput_render
from benchmarks.target_follow_transfer import render as transfer_render

REPO = Path(__file__).resolve().parents[1]

# the papers' numbers where a JSON does not carry them (docs/papers/*.md, as the README's tables gave them)
SOCIAL_NAV_PAPER = {"ppo": "0.70 (20 episodes)", "ppo_cl": "0.80 (20 episodes)"}  # success, 3 people
TARGET_FOLLOW_PAPER = {"finetuned": "0.758"}  # 758 of 1000 test episodes after fine-tuning on the simulator
MAZE_PAPER = "no rate over mazes: its student exited its training maze (in 256 s) and one unfamiliar maze"
KUKA_PAPER_NOTE = "its success and its time to the 50% stop on a 20-thread workstation"


class ReadmeError(Exception):
    """A README or results folder the blocks cannot be generated into or from."""


class Part(NamedTuple):
    lines: list[str]  # the block's tables and any generated sentence under them
    how: str  # how it was measured (one sentence, no final period)
    command: str  # the command that reruns it


@dataclass(frozen=True)
class Block:
    source: str | tuple[str, ...]  # JSON stem(s) in the results folder; with several, build
    build: Callable[[dict], Part]  # gets {stem: JSON} and "page", the results page's link
    figures: tuple[tuple[str, str], ...] = ()  # (png in the results folder, alt text)

    @property
    def sources(self) -> tuple[str, ...]:
        return (self.source,) if isinstance(self.source, str) else self.source


# ---- formatting -----------------------------------------------------------------------


def row_line(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def md_table(header: list[str], rows: list[list[str]], align: str) -> list[str]:
    """A markdown table; ``align`` has one letter per column, l(eft) or r(ight)."""
    rule = ["---:" if a == "r" else "---" for a in align]
    return [row_line(header), row_line(rule), *(row_line(r) for r in rows)]


def ci(mean: float, half: float, digits: int = 3) -> str:
    return f"{mean:.{digits}f} +- {half:.{digits}f}"


def joined(values, spec: str = ".2f") -> str:
    """Per-seed values side by side; '-' where one is missing (e.g. no exit, so no time)."""
    return ", ".join("-" if v is None else format(v, spec) for v in values)


def same_or_each(cells: list[str]) -> str:
    """One value when every seed gives it, else each seed's."""
    return cells[0] if len(set(cells)) == 1 else ", ".join(cells)


def minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min"


def kilo(frames: float) -> str:
    return f"{frames / 1000:,.0f}k"


def flags(config: dict, names: tuple[str, ...]) -> str:
    """The command-line flags that rerun a study with the configuration its JSON records.

    Derived, not written by hand: a study rerun with other flags then makes its block stale (``--check``
    fails) instead of leaving a command in the README that no longer reproduces the table."""
    parts = []
    for name in names:
        value = config.get(name)
        if value is not None and value != "" and value != []:
            text = " ".join(map(str, value)) if isinstance(value, list) else str(value)
            parts.append(f"--{name.replace('_', '-')} {text}")
    return " ".join(parts)


def body(md: str) -> list[str]:
    """A script's own .md report without its title: the README section gives the context."""
    lines = [line for line in md.strip("\n").split("\n") if not line.startswith("# ")]
    while lines and not lines[0].strip():
        lines.pop(0)
    return lines


# ---- learning cost ---------------------------------------------------------------------


def learning_cost(d: dict) -> Part:
    """Frames and wall-clock to each paper's headline, per task and algorithm: benchmarks/learning_cost.py's
    own table of its JSON (which already holds what it read from the studies and any long run)."""
    return Part(learning_cost_table(d), learning_cost_how(d), d["command"])


# ---- drone2d ---------------------------------------------------------------------------

# the committed 6-minute and to-66 tables ran SAC's defaults before the learner work: batch 512, 1/16 update per frame
SB3_AGENTS = {
    "ours": "ours (`algo=sac`, then batch 512 x 1/16 update per frame; 256 batched envs)",
    "sb3_default": "SB3 SAC at its defaults (1 env)",
    "sb3_oursettings": "SB3 SAC at our settings (8 envs, DummyVecEnv)",
}
# the seeded comparison at the current defaults (--seeds: agents named <agent>_s<seed>)
SEEDED_AGENTS = {
    "ours": "ours (`algo=sac`: batch 2048 x 1/64 update per frame, 3-step returns; 256 batched envs)",
    "ours_crossq": "ours, CrossQ (`algo=crossq`)",
    "sb3_oursettings": "SB3 SAC at our settings (8 envs, DummyVecEnv)",
    "sb3_crossq": "sb3-contrib CrossQ at our CrossQ settings (8 envs)",
}


def seeded_labels(d: dict) -> dict[str, str]:
    out = {}
    for name in d["agents"]:
        base, _, seed = name.rpartition("_s")
        out[name] = f"{SEEDED_AGENTS.get(base, base)}, seed {seed}"
    return out


def balloons(point: dict | None) -> str:
    return "n/a" if point is None else ci(point["balloons"], point["ci95"] or 0.0, 1)


TOURNAMENT_EXPERTS = {"pid": "PID, cascaded, gains adapted (`torchrl_nav/tasks/drone2d/pid.py`)", "random": "random"}


def produced_by(source: dict | None) -> str:
    """The command(s) that trained an entrant, with seed and the checkpoint it plays."""
    if not source:
        return "-"
    runs = source["produced_by"]
    commands = "; then ".join(f"`{r['command']}`" for r in runs)
    meta = source.get("checkpoint_metadata") or {}
    best = meta.get("best")
    which = (
        f"its best periodic evaluation ({best['score']:g} at {best['frames']:,} frames)"
        if best
        else f"checkpoint {source['checkpoint']}"
        if source.get("checkpoint")
        else "its last checkpoint"
    )
    return f"{commands} (seed {runs[0]['seed']}; {which})"


def drone2d_tournament(d: dict) -> Part:
    ref = d.get("reference") or {}
    by_spec = dict(zip((a for a in d["agents"]), d["policies"], strict=True))  # agent names follow the policies' order
    rows = []
    for name, a in sorted(d["agents"].items(), key=lambda kv: -kv[1]["mean"]):
        spec = by_spec.get(name, name)
        label = TOURNAMENT_EXPERTS.get(name, f"`{spec}`")
        paper = ref.get(name, ref.get("sac", "-") if "sac" in name else "-")
        rows.append([label, ci(a["mean"], a["ci95"], 1), produced_by(d["sources"].get(spec)), str(paper)])
    rows.append(["human", "not measured (`python launch/play.py`)", "-", str(ref.get("human", "-"))])
    header = ["agent", f"{d['metric'].replace('_', ' ')} (95% CI)", "trained with", "paper"]
    how = (
        f"one tournament: {d['games']} games per agent, the same balloon sequences for every agent (evaluation "
        f"seed {d['seed']}), deterministic policies, commit {d['commit'][:10]}"
    )
    command = (
        f"python launch/evaluate.py tournament=drone2d seed={d['seed']} "
        f"'tournament.policies=[{','.join(d['policies'])}]' out=benchmarks/results/drone2d_tournament.rrd"
    )
    return Part(md_table(header, rows, "lrll"), how, command)


def drone2d_agents(d: dict) -> Part:
    """The script's own table and its d = 0.003 / 0.0006 verdicts (its figure and run list stay in its .md)."""
    from benchmarks.drone2d_agents import table

    lines = body(table(d))
    method = lines.pop(0)  # the "how it was measured" paragraph, which the block's line carries
    while not lines[0].startswith("|"):
        lines.pop(0)
    lines = lines[: next(i for i, line in enumerate(lines) if line.startswith("Dashed lines"))]
    while lines and not lines[-1].strip():
        lines.pop()
    return Part(lines, method.rstrip("."), d["settings"]["command"])


SB3_DQN_AGENTS = {
    "ours": "ours (`experiment=drone2d_dqn_grid5`, 256 batched envs)",
    "sb3_oursettings": "SB3 DQN at our settings (8 envs, DummyVecEnv; no dueling, no double DQN)",
    "sb3_sac_oursettings": "SB3 SAC at our SAC settings (8 envs, DummyVecEnv)",
}


def drone2d_vs_sb3(d: dict, labels: dict[str, str] = SB3_AGENTS) -> Part:
    tag = f"{d['target']:g}"  # the summary's keys are named after the target: wall_s_to_66, frames_to_66
    rows = []
    for name, agent in d["agents"].items():
        s = agent["summary"]
        wall, frames_then = s[f"wall_s_to_{tag}"], s[f"frames_to_{tag}"]
        reached = "no" if wall is None else f"after {wall:.0f} s ({frames_then:,} frames)"
        frames = "-" if s["frames_total"] is None else f"{s['frames_total']:,}"
        rows.append([labels.get(name, name), frames, balloons(s["best"]), balloons(s["final"]), reached])
    stops = "--stop-at-target" in d["command"]
    header = [
        "agent",
        "frames run" if stops else f"frames in {d['minutes']:g} min",
        "best",
        "final",
        f"paper's {tag} reached",
    ]
    budget = f"up to {d['minutes']:g} minutes" if stops else f"{d['minutes']:g} minutes"
    how = (
        f"{budget} of wall clock per agent"
        + (", each stopped at its first score of the target" if stops else "")
        + (
            f", {d['parallel']} agents at a time, each single-threaded on its own core"
            if d.get("parallel", 1) > 1
            else ""
        )
        + f", evaluations and start-up included; balloons per 100-s game on the same {d['eval']} "
        f"(95% CI); {d['machine']}"
    )
    return Part(md_table(header, rows, "lrrrl"), how, d["command"])


def drone2d_vs_sb3_dqn(d: dict) -> Part:
    return drone2d_vs_sb3(d, SB3_DQN_AGENTS)


# ---- social_nav ------------------------------------------------------------------------

SOCIAL_NAV_SB3_AGENTS = {
    "ours": "ours (`experiment=social_nav_ppo`, 64 batched envs)",
    "ours_fast": "ours, 10 epochs of minibatch 512 (`experiment=social_nav_ppo_fast`)",
    "sb3_default": "SB3 PPO at its defaults (DummyVecEnv of 8 envs)",
    "sb3_oursettings": "SB3 PPO at our settings (64 envs, DummyVecEnv)",
}


def social_nav_vs_sb3(d: dict) -> Part:
    def success(point: dict | None) -> str:
        return "n/a" if point is None else ci(point["success"], point["ci95"] or 0.0, 2)

    rows = []
    for name, agent in d["agents"].items():
        s = agent["summary"]
        wall, frames_then = s["wall_s_to_target"], s["frames_to_target"]
        reached = "no" if wall is None else f"after {wall:.0f} s ({frames_then:,} frames)"
        rows.append(
            [
                SOCIAL_NAV_SB3_AGENTS.get(name, name),
                f"{s['frames_total']:,}",
                success(s["best"]),
                success(s["final"]),
                reached,
            ]
        )
    stops = "--stop-at-target" in d["command"]
    reached_col = f"paper's {d['target']:.2f} reached" if d["target"] == 0.70 else f"{d['target']:.2f} reached"
    frames_col = "frames run" if stops else f"frames in {d['minutes']:g} min"
    header = ["agent", frames_col, "best", "final", reached_col]
    how = (
        f"{'up to ' if stops else ''}{d['minutes']:g} minutes of wall clock per agent, one after the other"
        + (", each stopped at its first score of the target" if stops else "")
        + f", evaluations and start-up included; success on the same {d['eval']} (95% CI); {d['machine']}"
    )
    return Part(md_table(header, rows, "lrrrl"), how, d["command"])


KUKA_SB3_AGENTS = {
    "ours": "ours (`experiment=kuka_dqn`, 32 batched envs)",
    "ours_multiasync": "ours, collection beside the updates (`collector=multiasync collector.num_workers=1`)",
    "sb3_oursettings": "SB3 DQN, our ConvTrunk and numbers (DummyVecEnv of 8 envs)",
}


def kuka_vs_sb3(d: dict) -> Part:
    rows = []
    for name, agent in d["agents"].items():
        s = agent["summary"]
        wall, frames_then = s["wall_s_to_target"], s["frames_to_target"]
        reached = "no" if wall is None else f"after {wall:.0f} s ({frames_then:,} frames)"
        best = "n/a" if s["best"] is None else f"{s['best']['success']:.2f}"
        frames = "-" if s["frames_total"] is None else f"{s['frames_total']:,}"
        rows.append([KUKA_SB3_AGENTS.get(name, name), frames, best, reached])
    header = ["agent", "frames run", "best rolling success", f"{d['target']:.2f} reached"]
    how = (
        f"up to {d['minutes']:g} minutes of wall clock per agent, one after the other, each stopped at its "
        f"first rolling success of the target, start-up included; {d['eval']}; {d['machine']}"
    )
    return Part(md_table(header, rows, "lrrl"), how, d["command"])


def social_nav_suite(d: dict) -> Part:
    from torchrl_nav.evaluation.suite import TABLE_METRICS

    header = ["scenario", "policy", *(label for _, label, _ in TABLE_METRICS)]
    rows = []
    for scenario, by_policy in d["scenarios"].items():
        for name, metrics in by_policy.items():
            cells = [scenario, name.removeprefix("pretrained/")]
            for key, _, digits in TABLE_METRICS:
                mean, half = metrics.get(key, (float("nan"), float("nan")))
                cells.append("-" if mean != mean else f"{mean:.{digits}f}")
            rows.append(cells)
    how = (
        f"{d['episodes']} episodes per scenario and policy on identical cases (evaluation seed {d['seed']}, "
        f"never used in training), each scenario a seeded family of scenarios/social_nav/; means (the JSON "
        f"holds every 95% CI); commit {str(d.get('commit'))[:7]}"
    )
    for added, names in _added_under_final_names(d.get("added", [])):
        if "renamed" in added:
            old, new = added["renamed"]
            how += f"; {old.split('/')[-1]}'s rows relabelled {new}: {added['note']}"
            continue
        how += (
            f"; {', '.join(names)} added from a later run at commit {str(added['commit'])[:7]} (`{added['command']}`), "
            "on the same cases: its stand_still matched the stored one in every metric "
            "(benchmarks/social_nav_suite_add.py)"
        )
    return Part(md_table(header, rows, "ll" + "r" * len(TABLE_METRICS)), how, d.get("command", ""))


def _added_under_final_names(log: list[dict]) -> list[tuple[dict, list[str]]]:
    """Each entry of the suite's ``added`` log with the row names its entrants carry now (later renames applied)."""
    names = [[p.split("/")[-1] for p in entry.get("policies", [])] for entry in log]
    for i, entry in enumerate(log):
        if "renamed" in entry:
            old, new = (n.split("/")[-1] for n in entry["renamed"])
            names[:i] = [[new if n == old else n for n in earlier] for earlier in names[:i]]
    return list(zip(log, names, strict=True))


def _classical(by_policy: dict) -> list[str]:
    """The classical entrants of a suite scenario; a planner with the path's guidance ("orca + path") is one."""
    return [k for k in by_policy if k.split(" ")[0] in ("orca", "social_force", "dwa")]


def _intrusion_or_dash(share: float | None) -> str:
    """An intrusion share to 3 digits; '-' where there is none (no plan passed any case)."""
    return "-" if share is None else f"{share:.3f}"


def _best_of(by_policy: dict, names: list[str]) -> str:
    """'success (person collisions), name' of the entrant among ``names`` with the highest success."""
    name = max(names, key=lambda k: by_policy[k]["success"][0])
    m = by_policy[name]
    return f"{m['success'][0]:.2f} ({m['collision_person'][0]:.3f}), {name}"


def social_nav_bound(d: dict) -> Part:
    """The privileged search's passable share per scenario beside the best success the suite measured."""
    bound, suite = d["social_nav_bound"], d["social_nav_suite"]
    host = bound["machine"]
    header = ["scenario", "passable (some plan succeeds)", "safe (some plan hits no person)"]
    header += ["passable with robot intrusion <= 2%", "least robot intrusion of a passing plan (mean)"]
    header += ["plans succeeding", "best learned success (hit person)", "best classical success (hit person)"]
    rows = []
    for scenario, b in bound["scenarios"].items():
        by_policy = suite["scenarios"][scenario]
        classical = _classical(by_policy)
        learned = [k for k in by_policy if k not in classical and k != "stand_still"]
        rows.append(
            [
                scenario,
                f"{b['passable']:.2f}",
                f"{b['safe']:.2f}",
                f"{b['passable_within_intrusion']:.2f}",
                _intrusion_or_dash(b["mean_least_intrusion"]),
                f"{b['mean_plans_succeeding']:.1f} of {b['plans']}",
                _best_of(by_policy, learned),
                _best_of(by_policy, classical),
            ]
        )
    how = (
        f"{bound['cases']} suite cases per scenario (evaluation seed {bound['seed']}: the suite's own first "
        f"cases), each copied into one simulation per plan: via-points on a {bound['grid'][0]} x "
        f"{bound['grid'][1]} grid over the room and the start itself, waits of "
        f"{', '.join(f'{w:g}' for w in bound['waits_s'])} s there, then the goal; lower bounds on what a "
        f"planner that knew the future could do with this robot; the success columns from the suite's table "
        f"({d['page']}, {suite['episodes']} cases); {host['cpu_count']} {host['cpu_model']} cores"
    )
    return Part(md_table(header, rows, "lrrrrrrr"), how, bound["command"])


def social_nav_teacher(d: dict) -> Part:
    """The privileged teacher's endings per scenario, beside the bound's passable share where it was run."""
    teacher, bound = d["social_nav_teacher"], d["social_nav_bound"]["scenarios"]
    header = ["scenario", "success", "hit person", "hit obstacle", "hit wall", "timeout", "robot intrusion"]
    header += ["bound: passable"]
    rows = []
    for scenario, t in teacher["scenarios"].items():
        cells = [f"{t[k]:.2f}" for k in ("success", "collision_person", "collision_obstacle", "collision_wall")]
        cells += [f"{t['timeout']:.2f}", f"{t['robot_intrusion']:.3f}"]
        rows.append([scenario, *cells, f"{bound[scenario]['passable']:.2f}" if scenario in bound else "-"])
    host = teacher["machine"]
    how = (
        f"{teacher['cases']} suite cases per scenario (evaluation seed {teacher['seed']}: the suite's own first "
        f"cases), one simulation each, the teacher of tasks/social_nav/expert.py at its defaults replanning every "
        f"0.2 s against the sim's map and a copy of its crowd (privileged: no entrant); robot intrusion = steps "
        f"inside someone's intimate zone while the robot's own velocity closes the distance, over all steps; "
        f"{host['cpu_count']} {host['cpu_model']} cores"
    )
    return Part(md_table(header, rows, "lrrrrrrr"), how, teacher["command"])


TEACHERS = {  # the teacher studies the targets block sets side by side, by their results' stem
    "social_nav_teacher": "teacher (knows the waypoints)",
    "social_nav_teacher_intrusion": "the same, intrusion_cost 5",
    "social_nav_teacher_observed": "teacher (tracked people only, no waypoints)",
    "social_nav_teacher_observed_intrusion": "the same, intrusion_cost 5",
}


def _teacher_keys(d: dict) -> str:
    """' (predict=observed)': the env.expert keys a teacher study ran with, if any."""
    keys = d.get("expert") or {}
    return f" ({', '.join(f'{k}={v}' for k, v in keys.items())})" if keys else ""


def _ending(success: float, person: float, intrusion: float) -> str:
    return f"{success:.2f} / {person:.2f} / {intrusion:.3f}"


def social_nav_targets(d: dict) -> Part:
    """Per scenario, the field's targets against what the bound, each teacher and the shipped policy reach."""
    bound, suite = d["social_nav_bound"], d["social_nav_suite"]
    teachers = {stem: d[stem] for stem in TEACHERS}
    header = ["scenario", "bound: passable", "bound: passable with robot intrusion <= 2%"]
    header += ["bound: least robot intrusion of passing plans (mean)"]
    header += [*TEACHERS.values(), "social_nav_yield (shipped)", "least classical robot intrusion"]
    rows = []
    for scenario, b in bound["scenarios"].items():
        least = _intrusion_or_dash(b["mean_least_intrusion"])
        cells = [scenario, f"{b['passable']:.2f}", f"{b['passable_within_intrusion']:.2f}", least]
        for t in teachers.values():
            s = t["scenarios"].get(scenario)
            cells.append("-" if s is None else _ending(s["success"], s["collision_person"], s["robot_intrusion"]))
        by_policy = suite["scenarios"][scenario]
        m = by_policy["social_nav_yield"]
        cells.append(_ending(m["success"][0], m["collision_person"][0], m["robot_intrusion_ratio"][0]))
        calm = min(_classical(by_policy), key=lambda k: by_policy[k]["robot_intrusion_ratio"][0])
        cells.append(f"{by_policy[calm]['robot_intrusion_ratio'][0]:.3f}, {calm}")
        rows.append(cells)
    first = teachers["social_nav_teacher"]
    how = (
        f"each cell success / person collisions / robot-attributable intrusion; targets: success >= 0.95, "
        f"person collisions <= 0.01, robot intrusion <= 0.02 in every scenario; the bound on "
        f"{bound['cases']} and the teachers on {first['cases']} suite cases per scenario (evaluation seed "
        f"{bound['seed']}: the suite's own first cases), the shipped policy and the classical planners on the "
        f"suite's {suite['episodes']} ({d['page']}); standing still is left out of the last column (its robot "
        f"intrusion is 0 by definition); {first['machine']['cpu_count']} {first['machine']['cpu_model']} cores"
    )
    commands = " ; ".join(d[stem]["command"] for stem in ("social_nav_bound", *TEACHERS))
    return Part(md_table(header, rows, "l" + "r" * (len(header) - 1)), how, commands)


def social_nav_label_fit(d: dict) -> Part:
    """How much of the teacher's labels an MLP on the student's observation explains on unseen cases."""
    header = ["scenario", "labelled states", "teacher stops", "test R^2 speed", "test R^2 turn", "test R^2"]
    header += ["train R^2"]
    rows = [
        [name, str(s["labels"]), f"{s['stop_share']:.2f}"]
        + [f"{s[k]:.2f}" for k in ("r2_speed", "r2_turn", "r2", "train_r2")]
        for name, s in d["scenarios"].items()
    ]
    host = d["machine"]
    how = (
        f"{d['policy']} drives the first {d['cases']} suite cases per scenario (evaluation seed {d['seed']}, "
        f"stochastic actions) to their first ending; the teacher{_teacher_keys(d)} labels every state with a person "
        f"within 3 m; an MLP [256, 256] (tanh, Adam, {d['fit_steps']} steps of 256) is fitted on the first 80% of "
        f"the cases and scored on the rest; R^2 = 1 - squared error / the labels' variance; "
        f"{host['cpu_count']} {host['cpu_model']} cores"
    )
    return Part(md_table(header, rows, "lrrrrrr"), how, d["command"])


def target_follow_families(d: dict) -> Part:
    header = ["family", "policy", "success", "time to target s", "tracking", "mean distance m", "path m"]
    collisions = any("collision" in m for f in d["families"].values() for m in f["policies"].values())
    header += ["collisions"] if collisions else []
    rows = []
    for family, f in d["families"].items():
        bound = f.get("interception_bound_s")
        for name, m in f["policies"].items():
            cells = [
                family,
                name.removeprefix("pretrained/"),
                f"{m['success'][0]:.3f}",
                "-" if m["time_to_target_s"][0] != m["time_to_target_s"][0] else f"{m['time_to_target_s'][0]:.1f}",
                f"{m['tracking_share'][0]:.3f}",
                f"{m['mean_distance_m'][0]:.2f}",
                f"{m['path_length_m'][0]:.1f}",
            ]
            rows.append(cells + ([f"{m['collision'][0]:.3f}"] if collisions else []))
        if bound is not None:
            cells = [family, "lower bound (instant turns, known future)", "-", f"{bound[0]:.1f}", "-", "-", "-"]
            rows.append(cells + (["-"] if collisions else []))
    how = (
        f"{d['episodes']} episodes per family and policy on identical cases (evaluation seed {d['seed']}), the "
        "wheeled robot, chasing on to the 120-s limit after the first reach; means (the JSON holds the 95% CIs)"
    )
    return Part(md_table(header, rows, "ll" + "r" * (len(header) - 2)), how, d["command"])


def deploy(d: dict) -> Part:
    header = ["policy", "ONNX max abs diff", "TorchScript max abs diff", "TorchRL actor us"]
    header += ["deploy Policy.act us", "onnxruntime run us", "TorchScript us"]
    rows = []
    for name, p in d["policies"].items():
        lat = p["latency"]
        cells = [name, f"{p['formats']['onnx']['max_abs_difference']:.1e}"]
        cells.append(f"{p['formats']['torchscript']['max_abs_difference']:.1e}")
        for k in ("torchrl_actor", "deploy_policy_act", "onnxruntime_run", "torchscript"):
            cells.append(f"{lat[k]['median_us']:.0f} (p99 {lat[k]['p99_us']:.0f})")
        rows.append(cells)
    lines = md_table(header, rows, "lrrrrrr")
    adapted = [(n, p["adapter_evaluation"]) for n, p in d["policies"].items() if "adapter_evaluation" in p]
    if adapted:
        sub = [
            [
                n,
                str(a["episodes"]),
                ci(*a["torchrl_success"]),
                ci(*a["deployed_success"]),
                f"{a['same_outcome_share']:.3f}",
            ]
            for n, a in adapted
        ]
        lines += [""]
        lines += md_table(
            ["social_nav policy", "episodes", "TorchRL actor success", "through the adapter", "same outcome"],
            sub,
            "lrrrr",
        )
    how = (
        f"{d['observations']} observations per policy recorded from its env while the TorchRL actor drives (max abs "
        f"difference of the actions); one decision at batch 1, {d['repeats']} calls, one thread, median (p99) in "
        "microseconds; social_nav: the same evaluation cases (seed 2000) scored by the actor on the task's "
        "observation and by the ONNX model fed by SocialNavAdapter from the simulated scan, odometry, goal and people"
    )
    return Part(lines, how, d["command"])


SOCIAL_NAV_ARMS = {
    "ppo": "PPO (`experiment=social_nav_ppo`)",
    "ppo_cl": "PPO + four_stage (`experiment=social_nav_ppo_cl`)",
}


# columns a study shows when its JSON has them (studies before the safety stop do not)
SOCIAL_NAV_EXTRA = (
    ("collision_person", "of which with people"),
    ("timeout", "timeout"),
    ("stopped_ratio", "steps the safety stop shortened"),
)


def social_nav_curriculum(d: dict) -> Part:
    cfg = d["config"]
    main_people = cfg["people"][0]  # the final scene's crowd; the others test how the policy degrades
    env = "".join(f" `env.{kv}`" for kv in cfg.get("env") or [])  # both arms' env overrides
    first = next(iter(next(iter(d["arms"].values())).values()))
    extra = [(key, name) for key, name in SOCIAL_NAV_EXTRA if key in first]
    rows = []
    for arm, by_people in d["arms"].items():
        for i, (people, r) in enumerate(sorted(by_people.items(), key=lambda kv: int(kv[0]))):
            label = SOCIAL_NAV_ARMS.get(arm, arm) + env if i == 0 else f"the same, with {people} people"
            paper = SOCIAL_NAV_PAPER.get(arm, "-") if int(people) == main_people else "-"
            rows.append(
                [
                    label,
                    ci(r["success"], r["success_ci95"]),
                    joined(r["per_seed"], ".3f"),
                    f"{r['collision']:.3f}",
                    *(f"{r[key]:.3f}" for key, _ in extra),
                    f"{r['intimate_ratio']:.3f}",
                    paper,
                ]
            )
    header = [
        "policy",
        "success (pooled, 95% CI)",
        "per seed",
        "collision",
        *(name for _, name in extra),
        "intimate-zone steps",
        "paper",
    ]
    t = d["tests"]
    welch = "n/a" if t["welch_p_over_seeds"] is None else f"{t['welch_p_over_seeds']:.3g}"
    tests = (
        f"With {main_people} people, PPO + curriculum - PPO = {t['difference']:+.3f}: two-proportion z-test "
        f"on the pooled episodes p = {t['two_proportion_p']:.3g}, Welch's t-test over seeds p = {welch}."
    )
    how = (
        f"{len(cfg['seeds'])} seeds x {cfg['frames']:,} frames of training per arm, then {cfg['episodes']} test "
        "episodes per policy on the final scene (evaluation seed 1000: the same rooms, starts, goals and "
        "people for every policy)" + (f"; both arms' env in training and test:{env}" if env else "")
    )
    command = "python -m benchmarks.social_nav_curriculum " + flags(
        cfg, ("seeds", "frames", "episodes", "people", "env", "tag")
    )
    return Part(md_table(header, rows, "lrlr" + "r" * len(extra) + "rr") + ["", tests], how, command)


def social_nav_throughput(d: dict) -> Part:
    how = (
        "ours, `BatchedMujocoEnv` step_and_maybe_reset, against the raw limit, `Batch.step` of the same model "
        "plus one `Batch.ray` call casting the same beams and nothing else, timed in the same run"
    )
    return Part(body(social_nav_throughput_render(d)), how, "python -m benchmarks.social_nav_throughput")


# ---- target_follow ---------------------------------------------------------------------

TRANSFER_FLAGS = ("seeds", "pretrain_frames", "finetune_frames", "scratch_frames", "episodes", "target")
TRANSFER_HOW = (
    "DDPG with the default [128, 128] networks and the egocentric observation; {episodes} test "
    "episodes on the wheeled robot per policy and seed, mixed patterns (evaluation seed 1000); the "
    "wall-clock to {target:.0%} comes from each run's periodic evaluations"
)


def transfer_command(cfg: dict) -> str:
    return "python -m benchmarks.target_follow_transfer " + flags(cfg, TRANSFER_FLAGS)


def target_follow_transfer(d: dict) -> Part:
    cfg, seeds = d["config"], list(d["seeds"].values())
    scratch_frames = cfg.get("scratch_frames") or cfg["pretrain_frames"] + cfg["finetune_frames"]

    def success(key: str) -> str:
        return same_or_each([ci(*e[key]) for e in seeds])

    def seconds(key: str) -> str:
        return joined([e[key] for e in seeds], ".0f")

    # the kinematic policy's own time to the target exists only where its evaluations ran on wheels
    kinematic = seconds("transfer_time_to_target_s") if all(e.get("reached_in_pretraining") for e in seeds) else "-"
    pretrain = ", ".join(f"{e['pretrain_s']:.0f} s" for e in seeds)
    rows = [
        [
            f"pre-trained on the kinematic model ({kilo(cfg['pretrain_frames'])} frames, {pretrain}), no fine-tuning",
            success("kinematic_on_wheels"),
            kinematic,
            "-",
        ],
        [
            f"the same after {kilo(cfg['finetune_frames'])} frames of fine-tuning on wheels",
            success("finetuned"),
            seconds("transfer_time_to_target_s"),
            TARGET_FOLLOW_PAPER["finetuned"],
        ],
        [
            f"trained on wheels from scratch ({kilo(scratch_frames)} frames)",
            success("scratch"),
            seconds("scratch_time_to_target_s"),
            "-",
        ],
    ]
    seed_list = ", ".join(map(str, cfg["seeds"]))
    header = [
        "policy",
        f"success on wheels (95% CI; seeds {seed_list})",
        f"wall-clock to {cfg['target']:.0%} on wheels (s)",
        "paper",
    ]
    how = TRANSFER_HOW.format(**cfg) + ", the fine-tuned policy's counting its whole pre-training"
    return Part(md_table(header, rows, "lrrr"), how, transfer_command(cfg))


def target_follow_transfer_pretrain40k(d: dict) -> Part:
    how = (
        TRANSFER_HOW.format(**d["config"]) + ", 100 episodes every 10k frames, on the wheeled robot in every "
        "run (`eval.env.robot=wheeled`, set by `experiment=target_follow_transfer`), so the pre-training's "
        "own time to the target counts"
    )
    return Part(body(transfer_render(d)), how, transfer_command(d["config"]))


DECISION_ACTORS = {"paper": "the paper's sizes (`experiment=target_follow_paper`)", "default": "default, [128, 128]"}


def target_follow_decision_time(d: dict) -> Part:
    cfg = d["config"]
    rows = [
        [
            DECISION_ACTORS.get(name, name),
            f"{r['params']:,}",
            f"{r['median_ms']:.3f}",
            f"{r['p90_ms']:.3f}",
            f"{d['paper_ms']:g}" if name == "paper" else "-",
        ]
        for name, r in d["rows"].items()
    ]
    header = ["actor", "parameters", "one decision, median (ms)", "p90 (ms)", "paper (ms)"]
    update = (
        f"One DDPG update of the paper-sized actor and critic at the paper's batch of 200: "
        f"{d['paper_ddpg_update_s_batch200']:.2f} s."
    )
    threads = f"{cfg['threads']} torch thread" + ("" if cfg["threads"] == 1 else "s")
    how = (
        f"batch 1, {cfg['calls']} calls of the TorchRL actor module under torch.no_grad after 50 warm-up "
        f"calls, {threads}"
    )
    command = "python -m benchmarks.target_follow_decision_time " + flags(cfg, ("calls", "threads"))
    return Part(md_table(header, rows, "lrrrr") + ["", update], how, command)


# ---- maze ------------------------------------------------------------------------------

MAZE_METHODS = {
    "dagger": "BC + DAgger (`experiment=maze_bc_dagger`)",
    "bc": "behaviour cloning only (`algo.beta_decay=1.0`)",
    "paper": "the paper's method, PPO on its reward (`experiment=maze_paper`)",
}
MAZE_METRICS = {"success": "exits", "no_wall_contact": "no wall contact", "time_ratio_of_means": "time / expert"}


def seeds_label(seeds: list[int]) -> str:
    return ("seed " if len(seeds) == 1 else "seeds ") + ", ".join(map(str, seeds))


def maze_cells(results: list[dict], sizes: list[str]) -> list[str]:
    """Every size's metrics, each seed's value side by side."""
    return [joined([r[size][key] for r in results]) for size in sizes for key in MAZE_METRICS]


def maze_student(d: dict) -> Part:
    sizes = list(d["expert"])
    rows = [["the expert's labels driving the student", "-", *maze_cells([d["expert"]], sizes)]]
    methods = dict.fromkeys(r["method"] for r in d["runs"])  # in the order they ran
    for method in methods:
        runs = [r for r in d["runs"] if r["method"] == method]
        training = (
            ", ".join(dict.fromkeys(kilo(r["frames"]) for r in runs))
            + " frames, "
            + ", ".join(f"{r['train_wall_s'] / 60:.1f}" for r in runs)
            + " min"
        )
        label = f"{MAZE_METHODS.get(method, method)}, {seeds_label([r['seed'] for r in runs])}"
        rows.append([label, training, *maze_cells([r["solo"] for r in runs], sizes)])
    header = [
        "agent",
        "training",
        *(f"{size}: {name}" if i == 0 else name for size in sizes for i, name in enumerate(MAZE_METRICS.values())),
    ]
    how = (
        f"the student alone (`env.mode=solo`, no expert) on {d['episodes']} unseen test-set mazes per size "
        "(evaluation seed 1000: the same mazes for every agent); time / expert: its mean time to exit over the "
        f"right-hand expert's walk at 0.2 m/s on the same mazes. The paper reports {MAZE_PAPER}"
    )
    student = sorted({r["seed"] for r in d["runs"] if r["method"] != "paper"})
    paper = sorted({r["seed"] for r in d["runs"] if r["method"] == "paper"})
    command = (
        f"python -m benchmarks.maze_student --seeds {' '.join(map(str, student))} "
        f"--paper-seeds {' '.join(map(str, paper))} --episodes {d['episodes']}"
    )
    return Part(md_table(header, rows, "ll" + "r" * (len(header) - 2)), how, command)


def maze_tabular_q(d: dict) -> Part:
    cfg = d["config"]
    lines = body("\n".join(tabular_q_markdown(d["pairs"], cfg["learner_seeds"], d["seconds"])))
    how = (
        "the maze paper's motivating baseline: a Q-table learnt on one grid maze until its greedy walk is the "
        "shortest path, then run greedily on another maze, against a table learnt on that maze from zero"
    )
    command = "python -m benchmarks.maze_tabular_q " + flags(cfg, ("pairs", "learner_seeds", "cells"))
    return Part(lines, how, command)


# ---- kuka_grasp ------------------------------------------------------------------------

KUKA_AGENTS = {  # README order; {seed} from the JSON
    "kuka_dqn": "DQN, grayscale 48 x 48, 7 actions (`experiment=kuka_dqn`, 102k frames, seed {seed}; "
    "`pretrained/kuka_dqn`)",
    "kuka_ppo_keypoints": "PPO with spatial-softmax keypoints (`experiment=kuka_ppo_keypoints`, 102k frames, "
    "seed {seed})",
    "kuka_ppo": "PPO (`experiment=kuka_ppo`, seed {seed})",
    "kuka_ppov3": "PPOv3, shared conv trunk (`experiment=kuka_ppov3`, 102k frames, seed {seed})",
    "kuka_ppov4": "PPOv4, PPOv3 + self-attention (`experiment=kuka_ppov4`, 102k frames, seed {seed})",
    "kuka_ppov1": "PPOv1, 84 x 84, BatchNorm, Xavier, LeakyReLU (`experiment=kuka_ppov1`, 102k frames, seed {seed})",
    "kuka_ppov2": "PPOv2, PPOv1 with 2 worker processes of 32 envs (`experiment=kuka_ppov2`, 102k frames, seed {seed})",
}


def kuka_order(run: dict) -> int:
    return list(KUKA_AGENTS).index(run["variant"]) if run["variant"] in KUKA_AGENTS else len(KUKA_AGENTS)


def kuka_row(r: dict) -> list[str]:
    t50 = (
        "not reached"
        if r["time_to_50_s"] is None
        else f"{minutes(r['time_to_50_s'])} ({r['frames_to_50'] / 1000:.1f}k frames)"
    )
    success, time = KUKA_PAPER.get(r["variant"], (None, None))
    label = KUKA_AGENTS.get(r["variant"], f"`experiment={r['variant']}`, seed {{seed}}").format(seed=r["seed"])
    return [
        label,
        ci(r["success"], r["success_ci95"]),
        t50,
        minutes(r["train_wall_s"]),
        "-" if success is None else f"{success} ({time})",
    ]


def kuka_agents(d: dict) -> Part:
    runs = sorted(d["runs"], key=kuka_order)
    header = ["agent", "success (test objects)", "time to 50% rolling success", "training", "paper"]
    how = (
        f"success over {d['episodes']} episodes with the held-out test objects (evaluation seed 1000, 95% CI); "
        "time to 50%: training wall-clock until the success of the last 100 training episodes first reaches "
        f"0.5 (evaluations excluded); paper: {KUKA_PAPER_NOTE}"
    )
    command = (
        f"python -m benchmarks.kuka_agents --variants {' '.join(r['variant'] for r in d['runs'])} "
        f"--seed {' '.join(sorted({str(r['seed']) for r in d['runs']}))} --episodes {d['episodes']}"
    )
    return Part(md_table(header, [kuka_row(r) for r in runs], "lrllr"), how, command)


def kuka_breakdown(n: str, p: dict) -> str:
    return (
        f"Where a {n}-env step goes: physics {p['physics']:.3f} s, reset + settle {p['reset_settle']:.3f} s, "
        f"render {p['render']:.3f} s, IK {p['ik']:.3f} s, other {p['other']:.3f} s: {p['total']:.3f} s in all "
        f"({p['physics'] / p['total']:.0%} physics)."
    )


def kuka_throughput(d: dict) -> Part:
    cfg, size = d["config"], d["config"]["sizes"][0]
    by_envs: dict[int, dict[str, float]] = {}
    for r in d["rows"]:
        by_envs.setdefault(r["envs"], {})[r["key"]] = r["steps_per_s"]
    rows = []
    for n, sps in by_envs.items():
        ours, loop = sps[f"ours/render/{size}px"], sps[f"raw/render-loop/{size}px"]
        rows.append(
            [str(n), fmt(sps["raw/physics"]), fmt(sps["ours/torchrl"]), fmt(ours), fmt(loop), f"{ours / loop:.2f}"]
        )
    header = [
        "envs",
        "raw physics (env steps/s)",
        "ours, TorchRL (env steps/s)",
        f"images/s: ours, {size} px",
        f"images/s: `mujoco.Renderer` loop, {size} px",
        "ours / loop",
    ]
    lines = md_table(header, rows, "rrrrrr") + [""]
    lines += [kuka_breakdown(n, p) for n, p in d["breakdown_s_per_env_step"].items()]
    how = (
        f"uniformly random actions, MuJoCo nthread={cfg['nthread']}, best of {cfg['repeats']} round-robin repeats "
        f"of ~{cfg['target_s']:g} s per row; one env step = one image and 80 physics substeps; raw physics: "
        "`task.batch.step(nstep=80)` with the servo targets held"
    )
    return Part(lines, how, "python -m benchmarks.kuka_throughput")


# ---- throughput ------------------------------------------------------------------------


def scaling_name(task: str, curve: dict) -> str:
    fixed = ", ".join(f"{k} {v}" for k, v in curve["fixed"].items())
    return task + (f" ({fixed})" if fixed else "")


def scaling_ratio(point: dict | None) -> str:
    if point is None:
        return "-"
    return "failed" if point["error"] is not None else f"{point['ratio']:.2f}"


def scaling(d: dict) -> Part:
    curves = [(task, curve) for task, by_name in d["tasks"].items() for curve in by_name.values()]
    per_envs = [(t, c) for t, c in curves if c["xlabel"] == "num_envs"]
    xs = sorted({p["x"] for _, c in per_envs for p in c["points"]})
    rows = [
        [scaling_name(t, c), *(scaling_ratio(next((p for p in c["points"] if p["x"] == x), None)) for x in xs)]
        for t, c in per_envs
    ]
    lines = md_table(["ours / raw at num_envs", *map(str, xs)], rows, "l" + "r" * len(xs))
    others = [
        [f"{scaling_name(t, c)}: {c['xlabel']}", ", ".join(f"{p['x']}: {scaling_ratio(p)}" for p in c["points"])]
        for t, c in curves
        if c["xlabel"] != "num_envs"
    ]
    lines += [""] + md_table(["ours / raw against", "x: ours / raw"], others, "ll")
    cfg = d["settings"]
    how = (
        "every point's env steps/s (uniformly random actions, one process, MuJoCo "
        f"nthread={cfg['nthread']}, best of {cfg['repeats']} round-robin repeats of ~{cfg['target_s']:g} s) "
        "over its raw limit, the same model and sensors in `mujoco.batch.Batch` stepping plus the same ray casts "
        f"or renders and nothing else, measured in the same run; {d['seconds']:.0f} s in all"
    )
    return Part(lines, how, "python -m benchmarks.scaling")


SB3_PEERS = {"sb3/plain-gym/DummyVecEnvx8": "DummyVecEnv(8) over a plain Gymnasium env of the same model"}


def ratio(d: dict, numerator: str, denominator: str) -> dict:
    """The JSON's ratio whose numerator and denominator row keys start with these prefixes."""
    return next(
        q
        for q in d["ratios"]
        if (q["numerator"] or "").startswith(numerator) and (q["denominator"] or "").startswith(denominator)
    )


def ratio_text(q: dict, spec: str, unit: str = "", target_unit: str = "") -> str:
    value = "n/a" if q["value"] is None else format(q["value"], spec)
    return value + unit + ("" if q["target"] is None else f" (target {q['target']:g}{target_unit})")


def env_throughput(d: dict) -> Part:
    rows, n = d["rows"], d["num_envs"]

    def sps(key: str | None) -> str:
        row = rows.get(key or "")
        return "n/a" if row is None or row.get("steps_per_s") is None else fmt(row["steps_per_s"])

    torchrl, sb3 = ratio(d, "ours/torchrl", "raw/nthread=0"), ratio(d, "ours/torchrl", "sb3/")
    parallel = ratio(d, "ours/torchrl", "torchrl-mujocoenv/parallel")
    big, big_sb3 = ratio(d, "scale/ours", "scale/raw"), ratio(d, "scale/ours", "sb3/")
    sb3_key, parallel_key = sb3["denominator"], parallel["denominator"]
    table = [
        [f"raw `mujoco.batch.Batch({n})` stepping, both cores", sps("raw/nthread=0"), "1"],
        [
            "ours: `BatchedMujocoEnv`, TorchRL step_and_maybe_reset",
            sps("ours/torchrl"),
            ratio_text(torchrl, ".2f", " of raw"),
        ],
        [
            "ours inside a TorchRL `Collector` (its own random policy)",
            sps("ours/collector"),
            ratio_text(ratio(d, "ours/collector", "raw/nthread=0"), ".2f", " of raw"),
        ],
        [
            f"SB3 best: {SB3_PEERS.get(sb3_key) or rows.get(sb3_key, {}).get('label', sb3_key)}",
            sps(sb3_key),
            "ours = " + ratio_text(sb3, ".2f", "x", "x"),
        ],
        [
            f"TorchRL `MujocoEnv` in ParallelEnv({rows.get(parallel_key, {}).get('envs', '?')})",
            sps(parallel_key),
            "ours = " + ratio_text(parallel, ".0f", "x", "x"),
        ],
        [
            f"the same with {rows.get(big['numerator'], {}).get('envs', '?')} envs: ours / raw",
            f"{sps(big['numerator'])} / {sps(big['denominator'])}",
            f"{ratio_text(big, '.2f')}; {ratio_text(big_sb3, '.2f', 'x', 'x')} SB3 best",
        ],
    ]
    cfg, m = d["settings"], d["machine"]
    how = (
        f"{n} envs, uniformly random actions, every row built and warmed up, then {cfg['repeats']} round-robin "
        f"repeats of ~{cfg['target_s']:g} s per row, best kept; {m['cpus_usable']} CPUs, load average "
        f"{m['loadavg_start'][0]:.2f} at the start and {m['loadavg_end'][0]:.2f} at the end"
    )
    return Part(
        md_table(["measured side by side in one run", "env steps/s", "ratio"], table, "lrl"),
        how,
        "python -m benchmarks.env_throughput",
    )


def learner_cost(d: dict) -> Part:
    """Milliseconds per gradient update: ours, SB3's train() and the plain-PyTorch floor (learner_cost.py)."""
    meta = d["meta"]
    m = meta["machine"]
    how = learner.method(meta) + (
        f"; {m['cpus_usable']} CPUs, load average {m['loadavg_start'][0]:.2f} at the start and "
        f"{meta['loadavg_end'][0]:.2f} at the end"
    )
    return Part(md_table(learner.HEADER, learner.table_rows(d["results"]), "l" + "r" * 6 + "l"), how, meta["command"])


def task_peers(d: dict) -> Part:
    # the script's own table and notes (what each MujocoEnv peer does)
    lines = peers.markdown_table(peers.HEADER, peers.table_body(d["tasks"]))
    lines += [""] + [f"- {n}" for n in peers.notes(d["tasks"])]
    m = d["machine"]
    how = (
        peers.method_sentence(d["settings"]).rstrip(".") + f"; {m['cpus_usable']} CPUs, load average "
        f"{m['loadavg_start'][0]:.2f} at the start and {d['loadavg_end'][0]:.2f} at the end"
    )
    return Part(lines, how, d["command"])


# ---- the blocks ------------------------------------------------------------------------

SCALING_TASKS = ("drone2d", "social_nav", "maze", "target_follow", "kuka_grasp")
BLOCKS: dict[str, Block] = {
    "learning_cost": Block("learning_cost", learning_cost),
    "learner_cost": Block("learner_cost", learner_cost),
    "drone2d_tournament": Block("drone2d_tournament", drone2d_tournament),
    "drone2d_agents": Block(
        "drone2d_agents",
        drone2d_agents,
        (("drone2d_agents.png", "drone2d: every agent's periodic evaluations against env frames and wall clock"),),
    ),
    "drone2d_vs_sb3": Block(
        "drone2d_vs_sb3",
        drone2d_vs_sb3,
        (("drone2d_vs_sb3.png", "drone2d: balloons per 100 s against wall-clock minutes, ours and SB3's SAC"),),
    ),
    "drone2d_vs_sb3_to66": Block(
        "drone2d_vs_sb3_to66",
        drone2d_vs_sb3,
        (
            (
                "drone2d_vs_sb3_to66.png",
                "drone2d: balloons per 100 s against wall-clock minutes to 66, ours and SB3's SAC",
            ),
        ),
    ),
    "drone2d_vs_sb3_to66_seeds": Block(
        "drone2d_vs_sb3_to66_seeds",
        lambda d: drone2d_vs_sb3(d, seeded_labels(d)),
        (
            (
                "drone2d_vs_sb3_to66_seeds.png",
                "drone2d: balloons per 100 s against wall-clock minutes to 66, ours and SB3's SAC, two seeds each",
            ),
        ),
    ),
    "drone2d_vs_sb3_dqn": Block(
        "drone2d_vs_sb3_dqn",
        drone2d_vs_sb3_dqn,
        (
            (
                "drone2d_vs_sb3_dqn.png",
                "drone2d: balloons per 100 s against wall-clock minutes, our DQN and SB3's DQN and SAC",
            ),
        ),
    ),
    "social_nav_vs_sb3": Block(
        "social_nav_vs_sb3",
        social_nav_vs_sb3,
        (("social_nav_vs_sb3.png", "social_nav: success against wall-clock minutes, ours and SB3's PPO"),),
    ),
    "social_nav_vs_sb3_to95": Block(
        "social_nav_vs_sb3_to95",
        social_nav_vs_sb3,
        (("social_nav_vs_sb3_to95.png", "social_nav: success against wall-clock minutes to 0.95, ours and SB3's PPO"),),
    ),
    "social_nav_curriculum": Block(
        "social_nav_curriculum",
        social_nav_curriculum,
        (("social_nav_curriculum.png", "social_nav: periodic evaluation success against frames, both arms"),),
    ),
    "social_nav_curriculum_250k": Block(
        "social_nav_curriculum_250k",
        social_nav_curriculum,
        (("social_nav_curriculum_250k.png", "social_nav: the same study at a 250k-frame budget"),),
    ),
    "social_nav_curriculum_stop": Block(
        "social_nav_curriculum_stop",
        social_nav_curriculum,
        (("social_nav_curriculum_stop.png", "social_nav: the same study with the LiDAR safety stop on"),),
    ),
    "social_nav_curriculum_stop_500k": Block(
        "social_nav_curriculum_stop_500k",
        social_nav_curriculum,
        (("social_nav_curriculum_stop_500k.png", "social_nav: the stop study at a 500k-frame budget, fresh seeds"),),
    ),
    "target_follow_transfer": Block("target_follow_transfer_pretrain100k", target_follow_transfer),
    "target_follow_decision_time": Block("target_follow_decision_time", target_follow_decision_time),
    "target_follow_transfer_pretrain40k": Block(
        "target_follow_transfer_pretrain40k", target_follow_transfer_pretrain40k
    ),
    "maze_student": Block("maze_student", maze_student),
    "maze_tabular_q": Block("maze_tabular_q", maze_tabular_q),
    "kuka_agents": Block("kuka_agents", kuka_agents),
    "target_follow_families": Block("target_follow_families", target_follow_families),
    "target_follow_obstacles": Block("target_follow_obstacles", target_follow_families),
    "social_nav_suite": Block("social_nav_suite", social_nav_suite),
    "social_nav_bound": Block(("social_nav_bound", "social_nav_suite"), social_nav_bound),
    "social_nav_teacher": Block(("social_nav_teacher", "social_nav_bound"), social_nav_teacher),
    "social_nav_label_fit": Block("social_nav_label_fit", social_nav_label_fit),
    "social_nav_label_fit_observed": Block("social_nav_label_fit_observed", social_nav_label_fit),
    "social_nav_targets": Block(("social_nav_bound", "social_nav_suite", *TEACHERS), social_nav_targets),
    "deploy": Block("deploy", deploy),
    "kuka_vs_sb3": Block(
        "kuka_vs_sb3",
        kuka_vs_sb3,
        (("kuka_vs_sb3.png", "kuka_grasp: rolling success against wall-clock minutes, our DQN and SB3's on one net"),),
    ),
    "kuka_throughput": Block(
        "kuka_throughput",
        kuka_throughput,
        (
            (
                "kuka_throughput.png",
                "kuka_grasp: what the policy sees, one oracle episode per row, the reset image "
                "then every step's (84 px)",
            ),
        ),
    ),
    "social_nav_throughput": Block("social_nav_throughput", social_nav_throughput),
    "scaling": Block(
        "scaling",
        scaling,
        tuple(
            (f"scaling_{task}.png", f"{task}: env steps/s of ours and raw, and ours / raw, along each curve")
            for task in SCALING_TASKS
        ),
    ),
    "env_throughput": Block("env_throughput", env_throughput),
    "task_peers": Block("task_peers", task_peers),
}


# ---- the README's headline table --------------------------------------------------------

HEADLINE_TASKS = ("drone2d", "social_nav", "maze", "target_follow", "kuka_grasp")  # the page's section names
HEADLINE_SOURCES = (
    "drone2d_tournament",
    "social_nav_curriculum",
    "social_nav_curriculum_stop",
    "maze_student",
    "target_follow_transfer_pretrain100k",
    "kuka_agents",
)
KUKA_NAMES = {
    "kuka_dqn": "DQN",
    "kuka_ppo": "PPO",
    "kuka_ppov1": "PPOv1",
    "kuka_ppov2": "PPOv2",
    "kuka_ppov3": "PPOv3",
    "kuka_ppov4": "PPOv4",
    "kuka_ppo_keypoints": "PPO, keypoints",
}


def experiment_of(source: dict | None) -> str:
    """The ``experiment=`` a tournament entrant was trained with (its first command's)."""
    words = (source or {}).get("produced_by", [{}])[0].get("command", "").split()
    return next((w.split("=", 1)[1] for w in words if w.startswith("experiment=")), "?")


def headline_drone2d(d: dict) -> tuple[str, str, str]:
    ref = d.get("reference") or {}
    trained = {name: a for name, a in d["agents"].items() if name not in TOURNAMENT_EXPERTS}
    by_spec = dict(zip(d["agents"], d["policies"], strict=True))
    best = max(trained, key=lambda n: trained[n]["mean"])
    pid = d["agents"].get("pid")
    ours = (
        f"{ci(trained[best]['mean'], trained[best]['ci95'], 1)} (`experiment="
        f"{experiment_of(d['sources'].get(by_spec.get(best, best)))}`)"
        + (f"; the PID here {pid['mean']:.1f}" if pid else "")
    )
    paper = f"{ref.get('sac', '-')} (SAC, d = 0.003); PID {ref.get('pid', '-')}, human {ref.get('human', '-')}"
    return f"balloons per 100-s game, {d['games']} unseen games", paper, ours


def headline_social_nav(plain: dict, stop: dict) -> tuple[str, str, str]:
    def arms(d: dict) -> str:
        people = str(d["config"]["people"][0])
        return ", ".join(
            f"{SOCIAL_NAV_ARMS.get(arm, arm).split(' (')[0]} {ci(r[people]['success'], r[people]['success_ci95'])}"
            for arm, r in d["arms"].items()
        )

    cfg = plain["config"]
    paper = f"PPO + four_stage {SOCIAL_NAV_PAPER['ppo_cl']}; PPO {SOCIAL_NAV_PAPER['ppo']}"
    ours = f"{arms(plain)}; with the safety stop: {arms(stop)}"
    return (
        f"success, {cfg['people'][0]} people, {cfg['episodes']} test episodes x {len(cfg['seeds'])} seeds",
        paper,
        ours,
    )


def headline_maze(d: dict) -> tuple[str, str, str]:
    runs = [r for r in d["runs"] if r["method"] == "dagger"]
    cells = [size for r in runs for size in r["solo"].values()]
    exits = sum(c["success"] * c["episodes"] for c in cells)
    total = sum(c["episodes"] for c in cells)
    ours = (
        f"{exits:.0f} of {total} unseen mazes exited alone (BC + DAgger, {seeds_label([r['seed'] for r in runs])},"
        f" {' and '.join(runs[0]['solo'])})"
    )
    return "exits of mazes the student never saw", MAZE_PAPER, ours


def headline_target_follow(d: dict) -> tuple[str, str, str]:
    cfg, seeds = d["config"], list(d["seeds"].values())
    ours = (
        same_or_each([ci(*e["finetuned"]) for e in seeds]) + f" ({seeds_label(cfg['seeds'])}; DDPG, "
        f"{kilo(cfg['pretrain_frames'])} kinematic + {kilo(cfg['finetune_frames'])} wheeled frames)"
    )
    return (
        f"success on the wheeled robot after fine-tuning, {cfg['episodes']} test episodes",
        TARGET_FOLLOW_PAPER["finetuned"],
        ours,
    )


def headline_kuka(d: dict) -> tuple[str, str, str]:
    best = max(d["runs"], key=lambda r: r["success"])
    paper_best = max(KUKA_PAPER, key=lambda v: KUKA_PAPER[v][0])
    name = KUKA_NAMES.get(best["variant"], best["variant"])
    ours = f"{ci(best['success'], best['success_ci95'])} ({name}, `experiment={best['variant']}`, seed {best['seed']})"
    if best["variant"] in KUKA_PAPER and best["variant"] != paper_best:
        ours += f"; the paper's {name}: {KUKA_PAPER[best['variant']][0]}"
    return (
        f"lift success, {d['episodes']} episodes with held-out objects",
        f"{KUKA_PAPER[paper_best][0]} ({KUKA_NAMES.get(paper_best, paper_best)})",
        ours,
    )


def headline(d: dict) -> Part:
    """One row per task: the paper's headline beside our best, with a link to the task's full results."""
    rows_by_task = {
        "drone2d": headline_drone2d(d["drone2d_tournament"]),
        "social_nav": headline_social_nav(d["social_nav_curriculum"], d["social_nav_curriculum_stop"]),
        "maze": headline_maze(d["maze_student"]),
        "target_follow": headline_target_follow(d["target_follow_transfer_pretrain100k"]),
        "kuka_grasp": headline_kuka(d["kuka_agents"]),
    }
    rows = [[f"[{task}]({d['page']}#{task})", *rows_by_task[task]] for task in HEADLINE_TASKS]
    how = (
        "ours is each task's best result in its studies (95% CIs), the paper's is its own headline "
        f"(docs/papers/); the linked sections of {d['page']} hold every table, with its command"
    )
    table = md_table(["task", "measure", "paper", "ours"], rows, "llll")
    return Part(table, how, "python -m benchmarks.readme_results")


# the social_nav policy the README's encounter summary reports, against the issue's targets
SOCIAL_NAV_SHIPPED = "social_nav_yield"
SOCIAL_NAV_TARGETS = {"success": 0.95, "collision_person": 0.01, "robot_intrusion_ratio": 0.02}


def social_nav_suite_summary(d: dict) -> Part:
    """Per scenario: the shipped policy, the best other learned policy and the best classical planner on
    success, and where the shipped policy misses a target or trails a planner."""
    shipped = SOCIAL_NAV_SHIPPED
    rows = []
    for scenario, by_policy in d["scenarios"].items():
        if shipped not in by_policy:
            raise ReadmeError(f"social_nav_suite.json: {shipped} was not played in {scenario}")
        ours = {k: by_policy[shipped][k][0] for k in ("success", "collision_person", "robot_intrusion_ratio")}
        learned = [n for n in by_policy if n.startswith("social_nav_") and n != shipped]
        classical = _classical(by_policy)
        misses = [
            f"{label} {ours[k]:.{digits}f}"
            for k, label, digits, worse in (
                ("success", "success", 3, ours["success"] < SOCIAL_NAV_TARGETS["success"]),
                (
                    "collision_person",
                    "hits people",
                    3,
                    ours["collision_person"] > SOCIAL_NAV_TARGETS["collision_person"],
                ),
                (
                    "robot_intrusion_ratio",
                    "intrusion",
                    3,
                    ours["robot_intrusion_ratio"] > SOCIAL_NAV_TARGETS["robot_intrusion_ratio"],
                ),
            )
            if worse
        ]
        best = max(classical, key=lambda n: by_policy[n]["success"][0])
        if by_policy[best]["success"][0] >= ours["success"]:
            misses.append(f"success not above {best}")
        calm = min(classical, key=lambda n: by_policy[n]["robot_intrusion_ratio"][0])
        if by_policy[calm]["robot_intrusion_ratio"][0] <= ours["robot_intrusion_ratio"]:
            misses.append(f"intrusion above {calm}'s {by_policy[calm]['robot_intrusion_ratio'][0]:.3f}")
        rows.append(
            [
                scenario,
                f"{ours['success']:.2f} ({ours['collision_person']:.3f})",
                f"{ours['robot_intrusion_ratio']:.3f}",
                _best_of(by_policy, learned),
                _best_of(by_policy, classical),
                "; ".join(misses) or "-",
            ]
        )
    header = [
        "scenario",
        f"{shipped}: success (hit person)",
        "robot intrusion",
        "best other learned",
        "best classical",
        "where it still loses (targets: success >= 0.95, hits <= 1%, intrusion <= 2%, above every planner)",
    ]
    how = (
        f"the suite's table in docs/results.md ({d['episodes']} cases per scenario, evaluation seed {d['seed']}), "
        "success (person collisions); classical: ORCA, social force, DWA, with and without the path's guidance"
    )
    added = next((a for a in d.get("added", []) if any(p.endswith(shipped) for p in a.get("policies", []))), None)
    command = (
        d.get("command", "")
        if added is None
        else f"{added['command']}` then `python -m benchmarks.social_nav_suite_add <its .json>"
    )
    return Part(md_table(header, rows, "llllll"), how, command)


README_BLOCKS: dict[str, Block] = {
    "headline": Block(HEADLINE_SOURCES, headline),
    "social_nav_suite_summary": Block("social_nav_suite", social_nav_suite_summary),
}


# ---- writing the blocks ----------------------------------------------------------------


def link(path: Path, doc_dir: Path) -> str:
    return Path(os.path.relpath(path, doc_dir)).as_posix()


def load(results: Path, stem: str, name: str) -> dict:
    path = results / f"{stem}.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ReadmeError(f"results block '{name}' needs {path}, which does not exist") from None


def render_block(name: str, block: Block, results: Path, doc_dir: Path, page: Path) -> str:
    """The markdown between a block's markers: table(s), how it was measured and its rerun, figures."""
    files = [link(results / f"{stem}.json", doc_dir) for stem in block.sources]
    if isinstance(block.source, str):
        part = block.build(load(results, block.source, name))
        tail = f"Measured: {part.how}. Rerun: `{part.command}` (writes `{files[0]}`)."
    else:
        data = {stem: load(results, stem, name) for stem in block.sources}
        part = block.build({**data, "page": link(page, doc_dir)})
        tail = f"How: {part.how}. Regenerate: `{part.command}` (reads {', '.join(f'`{f}`' for f in files)})."
    lines = [*part.lines, "", tail]
    for png, alt in block.figures:
        if (results / png).is_file():  # embed only what the benchmark saved
            lines += ["", f"![{alt}]({link(results / png, doc_dir)})"]
    return "\n".join(lines)


def markers(name: str) -> tuple[str, str]:
    return f"<!-- results:{name} -->", f"<!-- /results:{name} -->"


def block_span(text: str, name: str, doc: Path) -> tuple[int, int]:
    """Offsets of a block's content: from after its start marker to its end marker."""
    start, end = markers(name)
    i, j = text.find(start), text.find(end)
    if text.count(start) != 1 or text.count(end) != 1 or j < i:
        raise ReadmeError(f"{doc}: results block '{name}' needs exactly one '{start}' followed by one '{end}'")
    return i + len(start), j


def unknown_blocks(text: str, blocks: dict[str, Block]) -> list[str]:
    """Marker names in a file that none of its blocks generates (a renamed, removed or misplaced block)."""
    found = re.findall(r"<!-- /?results:([\w.-]+) -->", text)
    return sorted(set(found) - set(blocks))


def update(
    text: str, results: Path, doc: Path, blocks: dict[str, Block] | None = None, page: Path | None = None
) -> tuple[str, list[str]]:
    """A file with every one of its blocks regenerated, and the names of the blocks that changed."""
    blocks = BLOCKS if blocks is None else blocks
    page = doc if page is None else page
    unknown = unknown_blocks(text, blocks)
    if unknown:
        raise ReadmeError(f"{doc}: unknown results block(s) {', '.join(unknown)} (not generated into this file)")
    stale = []
    for name, block in blocks.items():
        i, j = block_span(text, name, doc)
        content = "\n\n" + render_block(name, block, results, doc.parent, page) + "\n\n"
        if text[i:j] != content:
            stale.append(name)
            text = text[:i] + content + text[j:]
    return text, stale


def check_sections(page_text: str, page: Path) -> None:
    """The headline table links to one section per task: each must exist on the results page."""
    headings = set(re.findall(r"^## (\S+)\s*$", page_text, flags=re.M))
    missing = [task for task in HEADLINE_TASKS if task not in headings]
    if missing:
        raise ReadmeError(f"{page}: no section '## {missing[0]}' for the README's headline table to link to")


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="change nothing; exit 1 naming the blocks that differ from what the JSON gives",
    )
    ap.add_argument("--readme", type=Path, default=REPO / "README.md")
    ap.add_argument("--page", type=Path, default=REPO / "docs" / "results.md", help="the full results page")
    ap.add_argument("--results", type=Path, default=REPO / "benchmarks" / "results")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    done = []
    try:
        page_text = args.page.read_text()
        check_sections(page_text, args.page)
        files = ((args.page, page_text, BLOCKS), (args.readme, args.readme.read_text(), README_BLOCKS))
        for doc, text, blocks in files:
            done.append((doc, *update(text, args.results, doc, blocks, args.page)))
    except (ReadmeError, FileNotFoundError) as err:
        print(f"readme_results: {err}", file=sys.stderr)
        return 2
    if args.check:
        for doc, _, stale in done:
            if stale:
                print(
                    f"{doc}: results block(s) out of date with {args.results}: {', '.join(stale)} "
                    "(run python -m benchmarks.readme_results)",
                    file=sys.stderr,
                )
        return 1 if any(stale for _, _, stale in done) else 0
    for doc, new, stale in done:
        if stale:
            doc.write_text(new)
        print(f"{doc}: rewrote {', '.join(stale)}" if stale else f"{doc}: every results block up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
