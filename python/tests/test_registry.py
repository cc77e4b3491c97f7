"""Every task of the registry is a Gymnasium environment that passes the env checker."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uav

TASKS = uav.tasks()
IDS = [t.gym_id for t in TASKS]


def test_every_task_is_registered_with_gymnasium():
    assert "uav/Pendulum-v1" in IDS
    for t in TASKS:
        spec = gym.spec(t.gym_id)
        assert spec.kwargs["task"] == t.name
        assert spec.max_episode_steps == t.max_episode_steps


@pytest.mark.parametrize("gym_id", IDS)
def test_check_env_passes(gym_id):
    with warnings.catch_warnings():
        # The checker recommends [-1, 1] action boxes; physical ranges are on purpose.
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(gym.make(gym_id).unwrapped, skip_render_check=True)
        check_env(uav.make(gym_id, action_scale="normalized"), skip_render_check=True)


@pytest.mark.parametrize("gym_id", IDS)
def test_spaces_are_float32(gym_id):
    env = uav.make(gym_id, seed=0)
    for space in (env.observation_space, env.action_space):
        assert isinstance(space, (gym.spaces.Box, gym.spaces.Discrete))
        if isinstance(space, gym.spaces.Box):
            assert space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space


@pytest.mark.parametrize("gym_id", IDS)
def test_reset_with_state_starts_from_exactly_that_state(gym_id):
    env = uav.make(gym_id, seed=3)
    env.reset(seed=5)
    env.action_space.seed(0)
    for _ in range(3):
        env.step(env.action_space.sample())
    state = env.state()
    # Two copies built with other seeds start from that state (the same reset seed, for
    # tasks whose steps draw noise) and then step alike.
    a, b = uav.make(gym_id, seed=1), uav.make(gym_id, seed=2)
    oa, _ = a.reset(seed=11, options={"state": state})
    ob, _ = b.reset(seed=11, options={"state": state})
    np.testing.assert_array_equal(a.state(), state)
    np.testing.assert_array_equal(b.state(), state)
    np.testing.assert_array_equal(oa, ob)
    act = env.action_space.sample()
    sa, sb = a.step(act), b.step(act)
    np.testing.assert_array_equal(sa[0], sb[0])
    assert sa[1:4] == sb[1:4]


@pytest.mark.parametrize("gym_id", IDS)
def test_same_seed_same_episode(gym_id):
    def episode(seed):
        env = uav.make(gym_id)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(20):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(np.append(np.asarray(obs, dtype=np.float64), r))
            if term or trunc:
                break
        return out

    a, b, c = episode(7), episode(7), episode(8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_pendulum_exact_state_and_truncation():
    env = gym.make("uav/Pendulum-v1")
    obs, _ = env.reset(options={"state": [np.pi / 3, -0.5]})
    np.testing.assert_array_equal(obs, np.array([np.cos(np.pi / 3), np.sin(np.pi / 3), -0.5], dtype=np.float32))
    for k in range(1, 201):
        _, _, term, trunc, _ = env.step(np.zeros(1, dtype=np.float32))
        assert not term
        assert trunc == (k == 200)


def test_config_kwargs_reach_the_task():
    # Pendulum has no settings, so any key is refused by Rust, naming the task's config.
    with pytest.raises(uav.ConfigError, match="pendulum config"):
        gym.make("uav/Pendulum-v1", max_speed=3)
