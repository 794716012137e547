"""The training loop shared by every task and algorithm.

Hydra config -> checked plan -> batched env(s) -> TorchRL collector -> agent
update -> metrics.csv / loggers / checkpoints, with evaluation every K
iterations.  Builders live in their own modules; this file wires them.
"""

from __future__ import annotations

import contextlib
import json
import random
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential
from torchrl._utils import logger as torchrl_logger
from torchrl.checkpoint import GlobalRNGState, RunCheckpointer, StopOnSignal
from tqdm import tqdm

from torchrl_nav.algos import make_agent
from torchrl_nav.checkpoints import (
    VerifiedCheckpoint,
    clean_staging,
    quarantine,
    resolve_verified,
    resume_checkpoint,
    rotated,
)
from torchrl_nav.collectors import (
    close_collector,
    make_collector,
    push_weights,
    stop_on_worker_death,
)
from torchrl_nav.config import RunPlan, curriculum_of, eval_env_config
from torchrl_nav.curriculum import StageBroadcast
from torchrl_nav.early_stop import EarlyStop
from torchrl_nav.envs.builder import make_env
from torchrl_nav.errors import ConfigError
from torchrl_nav.evaluation.best_policy import BestPolicy
from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
from torchrl_nav.kernels import configure_torch, kernel_record
from torchrl_nav.logging.curves import plot_learning_curve
from torchrl_nav.logging.loggers import make_loggers
from torchrl_nav.logging.metrics import MetricsTable
from torchrl_nav.logging.rerun import SceneRecorder
from torchrl_nav.numerics import NumericalFault, require_finite
from torchrl_nav.provenance import write_run_info
from torchrl_nav.run_lock import RunLock


class RunProgress:
    """Iterations and frames done; a checkpoint component."""

    def __init__(self):
        self.iteration = 0
        self.frames = 0
        self.sim_resets = 0

    def state_dict(self) -> dict:
        return {"iteration": self.iteration, "frames": self.frames, "sim_resets": self.sim_resets}

    def load_state_dict(self, state: dict) -> None:
        self.iteration, self.frames = int(state["iteration"]), int(state["frames"])
        self.sim_resets = int(state.get("sim_resets", 0))


class CollectorCarrier:
    """The sync collector's carried TensorDict (each env's observation and flags between two batches)
    as a checkpoint component: with the env's runtime state it lets a resumed run continue every
    episode in flight. TorchRL's Collector keeps it in ``_carrier`` and offers no accessor; its own
    state_dict holds frame counters only."""

    def __init__(self):
        self.collector = None
        self.saved: dict | None = None

    def state_dict(self) -> dict:
        carrier = getattr(self.collector, "_carrier", None)
        return {"carrier": carrier.to_dict() if carrier is not None else {}}

    def load_state_dict(self, state: dict) -> None:
        self.saved = state.get("carrier") or None

    def attach(self, collector) -> None:
        """Use ``collector`` from now on; a loaded carrier replaces the one its first reset made."""
        self.collector = collector
        if self.saved is not None:
            fresh = collector._carrier
            collector._carrier = TensorDict(self.saved, batch_size=fresh.batch_size, device=fresh.device)
            self.saved = None


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def batch_metrics(batch) -> dict[str, float]:
    """Episode statistics and reward terms read from the env's info keys of one batch."""
    nxt = batch["next"]
    done = nxt["done"].squeeze(-1)
    info = nxt["info"]
    out: dict[str, float] = {}
    if done.any():
        out["train/return"] = float(info["episode_return"][done].float().mean())
        out["train/episode_length"] = float(info["episode_length"][done].float().mean())
        out["train/episodes"] = float(done.sum())
        for key in ("score", "success"):
            if key in info.keys():
                out[f"train/{key}"] = float(info[key][done].float().mean())
    if "reward" in info.keys():
        for term, value in info["reward"].items():
            out[f"reward/{term}"] = float(value.float().mean())
    return out


