"""`uav export --format onnx`: the model loads in ONNX Runtime and acts like `uav.Policy`
on 1,000 observations, for every head (TD3 deterministic, SAC mean, DQN argmax) and the
landing and FTC policies.

ONNX Runtime sums in its own order with fused multiply-adds and has its own tanh, so the
comparison allows rounding: 1e-5 on actions in [-1, 1] (float32 rounding of sums of a few
hundred products of magnitude below 10 stays under 1e-6; tanh's slope is at most 1), the
same scaled to the physical range, and for DQN the same index unless the two best Q-values
are within 1e-5 of each other (a near tie that rounding may break either way)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import uav
from conftest import run_uav

REQUIRED = os.environ.get("UAV_REQUIRE_EMBEDDED") == "1"
if REQUIRED:
    import onnxruntime as ort
else:
    ort = pytest.importorskip("onnxruntime", reason="pip install onnxruntime to check the ONNX export")

QUIET = ["--set", "train.eval_every=0", "--set", "train.eval_episodes=1", "--quiet", "--seed", "4"]
RUNS = {
    "pendulum-td3": ["pendulum", "--algo", "td3", "--preset", "thesis", "--steps", "600", "--set", "train.learning_starts=200"],
    "pendulum-sac": ["pendulum", "--algo", "sac", "--preset", "thesis", "--steps", "600", "--set", "train.learning_starts=200"],
    "path-following-dqn": ["path-following", "--algo", "dqn", "--episodes", "2", "--set", "train.learning_starts=300"],
    "landing": [
        "landing", "--algo", "td3", "--tilt", "bc", "--set", "tilt.demo_episodes=3", "--set", "tilt.bc.epochs=5",
    ],
    "ftc": [
        "ftc", "--algo", "sac", "--episodes", "2", "--set", "ftc.episode_steps=300",
        "--set", "ftc.faults.healthy_episodes=1", "--set", "train.learning_starts=100",
    ],
}


@pytest.fixture(scope="module")
def exported(tmp_path_factory, uav_bin):
    """(label, run directory, model path) for every policy, ftc's two agents apart."""
    if not uav_bin:
        pytest.skip("the ONNX export needs the `uav` binary (UAV_BIN)")
    base = tmp_path_factory.mktemp("export")
    out = []
    for label, args in RUNS.items():
        run = base / label
        run_uav(uav_bin, "train", *args, *QUIET, "--out", str(run))
        dest = base / f"{label}-onnx"
        stdout = run_uav(uav_bin, "export", str(run), "--format", "onnx", "--out", str(dest)).stdout
        if label == "ftc":
            for axis in ("lon", "lat"):
                out.append((f"ftc-{axis}", run / axis, dest / axis / f"uav_policy_{axis}.onnx"))
        else:
            out.append((label, run, dest / "uav_policy.onnx"))
        assert "uav_policy" in stdout
    return out


def observations(policy: uav.Policy, n: int = 1000) -> np.ndarray:
    scale = np.ones(policy.obs_dim, dtype=np.float32)
    if policy.meta["task"] == "pendulum":
        scale[2] = 8.0  # angular velocity in [-8, 8] rad/s
    rng = np.random.default_rng(7)
    return (rng.uniform(-1.0, 1.0, size=(n, policy.obs_dim)) * scale).astype(np.float32)


def test_onnx_runtime_acts_like_policy_act(exported):
    assert len(exported) == 6
    for label, run, model in exported:
        assert model.is_file(), label
        session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
        assert [i.name for i in session.get_inputs()] == ["obs"]
        policy = uav.Policy.load(str(run))
        obs = observations(policy)
        names = [o.name for o in session.get_outputs()]
        outs = dict(zip(names, session.run(None, {"obs": obs})))
        want = np.asarray(policy.act(obs), dtype=np.float32).reshape(len(obs), -1)
        want_physical = np.asarray(policy.act_physical(obs), dtype=np.float32).reshape(len(obs), -1)
        got, got_physical = outs["action"], outs["physical_action"]
        assert got.shape == want.shape == (1000, policy.action_dim), label
        if policy.meta["head"] == "argmax":
            q = outs["q_values"]
            differ = np.nonzero(got[:, 0] != want[:, 0])[0]
            for i in differ:
                a, b = int(got[i, 0]), int(want[i, 0])
                assert abs(q[i, a] - q[i, b]) <= 1e-5 * (1 + abs(q[i, a])), f"{label} obs {i}: {a} vs {b}"
            assert len(differ) <= 5, f"{label}: {len(differ)} of 1000 argmax indices differ"
            assert np.array_equal(got_physical, got)
        else:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-5, err_msg=label)
            half = 0.5 * (np.asarray(policy.meta["action_high"]) - np.asarray(policy.meta["action_low"]))
            np.testing.assert_allclose(got_physical, want_physical, rtol=0, atol=float(1e-5 * half.max()), err_msg=label)
            # Not everything saturates: the comparison sees the network, not just the bounds.
            assert np.mean(np.abs(want) < 0.999) > 0.1, label


def test_the_model_declares_its_opset_and_batch(exported):
    _, _, model = exported[0]
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    shape = session.get_inputs()[0].shape
    assert shape[0] == "batch" and shape[1] == 3
    meta = session.get_modelmeta()
    assert meta.producer_name == "uav"
    assert meta.custom_metadata_map["task"] == "pendulum"
    try:
        import onnx
    except ImportError:
        return
    proto = onnx.load(str(model))
    onnx.checker.check_model(proto, full_check=True)
    assert [o.version for o in proto.opset_import if o.domain == ""] == [13]
