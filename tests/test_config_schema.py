"""The declared config keys: conf/env/*.yaml agrees with the task dataclasses (the one source of each
default), every shipped group file passes its own declaration, and the schema's rules."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from torchrl_nav.algos import ALGOS
from torchrl_nav.app import CONF_DIR
from torchrl_nav.config import ENV_CORE_KEYS
from torchrl_nav.envs.builder import make_task
from torchrl_nav.envs.snapshot import runtime_state
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Choice, Float, Int, List, check_section
from torchrl_nav.tasks import TASKS, task_class


def _default(field):
    return field.default if field.default is not dataclasses.MISSING else field.default_factory()


@pytest.mark.parametrize("name", sorted(TASKS))
def test_env_yaml_equals_the_task_dataclass(name):
    """Every task key of conf/env/<task>.yaml is a field of its dataclass with the same default; a
    mapping the dataclass leaves empty ({} = the part's own defaults) must behave the same when
    spelled out: the task built both ways steps identically."""
    fields = {f.name: _default(f) for f in dataclasses.fields(task_class(name).params_cls)}
    spelled = yaml.safe_load((CONF_DIR / "env" / f"{name}.yaml").read_text())
    params = {k: v for k, v in spelled.items() if k not in ENV_CORE_KEYS}
    assert set(params) == set(fields), set(params) ^ set(fields)
    for key, value in params.items():
        if fields[key] == {} and isinstance(value, dict):
            continue  # checked by behaviour below
        assert value == pytest.approx(fields[key]) if isinstance(value, float) else value == fields[key], key
    n, rng = 4, np.random.default_rng(0)
    a = make_task({"name": name}, num_envs=n, seed=3, nthread=1)
    b = make_task({"name": name, **params}, num_envs=n, seed=3, nthread=1)
    a.reset(), b.reset()
    for _ in range(3 if name == "kuka_grasp" else 20):
        action = rng.uniform(-1, 1, (n, a.action_dim))
        ra, rb = a.step(action), b.step(action)
        assert np.array_equal(ra.obs, rb.obs) and np.array_equal(ra.reward, rb.reward)
    sa, sb = runtime_state(a), runtime_state(b)
    assert sa.keys() == sb.keys() and all(np.array_equal(sa[k].numpy(), sb[k].numpy()) for k in sa)


@pytest.mark.parametrize("name", sorted(ALGOS))
def test_every_algo_yaml_key_is_declared_and_allowed(name):
    check_section(
        "algo.",
        yaml.safe_load((CONF_DIR / "algo" / f"{name}.yaml").read_text()),
        ALGOS[name].config_keys,
        owner=f"algo {name}",
    )


@pytest.mark.parametrize(
    "key, value, fragment",
    [
        (Int(ge=1), True, "it must be an integer >= 1"),  # a bool is not an integer
        (Int(ge=1), 2.0, "it must be an integer >= 1"),
        (Float(gt=0, le=1), float("nan"), "a number > 0 and <= 1"),
        (Float(gt=0, nullable=True, doc="no clipping"), "x", "or null (no clipping)"),
        (Choice("l2", "smooth_l1"), "huber", "choose one of l2, smooth_l1"),
        (List(Int(ge=1), length=2), [3], "a list of 2 integers >= 1"),
        (List(Int(ge=1)), [3, 0], "a list of integers >= 1"),
    ],
)
def test_a_declaration_refuses_what_it_does_not_allow(key, value, fragment):
    with pytest.raises(ConfigError) as err:
        key.check("algo.x", value)
    assert fragment in str(err.value) and str(err.value).startswith("algo.x=")


def test_an_unknown_key_names_the_nearest_known_one():
    with pytest.raises(
        ConfigError, match=r"algo.lrr=0.1 is not allowed: algo ppo has no key lrr; did you mean algo.lr\?"
    ):
        check_section("algo.", {"lrr": 0.1}, ALGOS["ppo"].config_keys, owner="algo ppo")
    with pytest.raises(ConfigError, match="its keys are"):  # nothing close: the keys are listed
        check_section("algo.", {"zzzzzz": 1}, {"lr": Float(gt=0)}, owner="algo x")
