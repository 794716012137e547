"""TorchRL collectors for a run: one batched env in process, worker processes, or Ray actors.

    sync        Collector over the training process's batched env
    multisync   MultiSyncCollector: every batch stacks one rollout of each worker process
    multiasync  MultiAsyncCollector: every batch is the first-ready worker's rollout
    ray         TorchRL's Ray collector (Collector(backend="ray")): one Collector actor per worker,
                on a local Ray bound to 127.0.0.1 or on a cluster made with `ray start`

Every worker owns a batched env over its own range of global env ids (worker w: ids
[w * num_envs, (w + 1) * num_envs)), all from the run seed, so what a simulation draws does not
depend on the layout.  The curriculum stage rides with the policy's weights (StageBroadcast).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import signal
import threading
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig
from torchrl.collectors import Collector, MultiAsyncCollector, MultiSyncCollector
from torchrl.collectors.weight_update import RayWeightUpdater

from torchrl_nav.config import COLLECTORS, worker_env_configs
from torchrl_nav.envs.builder import env_maker
from torchrl_nav.errors import ConfigError
from torchrl_nav.kernels import worker_environment

LOOPBACK = "127.0.0.1"


class WorkerDied(RuntimeError):
    """A collector worker (process or Ray actor) died; the message is one sentence."""


def make_collector(cfg: DictConfig, plan, policy, frames_left: int, main_env, curriculum=None):
    """The run's collector, its workers holding the current policy weights."""
    name, fpb = cfg.collector.name, cfg.algo.frames_per_batch
    if name == "sync":
        collector = Collector(
            main_env, policy, frames_per_batch=fpb, total_frames=frames_left, auto_register_policy_transforms=True
        )
    elif name == "multisync":
        collector = MultiSyncCollector(
            worker_env_factories(cfg, plan, curriculum),
            policy,
            frames_per_batch=fpb,
            total_frames=frames_left,
            cat_results="stack",
            auto_register_policy_transforms=True,
        )
    elif name == "multiasync":
        # each worker collects a whole frames_per_batch; the batch has no worker dimension
        collector = MultiAsyncCollector(
            worker_env_factories(cfg, plan, curriculum),
            policy,
            frames_per_batch=fpb,
            total_frames=frames_left,
            auto_register_policy_transforms=True,
        )
    elif name == "ray":
        collector = make_ray_collector(cfg, plan, policy, frames_left, curriculum)
    else:  # plan_run refuses these first; kept for callers that skip it
        raise ConfigError("collector.name", name, f"choose one of {', '.join(COLLECTORS)}")
    collector.update_policy_weights_()
    return collector


def push_weights(cfg: DictConfig, collector) -> None:
    """After each update: hand the new weights to the workers.  The sync collector runs the trainer's
    own module; the Ray collector pushes them itself before each worker's next rollout."""
    if cfg.collector.name in ("multisync", "multiasync"):
        _raise_if_a_worker_died(collector)
        # a worker that dies during the push never acknowledges it and TorchRL's wait has no timeout:
        # a watchdog answers for it, then the dead worker is reported
        pushed = threading.Event()
        watchdog = threading.Thread(target=_answer_for_dead_workers, args=(collector, pushed), daemon=True)
        watchdog.start()
        try:
            collector.update_policy_weights_()
        finally:
            pushed.set()
        _raise_if_a_worker_died(collector)


def _raise_if_a_worker_died(collector) -> None:
    for i, proc in enumerate(collector.procs):
        if not proc.is_alive():
            raise _WorkerGone(_worker(i, proc.exitcode))


def _answer_for_dead_workers(collector, pushed: threading.Event) -> None:
    answered: set[int] = set()
    while not pushed.wait(0.2):
        for i, proc in enumerate(collector.procs):
            if i not in answered and not proc.is_alive():
                for scheme in (collector._weight_sync_schemes or {}).values():  # TorchRL's shared-memory scheme
                    queue = getattr(scheme, "_ack_queues", {}).get(i)
                    if queue is not None:
                        queue.put("updated")
                answered.add(i)


def close_collector(cfg: DictConfig, collector) -> None:
    """Stop the workers.  TorchRL's process collectors hand their workers' threads back to this process
    on shutdown; torch_threads is kept (2 threads on 2 busy cores made the final evaluation 5x slower)."""
    collector.shutdown()
    torch.set_num_threads(cfg.torch_threads)


