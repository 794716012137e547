"""Worker processes and Ray: bad collector configs, batches and tiny runs, the curriculum stage on Ray
workers, a local Ray that listens on loopback only, a two-node Ray cluster on 127.0.0.1 joined with
address=auto, and workers that die mid-run (one sentence, the run stops, the checkpoint stays)."""

from __future__ import annotations

import csv
import importlib.util
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import torch
from tensordict.nn import TensorDictSequential
from torchrl.checkpoint import Checkpoint, resolve_checkpoint_path

from tests.conftest import make_cfg
from torchrl_nav.algos import make_agent
from torchrl_nav.collectors import WorkerDied, make_collector, stop_on_worker_death, worker_env_factories
from torchrl_nav.config import curriculum_of, plan_run
from torchrl_nav.curriculum import STAGE_KEY, StageBroadcast
from torchrl_nav.errors import ConfigError
from torchrl_nav.train import RunProgress, run_training

needs_ray = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="the Ray collector needs Ray: pip install -e '.[distributed]'"
)

# a tiny PPO run: 4 iterations of 256 frames, a short final evaluation, nothing recorded
PPO = [
    "algo=ppo",
    "algo.frames_per_batch=256",
    "algo.minibatch_size=256",
    "algo.epochs=1",
    "algo.hidden=[16,16]",
    "total_frames=1024",
    "eval.interval=1000",
    "eval.episodes=4",
    "eval.record_envs=0",
    "env.game_seconds=10",
]


def rows_of(run_dir: Path) -> list[dict]:
    return list(csv.DictReader(open(run_dir / "metrics.csv")))


# ---- config errors ------------------------------------------------------------------------


def ray_case(*case):
    return pytest.param(*case, marks=needs_ray)


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["collector.name=mpi"], "collector.name='mpi' is not allowed: choose one of sync, multisync, multiasync, ray"),
        (["collector=multiasync", "collector.num_workers=0"], "collector.num_workers=0"),
        ray_case(["collector=ray", "collector.num_workers=-1"], "collector.num_workers=-1"),
        ray_case(
            ["collector=ray", "env.num_envs=32", "algo.frames_per_batch=96"],  # 96 frames cannot split over 2 x 32
            "algo.frames_per_batch=96 is not allowed: it must be a multiple of env.num_envs x collector.num_workers "
            "= 64",
        ),
        (
            ["collector=multiasync", "env.num_envs=32", "algo.frames_per_batch=48"],
            "it must be a multiple of env.num_envs = 32",
        ),
        ray_case(["collector=ray", "collector.ray.num_cpus=0"], "collector.ray.num_cpus=0"),
        ray_case(["collector=ray", "collector.ray.address=''"], "collector.ray.address=''"),
        ray_case(["collector=ray", "collector.sync=maybe"], "collector.sync='maybe'"),
        ray_case(["collector=ray", "collector.ray.object_store_mb=10"], "collector.ray.object_store_mb=10"),
        (["collector.name=ray"], "collector.name='ray' is not allowed: pick the Ray collector with collector=ray"),
        # a worker's own env: named as typed, one entry per worker, the same specs as env
        (
            ["env=social_nav", "collector=multisync", "collector.worker_env=[{layout_file: nope.yaml}, {}]"],
            "collector.worker_env.0.layout_file=",
        ),
        (
            ["env=social_nav", "collector=multisync", "collector.worker_env=[{}, {num_people: -1}]"],
            "collector.worker_env.1.num_people=-1 is not allowed: it must be an integer >= 0",
        ),
        (
            ["env=social_nav", "collector=multisync", "collector.worker_env=[{wind: 3}, {}]"],
            "collector.worker_env.0.wind=3 is not allowed: worker 0 may change an env key of social_nav",
        ),
        (
            ["env=social_nav", "collector=multisync", "collector.worker_env=[{}]"],
            "it needs one entry per worker (collector.num_workers=2)",
        ),
        (
            ["env=social_nav", "collector=multisync", "collector.worker_env=[{observed_people: 2}, {}]"],
            "that env's observation_shape is (55,) and env's is (60,): one policy runs on every worker",
        ),
        (["collector=multisync", "collector.worker_env=[3, {}]"], "collector.worker_env=[3, {}] is not allowed"),
    ],
)
def test_bad_collector_config_stops_before_any_work(tmp_path, overrides, fragment):
    cfg = make_cfg([f"run_dir={tmp_path / 'run'}", *overrides])
    with pytest.raises(ConfigError) as err:
        plan_run(cfg)
    assert fragment in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "run").exists()


@needs_ray
def test_async_ray_batches_need_only_whole_env_steps(tmp_path):
    cfg = make_cfg(
        [
            f"run_dir={tmp_path / 'run'}",
            "collector=ray",
            "collector.sync=false",
            "env.num_envs=32",
            "algo.frames_per_batch=96",
        ]
    )
    plan_run(cfg)  # each batch is one worker's 96 frames: 3 steps of its 32 envs


# ---- process workers ------------------------------------------------------------------------


