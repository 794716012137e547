"""The command-line catalogue of bad inputs, run through the real entry points (launch/train.py,
launch/evaluate.py, launch/ship.py, launch/export.py) in this process: every case exits with code 2 and one line
``error: <key the user typed>=... is not allowed: ...``, prints no traceback, starts no work (the
training loop, the evaluation and the export's scoring are replaced by functions that fail the
test), and creates or changes nothing on disk (the working folder, the shared run and pretrained/
are compared file by file before and after)."""

from __future__ import annotations

import runpy
import shutil
import sys
from pathlib import Path

import pytest

from torchrl_nav.run_lock import RunLock

from conftest import TINY, make_cfg

ROOT = Path(__file__).resolve().parents[1]

SN = ["env=social_nav"]
TF = ["env=target_follow", "algo=ddpg"]
MZ = ["env=maze", "algo=imitation"]


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    """A finished tiny PPO run on drone2d, and damaged copies of it (one per kind of damage)."""
    from torchrl_nav.config import plan_run
    from torchrl_nav.train import run_training

    base = tmp_path_factory.mktemp("shared")
    run = base / "run"
    run_training(
        plan_run(
            make_cfg(
                [
                    *TINY,
                    f"run_dir={run}",
                    "algo.frames_per_batch=1024",
                    "total_frames=2048",
                    "algo.minibatch_size=512",
                    "algo.epochs=1",
                    "eval.interval=1000",
                ]
            )
        )
    )
    newest = sorted((run / "checkpoints").glob("checkpoint-*"))[-1]
    tensor = next(newest.rglob("*.memmap"))
    damage = {
        "truncated": lambda d: d.write_bytes(d.read_bytes()[: d.stat().st_size // 2]),
        "flipped": lambda d: d.write_bytes(bytes([d.read_bytes()[0] ^ 0xFF]) + d.read_bytes()[1:]),
        "missing": lambda d: d.unlink(),
    }
    paths = {"run": run, "checkpoint": newest}
    for kind, spoil in damage.items():
        copy = base / kind
        shutil.copytree(run, copy)
        spoil(copy / tensor.relative_to(run))
        paths[kind] = copy
    manifest = base / "bad_manifest"
    shutil.copytree(run, manifest)
    m = manifest / newest.relative_to(run) / "manifest.json"
    m.write_text(m.read_text()[:40])
    paths["bad_manifest"] = manifest
    live = base / "live"
    shutil.copytree(run, live)
    paths["live"] = live
    empty = base / "no_checkpoints"
    empty.mkdir()
    (empty / "config.yaml").write_text("seed: 0\n")
    paths["no_checkpoints"] = empty
    # links and parts of the wrong kind: a resume must never write through them (into another run)
    for kind in ("checkpoints_file", "checkpoints_link", "metrics_link", "checkpoint_link"):
        copy = base / kind
        shutil.copytree(run, copy)
        paths[kind] = copy
    shutil.rmtree(paths["checkpoints_file"] / "checkpoints")
    (paths["checkpoints_file"] / "checkpoints").write_text("not a folder\n")
    shutil.rmtree(paths["checkpoints_link"] / "checkpoints")
    (paths["checkpoints_link"] / "checkpoints").symlink_to(run / "checkpoints")
    (paths["metrics_link"] / "metrics.csv").unlink()
    (paths["metrics_link"] / "metrics.csv").symlink_to(run / "metrics.csv")
    linked = paths["checkpoint_link"] / newest.relative_to(run)
    shutil.rmtree(linked)
    linked.symlink_to(newest)
    edited = base / "edited"
    shutil.copytree(run, edited)
    with open(edited / "config.yaml", "a") as f:
        f.write("# the learning rate was 3e-4 here\n")
    paths["edited"] = edited
    (base / "run_link").symlink_to(run)
    paths["run_link"] = base / "run_link"
    (base / "out_link.rrd").symlink_to(run / "metrics.csv")
    paths["out_link"] = base / "out_link.rrd"
    return paths


def _files(tmp_path: Path) -> dict[str, Path]:
    """Bad user files: binary, out-of-room layouts, a far CSV path, a big text maze."""
    f = {}
    f["binary"] = tmp_path / "blob.bin"
    f["binary"].write_bytes(bytes(range(256)) * 8)
    room = "room: [4.0, 4.0]\nstart: [0.0, 0.0, 0.0]\ngoal: [1.5, 0.0]\n"
    f["outside"] = tmp_path / "outside.yaml"
    f["outside"].write_text(room + "obstacles:\n  - {shape: cylinder, radius: 0.25, pos: [3.0, 0.0]}\n")
    f["route"] = tmp_path / "route.yaml"
    f["route"].write_text(room + "people:\n  - {route: [[-1.0, 1.0], [5.0, 1.0]], speed: 0.8}\n")
    f["blocked"] = tmp_path / "blocked.yaml"
    f["blocked"].write_text(room + "obstacles:\n  - {shape: box, size: [0.3, 0.3], pos: [0.1, 0.0]}\n")
    f["far"] = tmp_path / "far.csv"
    f["far"].write_text("t,x,y\n0,0,0\n1,1e300,0\n")
    rows = ["#" * 21] + ["#S" + " " * 18 + "#"] + ["#" + " " * 19 + "#"] * 11 + ["#" * 20 + "E", "#" * 21]
    f["big_maze"] = tmp_path / "big.txt"
    f["big_maze"].write_text("\n".join(rows) + "\n")
    f["a_file"] = tmp_path / "a_file"
    f["a_file"].write_text("not a folder\n")
    f["a_dir"] = tmp_path / "a_dir"
    f["a_dir"].mkdir()
    return f


# (entry, arguments, fragment of the one error line); {name} is a _files path or a shared run
TRAIN = [
    # the run's own keys
    ["seed=-1"],
    ["seed=1.5"],
    ["seed=null"],
    ["seed=abc"],
    ["seed=5000000000"],
    ["torch_threads=0"],
    ["progress=maybe"],
    ["total_frames=-5"],
    ["total_frames=1e3"],
    ["+foo=1"],
    ["run_dir={a_file}"],
    ["init_from=/nonexistent/run"],
    # checkpoint, eval, early_stop, logger
    ["checkpoint.interval=0"],
    ["checkpoint.keep_last=0"],
    ["checkpoint.fallback=maybe"],
    ["checkpoint.keep_best=2"],
    ["+checkpoint.every=3"],
    ["eval.interval=0"],
    ["eval.episodes=0"],
    ["eval.seed=-1"],
    ["eval.record_envs=-1"],
    ["eval.env={num_envs: 3}"],
    ["eval.env={bogus: 1}"],
    ["early_stop.enabled=maybe"],
    ["early_stop.metric=reward"],
    ["early_stop.episodes=0"],
    ["early_stop.threshold=high"],
    ["logger.backends=csv"],
    ["logger.backends=[tensorboard]"],
    ["+logger.dir=x"],
    # collector
    ["collector.num_workers=0"],
    ["collector.name=ray"],
    ["collector=ray", "collector.ray.num_cpus=0"],
    ["collector=ray", "collector.ray.memory_mb=0"],
    ["collector=ray", "collector.ray.object_store_mb=50"],
    ["collector=ray", "collector.sync=maybe"],
    ["collector=multisync", "collector.num_workers=-2"],
    ["collector=multisync", "collector.worker_env=[{}]"],
    ["env=social_nav", "collector=multisync", "collector.worker_env=[{layout_file: nope.yaml}, {}]"],
    ["algo.frames_per_batch=1000"],
    # algorithms
    ["algo.gamma=1.5"],
    ["algo.epochs=0"],
    ["algo.clip_epsilon=-0.2"],
    ["algo.grad_clip=-1"],
    ["algo.minibatch_size=0"],
    ["algo.activation=sigmoidd"],
    ["algo.hidden=[64,0]"],
    ["algo.hidden=64"],
    ["algo.lr=0"],
    ["algo.gae_lambda=2"],
    ["algo.entropy_coeff=-1"],
    ["algo.distribution=beta"],
    ["algo.conv=[[16,8]]"],
    ["algo.shared_trunk=maybe"],
    ["+algo.lrr=0.1"],
    ["+algo.unknown=1"],
    ["algo=sac", "algo.batch_size=0"],
    ["algo=sac", "algo.tau=0"],
    ["algo=sac", "algo.utd_ratio=0"],
    ["algo=sac", "algo.n_step=0"],
    ["algo=sac", "algo.alpha_init=-1"],
    ["algo=sac", "algo.buffer_size=0"],
    ["algo=sac", "algo.warmup_frames=-1"],
    ["algo=sac", "+algo.epochs=4"],
    ["algo=dqn", "algo.eps_start=2"],
    ["algo=dqn", "algo.loss_function=huber"],
    ["algo=dqn", "algo.dueling=maybe"],
    ["algo=ddpg", "algo.ou_sigma=-1"],
    ["algo=ddpg", "algo.model=big"],
    [*MZ, "algo.beta_decay=2"],
    ["env=moon"],
    ["algo=a3c"],
    # env core and drone2d
    ["env.num_envs=0"],
    ["env.nthread=-1"],
    ["env.action_mode=sideways"],
    ["env.mjcf=nowhere.xml"],
    ["env.mjcf={binary}"],
    ["env.differential=-1"],
    ["env.episode_seconds=-5"],
    ["env.frame_skip=0"],
    ["env.mode=arcade"],
    ["env.discrete_set=grid9"],
    ["env.reward={alive: 1, bogus: 2}"],
    ["+env.episod_seconds=5"],
    ["env.gravity=0"],
    # social_nav
    [*SN, "env.num_people=9"],
    [*SN, "env.num_people=2.5"],
    [*SN, "env.room=[1]"],
    [*SN, "env.lidar.beams=0"],
    [*SN, "env.lidar.policy_beams=7"],
    [*SN, "env.people_speed=[0.9,0.2]"],
    [*SN, "env.layout_file={binary}"],
    [*SN, "env.layout_file={outside}"],
    [*SN, "env.layout_file={route}"],
    [*SN, "env.layout_file={blocked}"],
    [*SN, "env.ctrl_dt=0"],
    [*SN, "+env.crowd.radius=-1"],
    [*SN, "env.safety_stop.penalty=1"],
    ["+seed=3"],
    ["algo.dueling=true"],
    [*SN, "+env.lidar.bems=3"],
    # target_follow, maze, kuka_grasp
    [*TF, "env.robot=tank"],
    [*TF, "env.pattern=csv", "env.path_file={binary}"],
    [*TF, "env.pattern=csv", "env.path_file={far}"],
    [*TF, "env.target_speed=0"],
    [*TF, "env.pattern=evasive", "env.obstacles=2"],  # an evasive path is not known ahead: nowhere to place them
    [*TF, "env.obstacles=-1"],
    [*TF, "env.lidar={beams: 90}"],  # a LiDAR only beside observation=egocentric_lidar
    [*TF, "env.observation=egocentric_lidar", "env.lidar={policy_beams: 7}"],  # 7 does not divide 360 beams
    [*TF, "env.success_radius=-1"],
    [*MZ, "env.cells=[1,5]"],
    [*MZ, "env.loops=2"],
    [*MZ, "env.maze_set=dev"],
    ["env=kuka_grasp", "algo=dqn", "env.image_size=4"],
    ["env=kuka_grasp", "algo=dqn", "env.object_split=val"],
    # continuing, fine-tuning
    ["resume={run}", "env=social_nav"],
    ["resume={run}", "algo=sac"],
    ["resume={run}", "algo.lr=0.1"],
    ["resume={run}", "seed=3"],
    ["resume={run}", "env.num_envs=64"],
    ["resume={run}", "total_frames=0"],
    ["resume={run}", "total_frames=1024"],  # below the 2048 frames it has trained
    ["resume={run}", "eval.episodes=0"],
    ["resume={live}"],
    ["resume={truncated}"],
    ["resume={flipped}"],
    ["resume={missing}"],
    ["resume={bad_manifest}"],
    ["resume={no_checkpoints}"],
    ["~algo"],
    ["algo=null"],
    ["experiment=null"],
    ["hydra.run.dir={a_dir}/elsewhere"],
    ["resume={checkpoints_file}"],
    ["resume={checkpoints_link}"],
    ["resume={metrics_link}"],
    ["resume={checkpoint_link}"],
    ["resume={run_link}"],
    ["resume={edited}"],  # config.yaml edited by hand after the run started
    ["run_dir={run_link}"],
    ["run_dir={run}"],
    ["algo=sac", "init_from={run}"],
    ["init_from={truncated}"],
    ["env=social_nav", "init_from={run}"],
    # sweeps: every job is checked before the first starts
    ["-m", "seed=0,-1"],
    ["-m", "algo.gamma=0.9,1.5"],
]
EVALUATE = [
    ["run={run}", "seed=-1"],
    ["run={run}", "episodes=0"],
    ["run={run}", "out={a_dir}"],
    ["run={run}", "out=x.txt"],
    ["run={run}", "out={out_link}"],  # a link: writing it would overwrite another run's metrics.csv
    ["run={run}", "policy=random"],  # two policies: never silently the one or the other
    ["checkpoint={binary}"],  # a file, not a checkpoint folder: named as the key typed
    ["run={run}", "out={binary}/eval.rrd"],  # under a file: refused before the evaluation
    ["env=drone2d", "policy=pid", "env_overrides={game_seconds: 10}"],
    [
        "env=drone2d",
        "tournament=drone2d",
        "tournament.policies=[]",
    ],  # a link: writing it would overwrite another run's metrics.csv
    ["run={run}", "record_envs=-1"],
    ["run={run}", "env=social_nav"],
    ["run={run}", "env.num_envs=5"],
    ["run={run}", "env.bogus=1"],
    ["run={run}", "env.differential=-1"],
    ["run={truncated}"],
    ["run={flipped}"],
    ["run={missing}"],
    ["run=/nonexistent"],
    ["policy=telepathy"],
    ["tournament=drone2d", "tournament.episodes=0"],
    ["tournament=drone2d", "tournament.policies=[pid,nowhere/run]"],
    ["+bogus=1"],
    ["checkpoint={truncated}/checkpoints/checkpoint-000000000002"],
    ["run={run}", "env_overrides={bogus: 1}"],
    ["policy=pid", "env.differential=-1"],
    ["env=social_nav", "policy=orca", "suite=nowhere"],
    ["policy=pid", "suite=social_nav"],  # drone2d's policy on social_nav's scenarios
    ["env=social_nav", "tournament=drone2d", "suite=maze"],
]
SHIP = [
    ["{run}", "x", "--episodes", "0"],
    ["{run}", "x", "--seed", "-1"],
    ["{truncated}", "x"],
    ["{run}", "../escape"],
    ["/nonexistent", "x"],
    ["{run}", "x", "--checkpoint", "{flipped}/checkpoints/checkpoint-000000000002"],
]
EXPORT = [  # {a_dir}/out would be written; {binary} is a file, {run} a folder that is not an export
    ["{run}", "--out", "{a_dir}/out", "--format", "tflite"],
    ["{run}", "--out", "{a_dir}/out", "--episodes", "0"],
    ["{run}", "--out", "{a_dir}/out", "--seed", "-1"],
    ["{run}", "--out", "{binary}"],
    ["{run}", "--out", "{run}"],
    ["{run}", "--out", "/proc/torchrl_nav_export"],  # unwritable: refused before the 100-episode evaluation
    ["{run}", "--out", "{out_link}"],
    ["{run}", "--out", "{a_dir}/out", "--episodes", "1e3"],  # argparse's refusal, one line too
    ["{truncated}", "--out", "{a_dir}/out"],
    ["/nonexistent", "--out", "{a_dir}/out"],
    ["{run}", "--out", "{a_dir}/out", "--checkpoint", "{flipped}/checkpoints/checkpoint-000000000002"],
]
# the key a message must start with, where it is not the key of the case's last key=value
KEY = {
    "~algo": "~algo",
    "env_overrides={bogus: 1}": "env.bogus",
    "+seed=3": "+seed",
    "{truncated} x": "run",
    "{run} ../escape": "name",
    "/nonexistent x": "run",
    "{run} x --episodes 0": "--episodes",
    "{run} x --seed -1": "--seed",
    "{run} x --checkpoint {flipped}/checkpoints/checkpoint-000000000002": "checkpoint",
    "--format tflite": "--format",
    "--out {a_dir}/out --episodes 0": "--episodes",
    "--out {a_dir}/out --seed -1": "--seed",
    "--out {binary}": "--out",
    "--out /proc/torchrl_nav_export": "--out",
    "--out {out_link}": "--out",
    "--episodes 1e3": "--episodes",
    "--out {run}": "--out",
    "{truncated} --out {a_dir}/out": "run",
    "/nonexistent --out {a_dir}/out": "run",
    "--out {a_dir}/out --checkpoint {flipped}/checkpoints/checkpoint-000000000002": "--checkpoint",
}


def _expected_key(args: list[str]) -> str:
    """The key the one error line must start with: the key of the last key=value the user typed."""
    joined = " ".join(args)
    for case, key in KEY.items():
        if joined == case or joined.endswith(case):
            return key
    return [a for a in args if "=" in a][-1].split("=")[0].lstrip("+")


def _tree(*roots: Path) -> dict:
    """Every file under ``roots`` with its size and modification time (nanoseconds)."""
    out = {}
    for root in roots:
        for p in sorted(root.rglob("*")):
            st = p.stat()
            out[str(p)] = (p.is_dir(), st.st_size if p.is_file() else 0, st.st_mtime_ns if p.is_file() else 0)
    return out


def _no_work(*_, **__):
    raise AssertionError("work started before the bad input was refused")


SCRIPTS = {
    "train": "launch/train.py",
    "evaluate": "launch/evaluate.py",
    "ship": "launch/ship.py",
    "export": "launch/export.py",
}
CASES = [("train", a) for a in TRAIN] + [("evaluate", a) for a in EVALUATE]
CASES += [("ship", a) for a in SHIP] + [("export", a) for a in EXPORT]


# the fast tier checks every fourth case of the catalogue and each entry point's first; the slow tier all
FIRSTS = {next(i for i, (e, _) in enumerate(CASES) if e == entry) for entry in SCRIPTS}
SAMPLED = [
    pytest.param(e, a, marks=() if i % 4 == 0 or i in FIRSTS else pytest.mark.slow) for i, (e, a) in enumerate(CASES)
]


@pytest.mark.parametrize("entry, args", SAMPLED, ids=[f"{e}:{' '.join(a)}" for e, a in CASES])
def test_bad_input_is_one_line_exit_2_no_work_nothing_on_disk(entry, args, shared, tmp_path, monkeypatch, capsys):
    import torchrl_nav.evaluation.export
    import torchrl_nav.evaluation.scoring
    import torchrl_nav.evaluation.ship
    import torchrl_nav.evaluation.tournament
    import torchrl_nav.train

    files = {**_files(tmp_path), **shared}
    key = None if args[0] == "-m" else _expected_key(args)
    for name, path in files.items():
        args = [a.replace("{" + name + "}", str(path)) for a in args]
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    for module, name in (
        (torchrl_nav.train, "run_training"),
        (torchrl_nav.evaluation.scoring, "evaluate"),
        (torchrl_nav.evaluation.ship, "evaluate"),
        (torchrl_nav.evaluation.export, "evaluate"),
        (torchrl_nav.evaluation.tournament, "evaluate"),
    ):
        monkeypatch.setattr(module, name, _no_work)
    monkeypatch.setattr(sys, "argv", [str(ROOT / SCRIPTS[entry]), *args])
    lock = (
        RunLock(shared["live"], "run_dir").acquire()
        if "{live}" in " ".join(args) or str(shared["live"]) in " ".join(args)
        else None
    )
    before = _tree(tmp_path, shared["run"].parent, ROOT / "pretrained")
    try:
        with pytest.raises(SystemExit) as stop:
            runpy.run_path(str(ROOT / SCRIPTS[entry]), run_name="__main__")
    finally:
        if lock is not None:
            lock.release()
    err = capsys.readouterr().err
    assert stop.value.code == 2, err[-1500:]
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, err[-1500:]
    assert errors[0].startswith(f"error: {key}") if key else "(sweep job 1:" in errors[0], errors[0]
    assert "is not allowed: " in errors[0]
    assert _tree(tmp_path, shared["run"].parent, ROOT / "pretrained") == before  # nothing created or changed
