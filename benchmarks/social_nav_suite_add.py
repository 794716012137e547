"""Add a later suite run's entrants to the stored suite table, once its cases are shown to be the same.

The suite's table (benchmarks/results/social_nav_suite.json) took an hour to play; a new policy joins it
from a run of its own, on the same evaluation seed and episode count, that also plays ``stand_still``: a
robot that never moves reads no observation, so its numbers depend on the cases alone. Every one of its
metrics must equal the stored ``stand_still``'s in every scenario, or nothing is added.

    python launch/evaluate.py env=social_nav suite=social_nav tournament=social_nav \\
        'tournament.policies=[stand_still, <run>]' out=outputs/suite/add.rrd
    python -m benchmarks.social_nav_suite_add outputs/suite/add.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
CONTROL = "stand_still"


def same_cases(stored: dict, new: dict) -> list[str]:
    """The differences that show ``new`` played other cases than ``stored`` (empty: the same cases)."""
    problems = [
        f"{key}: {new.get(key)} here, {stored.get(key)} stored"
        for key in ("episodes", "seed")
        if new.get(key) != stored.get(key)
    ]
    if set(new["scenarios"]) != set(stored["scenarios"]):
        problems.append(f"scenarios {sorted(new['scenarios'])} here, {sorted(stored['scenarios'])} stored")
        return problems
    for scenario, by_policy in new["scenarios"].items():
        if CONTROL not in by_policy:
            return [*problems, f"{CONTROL} was not played in {scenario}"]
        ours, theirs = by_policy[CONTROL], stored["scenarios"][scenario][CONTROL]
        for metric, value in theirs.items():
            a, b = ours.get(metric, [math.nan])[0], value[0]
            if not (a == b or (a != a and b != b)):
                problems.append(f"{scenario}: {CONTROL}'s {metric} is {a} here, {b} stored")
    return problems


def add(stored: dict, new: dict, source: str, suffix: str = "") -> dict:
    """``stored`` with ``new``'s entrants (all but the control) appended to every scenario; a name the table
    has already gets ``suffix`` (a classical planner played again under other settings is another row, not
    a replacement); without one, such a clash is refused."""
    specs = [p for p in new["policies"] if p != CONTROL]
    taken = {name for by_policy in stored["scenarios"].values() for name in by_policy}
    rename = {}
    for by_policy in new["scenarios"].values():
        for name in by_policy:
            if name != CONTROL and name in taken:
                if not suffix:
                    raise ValueError(f"{name} is in the stored table already: add it with --suffix")
                rename[name] = name + suffix
    for scenario, by_policy in new["scenarios"].items():
        for name, metrics in by_policy.items():
            if name != CONTROL:
                stored["scenarios"][scenario][rename.get(name, name)] = metrics
    names = [rename.get(p, p) for p in specs]
    stored["policies"] = [*stored["policies"], *names]
    stored["sources"].update({rename.get(p, p): new["sources"].get(p) for p in specs})
    stored.setdefault("added", []).append(
        {"policies": names, "commit": new.get("commit"), "command": new.get("command"), "from": source}
    )
    return stored


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("new", type=Path, help="the suite JSON of the later run (written beside its .rrd)")
    parser.add_argument("--into", type=Path, default=RESULTS / "social_nav_suite.json")
    parser.add_argument("--suffix", default="", help="for an added name the table has, e.g. ' + path'")
    args = parser.parse_args(argv)
    try:
        stored, new = (json.loads(p.read_text()) for p in (args.into, args.new))
    except (OSError, json.JSONDecodeError) as err:
        print(f"cannot read a suite JSON: {err}", file=sys.stderr)
        return 2
    problems = same_cases(stored, new)
    if problems:
        print(f"{args.new}: not the stored suite's cases, nothing added: {problems[0]}", file=sys.stderr)
        return 2
    try:
        merged = add(stored, new, str(args.new), args.suffix)
    except ValueError as err:
        print(f"{args.new}: {err}", file=sys.stderr)
        return 2
    tmp = args.into.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(merged, indent=1) + "\n")
    tmp.replace(args.into)
    print(f"added {', '.join(merged['added'][-1]['policies'])} to {args.into}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
