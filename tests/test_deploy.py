"""Exported policies (launch/export.py) and torchrl_nav.deploy: the exported model acts as the TorchRL actor does,
the adapters build the task's own observation from what a robot senses, and the runtime needs neither torch
nor the rest of the training stack."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch
from torchrl.envs.utils import step_mdp

from torchrl_nav.deploy import ADAPTERS, Policy, ScanSectors
from torchrl_nav.evaluation import export
from torchrl_nav.evaluation.deployed import DeployedPolicy
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.evaluation.export import (
    CAMERA_KEY,
    CameraImage,
    export_policy,
    exported_graph,
    model_actions,
    model_inputs,
    torchrl_actions,
)
from torchrl_nav.evaluation.loading import load_trained_agent
from torchrl_nav.paths import PRETRAINED_DIR, REPO_ROOT

# one worker runs the module: its fixture (the exports) is built once under pytest -n
pytestmark = pytest.mark.xdist_group("deploy")

EXPORTS = {  # shipped policies of the three adapted tasks and an image policy
    "social_nav_ppo_cl": "onnx",
    "maze_student": "onnx",
    "target_follow_wheeled": "torchscript",
    "kuka_dqn": "onnx",
    "drone2d_sac_d003": "torchscript",  # a tanh-squashed Gaussian: its custom autograd tanh must export too
}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("exports")
    out = {}
    for name, fmt in EXPORTS.items():
        formats = ("onnx", "torchscript") if fmt == "torchscript" else ("onnx",)
        for f in formats:
            export_policy(PRETRAINED_DIR / name, root / f"{name}_{f}", f, episodes=1, seed=1000)
        out[name] = root
    return out


def recorded(name: str, rows: int = 8, steps: int = 6):
    """(actor, its observations, the model's inputs for them: the same or, for an image task, the camera
    frames) seen while the actor drives its env: ``rows * steps`` of each."""
    cfg, mode, agent, _ = load_trained_agent(PRETRAINED_DIR / name)
    actor = agent.eval_policy.eval()
    env = make_eval_env(cfg.env, rows, 3000, mode)
    graph = exported_graph(actor, env.task.policy_interface()["observation"]["camera"])
    td, seen, inputs = env.reset(), [], []
    for _ in range(steps):
        seen.append(td.select(*actor.in_keys).clone())
        inputs.append(model_inputs(graph, env, td).clone())
        with torch.no_grad():
            td = actor(td)
        _, td = env.step_and_maybe_reset(td)
    return actor, torch.cat(seen), torch.cat(inputs)


@pytest.mark.parametrize("name", list(EXPORTS))
def test_the_exported_model_acts_as_the_torchrl_actor(exported, name):
    actor, observations, inputs = recorded(name)
    formats = ("onnx", "torchscript") if EXPORTS[name] == "torchscript" else ("onnx",)
    for fmt in formats:
        folder = exported[name] / f"{name}_{fmt}"
        spec = json.loads((folder / "policy.json").read_text())
        got = model_actions(fmt, folder / spec["model"], [i["name"] for i in spec["inputs"]], inputs)
        want = torchrl_actions(actor, observations)
        assert np.abs(got.astype(np.float64) - want).max() <= 1e-5, (name, fmt)
        assert spec["export"]["max_abs_difference"] <= 1e-5
        manifest = json.loads((PRETRAINED_DIR / name / "manifest.json").read_text())
        assert spec["produced_by"] == manifest["produced_by"] and "seed" in spec["produced_by"][0]
        assert spec["evaluation"]["episodes"] == 1 and "return" in spec["evaluation"]["metrics"]
        assert sum(f["size"] for f in spec["observation"]["fields"]) == int(np.prod(spec["observation"]["shape"]))


def test_an_image_policy_takes_the_camera_frame_as_it_comes(exported):
    policy = Policy.load(exported["kuka_dqn"] / "kuka_dqn_onnx")
    assert policy.spec["inputs"] == [{"name": CAMERA_KEY, "shape": [48, 48, 3], "dtype": "uint8"}]
    actor, observations, frames = recorded("kuka_dqn", rows=4, steps=2)
    camera = policy.spec["observation"]["camera"]
    gray = CameraImage(camera["gray"], camera["luma"])(frames[CAMERA_KEY])
    assert torch.equal(gray, observations["observation"])  # the graph's preprocessing is the task's, bit for bit
    index = policy.act(frames[CAMERA_KEY].numpy())
    assert np.array_equal(index, torchrl_actions(actor, observations).argmax(-1))
    assert policy.discrete and policy.command(index).shape == (8, 3)


def _sensed_observations(task, adapters):
    rows = []
    for i, (adapter, sensed) in enumerate(zip(adapters, task.robot_sensors(), strict=True)):
        if task.steps[i] == 0 and hasattr(adapter, "reset"):
            adapter.reset()
        rows.append(adapter.observation(**sensed))
    return np.stack(rows)


@pytest.mark.parametrize("name", ["social_nav_ppo_cl", "maze_student", "target_follow_wheeled"])
def test_the_adapter_builds_the_task_observation_from_the_robot_sensors(exported, name):
    policy = Policy.load(exported[name] / f"{name}_onnx")
    cfg, mode, _, _ = load_trained_agent(PRETRAINED_DIR / name)
    env = make_eval_env(cfg.env, 6, 11, mode)
    adapters = [ADAPTERS[policy.task](policy) for _ in range(6)]
    generator = torch.Generator().manual_seed(0)
    td = env.reset()
    for _ in range(25):
        got = _sensed_observations(env.task, adapters)
        np.testing.assert_allclose(got, td["observation"].numpy(), atol=1e-6, rtol=0)
        action = torch.rand(td.shape[0], 2, generator=generator) * 2 - 1
        td = step_mdp(env.step(td.set("action", action)))
    if name == "social_nav_ppo_cl":  # people were in view: the slots were exercised, not all zero
        assert np.abs(got[:, -5 * adapters[0].p["people_slots"] :]).sum() > 0


def test_social_nav_through_the_adapter_scores_as_the_torchrl_actor(exported):
    cfg, mode, agent, _ = load_trained_agent(PRETRAINED_DIR / "social_nav_ppo_cl")
    ours = evaluate(agent.eval_policy, make_eval_env(cfg.env, 24, 2000, mode))
    env = make_eval_env(cfg.env, 24, 2000, mode)
    deployed = evaluate(DeployedPolicy(exported["social_nav_ppo_cl"] / "social_nav_ppo_cl_onnx", env), env)
    np.testing.assert_array_equal(ours.per_episode["success"], deployed.per_episode["success"])
    np.testing.assert_allclose(ours.per_episode["length"], deployed.per_episode["length"])


BLOCKED = ("torch", "torchrl", "tensordict", "hydra", "omegaconf", "mujoco", "numba", "gymnasium")


def test_the_runtime_needs_no_torch_nor_the_training_stack(exported, tmp_path):
    folder = exported["social_nav_ppo_cl"] / "social_nav_ppo_cl_onnx"
    actor, observations, _ = recorded("social_nav_ppo_cl", rows=4, steps=3)  # no camera: inputs = observations
    np.save(tmp_path / "obs.npy", observations["observation"].numpy())
    script = textwrap.dedent(
        f"""
        import importlib.abc, json, sys
        import numpy as np
        BLOCKED = {BLOCKED!r}
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in BLOCKED:
                    raise ImportError(f"blocked: {{name}}")
        sys.meta_path.insert(0, Block())
        from torchrl_nav.deploy import Policy
        policy = Policy.load({str(folder)!r})
        raw = policy.raw(np.load({str(tmp_path / "obs.npy")!r}))
        loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set(BLOCKED))
        print(json.dumps({{"raw": raw.tolist(), "loaded": loaded}}))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=REPO_ROOT, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["loaded"] == []
    want = torchrl_actions(actor, observations)
    assert np.abs(np.asarray(out["raw"]) - want).max() <= 1e-5