def learn_from(batch, agent, progress: RunProgress) -> dict[str, float]:
    """Update the agent on one batch, then count it; return the iteration's metrics row.
    (Counted last, so a fault anywhere in the iteration leaves the progress of the last one.)"""
    for key in (("next", "observation"), ("next", "reward")):  # before anything learns from it
        require_finite(f"the collected {'/'.join(key[1:])}", batch[key])
    losses = agent.update(batch)
    progress.iteration += 1
    progress.frames += batch.numel()
    progress.sim_resets += int(batch["next", "info", "sim_reset"].sum())
    row: dict[str, float] = {
        "iteration": progress.iteration,
        "frames": progress.frames,
        "perf/sim_resets": progress.sim_resets,
    }
    row.update(batch_metrics(batch))
    row.update({f"loss/{k}": v for k, v in losses.items()})
    return row


def log_row(loggers, row: dict[str, float]) -> None:
    for logger in loggers:
        for k, v in row.items():
            if k not in ("iteration", "frames"):
                logger.log_scalar(k, v, step=row["frames"])


class Interrupted(Exception):
    """SIGTERM or SIGINT stopped the run after saving a checkpoint; the exit code says which."""

    def __init__(self, signal_name: str, iteration: int, run_dir: Path):
        self.exit_code = 128 + int(getattr(signal, signal_name))
        super().__init__(
            f"{signal_name} stopped the run at iteration {iteration}, its checkpoint saved; "
            f"resume={run_dir} continues it"
        )


def run_training(plan: RunPlan) -> dict[str, float]:
    """Train; return the final evaluation's scalars. The run folder's lock is held throughout; a fresh
    run that fails before its first iteration leaves no folder behind."""
    fresh = not plan.resume and not plan.run_dir.exists()
    lock = RunLock(plan.run_dir, "resume" if plan.resume else "run_dir").acquire()
    try:
        with StopOnSignal() as stop:
            return _train(plan, stop, fresh)
    finally:
        lock.release()


def _train(plan: RunPlan, stop: StopOnSignal, fresh: bool) -> dict[str, float]:
    cfg = plan.cfg
    run_dir = plan.run_dir
    ckpt_dir = run_dir / "checkpoints"
    for name in clean_staging(ckpt_dir):
        torchrl_logger.warning("removed %s, left by a save that was killed", name)
    resume_from = None
    if plan.resume:
        resume_from, damaged = resume_checkpoint(run_dir, bool(cfg.checkpoint.fallback))
        for path in damaged:
            torchrl_logger.warning("checkpoint %s is damaged; moved to %s", path.name, quarantine(path))
    try:
        parts = _build(plan, resume_from)
    except BaseException:
        if fresh:  # nothing was trained: leave no folder behind
            shutil.rmtree(run_dir, ignore_errors=True)
        raise
    agent, main_env, eval_env, progress, checkpointer, metrics, curriculum, carrier = parts
    loggers = make_loggers(cfg, run_dir)
    frames_left = cfg.total_frames - progress.frames
    bar = tqdm(
        total=cfg.total_frames,
        initial=progress.frames,
        unit="f",
        dynamic_ncols=True,
        disable=not cfg.progress,
        desc=f"{cfg.env.name}/{cfg.algo.name}",
    )
    last_eval: dict[str, float] = {}
    policy, broadcast = agent.policy, None
    if curriculum is not None:
        # the stage rides with the policy (and its weight sync) to every env copy
        broadcast = StageBroadcast(curriculum.stage)
        policy = TensorDictSequential(agent.policy, broadcast)
        main_env.transform.apply(curriculum.stage)  # a resumed run draws its first episodes in its stage
    early_stop = checkpointer.checkpoint.components.get("early_stop")
    best = BestPolicy(ckpt_dir, eval_env.task.headline_metric) if cfg.checkpoint.keep_best else None
    if frames_left > 0 and not stop.requested:
        collector = make_collector(cfg, plan, policy, frames_left, main_env, curriculum)
        if carrier is not None:
            carrier.attach(collector)
            saved = set(VerifiedCheckpoint.manifest(resume_from)["components"]) if resume_from is not None else set()
            if "carrier" in saved:  # the collector's first reset began new episodes: put back the saved ones
                checkpointer.checkpoint.load(resume_from, components={"env", "carrier"})
                carrier.attach(collector)
                checkpointer.checkpoint.load(resume_from, components={"rng"})
        t_last = t_start = time.perf_counter()
        elapsed_before = metrics.rows[-1].get("time/elapsed_s", 0.0) if metrics.rows else 0.0
        with (
            stop_on_numerical_fault(collector, progress, run_dir),
            stop_on_worker_death(cfg, collector, progress, run_dir),
        ):
            for batch in collector:
                row = learn_from(batch, agent, progress)
                if curriculum is not None and broadcast is not None:
                    if curriculum.observe(batch, progress.frames):
                        broadcast.set(curriculum.stage)
                        write_curriculum_log(run_dir, curriculum)
                    row["curriculum/stage"] = curriculum.stage
                push_weights(cfg, collector)
                now = time.perf_counter()
                row["perf/fps"] = batch.numel() / max(now - t_last, 1e-9)
                row["time/elapsed_s"] = elapsed_before + now - t_start  # wall clock of training, resumes included
                t_last = now
                if progress.iteration % cfg.eval.interval == 0:
                    last_eval = evaluate(agent.eval_policy, eval_env).scalars()
                    row.update(last_eval)
                    if best is not None:
                        best.offer(last_eval, agent.loss, progress.iteration, progress.frames)
                    t_last = time.perf_counter()  # evaluation time is not training throughput
                metrics.append(row)
                log_row(loggers, row)
                bar.update(batch.numel())
                bar.set_postfix(_postfix(row, last_eval, eval_env.task.headline_metric), refresh=False)
                # the early-stop window takes this batch before the save, so that every checkpoint holds it
                stopping_early = early_stop is not None and early_stop.observe(batch)
                # a signal saves now, while the collector still carries its episodes (after the loop it has
                # shut down): the same checkpoint an interval would have written at this iteration
                checkpointer.save(progress.iteration, force=stop.requested)
                if stop.requested:
                    break
                if stopping_early:
                    torchrl_logger.info(
                        "early stop: %s over the last %d episodes reached %g at %d frames",
                        cfg.early_stop.metric,
                        cfg.early_stop.episodes,
                        cfg.early_stop.threshold,
                        progress.frames,
                    )
                    break
        close_collector(cfg, collector)
    bar.close()
    checkpointer.save(progress.iteration, force=True)
    if stop.requested:  # a scheduler's preemption: saved, not finished (no final evaluation)
        raise Interrupted(stop.signal_name, progress.iteration, run_dir)

    final = final_evaluation(cfg, agent, eval_env, run_dir, progress)
    metrics.update_last(final)
    plot_learning_curve(
        metrics,
        run_dir / "learning_curve.png",
        eval_env.task.headline_metric,
        title=f"{cfg.env.name} / {cfg.algo.name} / seed {cfg.seed}",
    )
    return final


