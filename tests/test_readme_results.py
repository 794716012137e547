"""The generated results tables (benchmarks/readme_results.py) of README.md (the headline table) and
docs/results.md (every study) match the committed JSON."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from benchmarks.readme_results import BLOCKS, README_BLOCKS, main

REPO = Path(__file__).resolve().parents[1]

RESULTS = REPO / "benchmarks" / "results"


@pytest.fixture
def copy(tmp_path):
    """README.md, docs/results.md and the results' JSON and figures in a tmp folder laid out as the repo is
    (so the links match)."""
    results = tmp_path / "benchmarks" / "results"
    results.mkdir(parents=True)
    for path in [*RESULTS.glob("*.json"), *RESULTS.glob("*.png")]:
        shutil.copy(path, results)
    readme, page = tmp_path / "README.md", tmp_path / "docs" / "results.md"
    page.parent.mkdir()
    shutil.copy(REPO / "README.md", readme)
    shutil.copy(REPO / "docs" / "results.md", page)
    return readme, page, results


def run(capsys, readme: Path, page: Path, results: Path, *extra: str) -> tuple[int, str]:
    code = main([*extra, "--readme", str(readme), "--page", str(page), "--results", str(results)])
    return code, capsys.readouterr().err


def outside(text: str, name: str) -> tuple[str, str]:
    """The hand-written text before and after a block."""
    return text.split(f"<!-- results:{name} -->")[0], text.split(f"<!-- /results:{name} -->")[1]


def test_the_committed_files_match_the_committed_json(capsys):
    code, err = run(capsys, REPO / "README.md", REPO / "docs" / "results.md", RESULTS, "--check")
    assert code == 0, err  # if this fails: python -m benchmarks.readme_results, then commit both files


def test_the_readme_holds_only_the_headline_and_the_page_every_study():
    readme, page = (REPO / "README.md").read_text(), (REPO / "docs" / "results.md").read_text()
    for name in BLOCKS:
        assert f"<!-- results:{name} -->" in page and f"<!-- results:{name} -->" not in readme
    for name in README_BLOCKS:
        assert f"<!-- results:{name} -->" in readme and f"<!-- results:{name} -->" not in page
    for task in ("drone2d", "social_nav", "maze", "target_follow", "kuka_grasp"):
        assert f"(docs/results.md#{task})" in readme and f"\n## {task}\n" in page


def test_a_changed_json_makes_both_files_stale_until_they_are_rewritten(copy, capsys):
    readme, page, results = copy
    kuka = json.loads((results / "kuka_agents.json").read_text())
    dqn = next(r for r in kuka["runs"] if r["variant"] == "kuka_dqn")  # the headline's kuka row
    dqn["success"] = 0.777
    (results / "kuka_agents.json").write_text(json.dumps(kuka))
    before = readme.read_text(), page.read_text()

    code, err = run(capsys, readme, page, results, "--check")
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 2  # one line per stale file, naming its stale blocks and nothing else
    page_line = next(line for line in lines if line.startswith(str(page)))
    readme_line = next(line for line in lines if line.startswith(str(readme)))
    assert "kuka_agents" in page_line and not any(n in page_line for n in BLOCKS if n != "kuka_agents")
    assert "headline" in readme_line
    assert (readme.read_text(), page.read_text()) == before  # --check changes nothing

    assert run(capsys, readme, page, results)[0] == 0
    after = readme.read_text(), page.read_text()
    assert "| 0.777 +- " in after[1] and "| 0.777 +- " not in before[1]
    assert "0.777 +- " in after[0] and "0.777 +- " not in before[0]
    assert run(capsys, readme, page, results, "--check")[0] == 0
    assert outside(after[0], "headline") == outside(before[0], "headline")
    assert outside(after[1], "kuka_agents") == outside(before[1], "kuka_agents")


def test_a_json_only_the_page_reads_leaves_the_readme_current(copy, capsys):
    readme, page, results = copy
    scaling = json.loads((results / "scaling.json").read_text())
    scaling["seconds"] = 12345.0
    (results / "scaling.json").write_text(json.dumps(scaling))
    code, err = run(capsys, readme, page, results, "--check")
    assert code == 1
    assert err.strip().splitlines() == [err.strip()] and err.startswith(str(page)) and "scaling" in err


@pytest.mark.parametrize("marker", ["<!-- results:maze_student -->", "<!-- /results:maze_student -->"])
def test_a_missing_marker_is_a_one_line_error_naming_its_block(copy, capsys, marker):
    readme, page, results = copy
    page.write_text(page.read_text().replace(marker + "\n", ""))
    for extra in (("--check",), ()):
        code, err = run(capsys, readme, page, results, *extra)
        assert code == 2
        assert len(err.strip().splitlines()) == 1
        assert "maze_student" in err


def test_a_missing_headline_marker_is_a_one_line_error(copy, capsys):
    readme, page, results = copy
    readme.write_text(readme.read_text().replace("<!-- /results:headline -->\n", ""))
    code, err = run(capsys, readme, page, results, "--check")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "headline" in err


def test_a_block_in_the_wrong_file_is_refused(copy, capsys):
    readme, page, results = copy
    readme.write_text(readme.read_text() + "\n<!-- results:scaling -->\n<!-- /results:scaling -->\n")
    code, err = run(capsys, readme, page, results, "--check")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "scaling" in err and str(readme) in err


def test_a_missing_section_the_headline_links_to_is_an_error(copy, capsys):
    readme, page, results = copy
    page.write_text(page.read_text().replace("\n## maze\n", "\n## Mazes\n"))
    code, err = run(capsys, readme, page, results, "--check")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "## maze" in err


def test_a_missing_json_is_a_one_line_error_naming_its_block(copy, capsys):
    readme, page, results = copy
    (results / "scaling.json").unlink()
    code, err = run(capsys, readme, page, results, "--check")
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "'scaling'" in err and "scaling.json" in err