BLOCKER = f"""
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {BLOCKED!r}:
            raise ImportError("blocked: " + name)
sys.meta_path.insert(0, Block())
"""


def test_the_docs_robot_loop_runs_without_the_training_stack(exported):
    text = (REPO_ROOT / "docs" / "deploy.md").read_text()
    example = text.split("```python\n", 1)[1].split("```", 1)[0]
    folder = exported["social_nav_ppo_cl"] / "social_nav_ppo_cl_onnx"
    assert '"exports/social_nav"' in example
    code = BLOCKER + example.replace('"exports/social_nav"', repr(str(folder))).replace("time.sleep(", "(")
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("v = ") and "rad/s" in line for line in lines), lines


def test_a_damaged_model_is_refused_never_run(exported, tmp_path):
    import shutil

    folder = shutil.copytree(exported["target_follow_wheeled"] / "target_follow_wheeled_onnx", tmp_path / "copy")
    data = bytearray((folder / "policy.onnx").read_bytes())
    data[-10] ^= 0xFF
    (folder / "policy.onnx").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum"):
        Policy.load(folder)
    with pytest.raises(ValueError, match="TorchScript"):
        Policy.load(exported["target_follow_wheeled"] / "target_follow_wheeled_torchscript")


def test_a_failed_export_leaves_the_earlier_export(exported, tmp_path, monkeypatch):
    import shutil

    folder = shutil.copytree(exported["target_follow_wheeled"] / "target_follow_wheeled_onnx", tmp_path / "out")
    before = (folder / "policy.json").read_text()
    monkeypatch.setattr(export, "TOLERANCE", -1.0)  # no model can pass: the check must stop the swap
    with pytest.raises(RuntimeError, match="from the actor"):
        export_policy(PRETRAINED_DIR / "target_follow_wheeled", folder, "onnx", episodes=1)
    assert (folder / "policy.json").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left behind


