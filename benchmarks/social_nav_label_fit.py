"""How much of the privileged teacher's labels the student's observation explains (tasks/social_nav/expert.py).

DAgger's student and PPO with the teacher's behaviour-cloning term (algo.bc_coeff) both regress the
teacher's action on what the robot senses. This study measures how far that regression can go: the shipped
encounter policy drives each scenario's first ``--cases`` suite cases (stochastic actions, as in training)
to their first ending, the teacher labels every state with a person within 3 m, and an MLP ([256, 256],
tanh) is fitted to (observation, label) on the first 80% of the cases and scored on the other 20%.
R^2 = 1 - squared error / the labels' variance, per action dimension (a0: speed, a1: turn) and summed.
``--expert predict=observed`` labels with the teacher that reads only what the robot senses.

    python -m benchmarks.social_nav_label_fit --cases 100 --scenarios frontal_corridor fast_people
"""

from __future__ import annotations

import numpy as np

from benchmarks.harness import machine_info, markdown_table, scenario_study

POLICY = "pretrained/social_nav_yield"
FIT_STEPS = 4000


def collect(env_cfg, agent, cases: int, seed: int, expert: dict | None = None):
    """(observations, labels, case index) at the labelled steps of ``cases`` cases, each to its first ending."""
    import torch
    from omegaconf import OmegaConf
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_nav.envs.builder import make_task

    teacher = {**(expert or {}), "enabled": True, "label": "near_people", "near_people": 3.0}
    labelled = OmegaConf.merge(env_cfg, {"expert": teacher})
    task = make_task(labelled, cases, seed, nthread=1)
    torch.manual_seed(seed)  # the policy's sampled actions: the same cases and labels every run
    obs = task.reset()
    open_ = np.ones(cases, bool)
    rows: list = []
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        for _ in range(task.max_steps):
            label = task.expert_action()
            keep = open_ & np.isfinite(label[:, 0])
            rows += [(obs[i].copy(), label[i], i) for i in np.flatnonzero(keep)]
            act = agent.policy(TensorDict(observation=torch.as_tensor(obs), batch_size=[cases]))["action"]
            step = task.step(act.numpy().clip(-1.0, 1.0))
            obs = step.obs
            open_ &= ~(step.terminated | step.truncated)
            if not open_.any():
                break
    o, y, case = zip(*rows, strict=True)
    return np.stack(o), np.stack(y), np.asarray(case)


def fit_r2(x: np.ndarray, y: np.ndarray, train: np.ndarray, seed: int) -> dict:
    """Test R^2 of an MLP fitted on the ``train`` rows (per dimension and summed), and its train R^2."""
    import torch

    torch.manual_seed(seed)
    xs, ys = torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(y, dtype=torch.float32)
    net = torch.nn.Sequential(
        torch.nn.Linear(x.shape[1], 256),
        torch.nn.Tanh(),
        torch.nn.Linear(256, 256),
        torch.nn.Tanh(),
        torch.nn.Linear(256, 2),
    )
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    tr, rng = np.flatnonzero(train), np.random.default_rng(seed)
    for _ in range(FIT_STEPS):
        idx = torch.as_tensor(rng.choice(tr, 256))
        loss = (net(xs[idx]) - ys[idx]).pow(2).sum(-1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        pred = net(xs).numpy()

    def r2(rows):
        err = ((pred[rows] - y[rows]) ** 2).mean(0)
        var = y[rows].var(0)
        return err, var

    err, var = r2(~train)
    train_err, train_var = r2(train)
    return {
        "r2_speed": float(1 - err[0] / var[0]),
        "r2_turn": float(1 - err[1] / var[1]),
        "r2": float(1 - err.sum() / var.sum()),
        "train_r2": float(1 - train_err.sum() / train_var.sum()),
    }


def run(scenarios: list[str], cases: int, seed: int, expert: dict | None = None) -> dict:
    import torch

    from torchrl_nav.evaluation.loading import load_trained_agent
    from torchrl_nav.evaluation.suite import scenario_env, suite_scenarios

    torch.set_num_threads(1)
    cfg, _, agent, _ = load_trained_agent(POLICY)
    paths = {p.stem: p for p in suite_scenarios("social_nav")}
    out: dict = {"cases": cases, "seed": seed, "policy": POLICY, "expert": expert or {}, "fit_steps": FIT_STEPS}
    out["scenarios"] = {}
    for name in scenarios:
        x, y, case = collect(scenario_env(cfg.env, paths[name]), agent, cases, seed, expert)
        train = case < int(0.8 * cases)
        record = {"labels": len(y), "stop_share": float(np.mean(y[:, 0] < -0.99)), **fit_r2(x, y, train, seed)}
        out["scenarios"][name] = record
        print(name, record, flush=True)
    out["machine"] = machine_info()
    return out


def table(d: dict) -> str:
    header = [
        "scenario",
        "labelled states",
        "teacher stops",
        "test R^2 speed",
        "test R^2 turn",
        "test R^2",
        "train R^2",
    ]
    rows = [
        [name, str(s["labels"]), f"{s['stop_share']:.2f}"]
        + [f"{s[k]:.2f}" for k in ("r2_speed", "r2_turn", "r2", "train_r2")]
        for name, s in d["scenarios"].items()
    ]
    return "\n".join(markdown_table(header, rows)) + "\n"


def main(argv=None) -> dict:
    return scenario_study(__doc__, "social_nav_label_fit", run, table, argv, teacher=True)


if __name__ == "__main__":
    main()
