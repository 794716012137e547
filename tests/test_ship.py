"""Shipping a policy: pretrained/<name>/ with weights and a manifest, from the newest or the best checkpoint."""

from __future__ import annotations

import json
import shutil

import pytest

from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation import ship
from torchrl_nav.evaluation.loading import load_trained_agent
from torchrl_nav.evaluation.tournament import entrant_source, run_tournament

# one worker runs the whole module, so its module fixture (the slow part) is built once under pytest -n
pytestmark = pytest.mark.xdist_group("ship")


@pytest.fixture(scope="module")
def trained(tiny_sac_run):
    return tiny_sac_run  # shared with other modules: tests that change it work on a copy


def test_shipping_the_best_checkpoint_records_which_evaluation_it_was(trained, tmp_path, monkeypatch):
    monkeypatch.setattr(ship, "PRETRAINED", tmp_path / "pretrained")
    manifest = ship.ship_run(trained.run_dir, "best_sac", episodes=4, seed=2000, checkpoint="best")
    best = json.loads((trained.run_dir / "checkpoints" / "best.json").read_text())
    assert manifest["checkpoint_metadata"]["best"] == best
    assert manifest["checkpoint"] == f"checkpoint-{best['iteration']:012d}"
    assert manifest["evaluation"]["seed"] == 2000 and manifest["produced_by"][0]["seed"] == trained.cfg.seed
    cfg, _, _, path = load_trained_agent(tmp_path / "pretrained" / "best_sac")
    assert path.name == manifest["checkpoint"] and cfg.algo.name == "sac"
    newest = ship.ship_run(trained.run_dir, "newest_sac", episodes=4)
    assert newest["checkpoint"].startswith("checkpoint-")
    # a tournament names how each trained entrant was made
    shipped = entrant_source(str(tmp_path / "pretrained" / "best_sac"))
    assert shipped["produced_by"] == manifest["produced_by"] and shipped["checkpoint_metadata"]["best"] == best
    assert entrant_source(str(trained.run_dir / "checkpoints" / "best"))["checkpoint"] == "best"
    assert entrant_source("pid") is None


def test_shipping_best_without_one_is_one_sentence(trained, tmp_path, monkeypatch):
    monkeypatch.setattr(ship, "PRETRAINED", tmp_path / "pretrained")
    run = shutil.copytree(trained.run_dir, tmp_path / "run")
    shutil.rmtree(run / "checkpoints" / "best")
    with pytest.raises(ConfigError, match="checkpoints/best"):
        ship.ship_run(run, "x", episodes=4, checkpoint="best")
    assert not (tmp_path / "pretrained").exists()  # nothing was written


def test_a_tournament_entrant_can_be_one_checkpoint_of_a_run(trained):
    best = trained.run_dir / "checkpoints" / "best"
    results = run_tournament([str(best), str(trained.run_dir)], trained.cfg.env, games=2, seed=1000)
    assert set(results) == {f"{trained.run_dir.name}/best", trained.run_dir.name}


def test_a_failed_ship_leaves_the_shipped_policy_as_it_was(trained, tmp_path, monkeypatch):
    monkeypatch.setattr(ship, "PRETRAINED", tmp_path / "pretrained")
    first = ship.ship_run(trained.run_dir, "sac", episodes=4)
    shipped = sorted(p.relative_to(tmp_path) for p in (tmp_path / "pretrained").rglob("*"))

    def broken_save(self, path):
        raise OSError("disk full")

    with monkeypatch.context() as patched, pytest.raises(OSError, match="disk full"):
        patched.setattr(ship.Checkpoint, "save", broken_save)
        ship.ship_run(trained.run_dir, "sac", episodes=4, seed=2000, replace=True)
    manifest = json.loads((tmp_path / "pretrained" / "sac" / "manifest.json").read_text())
    assert manifest == first  # the old manifest and weights are still what loads
    assert load_trained_agent(tmp_path / "pretrained" / "sac")[3].name == first["checkpoint"]
    # a later ship that succeeds replaces it whole
    again = ship.ship_run(trained.run_dir, "sac", episodes=4, seed=2000, replace=True)
    assert json.loads((tmp_path / "pretrained" / "sac" / "manifest.json").read_text()) == again
    assert [p.name for p in (tmp_path / "pretrained").iterdir()] == ["sac"], shipped