def _build(plan: RunPlan, resume_from: Path | None):
    """Everything the loop needs, restored from ``resume_from`` when resuming."""
    cfg, run_dir = plan.cfg, plan.run_dir
    (run_dir / "rollouts").mkdir(exist_ok=True)
    if not plan.resume:
        OmegaConf.save(cfg, run_dir / "config.yaml", resolve=True)
    torch.set_num_threads(cfg.torch_threads)
    configure_torch()
    write_run_info(run_dir, cfg.seed, plan.resume, kernels=kernel_record())
    seed_everything(cfg.seed)

    curriculum = curriculum_of(cfg)
    main_env = make_env(
        cfg.env,
        cfg.env.num_envs,
        cfg.seed,
        action_mode=plan.action_mode,
        curriculum=(curriculum.stages, 0) if curriculum else None,
    )
    main_env.set_seed(cfg.seed)
    agent = make_agent(cfg.algo, main_env)
    if cfg.get("init_from"):
        load_agent_weights(agent, cfg.init_from)
    progress = RunProgress()
    components = {
        "config": OmegaConf.to_container(cfg, resolve=True),
        "progress": progress,
        "rng": GlobalRNGState(),
        **agent.components(),
    }
    carrier = None
    if cfg.collector.name == "sync":  # the env's streams, its runtime state and the collector's carrier
        components["env"] = base_env(main_env).task  # (worker processes own theirs: see README, Reliability)
        components["carrier"] = carrier = CollectorCarrier()
    early_stop = EarlyStop.from_config(cfg)
    if early_stop is not None:
        components["early_stop"] = early_stop
    if curriculum is not None:
        components["curriculum"] = curriculum
    checkpointer = RunCheckpointer(
        VerifiedCheckpoint(**components),
        directory=run_dir / "checkpoints",
        interval=cfg.checkpoint.interval,
        keep_last=cfg.checkpoint.keep_last,
        resume_path=resume_from,
        optional=("logger", "replay_buffer", "carrier", "early_stop"),
    )  # older checkpoints
    metrics = MetricsTable(run_dir / "metrics.csv")
    if resume_from is not None:
        checkpointer.restore()
        metrics.truncate(progress.iteration)
    elif plan.resume:  # stopped before its first checkpoint: start over in the same folder
        metrics.truncate(0)
        shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    # eval.env keys are the user's choice for evaluations: they win over the task's evaluation settings
    eval_env = make_eval_env(
        eval_env_config(cfg),
        cfg.eval.episodes,
        cfg.eval.seed,
        plan.action_mode,
        explicit=set(cfg.eval.get("env") or {}),
    )
    return agent, main_env, eval_env, progress, checkpointer, metrics, curriculum, carrier


