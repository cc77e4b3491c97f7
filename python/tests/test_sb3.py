"""Stable-Baselines3 trains SAC on uav/Pendulum-v1 from the wheel, as on Gymnasium's own."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav  # noqa: F401  (registers the uav/ environments with Gymnasium)

sb3 = pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402


def pendulum_reward(obs: np.ndarray, torque: np.ndarray) -> np.ndarray:
    th = np.arctan2(obs[:, 1], obs[:, 0])
    return -(th**2 + 0.1 * obs[:, 2] ** 2 + 0.001 * np.clip(torque[:, 0], -2, 2) ** 2)


def test_sb3_env_checker_accepts_it():
    check_env(gym.make("uav/Pendulum-v1"), warn=False)


def test_sac_learns_uav_pendulum():
    # One thread: on two cores, torch's thread pool spinning beside the environment costs
    # several times more than it gains for these small networks.
    torch.set_num_threads(1)
    env = gym.make("uav/Pendulum-v1")
    steps = 6000
    # RL Zoo's SAC settings for Pendulum-v1 (learning rate 1e-3, the rest SB3's defaults),
    # for 6,000 of their 20,000 steps. SB3's run is not bit-reproducible here: after 3,000
    # steps the same seed scored from -124 to -425, after 6,000 -165 twice.
    model = SAC("MlpPolicy", env, learning_rate=1e-3, learning_starts=100, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=steps)
    assert model.num_timesteps == steps
    # The replay buffer holds the environment's transitions: SB3 stores actions rescaled
    # from the env's [-2, 2] to [-1, 1], and the rewards are Pendulum's cost of the stored
    # observation and that torque.
    buf = model.replay_buffer
    obs = buf.observations[:steps, 0]
    torque = 2.0 * buf.actions[:steps, 0]
    assert np.max(np.abs(torque)) > 1.0
    np.testing.assert_allclose(buf.rewards[:steps, 0], pendulum_reward(obs, torque), rtol=0, atol=1e-4)
    mean, _ = evaluate_policy(model, Monitor(gym.make("uav/Pendulum-v1")), n_eval_episodes=5, deterministic=True)
    # A random policy scores about -1,200; the swing-up is learnt by then (-165 measured).
    assert mean > -400.0, mean


def test_rust_vec_env_behaves_as_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    from uav.sb3 import VecEnv

    n = 4
    ours = VecEnv("uav/Pendulum-v1", n)
    ref = DummyVecEnv([lambda: gym.make("uav/Pendulum-v1") for _ in range(n)])
    ours.seed(5)
    ref.seed(5)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(410):
        act = rng.uniform(-2, 2, size=(n, 1)).astype(np.float32)
        oa, ra, da, ia = ours.step(act)
        ob, rb, db, ib = ref.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(da, db)
        for i in np.flatnonzero(db):
            ends += 1
            np.testing.assert_array_equal(ia[i]["terminal_observation"], ib[i]["terminal_observation"])
            assert ia[i]["TimeLimit.truncated"] == ib[i]["TimeLimit.truncated"]
    assert ends == 2 * n
    torch.set_num_threads(1)
    model = SAC("MlpPolicy", ours, learning_starts=50, batch_size=32, policy_kwargs={"net_arch": [32]}, seed=0, device="cpu")
    model.learn(total_timesteps=200)
    assert model.num_timesteps == 200
