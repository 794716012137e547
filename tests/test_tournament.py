"""Tournaments and scripted scoring: every entrant plays the very same games."""

from __future__ import annotations

import numpy as np
import pytest

from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.tournament import format_tournament, run_tournament, tournament_record
from torchrl_nav.logging.rerun import SceneRecorder

from conftest import make_cfg


def test_entrants_face_the_same_balloons(tmp_path):
    env_cfg = make_cfg(["env.game_seconds=30"]).env  # 30-s games: recording four 100-s games took 15 s
    recorder = SceneRecorder(tmp_path / "t.rrd", app_id="test")
    try:
        results = run_tournament(["pid", "random"], env_cfg, games=4, seed=1000, recorder=recorder)
    finally:
        recorder.close()
    assert (tmp_path / "t.rrd").stat().st_size > 0
    # game by game, the PID's scores do not depend on who else plays: the games are the same
    again = run_tournament(["pid"], env_cfg, games=4, seed=1000)
    np.testing.assert_array_equal(
        results["pid"].per_episode["balloons_per_100s"], again["pid"].per_episode["balloons_per_100s"]
    )
    assert results["pid"].per_episode["balloons_per_100s"].mean() > 40
    assert results["random"].per_episode["balloons_per_100s"].mean() < 10
    table = format_tournament(results, {"pid": 55})
    assert table.splitlines()[1].startswith("pid") and "paper: pid 55" in table
    record = tournament_record(results, 4, 1000, {"pid": 55})
    pid = record["agents"]["pid"]
    assert record["metric"] == "balloons_per_100s" and pid["games"] == 4 and record["reference"] == {"pid": 55}
    assert pid["per_game"] == results["pid"].per_episode["balloons_per_100s"].tolist()
    assert f"{pid['mean']:.1f} +- {pid['ci95']:.1f}" in table.splitlines()[1]


def test_unknown_entrant_is_one_sentence():
    with pytest.raises(ConfigError, match="policies='nobody'"):
        run_tournament(["nobody"], make_cfg([]).env, games=2, seed=0)


def test_env_overrides_change_the_scene_a_trained_run_is_scored_in(tmp_path):
    """`launch/evaluate.py run=... 'env_overrides={num_people: 0}'`: the same policy, an empty room."""
    import math
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from torchrl_nav.app import CONF_DIR
    from torchrl_nav.evaluation.scoring import score

    run = Path(__file__).resolve().parents[1] / "pretrained" / "social_nav_ppo_cl"

    def scored(*overrides):
        with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
            cfg = compose(
                config_name="evaluate",
                overrides=[f"run={run}", "episodes=4", "record_envs=0", f"out={tmp_path / 'e.rrd'}", *overrides],
            )
        return score(cfg)[0].summary()

    assert math.isfinite(scored()["min_person_gap_m"][0])  # the run's own scene: 3 people
    assert math.isnan(scored("env_overrides={num_people: 0}")["min_person_gap_m"][0])  # nobody around


def test_a_discrete_entrant_plays_its_own_action_set_in_the_tournament_formula():
    from torchrl_nav.evaluation.tournament import discrete_table
    from torchrl_nav.tasks.drone2d.task import DISCRETE_SETS

    tournament_env = make_cfg([]).env  # continuous, d = 0.003
    paper = discrete_table(make_cfg(["env.discrete_set=paper"]).env, tournament_env).numpy()
    np.testing.assert_allclose(paper, DISCRETE_SETS["paper"] * [1.0, 0.0006 / 0.003], rtol=1e-6)
    grid = discrete_table(make_cfg(["env.discrete_set=grid5"]).env, tournament_env).numpy()
    np.testing.assert_array_equal(grid, DISCRETE_SETS["grid5"])
    # a grid5 entrant trained with d = 0.0015 tilts half as hard in a d = 0.003 tournament
    half = discrete_table(make_cfg(["env.discrete_set=grid5", "env.differential=0.0015"]).env, tournament_env)
    np.testing.assert_allclose(half.numpy(), DISCRETE_SETS["grid5"] * [1.0, 0.5], rtol=1e-6)
