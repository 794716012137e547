"""The README's generated results blocks (benchmarks/readme_results.py) match the committed JSON."""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from benchmarks.readme_results import BLOCKS, main  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"


@pytest.fixture
def copy(tmp_path):
    """README.md and the results' JSON and figures in a tmp folder laid out as the repo is (the links match)."""
    results = tmp_path / "benchmarks" / "results"
    results.mkdir(parents=True)
    for path in [*RESULTS.glob("*.json"), *RESULTS.glob("*.png")]:
        shutil.copy(path, results)
    readme = tmp_path / "README.md"
    shutil.copy(REPO / "README.md", readme)
    return readme, results


def run(capsys, readme: Path, results: Path, *extra: str) -> tuple[int, str]:
    code = main([*extra, "--readme", str(readme), "--results", str(results)])
    return code, capsys.readouterr().err


def test_the_committed_readme_matches_the_committed_json(capsys):
    code, err = run(capsys, REPO / "README.md", RESULTS, "--check")
    assert code == 0, err  # if this fails: python benchmarks/readme_results.py, then commit README.md


def test_a_changed_json_makes_its_block_stale_until_the_readme_is_rewritten(copy, capsys):
    readme, results = copy
    kuka = json.loads((results / "kuka_agents.json").read_text())
    kuka["runs"][0]["success"] = 0.123
    (results / "kuka_agents.json").write_text(json.dumps(kuka))
    before = readme.read_text()

    code, err = run(capsys, readme, results, "--check")
    assert code == 1
    assert len(err.strip().splitlines()) == 1
    assert "kuka_agents" in err and not any(name in err for name in BLOCKS if name != "kuka_agents")
    assert readme.read_text() == before  # --check changes nothing

    assert run(capsys, readme, results)[0] == 0
    after = readme.read_text()
    assert "| 0.123 +- " in after and "| 0.123 +- " not in before
    assert run(capsys, readme, results, "--check")[0] == 0
    assert after.split("<!-- results:kuka_agents -->")[0] == before.split("<!-- results:kuka_agents -->")[0]
    assert after.split("<!-- /results:kuka_agents -->")[1] == before.split("<!-- /results:kuka_agents -->")[1]


@pytest.mark.parametrize("marker", ["<!-- results:maze_student -->", "<!-- /results:maze_student -->"])
def test_a_missing_marker_is_a_one_line_error_naming_its_block(copy, capsys, marker):
    readme, results = copy
    readme.write_text(readme.read_text().replace(marker + "\n", ""))
    for extra in (("--check",), ()):
        code, err = run(capsys, readme, results, *extra)
        assert code == 2
        assert len(err.strip().splitlines()) == 1
        assert "maze_student" in err


def test_a_missing_json_is_a_one_line_error_naming_its_block(copy, capsys):
    readme, results = copy
    (results / "scaling.json").unlink()
    code, err = run(capsys, readme, results, "--check")
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "'scaling'" in err and "scaling.json" in err
