"""Exported policies against the TorchRL actors they came from: equal actions, one decision's latency, and
social_nav driven through the deploy adapter.

    python -m benchmarks.deploy [--policies social_nav_ppo ...] [--observations 1000] [--episodes 500]

For every shipped policy (pretrained/*): export it as ONNX and as TorchScript (launch/export.py's code),
record ``--observations`` observations from its env while the TorchRL actor drives (its evaluation
settings, seed 3000), and compare each format's actions with the actor's deterministic actions on them
(max |difference|).  Then one decision at batch 1, ``--repeats`` times, one thread: the TorchRL actor
(a TensorDict in, ``actor(td)`` under the deterministic exploration type), ``torchrl_nav.deploy.Policy.act``
(onnxruntime, clipping included), onnxruntime's bare ``session.run``, and the TorchScript module; median and
p99.  For the social_nav policies, ``--episodes`` evaluation episodes (seed 2000, the manifests' seed)
scored twice on the same cases: by the TorchRL actor on the task's observation, and by the exported model
fed by ``torchrl_nav.deploy.SocialNavAdapter`` from the sim's raw scan, odometry, goal and people.
Writes deploy.{json,md}.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import REPO, machine_info

POLICIES = sorted(p.name for p in (REPO / "pretrained").iterdir() if (p / "manifest.json").is_file())


def recorded_observations(agent, env, graph, count: int):
    """``count`` (observations, the model's inputs for them) from ``env`` while ``agent``'s deterministic
    actor drives (episodes restart); the inputs are the camera frames of an image task."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_nav.evaluation.export import model_inputs

    rows, inputs, td = [], [], env.reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        while sum(len(r) for r in rows) < count:
            rows.append(td.select(*agent.eval_policy.in_keys).clone())
            inputs.append(model_inputs(graph, env, td).clone())
            td = agent.eval_policy(td)
            _, td = env.step_and_maybe_reset(td)
    return torch.cat(rows)[:count], torch.cat(inputs)[:count]


def latency(call, repeats: int) -> dict:
    for _ in range(min(50, repeats)):
        call()
    times = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter()
        call()
        times[i] = time.perf_counter() - start
    return {"median_us": float(np.median(times) * 1e6), "p99_us": float(np.percentile(times, 99) * 1e6)}


def one_policy(name: str, observations: int, repeats: int, episodes: int, workdir: Path) -> dict:
    import torch
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_nav.deploy import Policy
    from torchrl_nav.evaluation.deployed import DeployedPolicy
    from torchrl_nav.evaluation.evaluate import evaluate, make_eval_env
    from torchrl_nav.evaluation.export import export_policy, exported_graph, model_actions, torchrl_actions
    from torchrl_nav.evaluation.loading import load_trained_agent

    run = REPO / "pretrained" / name
    cfg, mode, agent, _ = load_trained_agent(run)
    actor = agent.eval_policy.eval()
    env = make_eval_env(cfg.env, 50, 3000, mode)
    graph = exported_graph(actor, env.task.policy_interface()["observation"]["camera"])
    recorded, inputs = recorded_observations(agent, env, graph, observations)
    reference = torchrl_actions(actor, recorded)
    out: dict = {"observations": int(recorded.shape[0]), "formats": {}}
    for fmt in ("onnx", "torchscript"):
        folder = workdir / f"{name}_{fmt}"
        start = time.perf_counter()
        export_policy(run, folder, fmt, episodes=4, seed=1000)
        seconds = time.perf_counter() - start
        model = folder / ("policy.onnx" if fmt == "onnx" else "policy.pt")
        actions = model_actions(fmt, model, list(graph.in_keys), inputs)
        diff = np.abs(actions.astype(np.float64) - reference.astype(np.float64)).max()
        out["formats"][fmt] = {"max_abs_difference": float(diff), "export_s": seconds}
        print(name, fmt, f"max |diff| {diff:.2e}", f"export {seconds:.1f} s")

    key = actor.in_keys[0]
    obs = recorded[0][key].numpy()  # what the actor reads
    frame = inputs[0][graph.in_keys[0]].numpy()  # what the model reads (the same, or the camera frame)
    policy = Policy.load(workdir / f"{name}_onnx")
    scripted = torch.jit.load(str(workdir / f"{name}_torchscript" / "policy.pt"))

    def torchrl_call():
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            actor(TensorDict({key: torch.as_tensor(obs)}, batch_size=[]))

    def script_call():
        with torch.no_grad():
            scripted(torch.as_tensor(frame))

    feed = {policy.input_name: frame}
    out["latency"] = {
        "torchrl_actor": latency(torchrl_call, repeats),
        "deploy_policy_act": latency(lambda: policy.act(frame), repeats),
        "onnxruntime_run": latency(lambda: policy.session.run(None, feed), repeats),
        "torchscript": latency(script_call, repeats),
    }
    print(name, {k: round(v["median_us"], 1) for k, v in out["latency"].items()})

    if cfg.env.name == "social_nav" and episodes:
        start = time.perf_counter()
        ours = evaluate(actor, make_eval_env(cfg.env, episodes, 2000, mode))
        env = make_eval_env(cfg.env, episodes, 2000, mode)
        deployed = evaluate(DeployedPolicy(workdir / f"{name}_onnx", env), env)
        out["adapter_evaluation"] = {
            "episodes": episodes,
            "seed": 2000,
            "torchrl_success": [float(v) for v in ours.summary()["success"]],
            "deployed_success": [float(v) for v in deployed.summary()["success"]],
            "same_outcome_share": float(np.mean(ours.per_episode["success"] == deployed.per_episode["success"])),
            "seconds": time.perf_counter() - start,
        }
        print(name, out["adapter_evaluation"])
    return out


def run(policies, observations: int, repeats: int, episodes: int) -> dict:
    import torch

    torch.set_num_threads(1)  # one decision of a small network: threads cost more than they give
    d = {"observations": observations, "repeats": repeats, "machine": machine_info(), "policies": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for name in policies:
            d["policies"][name] = one_policy(name, observations, repeats, episodes, Path(tmp))
    return d


def table(d: dict) -> str:
    """The tables docs/results.md shows (benchmarks/readme_results.py renders them from the same JSON)."""
    from benchmarks.readme_results import deploy as rendered

    return "\n".join(rendered(d).lines) + "\n"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policies", nargs="+", default=POLICIES)
    ap.add_argument("--observations", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=2000)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    args = ap.parse_args(argv)
    d = run(args.policies, args.observations, args.repeats, args.episodes)
    d["command"] = "python -m benchmarks.deploy " + " ".join(
        ["--policies", *args.policies, "--observations", str(args.observations)]
        + ["--repeats", str(args.repeats), "--episodes", str(args.episodes)]
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "deploy.json").write_text(json.dumps(d, indent=1))
    (args.out / "deploy.md").write_text(table(d))
    print(table(d))
    return d


if __name__ == "__main__":
    main()