@pytest.mark.slow
def test_multiasync_batches_have_no_worker_dimension_and_a_tiny_run_trains(tiny_cfg, monkeypatch):
    import torchrl_nav.train as train

    shapes, learn = [], train.learn_from
    monkeypatch.setattr(train, "learn_from", lambda batch, *a: shapes.append(tuple(batch.shape)) or learn(batch, *a))
    plan = plan_run(tiny_cfg(*PPO, "collector=multiasync"))
    final = run_training(plan)
    assert shapes == [(32, 8)] * 4  # each batch: one worker's 32 envs x 8 steps
    rows = rows_of(plan.run_dir)
    assert [int(float(r["iteration"])) for r in rows] == [1, 2, 3, 4] and float(rows[-1]["frames"]) == 1024
    assert np.isfinite(float(rows[-1]["loss/loss_critic"])) and np.isfinite(final["eval/return"])
    assert torch.get_num_threads() == 1  # torch_threads survives the collector's shutdown


def test_each_worker_runs_the_env_its_worker_env_entry_makes(tmp_path):
    """collector.worker_env: worker 0 in the corridor scenario, worker 1 in the random rooms; a tiny run mixes both."""
    corridor = "scenarios/social_nav/frontal_corridor.yaml"
    cfg = make_cfg(
        [
            f"run_dir={tmp_path / 'run'}",
            "env=social_nav",
            "env.num_envs=4",
            "collector=multisync",
            f"collector.worker_env=[{{layout_file: {corridor}}}, {{}}]",
            *PPO[:-1],
            "total_frames=512",
        ]
    )
    plan = plan_run(cfg)
    rooms = [tuple(factory().task.layout.size) for factory in worker_env_factories(cfg, plan)]
    assert rooms == [(10.0, 3.0), (6.0, 6.0)]  # the corridor's 10 x 3 m, the default 6 x 6 m room
    final = run_training(plan)
    assert float(rows_of(plan.run_dir)[-1]["frames"]) == 512 and np.isfinite(final["eval/return"])


def running(proc: psutil.Process) -> bool:
    try:
        return proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def worker_processes(before: set[int]) -> list[psutil.Process]:
    return [p for p in psutil.Process().children() if p.pid not in before and "spawn_main" in " ".join(p.cmdline())]


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_a_killed_multisync_worker_stops_the_run_in_one_sentence_and_keeps_its_checkpoint(tiny_cfg):
    cfg = tiny_cfg(*PPO, "collector=multisync", "total_frames=204800", "checkpoint.interval=1")
    plan = plan_run(cfg)
    before = {p.pid for p in psutil.Process().children()}
    killed: list[int] = []

    def kill_one_after_the_first_checkpoint():
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not killed:
            if any((plan.run_dir / "checkpoints").glob("checkpoint-*")) and worker_processes(before):
                victim = worker_processes(before)[-1]
                victim.send_signal(signal.SIGKILL)
                killed.append(victim.pid)
            time.sleep(0.05)

    threading.Thread(target=kill_one_after_the_first_checkpoint, daemon=True).start()
    t0 = time.monotonic()
    with pytest.raises(WorkerDied) as err:
        run_training(plan)
    message = str(err.value)
    assert killed and time.monotonic() - t0 < 90
    assert "\n" not in message and "(killed by SIGKILL) of the multisync collector died during iteration" in message
    assert f"resume={plan.run_dir}" in message
    died_in = int(message.split("died during iteration ")[1].split(";")[0])
    progress = RunProgress()
    Checkpoint(progress=progress).load(resolve_checkpoint_path(plan.run_dir / "checkpoints"), components={"progress"})
    assert 1 <= progress.iteration < died_in  # the last periodic checkpoint is there, readable, from before
    time.sleep(0.5)
    assert not [p for p in worker_processes(before) if running(p)]  # no worker left behind


# ---- Ray ---------------------------------------------------------------------------------------


def people_seen(batch) -> np.ndarray:
    """The number of people in each step's observation (the masks of the 3 observed-person slots)."""
    obs = batch["observation"].reshape(-1, batch["observation"].shape[-1])
    return obs[:, -15:].reshape(-1, 3, 5)[:, :, 4].sum(-1).numpy()


def listening_sockets(root: psutil.Process) -> dict[str, set[str]]:
    """{address: names of the processes listening on it} for ``root`` and all its descendants."""
    found: dict[str, set[str]] = {}
    for proc in [root, *root.children(recursive=True)]:
        try:
            for c in proc.net_connections("inet"):
                if c.status == psutil.CONN_LISTEN:
                    found.setdefault(c.laddr.ip, set()).add(f"{proc.name()} (pid {proc.pid}) port {c.laddr.port}")
        except psutil.Error:
            pass
    return found


