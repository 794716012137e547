"""Tournaments and scripted scoring: every entrant plays the very same games."""
from __future__ import annotations

import numpy as np
import pytest

from torchrl_nav.errors import ConfigError
from torchrl_nav.logging.rerun import SceneRecorder
from torchrl_nav.tournament import format_tournament, run_tournament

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


def test_unknown_entrant_is_one_sentence():
    with pytest.raises(ConfigError, match="policies='nobody'"):
        run_tournament(["nobody"], make_cfg([]).env, games=2, seed=0)