@contextlib.contextmanager
def stop_on_numerical_fault(collector, progress: RunProgress, run_dir: Path):
    """A NaN or inf anywhere in collecting or learning ends the run with one sentence naming the
    tensor and the iteration; the checkpoints on disk stay the last good ones."""
    try:
        yield
    except NumericalFault as fault:
        collector.shutdown()
        saved = rotated(run_dir / "checkpoints")
        after = (
            f"its last good checkpoint is {saved[0].name} (resume={run_dir} continues from it)"
            if saved
            else "no checkpoint was saved before it, so there is nothing to resume; check the inputs the numbers "
            "came from"
        )
        raise NumericalFault(
            f"iteration {progress.iteration + 1}: {fault}; the run stopped without saving it, {after}"
        ) from None


def base_env(env):
    """The BatchedMujocoEnv under any transforms."""
    return getattr(env, "base_env", env)


def write_curriculum_log(run_dir: Path, curriculum) -> None:
    """curriculum.json: every stage switch with its frame count and wall-clock time."""
    tmp = run_dir / "curriculum.json.tmp"
    tmp.write_text(json.dumps({"stage": curriculum.stage, "switches": curriculum.switches}, indent=2))
    tmp.replace(run_dir / "curriculum.json")


def _postfix(row: dict, last_eval: dict, headline: str) -> dict:
    out: dict[str, str | int] = {"fps": f"{row.get('perf/fps', 0):.0f}"}
    if "train/return" in row:
        out["return"] = f"{row['train/return']:.1f}"
    if "curriculum/stage" in row:
        out["stage"] = int(row["curriculum/stage"])
    if "train/score" in row:
        out["score"] = f"{row['train/score']:.2f}"
    if f"eval/{headline}" in last_eval:
        out[headline] = f"{last_eval[f'eval/{headline}']:.1f}"
    return out


def final_evaluation(cfg, agent, eval_env, run_dir: Path, progress: RunProgress) -> dict[str, float]:
    """Evaluate the final policy and record the first few episodes as a Rerun scene (none: no file)."""
    if not cfg.eval.record_envs:
        return evaluate(agent.eval_policy, eval_env).scalars()
    path = run_dir / "rollouts" / f"eval_{progress.iteration:06d}.rrd"
    recorder = SceneRecorder(path, app_id=f"torchrl_nav_{cfg.env.name}", blueprint=eval_env.task.scene_blueprint())
    try:
        result = evaluate(agent.eval_policy, eval_env, recorder=recorder, record_rows=cfg.eval.record_envs)
    finally:
        recorder.close()
    return result.scalars()


def load_agent_weights(agent, path: str | Path) -> None:
    """Initialise an agent's networks from another run's checkpoint (fine-tuning)."""
    source = Path(path)
    path = source / "checkpoints" if (source / "checkpoints").is_dir() else source
    try:
        VerifiedCheckpoint(loss=agent.loss).load(resolve_verified(path, "init_from"), components={"loss"})
    except RuntimeError as err:  # torch's load_state_dict: other layer sizes, or other layers
        first = next((ln.strip() for ln in str(err).splitlines()[1:] if ln.strip()), str(err).splitlines()[0])
        raise ConfigError(
            "init_from", str(source), f"its networks do not fit this run's ({first[:160]}); give the same network keys"
        ) from None
