"""N-step returns: sums, bootstrap targets and the done flags of the window's last step."""

import torch
from tensordict import TensorDict

from torchrl_nav.algos.multistep import NStep


def _batch(terminated_at: dict, truncated_at: dict, T: int = 6) -> TensorDict:
    term = torch.zeros(2, T, 1, dtype=torch.bool)
    trunc = torch.zeros(2, T, 1, dtype=torch.bool)
    for env, t in terminated_at.items():
        term[env, t] = True
    for env, t in truncated_at.items():
        trunc[env, t] = True
    steps = torch.arange(T, dtype=torch.float32).expand(2, T).unsqueeze(-1)
    nxt = TensorDict(
        {
            "observation": steps + 1,
            "reward": torch.ones(2, T, 1),
            "done": term | trunc,
            "terminated": term,
            "truncated": trunc,
        },
        [2, T],
    )
    return TensorDict({"observation": steps.clone(), "next": nxt}, [2, T])


def test_a_window_that_runs_into_a_crash_is_terminal_and_a_time_limit_is_not():
    out = NStep(gamma=0.5, n=3)(_batch(terminated_at={0: 2}, truncated_at={1: 4}))
    # env 0 crashes at step 2: steps 0-2 end on it, sum only up to it and must not bootstrap
    assert out["next", "reward"][0, :3, 0].tolist() == [1.75, 1.5, 1.0]
    assert out["next", "terminated"][0, :, 0].tolist() == [True, True, True, False, False, False]
    assert out["next", "observation"][0, :, 0].tolist() == [3, 3, 3, 6, 6, 6]
    # env 1 hits the time limit at step 4: windows end there, not terminal (they bootstrap)
    assert not out["next", "terminated"][1].any()
    assert out["next", "truncated"][1, :, 0].tolist() == [False, False, True, True, True, False]
    assert out["next", "observation"][1, :, 0].tolist() == [3, 4, 5, 5, 5, 6]
    # gamma ** k for the TD(0) bootstrap; the last steps of a batch look ahead less
    assert out["steps_to_next_obs"][0].tolist() == [3, 2, 1, 3, 2, 1]


def test_one_step_is_the_batch_unchanged():
    batch = _batch({0: 2}, {})
    assert NStep(gamma=0.99, n=1)(batch) is batch
