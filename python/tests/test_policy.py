"""A policy saved by `uav train` loads with the safetensors package, and a plain NumPy
forward pass reproduces Policy.act."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from safetensors.numpy import load_file

import uav
from conftest import run_uav

TINY = [
    "--steps", "600",
    "--set", "train.learning_starts=200",
    "--set", "train.eval_every=600",
    "--set", "train.eval_episodes=1",
    "--set", "train.checkpoint_every=600",
]
TINY_CONFIG = {"train": {"learning_starts": 200, "eval_every": 600, "eval_episodes": 1, "checkpoint_every": 600}}


@pytest.fixture(scope="module", params=["td3", "sac"])
def run_dir(request, tmp_path_factory, uav_bin) -> Path:
    out = tmp_path_factory.mktemp(request.param) / "run"
    if uav_bin:
        run_uav(uav_bin, "train", "pendulum", "--algo", request.param, "--seed", "3", "--out", str(out), "--force", *TINY)
    else:
        uav.train("pendulum", request.param, seed=3, steps=600, config=TINY_CONFIG, out=out, force=True)
    return out


def numpy_forward(weights: dict[str, np.ndarray], meta: dict, obs: np.ndarray) -> np.ndarray:
    x = obs.astype(np.float32)
    for i, layer in enumerate(meta["layers"]):
        x = x @ weights[f"layers.{i}.weight"].T + weights[f"layers.{i}.bias"]
        act = layer["activation"]
        if act == "relu":
            x = np.maximum(x, 0)
        elif act == "tanh":
            x = np.tanh(x)
        else:
            assert act == "identity", act
    if meta["head"] == "squashed_gaussian_mean":
        return np.tanh(x[..., : meta["action_dim"]])
    assert meta["head"] == "deterministic"
    return x


def assert_same_json(a, b, path="meta"):
    # Floats to within an ulp: Rust's JSON parser rounds some long decimals to the
    # neighbouring double (serde_json without its float_roundtrip feature).
    assert type(a) is type(b), path
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            assert_same_json(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_json(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert abs(a - b) <= np.spacing(abs(b)), path
    else:
        assert a == b, path


def test_numpy_forward_reproduces_policy_act(run_dir):
    weights = load_file(str(run_dir / "policy.safetensors"))
    meta = json.loads((run_dir / "policy.json").read_text())
    for i, layer in enumerate(meta["layers"]):
        assert weights[f"layers.{i}.weight"].shape == (layer["outputs"], layer["inputs"])
        assert weights[f"layers.{i}.weight"].dtype == np.float32
    policy = uav.Policy.load(str(run_dir))
    assert_same_json(policy.meta, meta)
    obs = np.random.default_rng(0).uniform([-1, -1, -8], [1, 1, 8], size=(256, 3)).astype(np.float32)
    batch = policy.act(obs)
    assert batch.shape == (256, 1) and batch.dtype == np.float32
    ref = numpy_forward(weights, meta, obs)
    assert np.max(np.abs(batch - ref)) <= 1e-6
    for o, a in zip(obs[:16], batch[:16]):
        np.testing.assert_array_equal(policy.act(o), a)


def test_act_physical_is_the_scaled_action(run_dir):
    policy = uav.Policy.load(str(run_dir / "policy.json"))
    obs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0]], dtype=np.float32)
    np.testing.assert_allclose(policy.act_physical(obs), 2.0 * policy.act(obs), rtol=0, atol=1e-6)


def test_policy_drives_the_gymnasium_env(run_dir):
    policy = uav.Policy.load(str(run_dir))
    env = uav.make("uav/Pendulum-v1")
    obs, _ = env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(policy.act_physical(obs))
        total += r
        done = term or trunc
    # The same episode as the Rust evaluation loop would fly; finite and within Pendulum's range.
    assert -2000.0 < total <= 0.0
