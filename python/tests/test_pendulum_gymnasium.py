"""uav/Pendulum-v1 against the installed gymnasium's Pendulum-v1, step for step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav

STATES = [(0.0, 0.0), (np.pi, 0.0), (1.0, -0.5), (-2.9, 7.5), (3.0, 7.9), (0.3, -8.0)]


def pair(state):
    ref = gym.make("Pendulum-v1")
    ref.reset(seed=0)
    ref.unwrapped.state = np.array(state, dtype=np.float64)
    ours = gym.make("uav/Pendulum-v1")
    ours.reset(options={"state": list(state)})
    return ref, ours


def torques(seed, n):
    # Beyond ±2 too, so the clipping is compared; float32 values, as an agent sends them.
    return np.random.default_rng(seed).uniform(-2.5, 2.5, size=n).astype(np.float32)


def test_spaces_are_gymnasiums():
    ref, ours = gym.make("Pendulum-v1"), gym.make("uav/Pendulum-v1")
    assert ours.observation_space == ref.observation_space
    assert ours.action_space == ref.action_space
    assert ours.spec.max_episode_steps == ref.spec.max_episode_steps == 200


@pytest.mark.parametrize("k", range(len(STATES)))
def test_identical_states_with_float64_torques(k):
    ref, ours = pair(STATES[k])
    for step, u in enumerate(torques(k, 220)):
        # The same torque value, given to Gymnasium as float64 (its arithmetic is then all
        # float64, as ours is).
        o_ref, r_ref, te_ref, tr_ref, _ = ref.step(np.array([u], dtype=np.float64))
        o, r, te, tr, _ = ours.step(np.array([u], dtype=np.float32))
        np.testing.assert_array_equal(ours.unwrapped.state(), ref.unwrapped.state, err_msg=f"step {step}")
        # Gymnasium squares with NumPy's scalar `**`, which calls the C library's `pow`; that
        # is not always correctly rounded, while the Rust side squares exactly, so a reward
        # can differ in its last bit (the state, and so every later step, is unaffected).
        assert abs(r - r_ref) <= np.spacing(abs(r_ref)), f"step {step}: {r!r} vs {r_ref!r}"
        np.testing.assert_array_equal(o, o_ref)
        assert o.dtype == o_ref.dtype == np.float32
        assert (te, tr) == (te_ref, tr_ref), f"step {step}"
        if tr:
            assert step == 199
            break


@pytest.mark.parametrize("k", range(len(STATES)))
def test_float32_torques_agree_to_numpys_float32_rounding(k):
    # Gymnasium under NumPy 2 evaluates the torque terms in float32 when the action is
    # float32 (NEP 50 promotion); ours in float64. The difference stays at float32 rounding.
    ref, ours = pair(STATES[k])
    worst_r, worst_s = 0.0, 0.0
    for u in torques(100 + k, 50):
        a = np.array([u], dtype=np.float32)
        _, r_ref, *_ = ref.step(a)
        _, r, *_ = ours.step(a)
        worst_r = max(worst_r, abs(r - r_ref))
        worst_s = max(worst_s, float(np.max(np.abs(ours.unwrapped.state() - ref.unwrapped.state))))
    assert worst_r < 1e-5
    assert worst_s < 1e-5


def test_default_action_scale_hands_the_task_the_same_torque():
    env = uav.make("uav/Pendulum-v1")
    assert env.task_action(np.array([2.0], dtype=np.float32))[0] == 1.0
    assert env.task_action(np.array([-0.5], dtype=np.float32))[0] == -0.25
    norm = uav.make("uav/Pendulum-v1", action_scale="normalized")
    assert norm.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert norm.task_action(np.array([0.5], dtype=np.float32))[0] == 0.5