def test_a_policy_trained_in_stages_records_every_stage(tmp_path):
    """init_chain: each run the weights started from (init_from), newest first, with its command, commit and
    seed; a stage without its records is refused."""
    from omegaconf import OmegaConf

    def run(name: str, init_from: str | None) -> str:
        folder = tmp_path / name
        folder.mkdir()
        OmegaConf.save(OmegaConf.create({"init_from": init_from}), folder / "config.yaml")
        (folder / "run.json").write_text(json.dumps([{"command": f"train {name}", "commit": "c0ffee", "seed": 1}]))
        return str(folder)

    first = run("first", None)
    second = run("second", first)
    chain = ship.init_chain(OmegaConf.create({"init_from": second}))
    assert [stage["run"] for stage in chain] == [second, first]
    assert chain[1]["produced_by"][0]["command"] == "train first"
    assert ship.init_chain(OmegaConf.create({"init_from": None})) == []
    (tmp_path / "first" / "run.json").unlink()
    with pytest.raises(ConfigError) as err:
        ship.init_chain(OmegaConf.create({"init_from": second}))
    assert err.value.key == "init_from"


def test_shipping_over_a_shipped_name_is_refused_unless_replaced_by_the_same_task_and_algo(
    trained, tmp_path, monkeypatch
):
    monkeypatch.setattr(ship, "PRETRAINED", tmp_path / "pretrained")
    first = ship.ship_run(trained.run_dir, "policy", episodes=4)
    before = sorted((p.relative_to(tmp_path), p.stat().st_mtime_ns) for p in (tmp_path / "pretrained").rglob("*"))
    with pytest.raises(ConfigError, match="already holds a sac policy for drone2d; --replace replaces it"):
        ship.ship_run(trained.run_dir, "policy", episodes=4)
    other = shutil.copytree(trained.run_dir, tmp_path / "other")  # the same run, as if it were DQN's
    (other / "config.yaml").write_text((other / "config.yaml").read_text().replace("name: sac", "name: dqn", 1))
    with pytest.raises(ConfigError, match="holds a sac policy for drone2d, and .* trained dqn on drone2d"):
        ship.ship_run(other, "policy", episodes=4, replace=True)
    after = sorted((p.relative_to(tmp_path), p.stat().st_mtime_ns) for p in (tmp_path / "pretrained").rglob("*"))
    assert after == before and json.loads((tmp_path / "pretrained" / "policy" / "manifest.json").read_text()) == first


def test_a_replacement_that_does_not_load_leaves_the_old_policy(trained, tmp_path, monkeypatch):
    monkeypatch.setattr(ship, "PRETRAINED", tmp_path / "pretrained")
    first = ship.ship_run(trained.run_dir, "policy", episodes=4)
    real = ship.load_trained_agent
    calls = []

    def fails_on_the_staged_copy(path, *args, **kwargs):
        calls.append(path)
        if str(path).endswith(".partial"):
            raise ConfigError("run", str(path), "damaged")
        return real(path, *args, **kwargs)

    monkeypatch.setattr(ship, "load_trained_agent", fails_on_the_staged_copy)
    with pytest.raises(ConfigError, match="damaged"):
        ship.ship_run(trained.run_dir, "policy", episodes=4, seed=2000, replace=True)
    assert json.loads((tmp_path / "pretrained" / "policy" / "manifest.json").read_text()) == first
    assert [p.name for p in (tmp_path / "pretrained").iterdir()] == ["policy"]