@pytest.mark.slow
@needs_ray
@pytest.mark.timeout(150)
def test_local_ray_listens_on_loopback_only_and_the_stage_reaches_every_worker(tmp_path):
    """The default Ray collector: a local Ray on 127.0.0.1; the curriculum stage rides with the weights to
    both actors; a worker that dies is named in one sentence."""
    import ray

    cfg = make_cfg(
        [
            f"run_dir={tmp_path / 'run'}",
            "env=social_nav",
            "curriculum=four_stage",
            "collector=ray",
            "env.num_envs=4",
            "env.episode_seconds=8.0",
            "algo.frames_per_batch=400",
            "progress=false",
        ]
    )
    plan = plan_run(cfg)
    curriculum = curriculum_of(cfg)
    broadcast = StageBroadcast(0)
    agent = make_agent(cfg.algo, worker_env_factories(cfg, plan, curriculum)[0]())  # a fresh PPO actor
    policy = TensorDictSequential(agent.policy, broadcast)  # as train.py builds it
    collector = make_collector(cfg, plan, policy, 10_000, None, curriculum)
    try:
        sockets = listening_sockets(psutil.Process())
        outside = {ip: procs for ip, procs in sockets.items() if ip not in ("127.0.0.1", "::ffff:127.0.0.1")}
        assert sockets and not outside, outside
        it = iter(collector)
        before = next(it)
        assert before.shape == (2, 4, 50)  # stacked: 2 workers x 4 envs x 50 steps
        broadcast.set(3)  # the trainer moves to the last stage (3 people); the weights carry it
        next(it)  # episodes that start in this batch have 3 people
        after = next(it)
        assert people_seen(before).max() == 0
        assert [people_seen(after[w]).max() for w in range(2)] == [3, 3]  # both workers' envs switched
        assert (after[STAGE_KEY] == 3).all()

        pid = ray.get(collector.remote_collectors[1].__ray_call__.remote(lambda self: os.getpid()))
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(
            WorkerDied,
            match=r"^Ray worker 1 \(actor \w+\) of the ray collector died during "
            r"iteration 4; the run stopped",
        ):
            progress = RunProgress()
            progress.iteration = 3
            with stop_on_worker_death(cfg, collector, progress, plan.run_dir):
                next(it)
    finally:
        collector.shutdown()
    assert not ray.is_initialized()  # the local Ray went with the collector


@pytest.fixture
def two_node_cluster(monkeypatch):
    """Two Ray nodes of 1 CPU each on 127.0.0.1 (Ray's own multi-node-on-one-machine harness), listening on
    loopback only.  The README's `ray start --head` / `ray start --address=` make the same cluster on real
    machines; `ray start` itself refuses a second node under the loopback switch."""
    from ray._private import ray_constants
    from ray.cluster_utils import Cluster

    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    monkeypatch.setattr(ray_constants, "ENABLE_RAY_CLUSTER", False)  # this process's copy, read at import
    store = 100 * 1024**2
    cluster = Cluster(
        initialize_head=True, head_node_args={"num_cpus": 1, "object_store_memory": store, "include_dashboard": False}
    )
    try:
        cluster.add_node(num_cpus=1, object_store_memory=store)
        cluster.wait_for_nodes()
        monkeypatch.setenv("RAY_ADDRESS", cluster.address)  # what address=auto joins (`ray start` records it too)
        yield cluster.address
    finally:
        cluster.shutdown()


@pytest.mark.slow
@needs_ray
@pytest.mark.timeout(180)
def test_a_tiny_run_trains_on_a_two_node_ray_cluster_joined_with_address_auto(tiny_cfg, two_node_cluster):
    # first-ready batches here (collector.sync=false); the stacked ones are tested above
    plan = plan_run(tiny_cfg(*PPO, "collector=ray", "collector.ray.address=auto", "collector.sync=false"))
    final = run_training(plan)
    rows = rows_of(plan.run_dir)
    assert [int(float(r["iteration"])) for r in rows] == [1, 2, 3, 4] and float(rows[-1]["frames"]) == 1024
    assert np.isfinite(final["eval/return"])
    # the 2 workers of 1 CPU each needed both 1-CPU nodes; the cluster outlives the run (only the driver left)
    import ray

    ray.init(address="auto", log_to_driver=False)
    try:
        nodes = [n for n in ray.nodes() if n["Alive"]]
        assert len(nodes) == 2 and {n["NodeManagerAddress"] for n in nodes} == {"127.0.0.1"}
    finally:
        ray.shutdown()


@pytest.mark.slow
def test_multisync_with_the_same_seed_and_layout_reproduces_itself(tiny_cfg, tmp_path):
    """Each worker seeds torch from (run seed, worker index), so its policy samples the same actions."""
    import csv

    runs = []
    for i in range(2):
        cfg = tiny_cfg(
            *PPO,
            "collector=multisync",
            "total_frames=1536",
            "eval.interval=3",
            "eval.episodes=4",
            "+eval.env.game_seconds=5",
            f"run_dir={tmp_path / str(i)}",
        )
        run_training(plan_run(cfg))
        with open(tmp_path / str(i) / "metrics.csv") as f:
            runs.append(
                [{k: v for k, v in r.items() if not k.startswith(("perf/", "time/"))} for r in csv.DictReader(f)]
            )
    assert runs[0] == runs[1] and len(runs[0]) >= 4