LIDAR = {  # 8 sectors of 45 degrees around the robot, the first centred on the heading
    "sector_low_rad": [(k - 0.5) * np.pi / 4 for k in range(8)],
    "sector_high_rad": [(k + 0.5) * np.pi / 4 for k in range(8)],
    "range_min": 0.12,
    "range_max": 3.5,
    "scale": "linear",
}


def test_a_scan_of_any_resolution_pools_into_the_trained_sectors():
    sectors = ScanSectors(LIDAR)
    # a 720-beam scan starting behind the robot (angle_min = -pi) with one near return dead ahead
    ranges = np.full(720, 10.0)
    ranges[360] = 0.8  # the beam at angle 0
    ranges[359] = 0.0  # a driver's "no echo"
    ranges[100] = np.nan
    got = sectors.ranges(ranges, -np.pi, np.pi / 360, range_min=0.05, range_max=12.0)
    assert got[0] == pytest.approx(0.8) and np.all(got[1:] == 3.5)  # beyond the policy's range: its max
    # a scan sparser than the sectors: each sector reads the beam nearest its centre
    sparse = np.array([1.0, 2.0, 3.0, 0.5])  # at 0, 90, 180, 270 degrees
    got = sectors.ranges(sparse, 0.0, np.pi / 2)
    assert got[0] == 1.0 and got[2] == 2.0 and got[4] == 3.0 and got[6] == 0.5
    assert sectors.observe(sparse, 0.0, np.pi / 2)[0] == pytest.approx(1.0 / 3.5)
    assert sectors.ranges(np.full(8, 0.01), 0.0, np.pi / 4).min() == 0.12  # too near reads range_min


def test_the_deploy_benchmark_writes_equality_latency_and_its_table(tmp_path):
    from benchmarks.deploy import main

    d = main(
        ["--policies", "target_follow_wheeled", "--observations", "20", "--repeats", "20", "--episodes", "0"]
        + ["--out", str(tmp_path)]
    )
    row = d["policies"]["target_follow_wheeled"]
    assert row["observations"] == 20
    assert all(f["max_abs_difference"] <= 1e-5 for f in row["formats"].values())
    assert set(row["latency"]) == {"torchrl_actor", "deploy_policy_act", "onnxruntime_run", "torchscript"}
    assert "| target_follow_wheeled |" in (tmp_path / "deploy.md").read_text()
    assert json.loads((tmp_path / "deploy.json").read_text())["command"].startswith("python -m benchmarks.deploy")
