"""Property-based: whatever finite actions arrive (in range, far out of range, adversarial sequences),
every task's step keeps its outputs finite and its flags consistent, and never raises."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from torchrl_nav.envs.builder import make_task

N = 4
TASKS = {
    "drone2d": {},
    "social_nav": {"num_people": 2},
    "target_follow-kinematic": {"robot": "kinematic"},
    "target_follow-wheeled": {"robot": "wheeled"},
    "maze-follow_expert": {"mode": "follow_expert"},
    "maze-solo": {"mode": "solo"},
}
_built: dict = {}


def task_of(key):
    if key not in _built:
        _built[key] = make_task({"name": key.split("-")[0], **TASKS[key]}, num_envs=N, seed=0, nthread=1)
    return _built[key]


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
edges = st.sampled_from([-1e6, -1.0, -1.0 + 1e-12, 0.0, 1.0 - 1e-12, 1.0, 1e6])
action_seqs = st.lists(arrays(np.float64, (N, 2), elements=st.one_of(finite, edges)), min_size=1, max_size=6)


@pytest.mark.parametrize("key", sorted(TASKS))
@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(actions=action_seqs)
def test_any_finite_actions_keep_the_step_sound(key, actions):
    task = task_of(key)
    obs = task.reset()
    assert obs.shape == (N, task.obs_dim) and np.isfinite(obs).all()
    for action in actions:
        r = task.step(action)
        assert np.isfinite(r.obs).all() and np.isfinite(r.reward).all()
        assert r.terminated.dtype == bool and r.truncated.dtype == bool
        assert not (r.terminated & r.truncated).any()
        for name, value in r.info.items():
            if value.dtype.kind == "f" and name != "min_person_gap":  # nan there means "nobody around"
                assert np.isfinite(value).all(), name
        done = np.flatnonzero(r.terminated | r.truncated)
        if len(done):
            assert np.isfinite(task.reset(done)).all()
