"""Tournaments and scripted scoring: every entrant plays the very same games."""
from __future__ import annotations

import numpy as np
import pytest

from torchrl_nav.errors import ConfigError
from torchrl_nav.logging.rerun import SceneRecorder
from torchrl_nav.tournament import format_tournament, run_tournament, tournament_record

from conftest import make_cfg


def test_entrants_face_the_same_balloons(tmp_path):
    env_cfg = make_cfg([]).env
    recorder = SceneRecorder(tmp_path / "t.rrd", app_id="test")
    try:
        results = run_tournament(["pid", "random"], env_cfg, games=4, seed=1000, recorder=recorder)
    finally:
        recorder.close()
    assert (tmp_path / "t.rrd").stat().st_size > 0
    # game by game, the PID's scores do not depend on who else plays: the games are the same
    again = run_tournament(["pid"], env_cfg, games=4, seed=1000)
    np.testing.assert_array_equal(results["pid"].per_episode["balloons_per_100s"],
                                  again["pid"].per_episode["balloons_per_100s"])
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
    from torchrl_nav.scoring import score

    run = Path(__file__).resolve().parents[1] / "pretrained" / "social_nav_ppo_cl"

    def scored(*overrides):
        with initialize_config_dir(version_base=None, config_dir=str(CONF_DIR)):
            cfg = compose(config_name="evaluate", overrides=[f"run={run}", "episodes=4",
                                                             "record_envs=0", f"out={tmp_path / 'e.rrd'}",
                                                             *overrides])
        return score(cfg)[0].summary()

    assert math.isfinite(scored()["min_person_gap_m"][0])  # the run's own scene: 3 people
    assert math.isnan(scored("env_overrides={num_people: 0}")["min_person_gap_m"][0])  # nobody around
