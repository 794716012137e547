"""Add a later suite run's entrants to the stored suite table, once its cases are shown to be the same.

The suite's table (benchmarks/results/social_nav_suite.json) took an hour to play; a new policy joins it
from a run of its own, on the same evaluation seed and episode count, that also plays ``stand_still``: a
robot that never moves reads no observation, so its numbers depend on the cases alone. Every one of its
metrics must equal the stored ``stand_still``'s in every scenario, or nothing is added.

    python launch/evaluate.py env=social_nav suite=social_nav tournament=social_nav \\
        'tournament.policies=[stand_still, <run>]' out=outputs/suite/add.rrd
    python -m benchmarks.social_nav_suite_add outputs/suite/add.json

An entrant's rows keep the name they were played under; when what a name points at changes (a new policy
shipped under an old name), ``--rename OLD NEW --note WHY`` relabels the rows (every scenario, the policy
list, the sources) and logs the rename with its reason; numbers are never touched.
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


def rename(stored: dict, old: str, new: str, note: str) -> dict:
    """``stored`` with entrant ``old``'s rows relabelled ``new``; a missing ``old`` or a taken ``new`` is refused."""
    names = {name for by_policy in stored["scenarios"].values() for name in by_policy}
    if old not in names:
        raise ValueError(f"{old} is not in the stored table")
    if new in names:
        raise ValueError(f"{new} is in the stored table already: rename it first")
    for by_policy in stored["scenarios"].values():
        if old in by_policy:
            by_policy[new] = by_policy.pop(old)
    # the policy list and the sources hold the specs played (pretrained/<name>, outputs/ship/<name>)
    stored["policies"] = [new if _is(spec, old) else spec for spec in stored["policies"]]
    for spec in [spec for spec in stored["sources"] if _is(spec, old)]:
        stored["sources"][new] = stored["sources"].pop(spec)
    stored.setdefault("added", []).append({"renamed": [old, new], "note": note})
    return stored


def _is(spec: str, name: str) -> bool:
    return spec == name or spec.split("/")[-1] == name


def write(merged: dict, into: Path) -> None:
    tmp = into.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(merged, indent=1) + "\n")
    tmp.replace(into)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("new", type=Path, nargs="?", help="the suite JSON of the later run (written beside its .rrd)")
    parser.add_argument("--into", type=Path, default=RESULTS / "social_nav_suite.json")
    parser.add_argument("--suffix", default="", help="for an added name the table has, e.g. ' + path'")
    parser.add_argument("--rename", nargs=2, metavar=("OLD", "NEW"), help="relabel an entrant's rows instead")
    parser.add_argument("--note", default="", help="why (required with --rename)")
    args = parser.parse_args(argv)
    if args.rename:
        if args.new is not None or not args.note:
            parser.error("--rename takes no suite JSON and needs --note")
        try:
            write(rename(json.loads(args.into.read_text()), *args.rename, args.note), args.into)
        except (OSError, json.JSONDecodeError, ValueError) as err:
            print(f"--rename: {err}", file=sys.stderr)
            return 2
        print(f"renamed {args.rename[0]} to {args.rename[1]} in {args.into}")
        return 0
    if args.new is None:
        parser.error("give the suite JSON of the later run, or --rename")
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
    write(merged, args.into)
    print(f"added {', '.join(merged['added'][-1]['policies'])} to {args.into}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