def worker_env_factories(cfg: DictConfig, plan, curriculum=None) -> list:
    """One env factory per worker: its env (collector.worker_env), disjoint global env ids, the run seed, a
    share of the threads."""
    n, workers = cfg.env.num_envs, cfg.collector.num_workers
    if cfg.collector.name == "ray":  # the worker's node may not be this machine: use what Ray gives it
        nthread = max(1, cfg.env.nthread // workers) if cfg.env.nthread else max(1, int(cfg.collector.ray.num_cpus))
    else:
        nthread = max(1, (cfg.env.nthread or _cpus()) // workers)
    stages = (curriculum.stages, curriculum.stage) if curriculum is not None else None
    return [
        env_maker(
            env_cfg,
            n,
            cfg.seed,
            env_offset=w * n,
            action_mode=plan.action_mode,
            nthread=nthread,
            curriculum=stages,
            torch_seed=worker_torch_seed(cfg.seed, w),
        )
        for w, env_cfg in enumerate(worker_env_configs(cfg))
    ]


def worker_torch_seed(seed: int, worker: int) -> int:
    """Worker ``worker``'s torch seed: fixed by the run seed and the layout, distinct per worker."""
    return int(np.random.SeedSequence([seed, worker]).generate_state(1)[0])


def _cpus() -> int:
    return len(os.sched_getaffinity(0))


# ---- Ray ------------------------------------------------------------------------------------


def ray_init_config(ray_cfg) -> dict:
    """ray.init arguments: join ``address`` as it is, or start a local Ray that listens on loopback only."""
    if ray_cfg.get("address"):
        # workers on other machines do not inherit this process's variables: pass the kernel choice
        return {"address": ray_cfg.address, "log_to_driver": False, "runtime_env": {"env_vars": worker_environment()}}
    return {
        "address": "local",
        "_node_ip_address": LOOPBACK,
        "include_dashboard": False,
        "object_store_memory": int(ray_cfg.object_store_mb) * 1024**2,
        "log_to_driver": False,
    }


@contextlib.contextmanager
def _loopback_only(local: bool):
    """While a local Ray starts: without RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 its processes listen on every
    interface.  Ray reads that switch when it is imported (torchrl imports it before us), so the driver's copy
    is set too; both are put back afterwards, so a later join of a real cluster is unaffected."""
    if not local:
        yield
        return
    from ray._private import ray_constants

    saved_env = {k: os.environ.get(k) for k in ("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "RAY_USAGE_STATS_ENABLED")}
    saved_flag = ray_constants.ENABLE_RAY_CLUSTER
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no telemetry from a throwaway local Ray
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = saved_flag
        for key, value in saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def acquire_ray(ray_cfg, num_cpus: int):
    """A lease on this process's Ray runtime (TorchRL's own refcount, which its Ray collector shares): joins
    ``ray_cfg.address``, or starts a local Ray on loopback with ``num_cpus`` CPUs (the workers' ask, so none
    waits for a free one), unless one is already running.  ``release()`` stops a Ray it started."""
    from torchrl._comm.ray_runtime import _RayRuntimeLease

    init = ray_init_config(ray_cfg)
    local = init["address"] == "local"
    if local:
        init["num_cpus"] = num_cpus
    with _loopback_only(local):
        return _RayRuntimeLease.acquire(init)


def make_ray_collector(cfg: DictConfig, plan, policy, frames_left: int, curriculum=None):
    import ray

    rcfg, workers = cfg.collector.ray, cfg.collector.num_workers
    per_worker = {"num_cpus": float(rcfg.num_cpus), "memory": int(rcfg.memory_mb) * 1024**2}
    # held here only while checking the cluster: a Ray this call started stops again if the check fails
    lease = acquire_ray(rcfg, max(1, math.ceil(workers * float(rcfg.num_cpus))))
    init = ray_init_config(rcfg)
    try:
        _check_ray_resources(ray.available_resources(), workers, per_worker, rcfg.get("address"))
        return Collector(
            worker_env_factories(cfg, plan, curriculum),
            policy,
            backend="ray",
            sync=bool(cfg.collector.sync),
            frames_per_batch=cfg.algo.frames_per_batch,
            total_frames=frames_left,
            backend_options={
                "ray_init_config": init,
                "remote_configs": per_worker,
                # new weights reach a worker before each of its rollouts
                "update_after_each_batch": True,
                "weight_updater": ObjectStoreWeights(),
                "collector_kwargs": {"auto_register_policy_transforms": True},
            },
        )
    finally:
        lease.release()


class ObjectStoreWeights(RayWeightUpdater):
    """Policy weights (and the curriculum stage) to the Ray workers through Ray's object store.

    TorchRL's default for Ray, RayWeightSyncScheme, opens a torch.distributed TCPStore that listens on every
    network interface; this keeps a local Ray on loopback and a cluster on Ray's own channels, and costs a
    ray.put per update, nothing for networks of our size."""

    def __init__(self):
        super().__init__(policy_weights=None, remote_collectors=[])

    def register_collector(self, collector) -> None:
        super().register_collector(collector)
        self.policy_weights = collector.policy_weights  # views of the trainer's parameters and buffers
        self.remote_collectors = collector.remote_collectors
        self._batches_since_weight_update = [0] * len(self.remote_collectors)
        self.actor_ids = [a._actor_id.hex() for a in self.remote_collectors]  # names a dead worker after shutdown


def _check_ray_resources(free: dict, workers: int, per_worker: dict, address) -> None:
    """An actor that cannot be placed waits forever: refuse up front instead."""
    where = f"the Ray cluster at {address}" if address else "the local Ray"
    cpus = free.get("CPU", 0.0)
    if cpus < workers * per_worker["num_cpus"]:
        raise ConfigError(
            "collector.num_workers",
            workers,
            f"{where} has {cpus:g} free CPUs and each worker asks "
            f"for collector.ray.num_cpus={per_worker['num_cpus']:g}; add nodes or ask for fewer",
        )
    memory = free.get("memory", 0.0)
    if memory < workers * per_worker["memory"]:
        raise ConfigError(
            "collector.ray.memory_mb",
            per_worker["memory"] // 1024**2,
            f"{where} has {memory / 1024**2:.0f} MB of free memory for {workers} workers",
        )


# ---- a worker that dies -----------------------------------------------------------------------


class _WorkerGone(RuntimeError):
    """Raised where we find a dead worker ourselves; turned into WorkerDied with the run's context."""


def _worker(index: int, exitcode) -> str:
    code = int(exitcode) if exitcode is not None else None
    how = (
        f"killed by {signal.Signals(-code).name}"
        if code is not None and code < 0 and -code in signal.valid_signals()
        else f"exit code {code}"
    )
    return f"worker {index} ({how})"


def _dead_worker(collector) -> str | None:
    """The worker that died first, read from the collector's processes: the one not ended by the SIGTERM the
    liveness check sends the others."""
    dead = []
    for i, proc in enumerate(getattr(collector, "procs", None) or []):
        with contextlib.suppress(ValueError):  # a closed process has no exit code to read
            if proc.exitcode not in (None, 0):
                dead.append((i, proc.exitcode))
    first = next((d for d in dead if d[1] != -signal.SIGTERM), dead[0] if dead else None)
    return _worker(*first) if first else None


def _death_of(err: BaseException, collector) -> str | None:
    """What died, if ``err`` says a collector worker died (None otherwise)."""
    if isinstance(err, _WorkerGone):
        return str(err)
    text = str(err)
    found = re.search(r"process failed: worker (\d+) \(exit code (-?\d+)\)", text)  # torchrl's liveness check
    if isinstance(err, RuntimeError) and found:
        return _worker(int(found[1]), int(found[2]))
    if isinstance(err, (BrokenPipeError, ConnectionResetError, EOFError)):  # a pipe to a dead process
        return "a worker process"
    if isinstance(err, ValueError) and "Cannot close a process while it is still running" in text:
        # torchrl's liveness check terminates the other workers and closes each 0.1 s later; on a loaded
        # machine one is still exiting, and the close raises this instead of naming the dead worker
        return _dead_worker(collector)
    with contextlib.suppress(ImportError):
        from ray.exceptions import RayActorError, WorkerCrashedError

        if isinstance(err, (RayActorError, WorkerCrashedError)):  # not RayTaskError: an error the env raised
            actor = getattr(err, "actor_id", None)
            ids = getattr(getattr(collector, "weight_updater", None), "actor_ids", [])
            if actor is not None and actor in ids:
                return f"Ray worker {ids.index(actor)} (actor {actor[:8]})"
            return "a Ray worker"
    return None


@contextlib.contextmanager
def stop_on_worker_death(cfg: DictConfig, collector, progress, run_dir: Path):
    """A worker that dies ends the run with one sentence; the checkpoints on disk stay the last good ones."""
    try:
        yield
    except Exception as err:  # noqa: BLE001  (only worker deaths are turned into the sentence)
        what = _death_of(err, collector)
        if what is None:
            raise
        with contextlib.suppress(Exception):  # the other workers go too; a dead one cannot answer
            collector.shutdown()
        raise WorkerDied(
            f"{what} of the {cfg.collector.name} collector died during iteration "
            f"{progress.iteration + 1}; the run stopped, its last checkpoint is in "
            f"{run_dir / 'checkpoints'} (resume={run_dir} continues from it)"
        ) from None
