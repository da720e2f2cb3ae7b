"""agents.exact_policy: the float64 numba program gives SB3's deterministic actions (to
float32's rounding) for every algorithm the package trains, and refuses what it cannot express."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402

from agents.config import algo_class  # noqa: E402
from agents.exact_policy import ExactPolicy, UnsupportedPolicy  # noqa: E402
from agents.model_io import AgentLoadError, FrozenPolicy, load_agent  # noqa: E402
from presliding_env.envs.axis_env import PreslidingAxisEnv  # noqa: E402

torch.set_num_threads(1)


def _observations(env, n=300):
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    out = [obs]
    for _ in range(n - 1):
        obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, size=(1,)).astype(np.float32))
        out.append(obs)
        if term or trunc:
            obs, _ = env.reset()
    scale = rng.uniform(0.5, 3.0, size=(n, 1)).astype(np.float32)  # also far from the data
    return np.concatenate([np.array(out), np.array(out) * scale])


@pytest.mark.parametrize(
    "algo,kwargs",
    [
        ("ppo", {"policy_kwargs": {"net_arch": [32, 32]}}),
        ("ppo", {"policy_kwargs": {"net_arch": [16], "activation_fn": torch.nn.ReLU}}),
        ("sac", {"policy_kwargs": {"net_arch": [32, 32]}}),
        ("td3", {"policy_kwargs": {"net_arch": [32, 32]}}),
        ("tqc", {"policy_kwargs": {"net_arch": [32, 32], "n_critics": 2}}),
        ("crossq", {"policy_kwargs": {"net_arch": [32, 32]}}),
    ],
)
def test_exact_actions_equal_sb3_predict_to_float32_rounding(algo, kwargs):
    env = PreslidingAxisEnv()
    model = algo_class(algo)("MlpPolicy", env, seed=1, device="cpu", **kwargs)
    with torch.no_grad():  # random weights of a trained size, so that the outputs are not all ±1
        for p in model.policy.parameters():
            p.mul_(3.0)
    obs = _observations(env)
    want, _ = model.predict(obs, deterministic=True)
    exact = ExactPolicy(model.policy)
    got, _ = exact.predict(obs)
    assert got.dtype == np.float32 and got.shape == want.shape
    assert np.max(np.abs(got - want)) <= 2e-5
    assert np.max(np.abs(got - want)) > 0 or algo == "td3"  # computed apart from torch, not copied
    one, _ = exact.predict(obs[3])
    assert one.shape == (1,) and one[0] == got[3, 0]
    with pytest.raises(ValueError, match=r"shape \(n, 7\)"):
        exact.action(obs[:, :5])


def test_a_network_it_cannot_express_falls_back_to_torch_with_a_warning():
    env = PreslidingAxisEnv()
    model = algo_class("ppo")("MlpPolicy", env, seed=1, device="cpu", policy_kwargs={"activation_fn": torch.nn.ELU})
    with pytest.raises(UnsupportedPolicy, match="ELU"):
        ExactPolicy(model.policy)
    with pytest.warns(UserWarning, match="float32 predict"):
        frozen = FrozenPolicy(model, None, {}, "elu")
    assert frozen.numerics == "torch-float32"
    obs = _observations(env, 20)
    assert np.array_equal(frozen.predict(obs)[0], model.predict(obs, deterministic=True)[0])
    with pytest.raises(ValueError, match="numerics='fast'"):
        FrozenPolicy(model, None, {}, "x", numerics="fast")


def test_load_agent_numerics(tmp_path):
    from agents.compare import zoo_models

    model_dir = next(p for p in zoo_models() if (p / "model.zip").exists())  # a network, not a searched controller
    assert load_agent(model_dir, numerics="torch").numerics == "torch-float32"
    with pytest.raises(AgentLoadError, match="numerics='float16'"):
        load_agent(model_dir, numerics="float16")
